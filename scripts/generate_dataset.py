"""Generate the expert dataset: trot and crawl over pallet courses, pace on flat ground.

    python scripts/generate_dataset.py --minutes 30 --out outputs/datasets/gaitor/pallets-v0 \\
        --workers 2 --seed 0 [--resume] [--ray [ADDRESS]]

The output folder follows Minari's layout: with MINARI_DATASETS_PATH=outputs/datasets,
``minari.load_dataset("gaitor/pallets-v0")`` reads it; ``gaitor_env.dataset.DatasetReader(out)``
gives numpy arrays per episode. Kill it at any time; ``--resume`` continues the run.
"""

import argparse
import json
import sys

from expert.dataset import GenerationConfig, generate
from expert.dataset.startup import check_generation_config
from gaitor_env.arguments import (
    add_parallel_options,
    check_parallel_options,
    non_negative_int,
    output_dir,
    positive_float,
)
from gaitor_env.config import with_overrides
from gaitor_env.errors import DatasetError
from gaitor_env.parallel import optional_ray


def main(argv: list[str] | None = None) -> None:
    """Check every argument (exit 2 before anything is written), then generate."""
    defaults = GenerationConfig()
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--minutes", type=positive_float, default=defaults.minutes,
                   help="minutes of kept data (> 0)")
    p.add_argument("--out", type=output_dir, required=True, help="dataset folder")
    add_parallel_options(p)
    p.add_argument("--seed", type=non_negative_int, default=defaults.seed)
    p.add_argument("--resume", action="store_true", help="continue a killed run in --out")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--episode-lines", action="store_true",
                   help="print one JSON line per finished episode (kept or rejected) to stdout")
    p.add_argument("--config", default=None,
                   help='JSON overrides of GenerationConfig fields, e.g. \'{"pace_seconds": 10}\'')
    args = p.parse_args(argv)
    check_parallel_options(p, args)
    try:
        overrides = json.loads(args.config) if args.config else {}
        config = with_overrides(GenerationConfig(minutes=args.minutes, seed=args.seed),
                                overrides, "GenerationConfig")
        check_generation_config(config)
    except (json.JSONDecodeError, TypeError, ValueError) as err:
        p.error(f"--config: {err}")
    try:
        with optional_ray(args.ray, args.workers) as executor:
            summary = generate(config, args.out, workers=args.workers, resume=args.resume,
                               progress=not args.no_progress,
                               on_episode=_print_line if args.episode_lines else None,
                               executor=executor)
    except (DatasetError, ConnectionError) as err:
        sys.exit(f"error: {err}")
    print(json.dumps(summary, indent=2))


def _print_line(episode: dict) -> None:
    print(json.dumps({"episode": episode}), flush=True)


if __name__ == "__main__":
    main()
