"""Per-part time of the expert's tick, two code trees interleaved in one run (A, B, A, B ...).

    python benchmarks/wbc_ab.py --a ../before --b . [--rounds 10] [--ticks 200]

Each tree runs in a worker process of its own (PYTHONPATH set to the tree) that walks the trot
expert on the seed-1 course (a fresh episode every 1600 ticks or on a fall); the driver asks the
workers for ``--ticks`` ticks in turn and sums, per part, the time each spent. It prints the
mean us per tick of each part for A and B and their ratio B/A. Parts: the whole tick, the
measured state (of which the rigid-body dynamics), the guarded WBC (of which the problem
assembly, ``_fill`` or else ``problem``, and the QP solve), the inverse kinematics. Times are
the thread's CPU time, so that other processes on a shared machine count less.
"""

import argparse
import json
import os
import subprocess
import sys
import time

SEED, EPISODE_TICKS = 1, 1600
COMMAND = {"vx": 0.5, "gait": 1.0}


class _Timed:
    def __init__(self, fn, totals, name):
        self.fn, self.totals, self.name = fn, totals, name

    def __call__(self, *args, **kwargs):
        start = time.thread_time()
        try:
            return self.fn(*args, **kwargs)
        finally:
            self.totals[self.name] = self.totals.get(self.name, 0.0) + time.thread_time() - start


def worker() -> None:
    """Answers "run N" lines on stdin with the per-part seconds of N ticks (a JSON line)."""
    import gymnasium as gym
    import numpy as np

    import expert.controller as expert_controller
    import gaitor_env
    from expert import ExpertController

    totals: dict[str, float] = {}
    measured_cls = expert_controller.Measured
    original = measured_cls.from_observation.__func__
    timed_measured = _Timed(lambda obs, model: original(measured_cls, obs, model), totals,
                            "measured")
    measured_cls.from_observation = staticmethod(timed_measured)
    env = gym.make(gaitor_env.ENV_ID).unwrapped
    state = {"tick": EPISODE_TICKS}

    def new_episode():
        ctrl = ExpertController(gait="trot")
        robot = ctrl.robot
        robot.dynamics = _Timed(robot.dynamics, totals, "dynamics")
        robot.inverse_kinematics = _Timed(robot.inverse_kinematics, totals, "ik")
        ctrl._guard.command = _Timed(ctrl._guard.command, totals, "wbc")
        assembly = "_fill" if hasattr(ctrl.wbc, "_fill") else "problem"  # what solve calls
        setattr(ctrl.wbc, assembly, _Timed(getattr(ctrl.wbc, assembly), totals, "assembly"))
        ctrl.wbc.solver.solve = _Timed(ctrl.wbc.solver.solve, totals, "qp")
        state["ctrl"] = ctrl
        state["obs"], _ = env.reset(seed=SEED, options={"command": COMMAND})
        state["tick"] = 0

    for line in sys.stdin:
        ticks = int(line.split()[1])
        totals.clear()
        for _ in range(ticks):
            if state["tick"] >= EPISODE_TICKS:
                new_episode()
            start = time.thread_time()
            action, _ = state["ctrl"].predict(state["obs"],
                                              episode_start=np.array([state["tick"] == 0]))
            totals["tick"] = totals.get("tick", 0.0) + time.thread_time() - start
            state["obs"], _, terminated, _, _ = env.step(action)
            state["tick"] = EPISODE_TICKS if terminated else state["tick"] + 1
        print(json.dumps(totals), flush=True)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--a", required=True, help="tree A (e.g. the baseline)")
    p.add_argument("--b", required=True, help="tree B (e.g. this worktree)")
    p.add_argument("--rounds", type=int, default=10)
    p.add_argument("--ticks", type=int, default=200)
    args = p.parse_args()
    procs = {}
    for name, tree in (("A", args.a), ("B", args.b)):
        env = dict(os.environ, PYTHONPATH=os.path.abspath(tree), OPENBLAS_NUM_THREADS="1",
                   OMP_NUM_THREADS="1")
        procs[name] = subprocess.Popen([sys.executable, __file__, "--worker"], env=env,
                                       stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    sums = {"A": {}, "B": {}}
    for _ in range(args.rounds + 1):  # the first round warms up and is not counted
        for name, proc in procs.items():
            proc.stdin.write(f"run {args.ticks}\n")
            proc.stdin.flush()
            got = json.loads(proc.stdout.readline())
            if _ == 0:
                continue
            for part, seconds in got.items():
                sums[name][part] = sums[name].get(part, 0.0) + seconds
    for proc in procs.values():
        proc.stdin.close()
        proc.wait()
    ticks = args.rounds * args.ticks
    print(f"{ticks} ticks each, interleaved in {args.rounds} rounds; us per tick")
    print(f"{'part':10s} {'A':>9s} {'B':>9s} {'B/A':>6s}")
    for part in ("tick", "measured", "dynamics", "wbc", "assembly", "qp", "ik"):
        a = 1e6 * sums["A"].get(part, float("nan")) / ticks
        b = 1e6 * sums["B"].get(part, float("nan")) / ticks
        print(f"{part:10s} {a:9.1f} {b:9.1f} {b / a:6.2f}")


if __name__ == "__main__":
    if sys.argv[1:] == ["--worker"]:
        worker()
    else:
        main()
