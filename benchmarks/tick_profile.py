"""Where a control tick's time goes: the expert's and Gaitor's parts and the env's, per tick.

    python benchmarks/tick_profile.py [--ticks 2000] [--seed 1] [--controller expert gaitor]

Each controller walks the random course of ``--seed`` in trot at its evaluation command for
``--ticks`` ticks (one core), with every part below timed by a wrapper; the table lists
microseconds per tick (a part called every few ticks is averaged over all ticks) and the
closed loop's real-time factor. Nested parts are indented under the part that calls them.
The rows of docs/performance.md come from this script.
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one core, before numpy loads
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import time  # noqa: E402

import gymnasium as gym  # noqa: E402
from stopwatch import Stopwatch  # noqa: E402  (benchmarks/, the script's folder)

import gaitor_env  # noqa: E402  (registers the env)
from gaitor_env.constants import CONTROL_DT_S  # noqa: E402
from gaitor_env.gaits import GAIT_TABLE  # noqa: E402

# (label, dotted attribute path from the root object) - missing paths are skipped, so the
# table survives refactors of the parts it does not find.
EXPERT_PARTS = (
    ("expert tick", "act"),
    ("  measured state + dynamics", "robot.dynamics"),
    ("  footstep replan", "_footholds.replan"),
    ("  motion reference", "_motion.update"),
    ("    swing references", "_legs.reference"),
    ("    base motion", "_motion._base"),
    ("    inverse kinematics", "robot.inverse_kinematics"),
    ("  whole-body QP", "_guard.command"),
    ("    QP assembly", "wbc.problem"),
    ("    proxsuite", "wbc.solver.solve"),
)
GAITOR_PARTS = (
    ("Gaitor tick", "act"),
    ("  dynamics", "robot.dynamics"),
    ("  learned: encoders + planner", "runtime.latents"),
    ("  learned: decoder + predictor", "runtime.decode"),
    ("  learned: next footholds", "footholds.decoded_footholds"),
    ("  reference (IK, swing)", "reference.build"),
    ("  whole-body QP", "wbc.command"),
    ("    QP assembly", "wbc.wbc.problem"),
    ("    proxsuite", "wbc.wbc.solver.solve"),
)
ENV_PARTS = (
    ("env step", "step"),
    ("  physics (5 mj_step + drive)", "scene.apply_action"),
    ("  physics (5 mj_step + drive)", "scene.apply"),  # before apply_action
    ("  observation", "_observation"),
    ("  reward", "_reward_terms"),
    ("  termination", "_fall_reason"),
)


def wrap(root, parts) -> list[tuple[str, Stopwatch]]:
    """Replace each found attribute of ``root`` by a Stopwatch around it: (label, watch)."""
    found = []
    for label, path in parts:
        if label in (f[0] for f in found):  # the first path found for a label counts
            continue
        *owners, name = path.split(".")
        obj = root
        try:
            for owner in owners:
                obj = getattr(obj, owner)
            fn = getattr(obj, name)
        except AttributeError:
            continue
        watch = Stopwatch(fn)
        setattr(obj, name, watch)
        found.append((label, watch))
    return found


def make_controller(name: str):
    if name == "expert":
        from expert import ExpertController

        return ExpertController(gait="trot"), EXPERT_PARTS
    from gaitor import GaitorPolicy

    return GaitorPolicy.load(), GAITOR_PARTS


def profile(name: str, ticks: int, seed: int) -> None:
    controller, parts = make_controller(name)
    env = gym.make(gaitor_env.ENV_ID, command=GAIT_TABLE["trot"].evaluation_command,
                   max_episode_steps=ticks + 1).unwrapped
    watches = wrap(controller, parts) + wrap(env, ENV_PARTS)
    obs, _ = env.reset(seed=seed)
    start = time.perf_counter()
    done = 0
    for done in range(1, ticks + 1):  # noqa: B007  (the count is read after the loop)
        obs, _, terminated, _, _ = env.step(controller.act(obs))
        if terminated:
            break
    loop_s = (time.perf_counter() - start) / done
    print(f"\n{name}, trot, course seed {seed}, {done} ticks")
    for label, watch in watches:
        print(f"{label:34s}{watch.seconds / done * 1e6:9.1f} us per tick")
    print(f"{'closed loop':34s}{loop_s * 1e6:9.1f} us per tick, "
          f"{CONTROL_DT_S / loop_s:5.2f}x real time")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--controller", nargs="+", choices=("expert", "gaitor"),
                        default=["expert", "gaitor"])
    args = parser.parse_args()
    for name in args.controller:
        profile(name, args.ticks, args.seed)


if __name__ == "__main__":
    main()
