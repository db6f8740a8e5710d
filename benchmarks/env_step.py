"""Env control ticks per second, and their cost relative to the raw physics they contain.

    python benchmarks/env_step.py [--ticks 4000] [--seed 0]

One run measures both: ``env.step`` over a random pallet course under a PD stand, then the
same number of ticks of bare ``mj_step`` calls (``substeps`` per tick) on the same model.
The ratio is env tick time / raw physics time (goal: <= 1.3).
"""

import argparse
import time

import gymnasium as gym
import mujoco
import numpy as np

import gaitor_env  # registers the env
from gaitor_env import constants as C
from gaitor_env.action import encode_action


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=4000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    env = gym.make(gaitor_env.ENV_ID).unwrapped
    env.reset(seed=args.seed)
    action = encode_action(C.NOMINAL_JOINT_POS, np.zeros(12), np.zeros(12))
    start = time.perf_counter()
    for _ in range(args.ticks):
        env.step(action)
    env_s = (time.perf_counter() - start) / args.ticks

    model, data = env.scene.model, env.scene.data
    substeps = env.config.substeps
    start = time.perf_counter()
    for _ in range(args.ticks):
        for _ in range(substeps):
            mujoco.mj_step(model, data)
    raw_s = (time.perf_counter() - start) / args.ticks

    print(f"pallets on the course        {len(env.terrain.pallets)}")
    print(f"physics steps per tick       {substeps} x {1e3 * env.config.physics_dt_s:.2f} ms")
    print(f"env tick                     {1e6 * env_s:8.1f} us  ({1 / env_s:8.0f} ticks/s, "
          f"{C.CONTROL_DT_S / env_s:5.1f}x real time)")
    print(f"raw mj_step x {substeps} per tick      {1e6 * raw_s:8.1f} us  "
          f"({1 / raw_s:8.0f} ticks/s)")
    print(f"ratio env / raw physics      {env_s / raw_s:8.2f}x  (goal <= 1.3x)")


if __name__ == "__main__":
    main()
