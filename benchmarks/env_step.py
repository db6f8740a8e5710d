"""Env control ticks per second, and their cost relative to the raw physics they contain.

    python benchmarks/env_step.py [--ticks 2000] [--seed 0]

One run measures two episodes on the seed's random pallet course: a PD stand, and the expert
trotting over the course. Every tick ``env.step`` is timed, and so are the ``substeps``
``mj_step`` calls of that very tick, replayed on a copy of the simulation taken just before it
(same state, same drive set-points, same external force; the replay must land on the env's
state bit for bit). The ratio is env tick time / the physics inside it (goal: <= 1.3); the
overhead is their difference. The expert's own time is outside both.
"""

import argparse
import time

import gymnasium as gym
import mujoco
import numpy as np

import gaitor_env  # registers the env
from gaitor_env import constants as C
from gaitor_env.action import encode_action

STAND = encode_action(C.NOMINAL_JOINT_POS, np.zeros(12), np.zeros(12))


def timed_episode(env, obs: dict, policy, ticks: int) -> tuple[np.ndarray, np.ndarray]:
    """(env tick [s], physics of that tick [s]), each (ticks,) (fewer if the robot falls), of
    an episode from ``obs``, just reset, with ``policy(obs, tick)`` choosing the actions."""
    model, data = env.scene.model, env.scene.data
    shadow = mujoco.MjData(model)
    substeps = env.config.substeps
    step_s, physics_s = [], []
    for tick in range(ticks):
        action = policy(obs, tick)
        mujoco.mj_copyData(shadow, model, data)
        start = time.perf_counter()
        obs, _, terminated, _, _ = env.step(action)
        step_s.append(time.perf_counter() - start)
        shadow.ctrl[:] = data.ctrl  # no pushes: the external force stays as copied
        start = time.perf_counter()
        for _ in range(substeps):
            mujoco.mj_step(model, shadow)
        physics_s.append(time.perf_counter() - start)
        if not (np.array_equal(shadow.qpos, data.qpos) and np.array_equal(shadow.qvel, data.qvel)):
            raise RuntimeError(f"tick {tick}: the replayed physics left the env's state")
        if terminated:
            break
    return np.asarray(step_s), np.asarray(physics_s)


def report(name: str, step_s: np.ndarray, physics_s: np.ndarray) -> None:
    mean, phys = step_s.mean(), physics_s.mean()
    median_ratio = np.median(step_s) / np.median(physics_s)
    print(f"{name:6s} {len(step_s):5d} ticks  env tick {1e6 * mean:7.1f} us "
          f"({C.CONTROL_DT_S / mean:5.1f}x real time)  physics {1e6 * phys:7.1f} us  "
          f"overhead {1e6 * (mean - phys):6.1f} us  ratio {mean / phys:5.2f}x "
          f"(medians {median_ratio:5.2f}x)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    from expert import ExpertController  # the walking episode's controller

    env = gym.make(gaitor_env.ENV_ID).unwrapped
    obs, _ = env.reset(seed=args.seed)
    print(f"pallets on the course {len(env.terrain.pallets)}, physics steps per tick "
          f"{env.config.substeps} x {1e3 * env.config.physics_dt_s:.2f} ms; goal ratio <= 1.3x")
    report("stand", *timed_episode(env, obs, lambda obs, tick: STAND, args.ticks))

    expert = ExpertController(gait="trot")
    obs, _ = env.reset(seed=args.seed, options={"command": {"vx": 0.5, "gait": 1.0}})
    walk = lambda obs, tick: expert.predict(obs, episode_start=np.array([tick == 0]))[0]  # noqa: E731
    report("trot", *timed_episode(env, obs, walk, args.ticks))


if __name__ == "__main__":
    main()
