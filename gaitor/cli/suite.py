"""The evaluation suite (:mod:`gaitor_env.suite`): the expert and/or Gaitor over every
category of one part of the suite, side by side, with the ratio Gaitor / expert; one table.

    python scripts/evaluate.py --suite validation --json outputs/suite_val.json \\
        --markdown outputs/suite_val.md                  # tune on this part only
    python scripts/evaluate.py --suite validation --categories trot-0.3 pace-0.3 --episodes 3
    python scripts/evaluate.py --suite test --json outputs/suite_test.json --resume
    python scripts/evaluate.py --suite test --ray 10.0.0.1:6379   # on a cluster

The JSON is rewritten (atomically) after every category and controller, so a stopped run keeps
the rows it finished; ``--resume`` reuses those of the ``--json`` file (same part, same seeds)
and runs the rest.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import get_args

from gaitor.cli.evaluate import (
    ControllerName,
    add_controller_options,
    check_policy_config,
    report_json,
)
from gaitor.cli.sweep import controller_for_gait, run_and_write
from gaitor_env.arguments import (
    add_parallel_options,
    check_parallel_options,
    output_path,
    positive_int,
)
from gaitor_env.io import atomic_write_text
from gaitor_env.parallel import Executor
from gaitor_env.suite import CATEGORY_KEYS, SUITE_PARTS, Category, ratio_row, suite, suite_markdown
from gaitor_env.sweep import run_sweep

DESCRIPTION = ("The evaluation suite: the expert and/or Gaitor over every category of one "
               "part of the suite, side by side, with the ratio Gaitor / expert.")
REFERENCE = "expert"
"""The controller the others are divided by in the ratio rows."""


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The command line's options (``argv``: default ``sys.argv[1:]``)."""
    p = argparse.ArgumentParser(prog="evaluate.py", description=DESCRIPTION)
    p.add_argument("--suite", required=True, choices=list(SUITE_PARTS),
                   help="validation (seeds 1000..: tune here) or test (seeds 0..: report)")
    p.add_argument("--controllers", "--controller", dest="controller", nargs="+",
                   choices=get_args(ControllerName), default=["expert", "gaitor"])
    p.add_argument("--categories", nargs="+", choices=CATEGORY_KEYS, default=None,
                   metavar="CATEGORY", help="some of: " + " ".join(CATEGORY_KEYS))
    p.add_argument("--episodes", type=positive_int, default=None,
                   help="at most this many episodes per category (quick runs)")
    add_controller_options(p)
    add_parallel_options(p)
    p.add_argument("--json", type=output_path, default=None,
                   help="write the report here (after every category)")
    p.add_argument("--markdown", type=output_path, default=None, help="write the table here")
    p.add_argument("--resume", action="store_true",
                   help="reuse the categories the --json file already holds")
    args = p.parse_args(argv)
    check_parallel_options(p, args)
    check_policy_config(p, args)
    if len(set(args.controller)) != len(args.controller):
        p.error(f"argument --controllers: each controller once, got {args.controller}")
    if args.resume:
        if args.json is None:
            p.error("--resume reuses the rows of the --json file; give --json")
        try:
            args.previous = previous_report(args.json, args.suite)
        except ValueError as err:
            p.error(f"--resume: {err}")
    return args


def previous_report(path: Path, part: str) -> dict:
    """The suite report at ``path`` to resume (an empty one where no file is yet).

    Raises:
        ValueError: if the file is not a suite report of ``part``.
    """
    if not path.exists():
        return {}
    try:
        report = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise ValueError(f"{str(path)!r} is not JSON ({err})") from None
    if not isinstance(report, dict) or not isinstance(report.get("controllers"), dict):
        raise ValueError(f"{str(path)!r} is not a suite report (no 'controllers')")
    if report.get("suite") != part:
        raise ValueError(f"{str(path)!r} holds the suite part {report.get('suite')!r}, not "
                         f"{part!r}")
    return report


def new_report(args: argparse.Namespace, categories: list[Category]) -> dict:
    """The empty report of a run, with its settings."""
    return {"suite": args.suite, "first_seed": SUITE_PARTS[args.suite],
            "categories": [c.key for c in categories],
            "settings": {"planner": args.planner, "checkpoint": args.checkpoint or "shipped",
                         "policy_config": args.policy_config or {},
                         "expert_config": args.expert_config or {}},
            "controllers": {}, "ratios": {}, "ratio_label": "", "timings": {}}


def finished_row(previous: dict, label: str, category: Category) -> dict | None:
    """The row of ``category`` by ``label`` in a resumed report, if it ran the same seeds
    and the same condition."""
    row = previous.get("controllers", {}).get(label, {}).get(category.key)
    return row if isinstance(row, dict) and row.get("seeds") == category.seeds \
        and row.get("condition") == category.name else None


def run_category(args: argparse.Namespace, category: Category, report: dict,
                 labels: dict[str, str], executor: Executor | None) -> None:
    """Every controller over ``category`` (reusing a resumed row), then its ratios; the
    ``--json`` file is rewritten after each row."""
    previous = getattr(args, "previous", {})
    for name in args.controller:
        label, ran = labels[name], category.for_controller(name)
        row = finished_row(previous, label, ran)
        started = time.perf_counter()
        if row is None:
            row = run_sweep(lambda gait, name=name: controller_for_gait(name, args, gait)[0],
                            [ran], None, workers=args.workers, executor=executor)[0]
            report["timings"].setdefault(label, {})[category.key] = {
                "wall_s": time.perf_counter() - started}
        else:
            old = previous.get("timings", {}).get(label, {}).get(category.key)
            if old is not None:
                report["timings"].setdefault(label, {})[category.key] = old
        report["controllers"].setdefault(label, {})[category.key] = row
        print(f"{label} | {row['condition']}: {100 * row['success_rate']:.0f} % of "
              f"{row['episodes']} (failed {row['failed_seeds']})", flush=True)
        save(args, report)
    reference = labels.get(REFERENCE)
    for name in args.controller:
        if reference is not None and name != REFERENCE:
            rows = report["controllers"]
            report["ratios"][category.key] = ratio_row(rows[labels[name]][category.key],
                                                       rows[reference][category.key])
            report["ratio_label"] = f"{labels[name]} / {reference}"
    save(args, report)


def save(args: argparse.Namespace, report: dict) -> None:
    """Rewrite the ``--json`` file (atomically), if there is one."""
    if args.json is not None:
        atomic_write_text(args.json, report_json(report))


def main(argv: list[str] | None = None) -> dict:
    """Run the suite the command line asks for; returns the report."""
    args = parse_args(argv)
    categories = suite(args.suite, args.categories, args.episodes)
    report = new_report(args, categories)
    labels = {name: controller_for_gait(name, args, "trot")[1] for name in args.controller}

    def run(executor: Executor | None) -> tuple[dict, str]:
        for category in categories:
            run_category(args, category, report, labels, executor)
        return report, suite_markdown(report)

    return run_and_write(args, run)


if __name__ == "__main__":
    main()
