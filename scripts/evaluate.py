"""Evaluate a controller in GaitorPallet-v0 over seeded episodes.

    python scripts/evaluate.py --controller expert --gait trot --episodes 100 --seed 0 \\
        --json outputs/expert_trot.json

Courses are drawn from the seeds (``--terrain FILE.json`` for a fixed one, ``--terrain flat``
for flat ground); the command defaults to the gait's evaluation speed (trot 0.5, crawl 0.15,
pace 0.3 m/s). Prints a table and writes the full report as JSON.
"""

import argparse
import functools
import json
import os
from pathlib import Path

from expert.controller import ExpertController
from expert.rl_footstep import PLANNER_NAMES, RLFootstepPlanner
from expert.evaluation import evaluate, format_table, summarize
from gaitor_env.terrain import TerrainSpec

DEFAULT_SPEED = {"trot": 0.5, "crawl": 0.15, "pace": 0.3}
GAIT_LABEL = {"trot": 1.0, "crawl": 0.0, "pace": -1.0}


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--controller", choices=["expert"], default="expert")
    p.add_argument("--gait", choices=sorted(DEFAULT_SPEED), default="trot")
    p.add_argument("--planner", choices=PLANNER_NAMES, default="auto",
                   help="footstep planner of the expert (auto: rl when its weights are shipped)")
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--seed", type=int, default=0, help="first seed; episodes use seed .. seed+N-1")
    p.add_argument("--terrain", default=None, help="course JSON, 'flat', or omit for random")
    p.add_argument("--command", default=None, help='JSON, e.g. \'{"vx": 0.4, "gait": 1}\'')
    p.add_argument("--max-seconds", type=float, default=None,
                   help="episode length; default 20 s on flat ground, 1.5x the course time")
    p.add_argument("--friction", type=float, default=None, help="override the ground friction")
    p.add_argument("--added-mass", type=float, default=0.0, help="payload on the base [kg]")
    p.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    p.add_argument("--json", type=Path, default=None, help="write the report here")
    return p.parse_args()


def course_override(args):
    if args.terrain is None:
        return None
    if args.terrain == "flat":
        return TerrainSpec.flat(friction=args.friction or 1.0).to_dict()
    spec = TerrainSpec.from_json(args.terrain)
    return spec.to_dict()


def main() -> None:
    args = parse_args()
    command = (json.loads(args.command) if args.command
               else {"vx": DEFAULT_SPEED[args.gait], "gait": GAIT_LABEL[args.gait]})
    terrain = course_override(args)
    env_kwargs = {"added_base_mass_kg": args.added_mass}
    if args.friction is not None and terrain is None:
        from gaitor_env.terrain import RandomCourseConfig

        env_kwargs["random_course"] = RandomCourseConfig(friction=args.friction)
    elif args.friction is not None:
        terrain["friction"] = args.friction
    planner = args.planner
    if planner == "auto":
        planner = "rl" if RLFootstepPlanner.available() else "heuristic"
    make_policy = functools.partial(ExpertController, gait=args.gait, planner=planner)
    results = evaluate(make_policy, range(args.seed, args.seed + args.episodes),
                       env_kwargs=env_kwargs, terrain=terrain, command=command,
                       max_seconds=args.max_seconds, workers=args.workers)
    summary = summarize(results)
    summary["config"] = {"controller": args.controller, "gait": args.gait, "planner": planner,
                         "command": command,
                         "terrain": args.terrain or "random", "friction": args.friction,
                         "added_mass_kg": args.added_mass, "first_seed": args.seed}
    print(format_table(summary, f"{args.controller} ({planner} footsteps) / {args.gait} / "
                                f"{args.episodes} episodes"))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        tmp = args.json.with_name(args.json.name + ".tmp")
        tmp.write_text(json.dumps(summary, indent=2))
        os.replace(tmp, args.json)
        print(f"report written to {args.json}")


if __name__ == "__main__":
    main()
