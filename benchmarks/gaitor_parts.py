"""Where a Gaitor tick's time goes, part by part, on one core; with ``--baseline``, before ->
after against another source tree, interleaved in one run.

    python benchmarks/gaitor_parts.py [--ticks 800] [--rounds 3] [--baseline ../before]

Gaitor trots at 0.5 m/s on flat ground (seed 0) and on the seed's random course (seed 1), a
stopwatch on each part of ``GaitorPolicy.act``. Each row is the part's mean time per tick [us];
the indented rows are within the row above them. "learned" is the networks' part as
benchmarks/policy_step.py counts it (encoders and planner, decoder and predictor, the decoded
footholds); "Gaitor's own" is the tick less the WBC, the learned part and the rows marked
"(expert)" or "(env)" (it still holds the smaller calls into those packages).

With ``--baseline`` each round runs both trees, each in a fresh process, in alternating order
(A, B, B, A, A, B ...); the table gives the median over the rounds of each and the median of
the rounds' ratios.
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one core, before numpy loads
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

RUNS = {"flat": ("flat", 0), "course": (None, 1)}  # name -> (terrain, seed)
ROWS = (  # (key, label)
    ("tick", "Gaitor tick (act)"),
    ("wbc", "  WBC (guarded QP)"),
    ("learned", "  learned part"),
    ("observation", "  observation"),
    ("dynamics", "    dynamics (expert)"),
    ("footholds", "  next footholds (less learned)"),
    ("terrain", "  terrain history"),
    ("reference", "  WBC reference"),
    ("support", "    support terrain (expert)"),
    ("heights", "    height-map queries (env)"),
    ("rest", "  rest of act"),
    ("own", "Gaitor's own"),
)


def instrument(policy) -> dict:
    """Stopwatches on the parts of ``policy``'s tick (instance attributes; the height map's
    queries and the observation on their classes): name -> Stopwatch."""
    from stopwatch import Stopwatch  # benchmarks/, the script's folder

    from gaitor.tick_input import TickInput
    from gaitor_env.height_map import HeightMap

    parts = {"dynamics": (policy.robot, "dynamics"), "wbc": (policy.wbc, "command"),
             "latents": (policy.runtime, "latents"), "decode": (policy.runtime, "decode"),
             "decoded_feet": (policy.footholds, "decoded_footholds"),
             "footholds": (policy.footholds, "predict"), "terrain": (policy.terrain, "step"),
             "reference": (policy.reference, "build"),
             "support": (policy.reference.support, "update")}
    watches = {}
    for name, (owner, attr) in parts.items():
        watches[name] = Stopwatch(getattr(owner, attr))
        setattr(owner, attr, watches[name])
    watches["observation"] = Stopwatch(TickInput.from_observation)
    TickInput.from_observation = watches["observation"]
    for attr in ("height_at", "local_span_at"):
        watches[attr] = Stopwatch(getattr(HeightMap, attr))
        setattr(HeightMap, attr, lambda self, *a, _w=watches[attr]: _w(self, *a))
    return watches


def per_tick(watches: dict, tick) -> dict:
    """The rows of :data:`ROWS` [us per tick] from the stopwatches and the tick's."""
    n = tick.calls
    us = {name: 1e6 * w.seconds / n for name, w in watches.items()}
    out = {"tick": 1e6 * tick.seconds / n, "wbc": us["wbc"], "dynamics": us["dynamics"],
           "learned": us["latents"] + us["decode"] + us["decoded_feet"],
           "observation": us["observation"], "footholds": us["footholds"] - us["decoded_feet"],
           "terrain": us["terrain"], "reference": us["reference"], "support": us["support"],
           "heights": us["height_at"] + us["local_span_at"]}
    out["rest"] = out["tick"] - sum(out[k] for k in (
        "wbc", "learned", "observation", "footholds", "terrain", "reference"))
    out["own"] = out["tick"] - sum(out[k] for k in (
        "wbc", "learned", "dynamics", "support", "heights"))
    return out


def run(terrain, seed: int, ticks: int) -> dict:
    """Per-tick rows of one closed-loop run of Gaitor."""
    import gymnasium as gym
    from stopwatch import Stopwatch

    import gaitor_env
    from gaitor.policy import GaitorPolicy
    from gaitor_env.terrain import TerrainSpec

    options = {"terrain": TerrainSpec.flat()} if terrain == "flat" else {}
    env = gym.make(gaitor_env.ENV_ID, command={"vx": 0.5, "gait": 1.0},
                   max_episode_steps=ticks + 1, **options).unwrapped
    policy = GaitorPolicy.load()
    watches = instrument(policy)
    act = Stopwatch(policy.act)
    obs, _ = env.reset(seed=seed)
    for _ in range(ticks):
        obs, _, terminated, _, _ = env.step(act(obs))
        if terminated:
            break
    return per_tick(watches, act)


def measure(tree: str, ticks: int) -> dict:
    """The runs of :data:`RUNS` in a fresh process on the source tree ``tree``."""
    env = dict(os.environ, PYTHONPATH=tree)
    done = subprocess.run([sys.executable, __file__, "--worker", "--ticks", str(ticks)],
                          env=env, cwd=tree, capture_output=True, text=True, check=False)
    if done.returncode:
        raise RuntimeError(f"the run on {tree} failed:\n{done.stderr}")
    return json.loads(done.stdout.splitlines()[-1])


def table(results: dict[str, list[dict]]) -> None:
    """Print the median over the rounds of each row per tree and, with two trees, the median
    of the rounds' ratios (the second tree's over the first's, each round's pair run back to
    back: what a slowly changing load on the machine cancels from)."""
    names = list(results)
    for run_name in RUNS:
        head = "".join(f"{n:>12s}" for n in names) + ("       ratio" if len(names) > 1 else "")
        print(f"--- {run_name}, us per tick (median of {len(results[names[0]])} rounds)")
        print(f"{'':32s}{head}")
        for key, label in ROWS:
            rounds = np.array([[r[run_name][key] for r in results[n]] for n in names])
            line = f"{label:32s}" + "".join(f"{m:12.1f}" for m in np.median(rounds, axis=1))
            if len(names) > 1 and rounds[0].all():
                line += f"{np.median(rounds[-1] / rounds[0]):12.2f}"
            print(line)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ticks", type=int, default=800)
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--baseline", default=None, help="another source tree to compare with")
    p.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.worker:
        print(json.dumps({name: run(*spec, args.ticks) for name, spec in RUNS.items()}))
        return
    here = str(Path(__file__).resolve().parents[1])
    trees = {"baseline": args.baseline, "this tree": here} if args.baseline else {
        "this tree": here}
    results = {name: [] for name in trees}
    for i in range(args.rounds):
        for name in list(trees)[::1 if i % 2 == 0 else -1]:  # ABBA: a drifting load cancels
            results[name].append(measure(trees[name], args.ticks))
    table(results)


if __name__ == "__main__":
    main()
