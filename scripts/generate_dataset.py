"""Generate the expert dataset: trot and crawl over pallet courses, pace on flat ground.

    python scripts/generate_dataset.py --minutes 30 --out outputs/datasets/gaitor/pallets-v0 \\
        --workers 2 --seed 0 [--resume]

The output folder follows Minari's layout: with MINARI_DATASETS_PATH=outputs/datasets,
``minari.load_dataset("gaitor/pallets-v0")`` reads it; ``gaitor_env.dataset.DatasetReader(out)``
gives numpy arrays per episode. Kill it at any time; ``--resume`` continues the run.
"""

import argparse
import json
import os
import sys

from expert.dataset import GenerationConfig, generate
from gaitor_env.config import with_overrides
from gaitor_env.errors import DatasetError


def main() -> None:
    defaults = GenerationConfig()
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--minutes", type=float, default=defaults.minutes, help="minutes of kept data")
    p.add_argument("--out", required=True, help="dataset folder")
    p.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    p.add_argument("--seed", type=int, default=defaults.seed)
    p.add_argument("--resume", action="store_true", help="continue a killed run in --out")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--episode-lines", action="store_true",
                   help="print one JSON line per finished episode (kept or rejected) to stdout")
    p.add_argument("--config", default=None,
                   help='JSON overrides of GenerationConfig fields, e.g. \'{"pace_seconds": 10}\'')
    args = p.parse_args()
    if args.minutes <= 0 or args.workers < 1:
        p.error("--minutes must be > 0 and --workers >= 1")
    try:
        overrides = json.loads(args.config) if args.config else {}
        config = with_overrides(GenerationConfig(minutes=args.minutes, seed=args.seed),
                                overrides, "GenerationConfig")
    except (json.JSONDecodeError, TypeError, ValueError) as err:
        p.error(f"--config: {err}")
    try:
        summary = generate(config, args.out, workers=args.workers, resume=args.resume,
                           progress=not args.no_progress,
                           on_episode=_print_line if args.episode_lines else None)
    except DatasetError as err:
        sys.exit(f"error: {err}")
    print(json.dumps(summary, indent=2))


def _print_line(episode: dict) -> None:
    print(json.dumps({"episode": episode}), flush=True)


if __name__ == "__main__":
    main()
