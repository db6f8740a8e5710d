"""The project's main job on built-in defaults: `python scripts/demo.py`.

Gaitor (the shipped weights) crosses a seeded pallet course beside the expert, then walks the
trot -> crawl -> pace -> trot transition; the comparison is printed and the figures (and a GIF
where offscreen rendering works) are written to ``--out``.
"""

import argparse

from gaitor.demo import DEMO_SEED, run_demo


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=DEMO_SEED,
                        help="seed of the pallet course, the evaluation's course of that seed "
                             "(default: %(default)s)")
    parser.add_argument("--out", default="outputs/demo", help="folder for the figures")
    parser.add_argument("--no-video", action="store_true", help="skip the GIF")
    args = parser.parse_args()
    run_demo(seed=args.seed, out_dir=args.out, video=not args.no_video)


if __name__ == "__main__":
    main()
