"""The env's own demo: a PD stand on a random pallet course, with stats and a course figure."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np

from gaitor_env import constants as C
from gaitor_env.action import encode_action
from gaitor_env.plotting import plot_course


def stand_demo(seed: int = 0, seconds: float = 5.0, out_dir: str | Path = "outputs") -> dict:
    """Hold the nominal stance with the drives' PD law on a random course.

    Returns:
        Episode statistics (also printed); the course figure goes to ``out_dir``.
    """
    import gaitor_env  # noqa: F401  (registration)

    env = gym.make("GaitorPallet-v0")
    obs, info = env.reset(seed=seed)
    action = encode_action(C.NOMINAL_JOINT_POS, np.zeros(C.NUM_JOINTS), np.zeros(C.NUM_JOINTS))
    heights, forces, clipped, total, steps = [], [], 0, 0.0, 0
    for steps in range(1, int(round(seconds / C.CONTROL_DT_S)) + 1):
        obs, reward, terminated, truncated, info = env.step(action)
        heights.append(obs["base_pos"][2])
        forces.append(obs["foot_force"][:, 2].sum())
        clipped += info["torque_clipped"]
        total += reward
        if terminated or truncated:
            break
    terrain = env.unwrapped.terrain
    figure = plot_course(terrain, Path(out_dir) / f"course_seed{seed}.png",
                         title=f"random pallet course, seed {seed}")
    stats = {
        "seed": seed, "pallets": len(terrain.pallets),
        "max_pallet_height_cm": round(100 * terrain.max_height, 1),
        "seconds": round(steps * C.CONTROL_DT_S, 3),
        "terminated": bool(info["termination_reason"]),
        "termination_reason": info["termination_reason"] or "none",
        "mean_base_height_m": round(float(np.mean(heights)), 4),
        "mean_vertical_foot_force_n": round(float(np.mean(forces)), 1),
        "torque_clipped_joint_ticks": clipped, "return": round(total, 2),
        "figure": str(figure),
    }
    env.close()
    width = max(len(k) for k in stats)
    for key, value in stats.items():
        print(f"{key:<{width}}  {value}")
    return stats
