"""Gaitor on onnxruntime beside the numpy runtime: the networks' largest output differences on
inputs recorded in closed loop, and the demo course walked on each runtime.

    python benchmarks/onnx_check.py [--inputs 1000] [--seed 1] [--checkpoint PATH]

The inputs are recorded by the numpy policy on the demo course (``gaitor.demo``, the
evaluation's course of ``--seed``); the course runs are the demo's Gaitor episode, once per
runtime, with the largest action difference over their common ticks. Needs the onnx extra.
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one core, before numpy loads
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import gaitor_env  # noqa: E402  (registers the env)
from gaitor.checkpoint import load_checkpoint  # noqa: E402
from gaitor.demo import DEMO_COMMAND, DEMO_SEED  # noqa: E402
from gaitor.onnx_check import max_differences, record_inputs  # noqa: E402
from gaitor.onnx_runtime import onnx_sessions  # noqa: E402
from gaitor.policy import DEFAULT_WEIGHTS, GaitorPolicy, GaitorPolicyConfig  # noqa: E402
from gaitor_env.evaluation import run_episode  # noqa: E402


def course_run(checkpoint, runtime: str, seed: int):
    """The demo's Gaitor episode on ``runtime``: its result and its actions (ticks, 36)."""
    policy = GaitorPolicy.load(checkpoint, GaitorPolicyConfig(runtime=runtime))
    actions, act = [], policy.act

    def recording_act(obs):
        actions.append(act(obs))
        return actions[-1]

    policy.act = recording_act
    env = gym.make(gaitor_env.ENV_ID, command=DEMO_COMMAND, max_episode_steps=100_000).unwrapped
    result, _ = run_episode(env, policy, seed)
    return result, np.asarray(actions)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--inputs", type=int, default=1000, help="recorded inputs per network")
    p.add_argument("--seed", type=int, default=DEMO_SEED, help="the demo course's seed")
    p.add_argument("--checkpoint", default=None)
    args = p.parse_args()
    bundle = load_checkpoint(DEFAULT_WEIGHTS if args.checkpoint is None else args.checkpoint)
    inputs = record_inputs(bundle, args.inputs, args.seed, DEMO_COMMAND)
    print(f"max |onnxruntime - numpy| on {args.inputs} recorded inputs (normalised outputs):")
    for name, diff in max_differences(bundle, inputs, onnx_sessions(bundle)).items():
        print(f"  {name:24s}{diff:10.2e}")
    runs = {rt: course_run(args.checkpoint, rt, args.seed) for rt in ("numpy", "onnx")}
    for rt, (result, actions) in runs.items():
        print(f"demo course (seed {args.seed}) on {rt:6s} success {result.success}   distance "
              f"{result.distance_m:.3f} m   {len(actions)} ticks   "
              f"policy {result.policy_ms_per_tick:.2f} ms per tick")
    a, b = runs["numpy"][1], runs["onnx"][1]
    n = min(len(a), len(b))
    diff = np.abs(a[:n] - b[:n]).max(axis=1)
    apart = np.flatnonzero(diff > 1e-3)
    print(f"actions onnx vs numpy over {n} common ticks: equal {bool((diff == 0).all())}   "
          f"max |difference| {diff.max():.3e}   first 400 ticks {diff[:400].max():.3e}   "
          f"first tick over 1e-3: {apart[0] if len(apart) else 'none'}")


if __name__ == "__main__":
    main()
