"""The project's main job: Gaitor crossing a pallet course and changing gait, beside the expert.

``python scripts/demo.py`` runs it on built-in defaults: the shipped Gaitor and the shipped
expert on the same seeded course (trot), the trot -> crawl -> pace transition, a printed
comparison, and figures (and an animated GIF where offscreen rendering works) in
``outputs/demo/``. The course is the one ``scripts/evaluate.py`` runs for the same seed.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym

from expert import ExpertController
from gaitor_env.evaluation import run_episode, side_by_side, summarize
from gaitor.policy import GaitorPolicy
from gaitor.transition import (by_gait_label, format_by_gait_label, lag_monotone,
                               plot_transition, run_transition)
from gaitor_env.plotting import plot_course, save_figure

DEMO_COMMAND = {"vx": 0.5, "gait": 1.0}


def _course_run(policy, seed: int, snapshots: list | None):
    """One episode on the course the env draws from ``seed`` (the course ``scripts/evaluate.py``
    runs for that seed); returns (result, log, env). With ``snapshots``, the joint state every
    40 ms is kept there for the video, which is drawn afterwards: starting an OpenGL context
    changes the last bits of the floating-point arithmetic, and so the rest of a run."""
    import gaitor_env  # noqa: F401

    env = gym.make("GaitorPallet-v0", command=DEMO_COMMAND, render_mode="rgb_array",
                   max_episode_steps=100_000).unwrapped
    if snapshots is not None:
        original, ticks = env.step, [0]

        def step(action):
            out = original(action)
            ticks[0] += 1
            if ticks[0] % 16 == 0:
                snapshots.append(env.scene.data.qpos.copy())
            return out

        env.step = step
    result, log = run_episode(env, policy, seed)
    return result, log, env


def _write_gif(env, snapshots: list, path: Path) -> Path | None:
    """Draw the kept states offscreen into an animated GIF; None where rendering fails."""
    import mujoco
    from PIL import Image

    try:
        frames = []
        for qpos in snapshots:
            env.scene.data.qpos[:] = qpos
            mujoco.mj_forward(env.scene.model, env.scene.data)
            frames.append(Image.fromarray(env.render()).resize((320, 240)))
    except Exception:  # no OpenGL here: figures only
        return None
    if not frames:
        return None
    path.parent.mkdir(parents=True, exist_ok=True)
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=40, loop=0)
    return path


# The default course, the second of the evaluation's 100 (two pallets up to 10.7 cm). The first,
# seed 0, Gaitor crossed in all eleven 100-course runs before its landing guard, and fell on it
# in the one run with it (see the README).
DEMO_SEED = 1


def run_demo(seed: int = DEMO_SEED, out_dir: str | Path = "outputs/demo",
             video: bool = True) -> dict:
    """Run the demo; returns the numbers it prints."""
    out = Path(out_dir)
    gaitor, expert = GaitorPolicy.load(), ExpertController(gait="trot")
    snapshots = [] if video else None
    g_result, g_log, g_env = _course_run(gaitor, seed, snapshots)
    e_result, _, _ = _course_run(expert, seed, None)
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
    gif = _write_gif(g_env, snapshots, out / "gaitor_course.gif") if video else None
    print(f"\nfigures: {plot}, {out / 'transition.png'}" + (f", video: {gif}" if gif else ""))
    return {"course": summaries, "transition_fell": transition.fell,
            "lag_monotone": lag_monotone(table), "lag_by_gait_label": table}


__all__ = ["DEMO_SEED", "run_demo"]
