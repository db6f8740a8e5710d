"""Validate a dataset folder: schema, value ranges, no NaN, totals; print minutes per gait.

Exits 1 naming the first problem (file, episode, field, accepted range and the value found).
With ``--replay N`` it also replays the first N episodes in the env rebuilt from what each
episode stores, and exits 1 unless every replayed observation equals the stored one bit for bit
(in its stored dtype); it reports, per episode, the largest difference and the first step that
differs.

    python scripts/validate_dataset.py outputs/datasets/gaitor/pallets-v0 [--replay 10]
"""

import argparse
import json
import sys

import gymnasium as gym

import gaitor_env  # registers the env
from gaitor_env.arguments import non_negative_int
from gaitor_env.dataset import DatasetReader, validate
from gaitor_env.dataset.replay import replay_dataset
from gaitor_env.errors import DatasetError

OLD_FORMATS = ("gaitor.dataset/1",)  # datasets whose stored actions are not what the env got


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("path", help="dataset folder (or its data/ folder or main_data.hdf5)")
    p.add_argument("--replay", type=non_negative_int, default=0, metavar="N",
                   help="replay the first N episodes and compare their observations (default 0)")
    args = p.parse_args()
    env = gym.make(gaitor_env.ENV_ID)
    try:
        report = validate(args.path, env.observation_space, env.action_space)
        replays = [r.to_dict() for r in replay_dataset(args.path, args.replay)]
    except (DatasetError, FileNotFoundError) as err:
        sys.exit(f"invalid dataset: {err}")
    out = {"valid": True, "episodes": report.episodes, "steps": report.steps,
           "minutes": round(report.minutes, 3),
           "minutes_per_gait": {k: round(v, 3) for k, v in report.minutes_per_gait.items()}}
    if args.replay:
        out["replay"] = replays
    print(json.dumps(out, indent=2))
    bad = [r for r in replays if not r["bit_exact"]]
    if bad:
        old = DatasetReader(args.path).format in OLD_FORMATS
        sys.exit("replay mismatch: " + "; ".join(
            f"episode {r['episode']} first differs at step {r['first_diff_step']} "
            f"({r['first_diff_key']}), max abs difference {r['max_abs_diff']:.3g}"
            + (f", packages changed since recording: {r['versions_changed']}"
               if r["versions_changed"] else "") for r in bad)
            + (" (a dataset of format 1: its generator stepped the env with float64 actions "
               "and stored them rounded to float32, so its episodes do not replay bit for bit)"
               if old else ""))


if __name__ == "__main__":
    main()
