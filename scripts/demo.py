"""The project's main job on built-in defaults: `python scripts/demo.py`."""

import argparse

from gaitor_env.demo import stand_demo


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--out", default="outputs", help="folder for the figures")
    args = parser.parse_args()
    stand_demo(seed=args.seed, seconds=args.seconds, out_dir=args.out)


if __name__ == "__main__":
    main()
