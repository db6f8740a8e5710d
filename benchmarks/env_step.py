"""Env control ticks per second, and their cost relative to the raw physics they contain.

    python benchmarks/env_step.py [--ticks 2000] [--seed 0]

One run measures two episodes on the seed's random pallet course: a PD stand, and the expert
trotting over the course (its command is the behaviour check's). Every tick, ``env.step`` is
timed, and so are the ``mj_step`` calls made inside it (``substeps`` per tick, each timed by
a thin wrapper around ``mujoco.mj_step``). The ratio is env tick time / the physics inside
it (target <= 1.5, goal 1.3), from the medians over the ticks (a tick interrupted by another
process does not count) and from the means; the overhead is their difference. The expert's own time
is outside both.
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
TROT_COMMAND = {"vx": 0.5, "gait": 1.0}


class PhysicsClock:
    """Wraps ``mujoco.mj_step`` while in use and sums the time spent inside it [s]."""

    def __init__(self):
        self.seconds, self._step = 0.0, mujoco.mj_step

    def _timed(self, model, data):
        start = time.perf_counter()
        self._step(model, data)
        self.seconds += time.perf_counter() - start

    def __enter__(self):
        mujoco.mj_step = self._timed
        return self

    def __exit__(self, *exc):
        mujoco.mj_step = self._step


def timed_episode(env, obs: dict, policy, ticks: int) -> tuple[np.ndarray, np.ndarray]:
    """(env tick [s], physics inside it [s]), each (ticks,) (fewer if the robot falls), of an
    episode from ``obs``, just reset, with ``policy(obs, tick)`` choosing the actions."""
    step_s, physics_s = [], []
    with PhysicsClock() as physics:
        for tick in range(ticks):
            action = policy(obs, tick)
            physics.seconds = 0.0
            start = time.perf_counter()
            obs, _, terminated, _, _ = env.step(action)
            step_s.append(time.perf_counter() - start)
            physics_s.append(physics.seconds)
            if terminated:
                break
    return np.asarray(step_s), np.asarray(physics_s)


def report(name: str, step_s: np.ndarray, physics_s: np.ndarray) -> None:
    med_step, med_phys = np.median(step_s), np.median(physics_s)
    print(f"{name:5s} {len(step_s):5d} ticks, medians: env tick {1e6 * med_step:6.1f} us "
          f"({C.CONTROL_DT_S / med_step:4.1f}x real time), physics {1e6 * med_phys:6.1f} us, "
          f"overhead {1e6 * (med_step - med_phys):5.1f} us, ratio {med_step / med_phys:4.2f}x; "
          f"means: ratio {step_s.mean() / physics_s.mean():4.2f}x")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    from expert import ExpertController  # the walking episode's controller

    env = gym.make(gaitor_env.ENV_ID).unwrapped
    obs, _ = env.reset(seed=args.seed)
    print(f"{len(env.terrain.pallets)} pallets on the course, {env.config.substeps} physics "
          f"steps of {1e3 * env.config.physics_dt_s:.2f} ms per tick; "
          "target ratio <= 1.5x, goal 1.3x")
    report("stand", *timed_episode(env, obs, lambda obs, tick: STAND, args.ticks))

    expert = ExpertController(gait="trot")
    obs, _ = env.reset(seed=args.seed, options={"command": TROT_COMMAND})
    walk = lambda obs, tick: expert.predict(obs, episode_start=np.array([tick == 0]))[0]  # noqa: E731
    report("trot", *timed_episode(env, obs, walk, args.ticks))


if __name__ == "__main__":
    main()
