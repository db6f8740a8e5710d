"""Behaviour check for changes that must not change behaviour: the actions of the expert
(trot, crawl, pace) and of Gaitor over a few seconds of two seeded courses, recorded once and
compared after the change.

    python benchmarks/behaviour_check.py record outputs/behaviour_ref.npz   # before the change
    python benchmarks/behaviour_check.py compare outputs/behaviour_ref.npz  # after it

``compare`` prints the largest absolute action difference per run and exits non-zero when any
exceeds ``--tolerance`` (default 1e-9). Trot, crawl and Gaitor walk the random courses of the
seeds; pace walks flat ground (it does not climb).
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one thread: the same sums every run
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import sys  # noqa: E402

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import gaitor_env  # noqa: E402  (registers the env)
from expert import ExpertController  # noqa: E402
from gaitor import GaitorPolicy  # noqa: E402
from gaitor_env.constants import CONTROL_DT_S  # noqa: E402
from gaitor_env.terrain import TerrainSpec  # noqa: E402

SEEDS = (0, 1)
RUNS = {  # name -> (make the controller, command, course: None for the seed's random one)
    "expert_trot": (lambda: ExpertController(gait="trot"), {"vx": 0.5, "gait": 1.0}, None),
    "expert_crawl": (lambda: ExpertController(gait="crawl"), {"vx": 0.15, "gait": 0.0}, None),
    "expert_pace": (lambda: ExpertController(gait="pace"), {"vx": 0.3, "gait": -1.0}, "flat"),
    "gaitor_trot": (GaitorPolicy.load, {"vx": 0.5, "gait": 1.0}, None),
}


def actions(make_policy, command: dict, course, seed: int, seconds: float) -> np.ndarray:
    """(ticks, 36) the actions of a fresh policy from ``seed`` (fewer ticks if it falls)."""
    env = gym.make(gaitor_env.ENV_ID).unwrapped
    options = {"command": command}
    if course == "flat":
        options["terrain"] = TerrainSpec.flat()
    obs, _ = env.reset(seed=seed, options=options)
    policy, out = make_policy(), []
    for tick in range(int(round(seconds / CONTROL_DT_S))):
        action, _ = policy.predict(obs, episode_start=np.array([tick == 0]))
        out.append(action)
        obs, _, terminated, _, _ = env.step(action)
        if terminated:
            break
    return np.asarray(out)


def record_all(seconds: float) -> dict[str, np.ndarray]:
    return {f"{name}_seed{seed}": actions(*RUNS[name], seed, seconds)
            for name in RUNS for seed in SEEDS}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("mode", choices=["record", "compare"])
    p.add_argument("path", help="the .npz of recorded actions")
    p.add_argument("--seconds", type=float, default=4.0)
    p.add_argument("--tolerance", type=float, default=1e-9)
    args = p.parse_args()
    now = record_all(args.seconds)
    if args.mode == "record":
        os.makedirs(os.path.dirname(os.path.abspath(args.path)), exist_ok=True)
        np.savez(args.path, **now)
        print(f"recorded {len(now)} runs ({sum(len(a) for a in now.values())} ticks): {args.path}")
        return 0
    ref = np.load(args.path)
    worst = 0.0
    for key, got in now.items():
        want = ref[key]
        if got.shape != want.shape:
            print(f"{key}: {len(got)} ticks, recorded {len(want)}: DIFFERENT")
            worst = np.inf
            continue
        diff = float(np.max(np.abs(got - want))) if got.size else 0.0
        worst = max(worst, diff)
        print(f"{key}: {len(got)} ticks, max |action difference| {diff:.3g}")
    ok = worst <= args.tolerance
    print(f"largest difference {worst:.3g} (tolerance {args.tolerance:g}): "
          f"{'unchanged' if ok else 'CHANGED'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
