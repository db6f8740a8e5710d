"""Evaluate controllers in GaitorPallet-v0 over seeded episodes.

    python scripts/evaluate.py --controller expert --gait trot --episodes 100 --seed 0 \\
        --json outputs/expert_trot.json
    python scripts/evaluate.py --controller expert gaitor --gait trot --episodes 100 \\
        --json outputs/compare.json --markdown outputs/compare.md
    python scripts/evaluate.py --controller gaitor --experiment transition --episodes 10
    python scripts/evaluate.py --controller gaitor --seeds 1,2,4  # chosen courses
    python scripts/evaluate.py --controller gaitor --policy-config '{"stance_threshold": 0.6}'
    python scripts/evaluate.py --controller expert --episodes 500 --ray 10.0.0.1:6379  # cluster
    python scripts/evaluate.py --suite validation --controllers expert gaitor  # the suite

``--suite {validation,test}`` runs the evaluation suite instead, with options of its own
(:mod:`gaitor.cli.suite`; ``--suite validation --help`` lists them).

Courses are drawn from the seeds (``--terrain FILE.json`` for a fixed one, ``--terrain flat``
for flat ground); the command defaults to the gait's evaluation speed
(:data:`gaitor_env.gaits.GAIT_TABLE`). Several controllers run on the same seeds; the report
(JSON, and Markdown with ``--markdown``) puts them side by side.
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Literal, get_args

from expert.controller import ExpertConfig, ExpertController
from expert.rl_footstep import PLANNER_NAMES, RLFootstepPlanner
from gaitor_env.arguments import (
    add_parallel_options,
    check_parallel_options,
    float_in,
    non_negative_int,
    output_dir,
    output_path,
    positive_float,
    positive_int,
)
from gaitor_env.commands import CommandSchedule
from gaitor_env.evaluation import FLAT_EPISODE_S, evaluate, format_table, side_by_side, summarize
from gaitor_env.gaits import GAIT_NAMES, GAIT_TABLE
from gaitor_env.io import atomic_write_text
from gaitor_env.parallel import optional_ray
from gaitor_env.policy import Policy
from gaitor_env.terrain import RandomCourseConfig, TerrainSpec

ControllerName = Literal["expert", "gaitor"]
Experiment = Literal["courses", "transition"]
FLAT_TERRAIN = "flat"
"""``--terrain flat``: flat ground instead of a course."""
MAX_EPISODE_S = 3600.0
"""[s] the longest ``--max-seconds`` (an hour of simulated time per episode)."""
MAX_ADDED_MASS_KG = 20.0
"""[kg] the heaviest ``--added-mass`` payload accepted."""
MIN_ADDED_MASS_KG = -10.0
"""[kg] the most ``--added-mass`` may take off the base (a lighter base)."""


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The command line's options (``argv``: default ``sys.argv[1:]``)."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--controller", nargs="+", choices=get_args(ControllerName),
                   default=["expert"])
    p.add_argument("--experiment", choices=get_args(Experiment), default="courses")
    p.add_argument("--gait", choices=sorted(GAIT_NAMES), default="trot")
    add_controller_options(p)
    p.add_argument("--episodes", type=positive_int, default=20)
    p.add_argument("--seed", type=non_negative_int, default=0,
                   help="first seed; episodes use seed .. seed+N-1")
    p.add_argument("--seeds", type=seed_list, default=None,
                   help="comma-separated seeds, e.g. 1,2,4 (instead of --seed and --episodes)")
    p.add_argument("--terrain", default=None,
                   help=f"course JSON, '{FLAT_TERRAIN}', or omit for random")
    p.add_argument("--command", type=command_json, default=None,
                   help='JSON, e.g. \'{"vx": 0.4, "gait": 1}\'')
    p.add_argument("--max-seconds", type=float_in(0.1, MAX_EPISODE_S, "s"), default=None,
                   help=f"episode length; default {FLAT_EPISODE_S:g} s on flat ground, 1.5x "
                        "the course time")
    p.add_argument("--friction", type=positive_float, default=None,
                   help="override the ground friction (> 0)")
    p.add_argument("--added-mass", type=float_in(MIN_ADDED_MASS_KG, MAX_ADDED_MASS_KG, "kg"),
                   default=0.0, help="payload on the base [kg] (< 0: a lighter base)")
    add_parallel_options(p)
    p.add_argument("--json", type=output_path, default=None, help="write the report here")
    p.add_argument("--markdown", type=output_path, default=None,
                   help="write a Markdown table here")
    p.add_argument("--figures", type=output_dir, default=Path("outputs/transition"),
                   help="transition experiment: where the figures go")
    args = p.parse_args(argv)
    check_parallel_options(p, args)
    if args.ray is not None and args.experiment != "courses":
        p.error("--ray runs the courses experiment; the transition experiment runs on the "
                "local pool (leave --ray out)")
    try:
        args.course = course_override(args)
    except (OSError, TypeError, ValueError) as err:
        p.error(f"argument --terrain: {err}")
    check_policy_config(p, args)
    return args


def add_controller_options(parser: argparse.ArgumentParser) -> None:
    """``--planner`` (the expert's), ``--checkpoint`` and ``--policy-config`` (Gaitor's): what
    :func:`policy_factory` builds the controllers from."""
    parser.add_argument("--planner", choices=PLANNER_NAMES, default="auto",
                        help="footstep planner of the expert (auto: rl when its weights are "
                             "shipped)")
    parser.add_argument("--checkpoint", default=None, help="Gaitor weights (default: shipped)")
    parser.add_argument("--policy-config", type=json_dict, default=None,
                        help='Gaitor: JSON overrides of GaitorPolicyConfig fields, e.g. '
                             '\'{"stance_threshold": 0.6, "wbc": {"swing_weight": 10}}\'')
    parser.add_argument("--expert-config", type=json_dict, default=None,
                        help='the expert: JSON overrides of ExpertConfig fields, e.g. '
                             '\'{"slip": {"slippery_friction": 0.3}, "cadence_schedule": {}}\'')


def check_policy_config(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Refuse (exit 2) a ``--policy-config`` without Gaitor among the controllers, an
    ``--expert-config`` without the expert, or overrides their config does not take."""
    from gaitor.policy_config import GaitorPolicyConfig

    for option, controller, config in (("policy-config", "gaitor", GaitorPolicyConfig()),
                                       ("expert-config", "expert", ExpertConfig())):
        overrides = getattr(args, option.replace("-", "_"), None)
        if overrides is None:
            continue
        if controller not in args.controller:
            parser.error(f"--{option} configures the {controller}; add {controller} to "
                         "--controller")
        try:
            config.with_overrides(overrides)
        except (TypeError, ValueError) as err:
            parser.error(f"--{option}: {err}")


def seed_list(text: str) -> list[int]:
    """``--seeds``: "1,2,4" -> [1, 2, 4]."""
    try:
        seeds = [int(part) for part in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated integers such as 1,2,4, got {text!r}") from None
    if any(seed < 0 for seed in seeds):
        raise argparse.ArgumentTypeError(f"seeds must be non-negative, got {text!r}")
    return seeds


def command_json(text: str) -> dict | list:
    """``--command``: a command as JSON, a dict (``{"vx": 0.4}``) or a schedule (a list of
    dicts with ``"t"``), checked as the env checks it."""
    try:
        value = json.loads(text)
        CommandSchedule.coerce(value)
    except json.JSONDecodeError as err:
        raise argparse.ArgumentTypeError(f"expected a JSON command such as "
                                         f"'{{\"vx\": 0.4}}', got {text!r} ({err})") from None
    except (TypeError, ValueError) as err:
        raise argparse.ArgumentTypeError(f"{err}") from None
    return value


def json_dict(text: str) -> dict:
    """``--policy-config``: a JSON object."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError as err:
        raise argparse.ArgumentTypeError(f"expected a JSON object, got {text!r} ({err})") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"expected a JSON object, got {text!r}")
    return value


def seeds_of(args: argparse.Namespace) -> list[int]:
    """The episodes' seeds: ``--seeds``, else ``--seed`` .. ``--seed + --episodes - 1``."""
    return args.seeds if args.seeds is not None else list(range(args.seed,
                                                                args.seed + args.episodes))


def policy_factory(name: ControllerName,
                   args: argparse.Namespace) -> tuple[Callable[[], Policy], str]:
    """A picklable factory of the named controller, and the report's label for it."""
    if name == "gaitor":
        from gaitor.policy import GaitorPolicy, GaitorPolicyConfig

        config = GaitorPolicyConfig().with_overrides(args.policy_config or {})
        return functools.partial(GaitorPolicy.load, args.checkpoint, config), "gaitor"
    planner = args.planner
    if planner == "auto":
        planner = "rl" if RLFootstepPlanner.available() else "heuristic"
    config = ExpertConfig().with_overrides(getattr(args, "expert_config", None) or {})
    return (functools.partial(ExpertController, gait=args.gait, planner=planner, config=config),
            f"expert ({planner} footsteps)")


def course_override(args: argparse.Namespace) -> dict | None:
    """The fixed course of ``--terrain`` (with ``--friction``) as a dict; None: random ones.

    Raises:
        ValueError: if the file is not a course (or ``--terrain`` names a folder).
    """
    if args.terrain is None:
        return None
    if args.terrain != FLAT_TERRAIN and Path(args.terrain).is_dir():
        raise ValueError(f"expected a course JSON file or '{FLAT_TERRAIN}', got the folder "
                         f"{args.terrain!r}")
    spec = (TerrainSpec.flat() if args.terrain == FLAT_TERRAIN
            else TerrainSpec.from_json(args.terrain))
    data = spec.to_dict()
    if args.friction is not None:
        data["friction"] = args.friction
    return data


def report_json(report: dict) -> str:
    """``report`` as strict JSON text: a value that was not measured (NaN, e.g. the tracking
    error of an episode shorter than its skip) is ``null``, as JSON has no NaN."""
    def strict(value):
        if isinstance(value, float) and not math.isfinite(value):
            return None
        if isinstance(value, dict):
            return {k: strict(v) for k, v in value.items()}
        if isinstance(value, list | tuple):
            return [strict(v) for v in value]
        return value

    return json.dumps(strict(report), indent=2, allow_nan=False)


def write(path: Path | None, text: str) -> None:
    """Write ``text`` to ``path`` atomically and say so; nothing without a path."""
    if path is None:
        return
    atomic_write_text(path, text)
    print(f"written: {path}")


def courses(args: argparse.Namespace) -> None:
    """The course experiment: every controller over the same seeds, a table each."""
    command = (args.command if args.command is not None
               else GAIT_TABLE[args.gait].evaluation_command)
    terrain = args.course
    env_kwargs = {"added_base_mass_kg": args.added_mass}
    if args.friction is not None and terrain is None:
        env_kwargs["random_course"] = RandomCourseConfig(friction=args.friction)
    report = {}
    with optional_ray(args.ray, args.workers) as executor:
        for name in args.controller:
            make_policy, label = policy_factory(name, args)
            results = evaluate(make_policy, seeds_of(args),
                               env_kwargs=env_kwargs, terrain=terrain, command=command,
                               max_seconds=args.max_seconds, workers=args.workers,
                               executor=executor)
            summary = summarize(results)
            summary["config"] = {"controller": label, "gait": args.gait, "command": command,
                                 "terrain": args.terrain or "random",
                                 "friction": args.friction, "added_mass_kg": args.added_mass,
                                 "seeds": seeds_of(args)}
            if name == "gaitor":
                summary["config"].update(checkpoint=args.checkpoint or "shipped",
                                         policy_config=args.policy_config or {})
            else:
                summary["config"].update(expert_config=args.expert_config or {})
            print(format_table(summary, f"{label} / {args.gait} / {len(results)} episodes"))
            report[label] = summary
    if len(report) > 1:
        print(side_by_side(report))
        write(args.markdown, side_by_side(report) + "\n")
    write(args.json, report_json(report if len(report) > 1 else next(iter(report.values()))))


def transition(args: argparse.Namespace) -> None:
    """The transition experiment: trot -> crawl -> pace in closed loop (and decoded)."""
    from gaitor.transition import (
        by_gait_label,
        format_by_gait_label,
        lag_monotone,
        plot_transition,
        run_transitions,
    )
    from gaitor_env.plotting import save_figure

    make_policy, label = policy_factory(args.controller[0], args)
    runs = run_transitions(make_policy, seeds_of(args), workers=args.workers)
    by_label = [by_gait_label(r) for r in runs]
    report = {"controller": label, "episodes": len(runs),
              "falls": int(sum(r.fell for r in runs)),
              "runs": [{"seed": r.seed, "fell": r.fell, "seconds": round(r.seconds, 2),
                        "lag_monotone": lag_monotone(t), **t}
                       for r, t in zip(runs, by_label, strict=True)]}
    tables = {f"closed loop, seed {runs[0].seed}": report["runs"][0]}
    if args.controller[0] == "gaitor":  # also the decoder's own gaits, open loop
        from gaitor.analysis import intermediate_gaits

        report.update(checkpoint=args.checkpoint or "shipped",
                      policy_config=args.policy_config or {})
        decoded = intermediate_gaits(make_policy().bundle)
        report["decoded"] = {"lag_monotone": lag_monotone(decoded), **decoded}
        tables["decoded, open loop"] = report["decoded"]
    save_figure(plot_transition(runs[0]), args.figures / f"transition_seed{runs[0].seed}.png")
    print(json.dumps({k: report[k] for k in ("controller", "episodes", "falls")}, indent=2))
    print("lag monotone in g:", sum(r["lag_monotone"] for r in report["runs"]), "of",
          len(runs), "runs")
    for name, table in tables.items():
        print(f"{name}: lag monotone {table['lag_monotone']}")
        print(format_by_gait_label(table))
    write(args.json, report_json(report))


def main(argv: list[str] | None = None) -> None:
    """Run the experiment the command line asks for (the suite's, with ``--suite``)."""
    argv = sys.argv[1:] if argv is None else argv
    if any(a == "--suite" or a.startswith("--suite=") for a in argv):
        from gaitor.cli.suite import main as suite_main

        suite_main(argv)
        return
    args = parse_args(argv)
    try:
        (transition if args.experiment == "transition" else courses)(args)
    except ConnectionError as err:  # --ray ADDRESS where no cluster answers
        sys.exit(f"error: {err}")


if __name__ == "__main__":
    main()
