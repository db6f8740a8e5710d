"""The project's main job: Gaitor crossing a pallet course and changing gait, beside the expert.

``python scripts/demo.py`` runs it on built-in defaults: the shipped Gaitor and the shipped
expert on the same seeded course (trot), the trot -> crawl -> pace transition, a printed
comparison, and figures (and an animated GIF where offscreen rendering works) in
``outputs/demo/``. The course is the one ``scripts/evaluate.py`` runs for the same seed.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np

import gaitor_env
from expert import ExpertController
from gaitor.policy import GaitorPolicy
from gaitor.transition import (
    by_gait_label,
    format_by_gait_label,
    lag_monotone,
    plot_transition,
    run_transition,
)
from gaitor_env.constants import CONTROL_DT_S
from gaitor_env.evaluation import run_episode, side_by_side, summarize
from gaitor_env.gaits import GAIT_TABLE
from gaitor_env.io import atomic_path
from gaitor_env.pallet_env import GaitorPalletEnv
from gaitor_env.plotting import plot_course, save_figure

DEMO_COMMAND = GAIT_TABLE["trot"].evaluation_command
DEMO_SEED = 1
"""The default course: the one the evaluation runs for seed 1 (docs/experiments.md#demo-course)."""

FRAME_PERIOD_S = 0.04
"""Time between two frames of the video (25 frames per second)."""
GIF_SIZE_PX = (320, 240)


class SnapshotRecorder(gym.Wrapper):
    """Keeps the MuJoCo joint state ``qpos`` every ``period_s`` of an episode.

    The video is drawn from these afterwards: starting an OpenGL context changes the last bits
    of the floating-point arithmetic, and so the rest of a run that rendered while it walked.
    """

    def __init__(self, env: GaitorPalletEnv, period_s: float = FRAME_PERIOD_S):
        super().__init__(env)
        self.every_ticks = max(int(round(period_s / CONTROL_DT_S)), 1)
        self.snapshots: list[np.ndarray] = []  # each (nq,) MuJoCo qpos
        self._ticks = 0

    def reset(self, *, seed: int | None = None,
              options: dict | None = None) -> tuple[dict, dict]:
        """Reset the env and start an empty list of snapshots."""
        self.snapshots, self._ticks = [], 0
        return self.env.reset(seed=seed, options=options)

    def step(self, action: np.ndarray) -> tuple[dict, float, bool, bool, dict]:
        """Step the env; keep its ``qpos`` if a frame falls on this tick."""
        out = self.env.step(action)
        self._ticks += 1
        if self._ticks % self.every_ticks == 0:
            self.snapshots.append(self.env.unwrapped.scene.data.qpos.copy())
        return out


def _course_env() -> GaitorPalletEnv:
    """The env of a course run; ``reset(seed=s)`` draws the course the evaluation runs for s."""
    return gym.make(gaitor_env.ENV_ID, command=DEMO_COMMAND, render_mode="rgb_array",
                    max_episode_steps=100_000).unwrapped


def _render_errors() -> tuple[type[Exception], ...]:
    """What a missing offscreen OpenGL raises: GLFW without a display (``mujoco.FatalError``),
    no EGL or OSMesa library (``ImportError``, PyOpenGL's ``Error``), no context
    (``RuntimeError``)."""
    import mujoco

    errors: list[type[Exception]] = [ImportError, RuntimeError, mujoco.FatalError]
    try:
        from OpenGL.error import Error as GLError
    except ImportError:
        return tuple(errors)
    return (*errors, GLError)


def _write_gif(env: GaitorPalletEnv, snapshots: list[np.ndarray], path: Path) -> Path | None:
    """Draw the kept states offscreen into an animated GIF; None where rendering fails."""
    import mujoco
    from PIL import Image

    try:
        frames = []
        for qpos in snapshots:
            env.scene.data.qpos[:] = qpos
            mujoco.mj_forward(env.scene.model, env.scene.data)
            frames.append(Image.fromarray(env.render()).resize(GIF_SIZE_PX))
    except _render_errors():  # no OpenGL here: figures only
        return None
    finally:
        env.close()
    if not frames:
        return None
    with atomic_path(path) as tmp:
        frames[0].save(tmp, format="GIF", save_all=True, append_images=frames[1:],
                       duration=int(round(1e3 * FRAME_PERIOD_S)), loop=0)
    return path


def run_demo(seed: int = DEMO_SEED, out_dir: str | Path = "outputs/demo",
             video: bool = True) -> dict:
    """Run the demo; returns the numbers it prints."""
    out = Path(out_dir)
    gaitor, expert = GaitorPolicy.load(), ExpertController(gait="trot")
    g_env = _course_env()
    recorder = SnapshotRecorder(g_env) if video else None
    g_result, g_log = run_episode(recorder or g_env, gaitor, seed)
    e_result, _ = run_episode(_course_env(), expert, seed)
    terrain = g_env.terrain
    summaries = {"gaitor": summarize([g_result]), "expert": summarize([e_result])}
    print(f"pallet course of seed {seed}: {len(terrain.pallets)} pallets up to "
          f"{100 * terrain.max_height:.1f} cm, goal at x = {terrain.goal_x:.2f} m")
    print(side_by_side(summaries))
    plot = plot_course(terrain, out / "course.png", trajectory=g_log.array("base_pos")[:, :2],
                       title=f"Gaitor on the course of seed {seed}: "
                             f"{'crossed' if g_result.success else 'did not cross'}")
    transition = run_transition(gaitor, seed)
    table = by_gait_label(transition)
    save_figure(plot_transition(transition), out / "transition.png")
    print(f"\ntransition trot -> crawl -> pace -> trot: "
          f"{'fell' if transition.fell else 'no fall'} in {transition.seconds:.1f} s")
    print(format_by_gait_label(table))
    gif = _write_gif(g_env, recorder.snapshots, out / "gaitor_course.gif") if recorder else None
    print(f"\nfigures: {plot}, {out / 'transition.png'}" + (f", video: {gif}" if gif else ""))
    return {"course": summaries, "transition_fell": transition.fell,
            "lag_monotone": lag_monotone(table), "lag_by_gait_label": table}


__all__ = ["DEMO_COMMAND", "DEMO_SEED", "FRAME_PERIOD_S", "SnapshotRecorder", "run_demo"]
