"""Mutation score of the core modules (issue 20; results in docs/results.md#mutation-score).

mutmut (configured in ``[tool.mutmut]`` of pyproject.toml: the core modules, the fast tests of
``tests/expert`` and ``tests/gaitor_env``) mutates the WBC, the height map, the terrain, the
rotations, the evaluation and the footstep planners, and runs the tests that cover each mutant.
This script runs it and scores the result per module::

    PYTHONPATH=$PWD python benchmarks/mutation.py run --workers 2   # mutmut run, then the table
    PYTHONPATH=$PWD python benchmarks/mutation.py report            # the table of the last run
    PYTHONPATH=$PWD python benchmarks/mutation.py report --survivors  # with each survivor's diff

Score = killed / (killed + survived). A timeout counts as killed (the mutant hangs the
robot's code); a mutant with no test that reaches it counts as survived. Mutants listed in
:data:`EQUIVALENT` (they cannot change behaviour) and the PPO training code are left out of the
score and listed. mutmut keeps its results in ``mutants/`` (git-ignored) and reruns only what
changed, so a second ``run`` after new tests is quick.
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MUTANTS = ROOT / "mutants"
EXCLUDED_FUNCTIONS = {
    "expert.rl_footstep.x_train": "PPO training (stable-baselines3 run)",
    # runs once when expert.wbc.qp is imported, before mutmut picks a mutant to activate
    "expert.wbc.qp.x__import_baseline_proxsuite": "import-time build choice",
}
KILLED = {1, 3, 36, -24, 24, 152, 255}  # killed, pytest internal error, timeouts
SURVIVED = {0, 5, 33}  # survived, no tests
TIMEOUTS = {36, -24, 24, 152, 255}

# mutant -> why it cannot change behaviour (triaged by hand; docs/results.md lists them)
EQUIVALENT: dict[str, str] = {
    'gaitor_env.evaluation.x_summarize__mutmut_27':
        "`if n or True`: np.mean([]) is NaN, the else branch's value",
    'gaitor_env.evaluation.x_summarize__mutmut_34':
        'same as _27 for fall_rate',
    'gaitor_env.evaluation.x_summarize__mutmut_65':
        'same as _27 for tracking_rmse_rad',
    'gaitor_env.evaluation.x_summarize__mutmut_105':
        'same as _27 for policy_ms_per_tick',
    'gaitor_env.evaluation.x_summarize__mutmut_93':
        '`< 0.04` -> `<=`: a measured edge distance never ties at 0.04',
    'gaitor_env.height_map.x_inpaint__mutmut_49':
        'NaN -> None where count == 0: only count > 0 cells are filled',
    'gaitor_env.height_map.x_inpaint__mutmut_53':
        '`count > 0` -> `>=` in the mean: only count > 0 cells are filled',
    'gaitor_env.height_map.xǁHeightMapǁfrom_observation__mutmut_3':
        'dtype dropped: HeightMap() converts base_xy to float, yaw via float()',
    'gaitor_env.height_map.xǁHeightMapǁfrom_observation__mutmut_5':
        'same as _3',
    'gaitor_env.height_map.xǁHeightMapǁfrom_observation__mutmut_17':
        'pose[:3]: HeightMap() keeps base_xy[:2]',
    'gaitor_env.rotations.x_matrix_to_quat__mutmut_3':
        'dtype dropped: the arithmetic is float for any numeric input',
    'gaitor_env.rotations.x_matrix_to_quat__mutmut_5':
        'same as _3',
    'gaitor_env.rotations.x_matrix_to_quat__mutmut_59':
        'clamp 1e-12 -> 1+1e-12: the largest candidate is >= 1 (the four sum to 4)',
    'gaitor_env.rotations.x_matrix_to_quat__mutmut_183':
        'x * (+-1) -> x / (+-1): identical',
    'gaitor_env.rotations.x_matrix_to_quat__mutmut_191':
        'w < 0 -> w <= 0: at w == 0 both signs are the same rotation, both w >= 0',
    'gaitor_env.rotations.x_so3_exp__mutmut_3':
        'dtype dropped: the arithmetic is float for any numeric input',
    'gaitor_env.rotations.x_so3_exp__mutmut_5':
        'same as _3',
    'gaitor_env.rotations.x_so3_exp__mutmut_54':
        'angle < 1e-8 -> <=: both branches agree to 1e-16 at the threshold',
    'gaitor_env.rotations.x_so3_exp__mutmut_66':
        'inner where (guards 0/0): the outer where takes 1.0 there',
    'gaitor_env.rotations.x_so3_exp__mutmut_72':
        'same as _66',
    'gaitor_env.rotations.x_so3_exp__mutmut_85':
        'same as _66 for b',
    'gaitor_env.rotations.x_so3_exp__mutmut_91':
        'same as _66 for b',
    'gaitor_env.rotations.x_so3_exp__mutmut_74':
        'b (of hat^2, < 1e-16 where small) becomes (1 - cos)/1 ~ 0 there: invisible',
    'gaitor_env.rotations.x_so3_exp__mutmut_80':
        'b = 1.5 where small multiplies hat^2 < 1e-16: below double precision',
    'expert.wbc.qp.xǁQPSolverǁ_solve_qpsolvers__mutmut_20':
        'message text only (the match= is on the unwrapped text; XX-wrapped still matches)',
}


def module_of(key: str) -> str:
    return key.split(".x_")[0].split(".xǁ")[0]


def function_of(key: str) -> str:
    return key.rsplit("__mutmut_", 1)[0]


def load_results() -> dict[str, int | None]:
    results: dict[str, int | None] = {}
    for meta in sorted(MUTANTS.rglob("*.py.meta")):
        results.update(json.loads(meta.read_text())["exit_code_by_key"])
    return results


def classify(key: str, code: int | None) -> str:
    if function_of(key) in EXCLUDED_FUNCTIONS:
        return "excluded"
    if code in KILLED:
        return "killed"
    if code in SURVIVED:
        return "equivalent" if key in EQUIVALENT else "survived"
    return "not run" if code is None else "other"


def table(results: dict[str, int | None]) -> tuple[str, list[str]]:
    rows: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    survivors = []
    for key, code in results.items():
        kind = classify(key, code)
        rows[module_of(key)][kind] += 1
        rows[module_of(key)]["timeouts"] += code in TIMEOUTS
        if kind == "survived":
            survivors.append(key)
    lines = ["| module | mutants | killed | survived | equivalent | excluded | timeouts | score |",
             "|---|---|---|---|---|---|---|---|"]
    total: collections.Counter = collections.Counter()
    for module in sorted(rows) + ["all"]:
        c = rows[module] if module != "all" else total
        if module != "all":
            total.update(c)
        scored = c["killed"] + c["survived"]
        score = f"{100 * c['killed'] / scored:.1f} %" if scored else "-"
        n = sum(v for k, v in c.items() if k != "timeouts")
        lines.append(f"| {module} | {n} | {c['killed']} | {c['survived']} | {c['equivalent']} | "
                     f"{c['excluded']} | {c['timeouts']} | {score} |")
        if c["not run"] or c["other"]:
            lines[-1] += f" ({c['not run']} not run, {c['other']} other)"
    return "\n".join(lines), survivors


def mutmut() -> list[str]:
    exe = shutil.which("mutmut", path=str(Path(sys.executable).parent))
    return [exe] if exe else [sys.executable, "-m", "mutmut"]


def report(show_survivors: bool) -> None:
    text, survivors = table(load_results())
    print(text)
    for key in sorted(survivors) if show_survivors else []:
        print(f"\n=== {key}")
        subprocess.run(mutmut() + ["show", key], cwd=ROOT, check=False)
    if EQUIVALENT:
        print("\nequivalent:\n" + "\n".join(f"- {k}: {v}" for k, v in sorted(EQUIVALENT.items())))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("command", choices=("run", "report"))
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--survivors", action="store_true", help="show each survivor's diff")
    args = parser.parse_args()
    if args.command == "run":
        env = {**os.environ, "PYTHONPATH": str(ROOT)}
        tic = time.perf_counter()
        subprocess.run(mutmut() + ["run", "--max-children", str(args.workers)], cwd=ROOT,
                       env=env, check=True)
        print(f"\nmutmut run: {time.perf_counter() - tic:.0f} s wall time, "
              f"{args.workers} workers")
    report(args.survivors)


if __name__ == "__main__":
    main()
