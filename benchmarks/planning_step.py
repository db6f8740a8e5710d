"""Time of the expert's planning parts per tick, this tree against another, interleaved.

    python benchmarks/planning_step.py --other ../before [--rounds 3] [--replays 3]
                                       [--lean] [--replan-ticks N]

The observations of one closed-loop trot episode on the random course of ``--seed`` (recorded
once with the tree of ``--other``) are replayed through fresh experts of each tree in turn
(A = ``--other``, B = this tree, A, B, ...; ``--replays`` experts per process), with a stopwatch
on every part of the tick. A part's time at each of its calls is the least over all replays
of that tree (the replays make the same calls: the least is the one no other job on the
machine disturbed); the table shows their sum per tick. "planning" is the whole tick less the
observation's dynamics (``Measured.from_observation``), the inverse kinematics and the guarded
WBC solve, tick by tick (its least over the replays, as for a part); ``--lean`` times those
three parts only, so no stopwatch of another part adds to it.
"""

import argparse
import json
import os
import pickle
import subprocess
import sys
import tempfile
from pathlib import Path

from stopwatch import Stopwatch  # benchmarks/, the script's folder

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


def replay(observations: list, lean: bool, replan_ticks: int | None) -> dict[str, list[float]]:
    """{part: [s] of each call} of a fresh expert replaying the observations (``lean``: only
    the parts left out of "planning" are timed; ``replan_ticks``: the expert's, else the
    default)."""
    import dataclasses

    import numpy as np

    import expert.controller as controller_module
    from expert import ExpertConfig, ExpertController

    config = ExpertConfig() if replan_ticks is None else dataclasses.replace(
        ExpertConfig(), replan_ticks=replan_ticks)
    expert = ExpertController(gait="trot", config=config)
    watches = {}
    for name, (owner, attr) in PARTS.items():
        if lean and name not in EXCLUDED:
            continue
        obj = expert if owner is None else getattr(expert, owner, None)
        if obj is not None and hasattr(obj, attr):
            watches[name] = Stopwatch(getattr(obj, attr))
            setattr(obj, attr, watches[name])
    measured_cls = controller_module.Measured
    original = measured_cls.from_observation
    measured_cls.from_observation = watches["Measured.from_observation"] = Stopwatch(original)
    act = watches["act"] = Stopwatch(expert.act)
    try:
        for tick, obs in enumerate(observations):
            if tick == 0:
                expert.reset()
            act({k: np.array(v) for k, v in obs.items()})
    finally:
        measured_cls.from_observation = original
    times = {name: w.each for name, w in watches.items()}
    # each excluded part runs once a tick: the planning time of each tick
    times["planning"] = [total - sum(parts) for total, *parts in zip(
        times["act"], *(times[name] for name in EXCLUDED), strict=True)]
    return times


def worker(path: str, replays: int, lean: bool, replan_ticks: int | None) -> None:
    """Print {part: least [s] of each call over ``replays`` replays} as JSON."""
    with open(path, "rb") as f:
        observations = pickle.load(f)
    least = None
    for _ in range(replays):
        times = replay(observations, lean, replan_ticks)
        least = times if least is None else {
            k: [min(a, b) for a, b in zip(least[k], v, strict=True)] for k, v in times.items()}
    print(json.dumps(least))


def run_worker(tree: str, path: str, replays: int, flags: list[str]) -> dict:
    env = dict(os.environ, PYTHONPATH=tree, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    done = subprocess.run([sys.executable, str(Path(__file__).resolve()), "worker", path,
                           "--replays", str(replays), *flags],
                          env=env, capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("mode", nargs="?", default="compare", choices=["compare", "worker", "record"])
    p.add_argument("path", nargs="?", help="worker/record: the observations' pickle")
    p.add_argument("--other", help="compare: the code tree to compare against (A)")
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--replays", type=int, default=3, help="replays per worker process")
    p.add_argument("--ticks", type=int, default=2000)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--lean", action="store_true",
                   help="time only the parts left out of planning (no stopwatch on the others)")
    p.add_argument("--replan-ticks", type=int, default=None,
                   help="B's ExpertConfig.replan_ticks (A keeps its default)")
    args = p.parse_args()
    if args.mode == "worker":
        return worker(args.path, args.replays, args.lean, args.replan_ticks)
    if args.mode == "record":
        return record(args.path, args.seed, args.ticks)
    if not args.other:
        p.error("compare needs --other TREE (a checkout of the code to compare against)")
    this = str(HERE.parent)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "obs.pkl")
        env = dict(os.environ, PYTHONPATH=args.other, OPENBLAS_NUM_THREADS="1",
                   OMP_NUM_THREADS="1")
        subprocess.run([sys.executable, str(Path(__file__).resolve()), "record", path,
                        "--seed", str(args.seed), "--ticks", str(args.ticks)], env=env, check=True)
        with open(path, "rb") as f:
            ticks = len(pickle.load(f))
        least: dict[str, dict[str, list[float]]] = {"A": {}, "B": {}}
        for _ in range(args.rounds):
            lean = ["--lean"] if args.lean else []
            replan = [] if args.replan_ticks is None else ["--replan-ticks", str(args.replan_ticks)]
            for side, tree, flags in (("A", args.other, lean), ("B", this, lean + replan)):
                for part, each in run_worker(tree, path, args.replays, flags).items():
                    old = least[side].get(part)
                    least[side][part] = each if old is None else [
                        min(a, b) for a, b in zip(old, each, strict=True)]
    us = {side: {part: 1e6 * sum(each) / ticks for part, each in parts.items()}
          for side, parts in least.items()}
    print(f"A = {args.other}, B = {this}"
          + ("" if args.replan_ticks is None else f" (replan_ticks={args.replan_ticks})")
          + f"; us per tick over {ticks} ticks, each call's least time over {args.rounds} x "
          f"{args.replays} interleaved replays" + (" (lean)" if args.lean else ""))
    print(f"{'part':28s} {'A':>9s} {'B':>9s} {'B/A':>6s}")
    for part in list(PARTS) + ["Measured.from_observation", "act", "planning"]:
        a, b = us["A"].get(part, float("nan")), us["B"].get(part, float("nan"))
        print(f"{part:28s} {a:9.1f} {b:9.1f} {b / a if a else float('nan'):6.2f}")


if __name__ == "__main__":
    main()
