"""Apply each deliberate break of issue 20 to a scratch copy of the repository and run the tests
of its area: every break must make at least one test fail.

    PYTHONPATH=$PWD python benchmarks/deliberate_breaks.py [--only NAME ...] [--keep]

For each break the repository's tracked files are copied to a temporary folder, the break's
exact old text (found exactly once) is replaced there, and ``pytest -x`` runs the break's test
subset (the tests of that area, slow ones included) with ``PYTHONPATH`` at the copy. The project
itself is never touched. Prints a Markdown table; exits non-zero if any break goes unnoticed.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


@dataclasses.dataclass(frozen=True)
class Break:
    name: str
    file: str
    old: str
    new: str
    tests: tuple[str, ...]  # pytest arguments: files, -k / -m selections


WBC = "expert/wbc/controller.py"
EVAL = ("tests/gaitor_env/test_evaluation.py", "tests/gaitor/test_cli_evaluate.py")
ENV_FAST = ("tests/gaitor_env/test_pallet_env.py", "-m", "not slow")
GUARDS = ("tests/gaitor/test_swing_guards.py", "tests/gaitor/test_reference.py")

BREAKS = (
    Break("friction rows removed", WBC,
          "rows[5 * k:5 * k + 5, NV + 3 * k:NV + 3 * k + 3] = cone",
          "rows[5 * k + 4, NV + 3 * k:NV + 3 * k + 3] = cone[4]", ("tests/expert/test_wbc.py",)),
    Break("friction face turned (+x face made -x)", WBC,
          "[[1, 0, -mu], [-1, 0, -mu]", "[[-1, 0, -mu], [-1, 0, -mu]",
          ("tests/expert/test_wbc.py",)),
    Break("friction face sign of mu flipped (-y face)", WBC,
          "[0, -1, -mu], [0, 0, 1]", "[0, -1, mu], [0, 0, 1]", ("tests/expert/test_wbc.py",)),
    Break("height-map query: yaw sign flipped", "gaitor_env/height_map.py",
          "c, s = np.cos(self.yaw), np.sin(self.yaw)", "c, s = np.cos(self.yaw), np.sin(-self.yaw)",
          ("tests/gaitor_env/test_height_map.py", "tests/expert/test_footstep.py")),
    Break("height-map scan: yaw sign flipped", "gaitor_env/terrain.py",
          "rel = yaw - p.yaw", "rel = -yaw - p.yaw",
          ("tests/gaitor_env/test_height_map.py", "tests/expert/test_footstep.py")),
    Break("overlap check ignores yaw", "gaitor_env/terrain.py",
          "footprints = [p.corners() for p in self.pallets]",
          "footprints = [dataclasses.replace(p, yaw=0.0).corners() for p in self.pallets]",
          ("tests/gaitor_env/test_terrain.py",)),
    Break("overlap check compares x-extents only", "gaitor_env/terrain.py",
          "if _footprints_overlap(footprints[i], footprints[j]):",
          "if min(footprints[i][:, 0].max(), footprints[j][:, 0].max()) > "
          "max(footprints[i][:, 0].min(), footprints[j][:, 0].min()):",
          ("tests/gaitor_env/test_terrain.py",)),
    Break("RL footstep acceptance inverted", "expert/rl_footstep.py",
          "xy = np.where(keep[:, None], xy, base)", "xy = np.where(~keep[:, None], xy, base)",
          ("tests/expert/test_footstep_planner_rl.py", "tests/expert/test_footstep.py")),
    Break("evaluation: fell hard-wired to False", "gaitor_env/evaluation.py",
          'fell = bool(terminated and reason not in ("",))', "fell = False", EVAL),
    Break("evaluation: timeouts count as successes", "gaitor_env/evaluation.py",
          "success = bool(info.get(\"success\", False)) or (flat and not fell)",
          "success = bool(info.get(\"success\", False)) or (flat and not fell) "
          "or reason == \"timeout\"", EVAL),
    Break("evaluation: every bin gets the overall success rate", "gaitor_env/evaluation.py",
          '{"success_rate": float(np.mean(v)), "episodes": len(v)}',
          '{"success_rate": float(np.mean([r.success for r in results])), "episodes": len(v)}',
          EVAL),
    Break("termination: pitch ignored in tilt", "gaitor_env/pallet_env.py",
          "if max(abs(roll), abs(pitch)) > self.config.max_tilt_rad:",
          "if abs(roll) > self.config.max_tilt_rad:", ENV_FAST),
    Break("termination: body contact never checked", "gaitor_env/pallet_env.py",
          "if self.scene.body_contact():", "if False:", ENV_FAST),
    Break("roll_pitch_yaw: roll sign flipped (one quaternion)", "gaitor_env/rotations.py",
          "return np.array([math.atan2(2 * (w * x + y * z)",
          "return np.array([math.atan2(-2 * (w * x + y * z)",
          ("tests/gaitor_env/test_rotations.py",)),
    Break("roll_pitch_yaw: pitch formula wrong (batched)", "gaitor_env/rotations.py",
          "pitch = np.arcsin(np.clip(2 * (w * y - z * x)",
          "pitch = np.arcsin(np.clip(2 * (w * y + z * x)",
          ("tests/gaitor_env/test_rotations.py",)),
    Break("riser guard: stepping-up gate removed", "gaitor/swing_guards.py",
          "blocked = ((goal[:, 2] - radius > under + RISER_M) & (top > under + RISER_M)",
          "blocked = ((top > under + RISER_M)", GUARDS),
    Break("landing guard: different-heights gate removed", "gaitor/reference.py",
          "np.concatenate([ground, footholds[:, 2] - r])) > RISER_M:",
          "np.concatenate([ground, footholds[:, 2] - r])) >= 0:", GUARDS),
    Break("GECO: moving-average weights swapped", "gaitor/losses.py",
          "c.geco_smoothing * self.constraint + (1 - c.geco_smoothing) * value",
          "(1 - c.geco_smoothing) * self.constraint + c.geco_smoothing * value",
          ("tests/gaitor/test_gaitor_model.py", "-k", "geco")),
    Break("GECO: step not divided by the target", "gaitor/losses.py",
          "/ c.reconstruction_target),", "),", ("tests/gaitor/test_gaitor_model.py", "-k", "geco")),
    Break("lag_monotone always true", "gaitor/transition.py",
          "return bool(np.all(steps >= -0.03) or np.all(steps <= 0.03))", "return True",
          ("tests/gaitor/test_transition.py", "tests/gaitor_env/test_metrics.py")),
    Break("transition_schedule: label from the speed column", "gaitor/transition.py",
          "Command(vx=k[1], gait=k[2])", "Command(vx=k[1], gait=k[1])",
          ("tests/gaitor/test_transition.py", "tests/gaitor_env/test_metrics.py")),
    Break("run_transition records vx as the label", "gaitor/transition.py",
          'rows.append((obs["time"][0], obs["command"][3]',
          'rows.append((obs["time"][0], obs["command"][0]',
          ("tests/gaitor/test_transition.py", "tests/gaitor_env/test_metrics.py")),
    Break("min_jerk: acceleration not zero at the ends", "expert/swing.py",
          "60 * u * (1 - 3 * u + 2 * u2))", "60 * u * (1 - 3 * u + 2 * u2) + 1.0)",
          ("tests/expert/test_swing.py",)),
    Break("scene: pallet boxes at twice their height", "gaitor_env/scene.py",
          "pos=[p.center[0], p.center[1], p.height / 2],",
          "pos=[p.center[0], p.center[1], p.height],", ENV_FAST),
    Break("env: action space not normalised (SB3 warns)", "gaitor_env/pallet_env.py",
          "return spaces.Box(-1.0, 1.0, (ACTION_DIM,), dtype=np.float32)",
          "return spaces.Box(-1.0, 2.0, (ACTION_DIM,), dtype=np.float32)", ENV_FAST),
    Break("expert ignores the velocity command (stands)", "expert/controller.py",
          'command = np.asarray(obs["command"], dtype=float)',
          'command = np.asarray(obs["command"], dtype=float) * [0, 0, 0, 1, 1]',
          ("tests/expert/test_expert_controller.py",)),
    Break("foothold reward: clearance term inverted", "expert/footstep_env.py",
          '"clearance": min(clearance, c.clearance_full_m) / c.clearance_full_m,',
          '"clearance": 1.0 - min(clearance, c.clearance_full_m) / c.clearance_full_m,',
          ("tests/expert/test_footstep_planner_rl.py",)),
    Break("checkpoint: VAE weights not loaded", "gaitor/checkpoint.py",
          'vae.load_state_dict(data["vae"])', "pass",
          ("tests/gaitor/test_gaitor_model.py", "-k", "round_trip")),
)


def scratch_copy(dest: Path) -> None:
    """The repository's tracked files (as they are in the working tree) under ``dest``."""
    names = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, check=True,
                           capture_output=True).stdout.decode().split("\0")
    for name in filter(None, names):
        src = ROOT / name
        if src.is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / name)


def apply(root: Path, b: Break) -> None:
    path = root / b.file
    text = path.read_text()
    count = text.count(b.old)
    if count != 1:
        raise SystemExit(f"{b.name}: the old text is found {count} times in {b.file}, not once")
    path.write_text(text.replace(b.old, b.new))


def run_break(b: Break) -> tuple[bool, str, float]:
    """(a test failed, the first failing test, seconds)."""
    with tempfile.TemporaryDirectory(prefix="break-") as tmp:
        root = Path(tmp)
        scratch_copy(root)
        apply(root, b)
        env = {**os.environ, "PYTHONPATH": str(root), "MUJOCO_GL": os.environ.get("MUJOCO_GL",
                                                                                 "egl")}
        tic = time.time()
        proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-x", "-n", "0",
                               "-p", "no:cacheprovider", *b.tests], cwd=root, env=env,
                              capture_output=True, text=True)
        seconds = time.time() - tic
    failed = re.findall(r"^(?:FAILED|ERROR) (\S+)", proc.stdout, re.MULTILINE)
    if proc.returncode not in (0, 1) and not failed:
        tail = "\n".join(proc.stdout.splitlines()[-15:])
        raise SystemExit(f"{b.name}: pytest exited {proc.returncode}:\n{tail}")
    return bool(failed), failed[0] if failed else "-", seconds


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--only", nargs="*", help="names (substrings) of the breaks to run")
    args = p.parse_args()
    breaks = [b for b in BREAKS if not args.only or any(o in b.name for o in args.only)]
    print("| break | tests run | failed | first failing test |")
    print("|---|---|---|---|")
    missed = []
    for b in breaks:
        failed, first, seconds = run_break(b)
        print(f"| {b.name} | `{' '.join(b.tests)}` | {'yes' if failed else 'NO'} | "
              f"`{first}` ({seconds:.0f} s) |", flush=True)
        if not failed:
            missed.append(b.name)
    if missed:
        sys.exit(f"unnoticed: {missed}")


if __name__ == "__main__":
    main()
