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
    'gaitor_env.evaluation.x_summarize__mutmut_106':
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
    'expert.wbc.qp.xǁWBCProblemǁfrom_terms__mutmut_8':
        'reshape(-2): numpy takes any negative size as the one to infer',
    'expert.wbc.controller.xǁWholeBodyControllerǁsolve__mutmut_35':
        'reshape(-2, 3): same as from_terms _8',
    'expert.wbc.tasks.xǁSwingFootTaskǁcost__mutmut_16':
        'reshape(-2, NV): same as from_terms _8',
    'expert.wbc.controller.xǁWholeBodyControllerǁ_knee_acceleration_bounds__mutmut_27':
        'clip(low, None, cap) for clip(low, -1e20, cap): low is finite, far above -1e20',
    'expert.wbc.controller.xǁWholeBodyControllerǁ_knee_acceleration_bounds__mutmut_35':
        'clip(high, -cap, None) for (.., 1e20): same as _27',
    'expert.wbc.unloading.x_unloading_caps__mutmut_13':
        'ramp clip without its upper 1: an unloading foot has to_liftoff < unload_s (ratio < 1)',
    'expert.wbc.unloading.x_unloading_caps__mutmut_19':
        'upper clip 2 for 1: same as _13',
    'gaitor_env.evaluation.x__result__mutmut_4':
        "info.get('termination_reason', None): None and '' are both falsy before the `or`",
    'gaitor_env.evaluation.x__result__mutmut_6':
        'same as _4 (get without a default)',
    'gaitor_env.evaluation.x__result__mutmut_24':
        "bool(info.get('success', None)) is False like the default False",
    'gaitor_env.evaluation.x__result__mutmut_26':
        'same as _24 (get without a default)',
    'gaitor_env.evaluation.x__result__mutmut_44':
        'guard of an empty log: an episode logs >= 1 tick (max_seconds=0 fails in metrics first)',
    'gaitor_env.evaluation.x__result__mutmut_52':
        'same as _44 (its else value)',
    'gaitor_env.evaluation.x__result__mutmut_133':
        'same as _44: seconds > 0 in every episode',
    'gaitor_env.evaluation.x__result__mutmut_135':
        'same as _133 (its else value)',
    'gaitor_env.evaluation.x__result__mutmut_146':
        'same as _44: the contact log is never empty',
    'gaitor_env.evaluation.x__result__mutmut_149':
        'same as _146 for phase_lags',
    'gaitor_env.evaluation.x__result__mutmut_84':
        '`if planned or True`: tracking_rmse of no rows is NaN, the else value',
    'gaitor_env.evaluation.x__result__mutmut_143':
        '`< 0.3` -> `<=`: a measured edge distance never ties at 0.3',
    'gaitor_env.evaluation.x_map_seeds__mutmut_21':
        'Pool(None) for Pool(workers): more processes, the same results in seed order',
    'gaitor_env.evaluation.x_map_seeds__mutmut_22':
        "the platform's start method for 'spawn': the same results (tests spawn no threads)",
    'gaitor_env.rotations.x_so3_log__mutmut_3':
        'dtype dropped: the arithmetic is float for any numeric input',
    'gaitor_env.rotations.x_so3_log__mutmut_5':
        'same as _3',
    'gaitor_env.rotations.x_so3_log__mutmut_7':
        'the per-tick branch skipped: the batch formulas give the same vector (to 1 ulp)',
    'gaitor_env.rotations.x_so3_log__mutmut_8':
        'same as _7',
    'gaitor_env.rotations.x_so3_log__mutmut_37':
        'sin > 1e-6 -> >=: both branches agree to 1e-13 at the threshold',
    'gaitor_env.rotations.x_so3_log__mutmut_108':
        'same as _37 in the batch branch',
    'expert.rl_footstep.xǁRLFootstepPlannerǁ__init____mutmut_11':
        "bias dtype dropped: the checkpoint's biases are float arrays, the MLP's arithmetic float",
    'expert.rl_footstep.xǁRLFootstepPlannerǁ__init____mutmut_13':
        'same as _11',
    'expert.rl_footstep.xǁRLFootstepPlannerǁact__mutmut_9':
        'observation dtype dropped: the MLP arithmetic is float for any numeric input',
    'expert.rl_footstep.xǁRLFootstepPlannerǁact__mutmut_11':
        'same as _9',
    'expert.rl_footstep.xǁRLFootstepPlannerǁload__mutmut_9':
        'map_location None: the checkpoint holds CPU tensors',
    'expert.rl_footstep.xǁRLFootstepPlannerǁload__mutmut_12':
        'same as _9',
    'expert.rl_footstep.xǁRLFootstepPlannerǁload__mutmut_10':
        "weights_only=None: torch's default is True",
    'expert.rl_footstep.xǁRLFootstepPlannerǁload__mutmut_13':
        'same as _10 (argument dropped)',
    'gaitor_env.height_map.xǁHeightMapǁ_span_grids__mutmut_32':
        'offsets to reach + 1: that ring lies outside the disk (reach + 1 > r + 0.5), skipped',
    'gaitor_env.height_map.xǁHeightMapǁ_span_grids__mutmut_39':
        'same as _32 across',
    'expert.footstep.xǁHeuristicFootstepPlannerǁreachable__mutmut_29':
        '`<= 1` -> `< 1`: candidates around measured footholds never lie exactly on the ellipse',
    'expert.footstep.xǁHeuristicFootstepPlannerǁflat_nearest__mutmut_27':
        '`<` -> `<=` in the crack test: a measured height never ties at the threshold',
    'expert.footstep.xǁHeuristicFootstepPlannerǁ__init____mutmut_42':
        'reshape(-2, 2): same as from_terms _8',
    'expert.footstep.xǁHeuristicFootstepPlannerǁ__init____mutmut_73':
        'linspace(endpoint=None): None is falsy, as False',
    'expert.wbc.controller.x__pyramid__mutmut_2':
        'dtype None: mu is a float (config or course friction), the rows are float64 either way',
    'expert.wbc.controller.x__pyramid__mutmut_4':
        'same as _2 (dtype dropped)',
    'expert.wbc.qp.xǁWBCProblemǁto_qpsolvers__mutmut_2':
        '`> -1e20/2` -> `>=`: bounds are -1e20 or physical (|b| < 1e5), never -5e19',
    'expert.wbc.qp.xǁWBCProblemǁto_qpsolvers__mutmut_5':
        '-1e20/3 for -1e20/2: same as _2',
    'expert.wbc.qp.xǁWBCProblemǁto_qpsolvers__mutmut_7':
        'same as _2 for the upper side',
    'expert.wbc.qp.xǁWBCProblemǁto_qpsolvers__mutmut_9':
        'same as _5 for the upper side',
    'gaitor_env.evaluation.x__result__mutmut_76':
        '`if touchdowns or True`: edge_distance of no points is empty too',
    'gaitor_env.evaluation.x_evaluate__mutmut_1':
        'workers default 2 for 1: the same results in seed order, in spawned processes',
    'gaitor_env.evaluation.x_run_episode__mutmut_26':
        'terminated starts True: overwritten on the first tick, and every episode has one',
    'gaitor_env.height_map.x_inpaint__mutmut_15':
        'np.pad(constant_values=None) pads a float grid with NaN as well',
    'gaitor_env.rotations.x_matrix_to_quat__mutmut_55':
        "take_along_axis without axis: numpy's default axis is -1, the one given",
    'gaitor_env.height_map.xǁHeightMapǁ_interpolate__mutmut_3':
        'dtype dropped: the offsets from the float base_xy are float for any numeric input',
    'gaitor_env.height_map.xǁHeightMapǁ_interpolate__mutmut_5':
        'same as _3',
    'gaitor_env.height_map.xǁHeightMapǁ__init____mutmut_5':
        'heights dtype dropped: interpolation and the min/max grids are float arithmetic',
    'gaitor_env.height_map.xǁHeightMapǁ__init____mutmut_7':
        'same as _5',
    'gaitor_env.height_map.xǁHeightMapǁ__init____mutmut_10':
        'base_xy dtype dropped: only used in float arithmetic',
    'gaitor_env.height_map.xǁHeightMapǁ__init____mutmut_12':
        'same as _10',
    'gaitor_env.height_map.xǁHeightMapǁ__init____mutmut_13':
        'base_xy[:3]: only base_xy[0] and [1] are read',
    'gaitor_env.terrain.xǁTerrainSpecǁ_local__mutmut_4':
        'dtype dropped: the arithmetic is float for any numeric input',
    'gaitor_env.terrain.xǁTerrainSpecǁ_local__mutmut_6':
        'same as _4',
    'gaitor_env.terrain.xǁTerrainSpecǁ_local__mutmut_10':
        'reshape to (-2, 1, ...): same as from_terms _8',
    'gaitor_env.terrain.xǁTerrainSpecǁedge_distance__mutmut_3':
        'dtype dropped: same as _local _4',
    'gaitor_env.terrain.xǁTerrainSpecǁedge_distance__mutmut_5':
        'same as _3',
    'gaitor_env.terrain.xǁTerrainSpecǁedge_distance__mutmut_47':
        '`ox <= 0` -> `<`: on an edge (ox == 0) the inside and outside distances are both 0',
    'gaitor_env.terrain.xǁTerrainSpecǁedge_distance__mutmut_49':
        'same as _47 for oy',
    'gaitor_env.rotations.x_quat_mul__mutmut_9':
        'dtype dropped: the products are float for any numeric input',
    'gaitor_env.rotations.x_quat_mul__mutmut_11':
        'same as _9',
    'gaitor_env.rotations.x_quat_mul__mutmut_23':
        'same as _9 for b',
    'gaitor_env.rotations.x_quat_mul__mutmut_25':
        'same as _9 for b',
    'gaitor_env.terrain.x__footprints_overlap__mutmut_9':
        'roll +1: every edge and its normal flip sign; the separating-axis test is symmetric',
    'gaitor_env.terrain.xǁRandomCourseConfigǁsample__mutmut_59':
        "rng.uniform(-1): numpy's default high is 1.0, the one given",
    'gaitor_env.terrain.xǁRandomCourseConfigǁsample__mutmut_70':
        '`<` -> `<=` on rng.random(): a draw equal to the probability has probability 0',
    'gaitor_env.terrain.xǁRandomCourseConfigǁsample__mutmut_42':
        '`>` -> `>=`: a course length drawn exactly at the limit has probability 0',
    'gaitor_env.rotations.x_roll_pitch_yaw__mutmut_3':
        'dtype dropped: the arithmetic is float for any numeric input',
    'gaitor_env.rotations.x_roll_pitch_yaw__mutmut_5':
        'same as _3',
    'gaitor_env.terrain.xǁTerrainSpecǁheight_at__mutmut_3':
        'dtype dropped: the arithmetic is float for any numeric input',
    'gaitor_env.terrain.xǁTerrainSpecǁheight_at__mutmut_5':
        'same as _3',
    'gaitor_env.terrain.xǁTerrainSpecǁheight_at__mutmut_11':
        'one point skips its fast path: the batch path gives the same height',
    'gaitor_env.terrain.xǁTerrainSpecǁheight_at__mutmut_22':
        'local point zeros(3) for zeros(2): only its [..., 0] and [..., 1] are read',
    'gaitor_env.terrain.xǁTerrainSpecǁheight_at__mutmut_23':
        'yaw 1 for 0 of a zero local offset: a rotated zero is zero',
    'gaitor_env.terrain.xǁTerrainSpecǁheight_at__mutmut_24':
        'reach 1 for 0: the reach only skips far pallets, a larger one gives the same heights',
    'gaitor_env.terrain.xǁTerrainSpecǁheight_at__mutmut_32':
        'reshape to (-2, 1, ...): same as from_terms _8',
    'gaitor_env.height_map.xǁHeightMapSensorǁ__init____mutmut_6':
        'a larger reach (norm of all cells): same as height_at _24',
    'gaitor_env.height_map.xǁHeightMapSensorǁ__init____mutmut_8':
        'same as _6',
    'gaitor_env.height_map.xǁHeightMapSensorǁ__init____mutmut_9':
        'norm along the cells of a row (> the largest cell radius): same as _6',
    'gaitor_env.height_map.xǁHeightMapSensorǁ__init____mutmut_10':
        'same as _9 along a column',
    'gaitor_env.height_map.xǁHeightMapSensorǁmeasure__mutmut_15':
        'with a generator and no noise: no early return, then neither noise nor dropout, and a '
        'clip of heights within +-1 m',
    'gaitor_env.rotations.x_quat_from_yaw__mutmut_4':
        'dtype dropped: halving is float for any numeric input',
    'gaitor_env.rotations.x_quat_from_yaw__mutmut_6':
        'same as _4',
    'gaitor_env.rotations.x_quat_to_matrix__mutmut_3':
        "dtype dropped: mujoco's binding converts an integer quaternion to float (tested)",
    'gaitor_env.rotations.x_quat_to_matrix__mutmut_5':
        'same as _3',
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
