"""The project's main job: Gaitor crossing a pallet course and changing gait, beside the expert.

``python scripts/demo.py`` runs it on built-in defaults: the shipped Gaitor and the shipped
expert on the same seeded course (trot), the trot -> crawl -> pace transition, a printed
comparison, and figures (and an animated GIF where offscreen rendering works) in ``outputs/``.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np

from expert import ExpertController
from expert.evaluation import run_episode, side_by_side, summarize
from gaitor.policy import GaitorPolicy
from gaitor.transition import by_gait_label, lag_monotone, plot_transition, run_transition
from gaitor_env.plotting import plot_course, save_figure
from gaitor_env.terrain import TerrainSpec

DEMO_COMMAND = {"vx": 0.5, "gait": 1.0}


def _course_run(policy, terrain: TerrainSpec, seed: int, frames: list | None):
    import gaitor_env  # noqa: F401

    env = gym.make("GaitorPallet-v0", terrain=terrain, command=DEMO_COMMAND,
                   render_mode="rgb_array" if frames is not None else None,
                   max_episode_steps=100_000).unwrapped
    if frames is None:
        return run_episode(env, policy, seed)
    original = env.step
    ticks = [0]

    def step(action):  # grab a frame every 40 ms
        out = original(action)
        ticks[0] += 1
        if ticks[0] % 16 == 0:
            frames.append(env.render())
        return out

    env.step = step
    return run_episode(env, policy, seed)


def _write_gif(frames: list, path: Path) -> Path | None:
    if not frames:
        return None
    from PIL import Image

    images = [Image.fromarray(f).resize((320, 240)) for f in frames]
    path.parent.mkdir(parents=True, exist_ok=True)
    images[0].save(path, save_all=True, append_images=images[1:], duration=40, loop=0)
    return path


def _rendering_works() -> bool:
    try:
        import mujoco

        model = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
        mujoco.Renderer(model, 32, 32).close()
        return True
    except Exception:  # no OpenGL here: figures only
        return False


def run_demo(seed: int = 0, out_dir: str | Path = "outputs/demo", video: bool = True) -> dict:
    """Run the demo; returns the numbers it prints."""
    out = Path(out_dir)
    terrain = TerrainSpec.random(np.random.default_rng(seed))
    gaitor, expert = GaitorPolicy.load(), ExpertController(gait="trot")
    frames = [] if video and _rendering_works() else None
    g_result, g_log = _course_run(gaitor, terrain, seed, frames)
    e_result, e_log = _course_run(expert, terrain, seed, None)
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
    for g, lag, duty in zip(table["gait_label"], table["lf_lh_lag"], table["duty_factors"]):
        print(f"  g = {g:+.2f}   LF-LH phase lag {lag:.2f} cycles   "
              f"duty factors {' '.join(f'{d:.2f}' for d in duty)}")
    gif = _write_gif(frames or [], out / "gaitor_course.gif")
    print(f"\nfigures: {plot}, {out / 'transition.png'}" + (f", video: {gif}" if gif else ""))
    return {"course": summaries, "transition_fell": transition.fell,
            "lag_monotone": lag_monotone(table), "lag_by_gait_label": table}


__all__ = ["run_demo"]
