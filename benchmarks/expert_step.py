"""Time of the expert's parts and the real-time factor of env + expert, on one core.

    python benchmarks/expert_step.py [--ticks 2000] [--gait trot]

One run, flat ground, the gait's evaluation speed: the rigid-body dynamics of the measured
state, the inverse kinematics of the planned feet, the whole-body QP solve (problem assembly +
proxsuite), the expert's whole tick (planning, IK, QP), the env's step, and the real-time
factor of the closed loop (target >= 6x, goal 10x). benchmarks/wbc_ab.py compares the WBC's parts of
two code trees in one run.
"""

import argparse
import time

import gymnasium as gym
from stopwatch import Stopwatch  # benchmarks/, the script's folder

import gaitor_env  # registers the env
from expert import ExpertController
from gaitor_env.constants import CONTROL_DT_S
from gaitor_env.gaits import GAIT_TABLE
from gaitor_env.terrain import TerrainSpec


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=2000)
    parser.add_argument("--gait", choices=sorted(GAIT_TABLE), default="trot")
    args = parser.parse_args()
    spec = GAIT_TABLE[args.gait]

    env = gym.make(gaitor_env.ENV_ID, terrain=TerrainSpec.flat(), command=spec.evaluation_command,
                   max_episode_steps=args.ticks + 1).unwrapped
    expert = ExpertController(gait=args.gait)
    qp = expert.wbc.solve = Stopwatch(expert.wbc.solve)
    dynamics = expert.robot.dynamics = Stopwatch(expert.robot.dynamics)
    ik = expert.robot.inverse_kinematics = Stopwatch(expert.robot.inverse_kinematics)
    act = Stopwatch(expert.act)
    step = Stopwatch(env.step)
    obs, _ = env.reset(seed=0)
    start = time.perf_counter()
    for _ in range(args.ticks):
        obs, *_ = step(act(obs))
    loop = (time.perf_counter() - start) / args.ticks

    print(f"gait                      {args.gait} at {spec.evaluation_speed_mps} m/s, flat ground")
    print(f"rigid-body dynamics       {dynamics.per_call_us():8.1f} us per tick")
    print(f"inverse kinematics        {ik.per_call_us():8.1f} us per tick")
    print(f"WBC solve (QP + assembly) {qp.per_call_us():8.1f} us per tick")
    print(f"expert tick (all of it)   {act.per_call_us():8.1f} us")
    print(f"env step                  {step.per_call_us():8.1f} us")
    print(f"closed loop               {1e6 * loop:8.1f} us per tick, "
          f"{CONTROL_DT_S / loop:5.1f}x real time (target >= 6x, goal 10x)")


if __name__ == "__main__":
    main()
