"""One DAgger round: Gaitor drives seeded tasks, the expert takes over before its falls (or at
a random tick), and those episodes are written as a dataset folder of their own.

    python scripts/dagger.py --checkpoint gaitor/weights/gaitor.pt \\
        --out outputs/datasets/dagger-1 --minutes 12 --workers 2 [--seed 100000] [--resume] \\
        [--config JSON] [--rules JSON] [--policy-config JSON]

Then retrain on the reference dataset and every round's folder: ``python
scripts/train_gaitor.py --data outputs/datasets/gaitor/pallets-v0 outputs/datasets/dagger-1``.
``--minutes`` counts whole kept episodes (Gaitor's part and the expert's); the summary also
gives the expert's minutes (``teacher_minutes``), the part that training learns from. See
:mod:`gaitor.dagger` for where the expert takes over and what is kept.
"""

import argparse
import json
import sys

from expert.dataset import GenerationConfig, generate
from expert.dataset.startup import check_generation_config
from gaitor.dagger import DaggerRunner, HandoverRules, teacher_seconds
from gaitor.policy_config import GaitorPolicyConfig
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

DEFAULT_SEED = 100_000  # task seeds apart from the dataset's (0 on) and every evaluation's
# Gaitor falls most in trot. No crawl: in Gaitor's crawl the measured contacts agree with the
# schedule at its clock's phase too rarely for a hand-over (docs/experiments.md#dagger).
DEFAULT_GAIT_MIX = ("trot", "trot", "pace")


def _json(parser: argparse.ArgumentParser, name: str, text: str | None) -> dict:
    try:
        value = json.loads(text) if text else {}
    except json.JSONDecodeError as err:
        parser.error(f"{name}: not JSON ({err})")
    if not isinstance(value, dict):
        parser.error(f"{name}: expected a JSON object of field overrides, got {text}")
    return value


def main(argv: list[str] | None = None) -> None:
    """Check every argument (exit 2 before anything is written), then collect the round."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--checkpoint", default=None,
                   help="the Gaitor checkpoint that drives (default: the shipped weights)")
    p.add_argument("--out", type=output_dir, required=True, help="the round's dataset folder")
    p.add_argument("--minutes", type=positive_float, default=12.0,
                   help="minutes of kept episodes, Gaitor's part included (> 0)")
    add_parallel_options(p)
    p.add_argument("--seed", type=non_negative_int, default=DEFAULT_SEED,
                   help="first task seed (task i has seed + i)")
    p.add_argument("--resume", action="store_true", help="continue a killed run in --out")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--config", default=None,
                   help="JSON overrides of the tasks' GenerationConfig fields (default gait "
                        f"mix {list(DEFAULT_GAIT_MIX)})")
    p.add_argument("--rules", default=None, help="JSON overrides of HandoverRules fields")
    p.add_argument("--policy-config", default=None,
                   help="JSON overrides of the driving Gaitor's GaitorPolicyConfig fields")
    args = p.parse_args(argv)
    check_parallel_options(p, args)
    try:
        config = with_overrides(GenerationConfig(minutes=args.minutes, seed=args.seed,
                                                 gait_mix=DEFAULT_GAIT_MIX),
                                _json(p, "--config", args.config), "GenerationConfig")
        check_generation_config(config)
        rules = with_overrides(HandoverRules(), _json(p, "--rules", args.rules), "HandoverRules")
        overrides = _json(p, "--policy-config", args.policy_config)
        GaitorPolicyConfig().with_overrides(overrides)
    except (TypeError, ValueError) as err:
        p.error(str(err))
    if args.checkpoint is not None:
        from gaitor.checkpoint import load_checkpoint

        try:
            load_checkpoint(args.checkpoint)
        except (FileNotFoundError, ValueError) as err:
            p.error(f"--checkpoint: {err}")
    runner = DaggerRunner(args.checkpoint, json.dumps(overrides, sort_keys=True), rules)
    try:
        with optional_ray(args.ray, args.workers) as executor:
            summary = generate(config, args.out, workers=args.workers, resume=args.resume,
                               progress=not args.no_progress, executor=executor,
                               runner=runner)
    except (DatasetError, ConnectionError) as err:
        sys.exit(f"error: {err}")
    summary["teacher_minutes"] = round(teacher_seconds(args.out) / 60, 3)
    print(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
