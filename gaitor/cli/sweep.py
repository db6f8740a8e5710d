"""The robustness sweep: the expert and/or Gaitor over the same seeded random courses at each
commanded speed, ground friction, payload and push of :mod:`gaitor_env.sweep`; one table.

    python scripts/sweep.py --controller expert gaitor --episodes 30 \\
        --json outputs/sweep.json --markdown outputs/sweep.md
    python scripts/sweep.py --gaits trot --groups friction --seed 1000   # validation seeds
    python scripts/sweep.py --controller expert gaitor --ray 10.0.0.1:6379  # on a cluster

Seeds 0.. are the sweep's reported courses; tune on others (e.g. ``--seed 1000``). The JSON is
rewritten after every cell, so a stopped sweep keeps the cells it finished.
"""

from __future__ import annotations

import argparse
import functools
import sys
import time
from collections.abc import Callable
from typing import get_args

from gaitor.cli.evaluate import (
    ControllerName,
    add_controller_options,
    check_policy_config,
    policy_factory,
    report_json,
    write,
)
from gaitor_env.arguments import (
    add_parallel_options,
    check_parallel_options,
    non_negative_int,
    output_path,
    positive_int,
)
from gaitor_env.gaits import PALLET_GAITS
from gaitor_env.io import atomic_write_text
from gaitor_env.parallel import Executor, optional_ray
from gaitor_env.policy import Policy
from gaitor_env.sweep import robustness_conditions, run_sweep, sweep_markdown

GROUPS = ("speed", "friction", "payload", "push")


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The command line's options (``argv``: default ``sys.argv[1:]``)."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--controller", nargs="+", choices=get_args(ControllerName),
                   default=["expert"])
    p.add_argument("--gaits", nargs="+", choices=PALLET_GAITS, default=list(PALLET_GAITS))
    p.add_argument("--groups", nargs="+", choices=GROUPS, default=list(GROUPS),
                   help="which kinds of cells to run")
    p.add_argument("--episodes", type=positive_int, default=30, help="courses per cell")
    p.add_argument("--seed", type=non_negative_int, default=0,
                   help="first seed; every cell uses seed .. seed+N-1")
    add_controller_options(p)
    add_parallel_options(p)
    p.add_argument("--json", type=output_path, default=None,
                   help="write the table's data here (after every cell)")
    p.add_argument("--markdown", type=output_path, default=None, help="write the table here")
    args = p.parse_args(argv)
    check_parallel_options(p, args)
    check_policy_config(p, args)
    return args


def controller_for_gait(name: ControllerName, args: argparse.Namespace,
                        gait: str) -> tuple[Callable[[], Policy], str]:
    """The picklable factory of controller ``name`` walking ``gait``, and its label."""
    gait_args = argparse.Namespace(**{**vars(args), "gait": gait})
    return policy_factory(name, gait_args)


def main(argv: list[str] | None = None) -> dict:
    """Run the sweep the command line asks for; returns the report (label -> rows)."""
    args = parse_args(argv)
    conditions = [c for c in robustness_conditions(args.gaits) if c.group in args.groups]
    seeds = list(range(args.seed, args.seed + args.episodes))

    def run(executor: Executor | None) -> tuple[dict, str]:
        tables, report = _run(args, conditions, seeds, executor)
        return report, sweep_markdown(tables)

    return run_and_write(args, run)


def run_and_write(args: argparse.Namespace,
                  run: Callable[[Executor | None], tuple[dict, str]]) -> dict:
    """``run(executor)`` on the executor ``--ray`` / ``--workers`` name, then the report it
    returns to ``--json`` and its Markdown table to stdout and ``--markdown``; returns the
    report. An unreachable ``--ray`` address exits with its error."""
    try:
        with optional_ray(args.ray, args.workers) as executor:
            report, table = run(executor)
    except ConnectionError as err:  # --ray ADDRESS where no cluster answers
        sys.exit(f"error: {err}")
    write(args.json, report_json(report))
    print(table)
    write(args.markdown, table + "\n")
    return report


def _run(args: argparse.Namespace, conditions: list, seeds: list[int],
         executor: Executor | None) -> tuple[dict, dict]:
    """Every controller over every condition; (label -> rows, the report)."""
    tables, report = {}, {"seeds": seeds, "controllers": {}}
    for name in args.controller:
        label = controller_for_gait(name, args, args.gaits[0])[1]
        rows = tables.setdefault(label, [])
        started = time.perf_counter()

        def done(row: dict, label=label, rows=rows) -> None:
            rows.append(row)
            print(f"{label} | {row['condition']}: {100 * row['success_rate']:.0f} % "
                  f"(failed {row['failed_seeds']})", flush=True)
            report["controllers"][label] = rows
            if args.json is not None:
                atomic_write_text(args.json, report_json(report))

        run_sweep(functools.partial(_factory, name, args), conditions, seeds,
                  workers=args.workers, executor=executor, on_row=done)
        report.setdefault("timings", {})[label] = {"wall_s": time.perf_counter() - started}
    return tables, report


def _factory(name: ControllerName, args: argparse.Namespace, gait: str) -> Callable[[], Policy]:
    return controller_for_gait(name, args, gait)[0]


if __name__ == "__main__":
    main()
