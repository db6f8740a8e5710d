"""Validate a dataset folder: schema, value ranges, no NaN, totals; print minutes per gait.

Exits 1 naming the first problem (file, episode, field, accepted range and the value found).

    python scripts/validate_dataset.py outputs/datasets/gaitor/pallets-v0
"""

import argparse
import json
import sys

import gymnasium as gym

import gaitor_env  # registers the env
from gaitor_env.dataset import validate
from gaitor_env.errors import DatasetError


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("path", help="dataset folder (or its data/ folder or main_data.hdf5)")
    args = p.parse_args()
    env = gym.make(gaitor_env.ENV_ID)
    try:
        report = validate(args.path, env.observation_space, env.action_space)
    except (DatasetError, FileNotFoundError) as err:
        sys.exit(f"invalid dataset: {err}")
    print(json.dumps({"valid": True, "episodes": report.episodes, "steps": report.steps,
                      "minutes": round(report.minutes, 3),
                      "minutes_per_gait": {k: round(v, 3) for k, v in
                                           report.minutes_per_gait.items()}}, indent=2))


if __name__ == "__main__":
    main()
