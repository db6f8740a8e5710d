"""Time of the expert's planning parts per tick, this tree against another, interleaved.

    python benchmarks/planning_step.py [--other /work/baseline] [--rounds 3] [--ticks 2000]

The observations of one closed-loop trot episode on the random course of ``--seed`` (recorded
once with the tree of ``--other``) are replayed through a fresh expert of each tree in turn
(A = ``--other``, B = this tree, A, B, ...), each in its own process, with a stopwatch on every
part of the tick. "planning" is the whole tick less the observation's dynamics
(``Measured.from_observation``), the inverse kinematics and the guarded WBC solve. Prints the
mean per-tick time of every part for A and B (the best of the rounds) and their ratio. The
parts are timed in CPU time of the thread (``time.thread_time``), so time the process spends
waiting for a core (other jobs on the machine) does not count.
"""

import argparse
import json
import os
import pickle
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
# part -> (owner path from the controller, attribute): wrapped by a stopwatch when present
PARTS = {
    "velocity.corrected": ("_velocity", "corrected"),
    "GaitTimer.advance": ("_timer", "advance"),
    "LegStates.update": ("_legs", "update"),
    "HeightMapCache.get": ("_maps", "get"),
    "FootholdScheduler.tick": ("_footholds", "tick"),
    "footstep_state": ("_motion", "footstep_state"),
    "FootholdScheduler.replan": ("_footholds", "replan"),
    "WBCReferenceBuilder.update": ("_motion", "update"),
    "LegStates.reference": ("_legs", "reference"),
    "_base": ("_motion", "_base"),
    "IK": ("robot", "inverse_kinematics"),
    "guard.command": ("_guard", "command"),
    "_record": (None, "_record"),
}
EXCLUDED = ("Measured.from_observation", "IK", "guard.command")


def record(path: str, seed: int, ticks: int) -> None:
    """Pickle the observations of one closed-loop trot episode (fewer ticks if it falls)."""
    import gymnasium as gym
    import numpy as np

    import gaitor_env
    from expert import ExpertController

    env = gym.make(gaitor_env.ENV_ID).unwrapped
    obs, _ = env.reset(seed=seed, options={"command": {"vx": 0.5, "gait": 1.0}})
    expert, out = ExpertController(gait="trot"), []
    for tick in range(ticks):
        out.append({k: np.array(v) for k, v in obs.items()})
        action, _ = expert.predict(obs, episode_start=np.array([tick == 0]))
        obs, _, terminated, _, _ = env.step(action)
        if terminated:
            break
    with open(path, "wb") as f:
        pickle.dump(out, f)


class CPUStopwatch:
    """A Stopwatch (benchmarks/stopwatch.py) on the thread's CPU time."""

    def __init__(self, fn):
        self.fn, self.seconds = fn, 0.0

    def __call__(self, *args, **kwargs):
        start = time.thread_time()
        try:
            return self.fn(*args, **kwargs)
        finally:
            self.seconds += time.thread_time() - start


def worker(path: str) -> None:
    """Replay the observations through a fresh expert; print {part: us per tick} as JSON."""
    import numpy as np

    import expert.controller as controller_module
    from expert import ExpertController

    with open(path, "rb") as f:
        observations = pickle.load(f)
    expert = ExpertController(gait="trot")
    watches = {}
    for name, (owner, attr) in PARTS.items():
        obj = expert if owner is None else getattr(expert, owner, None)
        if obj is not None and hasattr(obj, attr):
            watches[name] = CPUStopwatch(getattr(obj, attr))
            setattr(obj, attr, watches[name])
    measured_cls = controller_module.Measured
    from_obs = CPUStopwatch(measured_cls.from_observation)
    measured_cls.from_observation = from_obs
    watches["Measured.from_observation"] = from_obs
    act = watches["act"] = CPUStopwatch(expert.act)
    for tick, obs in enumerate(observations):
        act_obs = {k: np.array(v) for k, v in obs.items()}
        if tick == 0:
            expert.reset()
        act(act_obs)
    ticks = len(observations)
    out = {name: w.seconds * 1e6 / ticks for name, w in watches.items()}
    out["planning"] = out["act"] - sum(out.get(name, 0.0) for name in EXCLUDED)
    print(json.dumps(out))


def run_worker(tree: str, path: str) -> dict:
    env = dict(os.environ, PYTHONPATH=tree, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    done = subprocess.run([sys.executable, str(Path(__file__).resolve()), "worker", path],
                          env=env, capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("mode", nargs="?", default="compare", choices=["compare", "worker", "record"])
    p.add_argument("path", nargs="?", help="worker/record: the observations' pickle")
    p.add_argument("--other", default="/work/baseline", help="the tree to compare against (A)")
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--ticks", type=int, default=2000)
    p.add_argument("--seed", type=int, default=1)
    args = p.parse_args()
    if args.mode == "worker":
        return worker(args.path)
    if args.mode == "record":
        return record(args.path, args.seed, args.ticks)
    this = str(HERE.parent)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "obs.pkl")
        env = dict(os.environ, PYTHONPATH=args.other, OPENBLAS_NUM_THREADS="1",
                   OMP_NUM_THREADS="1")
        subprocess.run([sys.executable, str(Path(__file__).resolve()), "record", path,
                        "--seed", str(args.seed), "--ticks", str(args.ticks)], env=env, check=True)
        runs = {"A": [], "B": []}
        for _ in range(args.rounds):
            runs["A"].append(run_worker(args.other, path))
            runs["B"].append(run_worker(this, path))
    best = {k: {part: min(r.get(part, float("nan")) for r in v) for part in v[0]}
            for k, v in runs.items()}
    print(f"A = {args.other}, B = {this}; us per tick, best of {args.rounds} interleaved rounds")
    print(f"{'part':28s} {'A':>9s} {'B':>9s} {'B/A':>6s}")
    for part in list(PARTS) + ["Measured.from_observation", "act", "planning"]:
        a, b = best["A"].get(part, float("nan")), best["B"].get(part, float("nan"))
        print(f"{part:28s} {a:9.1f} {b:9.1f} {b / a if a else float('nan'):6.2f}")


if __name__ == "__main__":
    main()
