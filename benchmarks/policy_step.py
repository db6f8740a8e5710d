"""Time per tick of Gaitor's learned part on numpy and on onnxruntime, of the whole Gaitor
loop (with the WBC), and of the expert, side by side in one run on one core.

    python benchmarks/policy_step.py [--ticks 2000] [--rounds 4] [--checkpoint PATH]

The learned part is the encoder, terrain encoder, planner, decoder and performance predictor,
and the decoder and planner once more where they give the next footholds (one BLAS thread,
one onnxruntime thread; goal <= 0.25 ms per tick; the paper's budget is 2.5 ms at 400 Hz, in
C++): its mean, 99th percentile and worst tick, with the robot encoder spread over its default
ticks (numpy; onnxruntime evaluates it whole at the last of them), on each runtime, and,
beside them, numpy with both encoders evaluated whole at every tick (and so the planner's
radius table too: the ratio is not comparable with runs before the terrain encoder went to the
encoder's rate). The runtimes take turns, ``--rounds`` episodes each of ``--ticks / --rounds``
ticks, so that a load on the machine falls on them alike. Flat-ground trot at 0.4 m/s. The
onnx runtime needs the onnx extra (``pip install -e ".[onnx]"``).
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one core, before numpy loads
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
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
    """Run ``policy`` for ``ticks`` from a fresh episode on flat ground: its and the env's
    stopwatches, s per tick."""
    env = gym.make(gaitor_env.ENV_ID, terrain=TerrainSpec.flat(),
                   command={"vx": 0.4, "gait": 1.0}, max_episode_steps=ticks + 1).unwrapped
    act, step = Stopwatch(policy.act), Stopwatch(env.step)
    policy.reset()
    obs, _ = env.reset(seed=0)
    start = time.perf_counter()
    for _ in range(ticks):
        obs, *_ = step(act(obs))
    return act, step, (time.perf_counter() - start) / ticks


class TimedGaitor:
    """A Gaitor policy whose learned part is timed: its pieces' stopwatches, and the learned
    part's time [s] within each tick in :attr:`per_tick`."""

    def __init__(self, checkpoint, stages: int, runtime: str):
        config = GaitorPolicyConfig(encoder_stages=stages, runtime=runtime)
        self.policy = gaitor = GaitorPolicy.load(checkpoint, config)
        parts = ((gaitor.runtime, "latents"), (gaitor.runtime, "decode"),
                 (gaitor.footholds, "decoded_footholds"))
        self.pieces = [Stopwatch(getattr(part, name)) for part, name in parts]
        for (part, name), piece in zip(parts, self.pieces, strict=True):
            setattr(part, name, piece)
        self.per_tick: list[float] = []
        self.acts: list[Stopwatch] = []
        self.loop_s: list[float] = []
        act = gaitor.act

        def timed_act(obs):  # the learned part's time within each tick
            before = sum(p.seconds for p in self.pieces)
            out = act(obs)
            self.per_tick.append(sum(p.seconds for p in self.pieces) - before)
            return out

        gaitor.act = timed_act

    def run(self, ticks: int) -> None:
        """One episode of ``ticks`` on flat ground, its times kept."""
        act, _, loop_s = loop(self.policy, ticks)
        self.acts.append(act)
        self.loop_s.append(loop_s)

    def learned_us(self) -> np.ndarray:
        """The learned part's time per tick [us] over all runs."""
        return 1e6 * np.asarray(self.per_tick)

    def act_us(self) -> float:
        """The whole tick's mean time [us] (with the WBC) over all runs."""
        return 1e6 * sum(a.seconds for a in self.acts) / sum(a.calls for a in self.acts)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ticks", type=int, default=2000, help="ticks of each runtime in all")
    p.add_argument("--rounds", type=int, default=4,
                   help="episodes per runtime, taken in turns (numpy, onnx, ...)")
    p.add_argument("--checkpoint", default=None)
    args = p.parse_args()
    stages = GaitorPolicyConfig().encoder_stages
    runs = {"numpy": TimedGaitor(args.checkpoint, stages, "numpy"),
            "onnx": TimedGaitor(args.checkpoint, stages, "onnx"),
            "whole": TimedGaitor(args.checkpoint, 1, "numpy")}
    per_round = max(args.ticks // args.rounds, 1)
    for _ in range(args.rounds):  # in turns, so that a load on the machine hits them alike
        for run in runs.values():
            run.run(per_round)
    e_act, e_step, e_loop = loop(ExpertController(gait="trot"), args.ticks)
    report(runs, per_round * args.rounds)
    g_us, e_us = runs["numpy"].act_us(), e_act.per_call_us()
    print(f"expert whole tick         {e_us:8.1f} us   env step {e_step.per_call_us():7.1f} us   "
          f"closed loop {CONTROL_DT_S / e_loop:5.2f}x real time")
    print(f"ratio Gaitor (numpy) / expert {g_us / e_us:4.2f}")


def report(runs: dict, ticks: int) -> None:
    """Print the learned part per tick of each runtime, its pieces and the whole tick."""
    rows = (("Gaitor learned part numpy", runs["numpy"]),
            ("Gaitor learned part onnx", runs["onnx"]), ("  numpy, encoders whole", runs["whole"]))
    for name, run in rows:
        us = run.learned_us()
        print(f"{name:26s}{us.mean():8.1f} us per tick (goal <= 250)   "
              f"p99 {np.percentile(us, 99):6.1f}   worst {us.max():6.1f}")
    for rt in ("numpy", "onnx"):
        latents, decode, feet = runs[rt].pieces
        print(f"  {rt:5s} encoders + planner {latents.per_call_us():8.1f} us   decoder + "
              f"predictor {decode.per_call_us():6.1f} us   next footholds "
              f"{feet.per_call_us() * feet.calls / ticks:6.1f} us per tick "
              f"({feet.per_call_us():.1f} us per call)")
    numpy_us, onnx_us = runs["numpy"].learned_us().mean(), runs["onnx"].learned_us().mean()
    print(f"ratio onnx / numpy        {onnx_us / numpy_us:8.2f}")
    print(f"ratio spread / whole      {numpy_us / runs['whole'].learned_us().mean():8.2f}")
    for rt in ("numpy", "onnx"):
        run = runs[rt]
        print(f"Gaitor whole tick {rt:5s}   {run.act_us():8.1f} us   closed loop "
              f"{CONTROL_DT_S / np.mean(run.loop_s):5.2f}x real time")


if __name__ == "__main__":
    main()
