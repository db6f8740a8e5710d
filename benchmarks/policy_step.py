"""Time per tick of Gaitor's learned part, of the whole Gaitor loop (with the WBC), and of the
expert, side by side in one run on one core.

    python benchmarks/policy_step.py [--ticks 2000] [--checkpoint gaitor/weights/gaitor.pt]

The learned part is the encoder, terrain encoder, planner, decoder and performance predictor,
and the decoder and planner once more where they give the next footholds (numpy, one BLAS
thread; goal <= 0.25 ms per tick; the paper's budget is 2.5 ms at 400 Hz, in C++): its mean,
99th percentile and worst tick, with the robot encoder spread over its default ticks
and, beside it, both encoders evaluated whole at every tick (and so the planner's radius
table too: the ratio is not comparable with runs before the terrain encoder went to the
encoder's rate). Flat-ground trot at 0.4 m/s.
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one core, before numpy loads
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import time  # noqa: E402

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
from stopwatch import Stopwatch  # noqa: E402  (benchmarks/, the script's folder)

import gaitor_env  # noqa: E402  (registers the env)
from expert import ExpertController  # noqa: E402
from gaitor.policy import GaitorPolicy, GaitorPolicyConfig  # noqa: E402
from gaitor_env.constants import CONTROL_DT_S  # noqa: E402
from gaitor_env.terrain import TerrainSpec  # noqa: E402


def loop(policy, ticks: int) -> tuple[Stopwatch, Stopwatch, float]:
    """Run ``policy`` for ``ticks`` on flat ground: its and the env's stopwatches, s per tick."""
    env = gym.make(gaitor_env.ENV_ID, terrain=TerrainSpec.flat(),
                   command={"vx": 0.4, "gait": 1.0}, max_episode_steps=ticks + 1).unwrapped
    act, step = Stopwatch(policy.act), Stopwatch(env.step)
    obs, _ = env.reset(seed=0)
    start = time.perf_counter()
    for _ in range(ticks):
        obs, *_ = step(act(obs))
    return act, step, (time.perf_counter() - start) / ticks


def learned_part(stages: int, checkpoint,
                 ticks: int) -> tuple[np.ndarray, list[Stopwatch], Stopwatch, Stopwatch, float]:
    """Per-tick times [us] of the learned part, its three pieces, and the whole Gaitor tick."""
    config = dataclasses.replace(GaitorPolicyConfig(), encoder_stages=stages)
    gaitor = GaitorPolicy.load(checkpoint, config)
    parts = ((gaitor.runtime, "latents"), (gaitor.runtime, "decode"),
             (gaitor.footholds, "decoded_footholds"))
    pieces = [Stopwatch(getattr(part, name)) for part, name in parts]
    for (part, name), piece in zip(parts, pieces, strict=True):
        setattr(part, name, piece)
    per_tick, act = [], gaitor.act

    def timed_act(obs):  # the learned part's time within each tick
        before = sum(p.seconds for p in pieces)
        out = act(obs)
        per_tick.append(sum(p.seconds for p in pieces) - before)
        return out

    gaitor.act = timed_act
    act, step, loop_s = loop(gaitor, ticks)
    return 1e6 * np.asarray(per_tick), pieces, act, step, loop_s


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ticks", type=int, default=2000)
    p.add_argument("--checkpoint", default=None)
    args = p.parse_args()
    stages = GaitorPolicyConfig().encoder_stages
    learned, (latents, decode, feet), g_act, g_step, g_loop = learned_part(
        stages, args.checkpoint, args.ticks)
    whole = learned_part(1, args.checkpoint, args.ticks)[0]
    e_act, e_step, e_loop = loop(ExpertController(gait="trot"), args.ticks)
    for name, us in (("Gaitor learned part", learned), ("  encoders whole each tick", whole)):
        print(f"{name:26s}{us.mean():8.1f} us per tick (goal <= 250)   "
              f"p99 {np.percentile(us, 99):6.1f}   worst {us.max():6.1f}")
    print(f"  encoders + planner      {latents.per_call_us():8.1f} us")
    print(f"  decoder + predictor     {decode.per_call_us():8.1f} us")
    print(f"  next footholds          {feet.per_call_us() * feet.calls / args.ticks:8.1f} us "
          f"per tick ({feet.per_call_us():.1f} us per call)")
    print(f"ratio spread / whole      {learned.mean() / whole.mean():8.2f}")
    g_us, e_us = g_act.per_call_us(), e_act.per_call_us()
    print(f"Gaitor whole tick (+WBC)  {g_us:8.1f} us   env step {g_step.per_call_us():7.1f} us   "
          f"closed loop {CONTROL_DT_S / g_loop:5.2f}x real time")
    print(f"expert whole tick         {e_us:8.1f} us   env step {e_step.per_call_us():7.1f} us   "
          f"closed loop {CONTROL_DT_S / e_loop:5.2f}x real time")
    print(f"ratio Gaitor / expert     {g_us / e_us:8.2f}")


if __name__ == "__main__":
    main()
