"""Record whole-body QP cases of a walking expert, with the answers of the code that runs it.

    PYTHONPATH=../before python benchmarks/record_wbc_cases.py tests/data/wbc_cases.npz

Walks the trot expert on the seed-1 course (vx 0.5 m/s) and keeps, at chosen ticks, what the
guarded WBC got (the ``Dynamics`` and the ``WBCReference``) and the inverse-kinematics query of
the tick. The ticks: a consecutive block across the first stance change (four feet, some
unloading, then two), and ticks of every other QP shape met (three feet, four feet with and
without unloading caps, a tick whose strict QP failed). Beside the cases it stores the answers
of the code on PYTHONPATH, which the tests compare against (tests/expert/test_wbc_recorded.py):
the IK's joints, and the torques, forces and joint commands of a cold solve of each case
(strict, NaN where infeasible, and relaxed) and of one warm-started controller solving the
block in order; the dynamics of each case's robot state are the recorded ``Dynamics`` itself.
Run it with the code whose answers should be kept (the baseline before a change that must not
change them).
"""

import argparse
import os

import gymnasium as gym
import numpy as np

import gaitor_env  # registers the env
from expert import ExpertController, WBCInfeasible
from expert.kinematics import RobotModel
from expert.wbc import WholeBodyController
from gaitor_env.state import RobotState

SEED, TICKS = 1, 1600
COMMAND = {"vx": 0.5, "gait": 1.0}
BLOCK = 24  # consecutive ticks of the block
SCATTERED = 4  # further ticks of each kind
DYN_FIELDS = ("q", "v", "mass_matrix", "nonlinear", "base_rot", "base_ang_vel_world", "foot_pos",
              "foot_vel", "foot_jac", "foot_drift", "com", "com_vel", "com_jac", "com_drift")
REF_FIELDS = ("stance", "com_pos", "com_vel", "com_acc", "base_rot", "base_ang_vel",
              "base_ang_acc", "foot_pos", "foot_vel", "foot_acc", "joint_pos")


def walk() -> list[dict]:
    """Every tick's WBC inputs, IK query and whether its QP failed."""
    env = gym.make(gaitor_env.ENV_ID).unwrapped
    obs, _ = env.reset(seed=SEED, options={"command": COMMAND})
    ctrl = ExpertController(gait="trot")
    ticks, command, ik = [], ctrl._guard.command, ctrl.robot.inverse_kinematics

    def record_command(dyn, ref, joint_pos):
        ticks[-1].update(dyn=dyn, ref=ref)
        return command(dyn, ref, joint_pos)

    def record_ik(base_pos, base_rot, feet, guess):
        ticks[-1]["ik"] = tuple(np.array(a, dtype=float) for a in (base_pos, base_rot, feet, guess))
        return ik(base_pos, base_rot, feet, guess)

    ctrl._guard.command, ctrl.robot.inverse_kinematics = record_command, record_ik
    for tick in range(TICKS):
        ticks.append({})
        action, _ = ctrl.predict(obs, episode_start=np.array([tick == 0]))
        ticks[-1]["failed"] = ctrl.last_tick.qp_failed
        obs, _, terminated, _, _ = env.step(action)
        if terminated:
            break
    return ticks


def choose(ticks: list[dict]) -> list[int]:
    """The block (ending BLOCK // 2 ticks after the first change to two feet), then SCATTERED
    ticks of every other kind, evenly spread over the walk."""
    nc = np.array([int(t["ref"].stance.sum()) for t in ticks])
    capped = np.array([t["ref"].max_normal_force is not None for t in ticks])
    first_two = int(np.flatnonzero(nc == 2)[0])
    block = list(range(first_two - BLOCK // 2, first_two + BLOCK // 2))
    chosen = list(block)
    kinds = [(nc == 3), (nc == 4) & capped, (nc == 4) & ~capped, (nc == 2)]
    for kind in kinds:
        pool = [i for i in np.flatnonzero(kind) if i not in chosen]
        chosen += [pool[k] for k in np.linspace(0, len(pool) - 1, SCATTERED).astype(int)]
    chosen += [i for i, t in enumerate(ticks) if t["failed"] and i not in chosen]
    return [int(i) for i in chosen]


def answers(cases: list[dict], block: int) -> dict[str, np.ndarray]:
    """The code's dynamics, IK joints and WBC commands (cold strict, cold relaxed, warm block)."""
    robot = RobotModel()
    for c in cases:  # the cases' dynamics are the code's answers for their states
        again = robot.dynamics(RobotState.from_pinocchio(c["dyn"].q, c["dyn"].v))
        assert all(np.array_equal(getattr(again, f), getattr(c["dyn"], f)) for f in DYN_FIELDS)
    out = {"ik_joints": np.stack([robot.inverse_kinematics(*c["ik"]) for c in cases])}
    for name, relaxed in (("strict", False), ("relaxed", True)):
        cmds = []
        for c in cases:
            try:
                cmds.append(WholeBodyController(robot).solve(c["dyn"], c["ref"], relaxed))
            except WBCInfeasible:
                cmds.append(None)
        out.update(commands(name, cmds))
    warm = WholeBodyController(robot)
    out.update(commands("warm", [warm.solve(c["dyn"], c["ref"]) for c in cases[:block]]))
    return out


def commands(name: str, cmds: list) -> dict[str, np.ndarray]:
    out = {}
    for field, shape in (("torques", (12,)), ("joint_pos", (12,)), ("joint_vel", (12,)),
                         ("forces", (4, 3))):
        out[f"{name}_{field}"] = np.stack([np.full(shape, np.nan) if c is None
                                           else getattr(c, field) for c in cmds])
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("path", help="the .npz to write")
    args = p.parse_args()
    ticks = walk()
    chosen = choose(ticks)
    cases = [ticks[i] for i in chosen]
    data = {"tick": np.array(chosen), "block": np.array(BLOCK)}
    for f in DYN_FIELDS:
        data[f"dyn_{f}"] = np.stack([getattr(c["dyn"], f) for c in cases])
    for f in REF_FIELDS:
        data[f"ref_{f}"] = np.stack([getattr(c["ref"], f) for c in cases])
    data["ref_max_normal_force"] = np.stack([
        np.full(4, np.nan) if c["ref"].max_normal_force is None else c["ref"].max_normal_force
        for c in cases])
    data["ref_com_xy_stiff"] = np.array([c["ref"].com_xy_stiff for c in cases])
    data["ref_friction_coefficient"] = np.array([
        np.nan if c["ref"].friction_coefficient is None else c["ref"].friction_coefficient
        for c in cases])
    for k, name in enumerate(("base_pos", "base_rot", "feet", "guess")):
        data[f"ik_{name}"] = np.stack([c["ik"][k] for c in cases])
    data.update(answers(cases, BLOCK))
    os.makedirs(os.path.dirname(os.path.abspath(args.path)), exist_ok=True)
    np.savez_compressed(args.path, **data)
    print(f"{len(cases)} cases (ticks {chosen}) -> {args.path} "
          f"({os.path.getsize(args.path) / 1e3:.0f} kB)")


if __name__ == "__main__":
    main()
