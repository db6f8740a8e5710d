"""Closed-loop evaluation: run a policy over seeded courses, log every tick, summarise.

A policy is anything with the stable-baselines3 ``predict`` protocol; for a
:class:`~gaitor_env.policy.Policy`, whose ``last_tick`` says what it planned and commanded,
tracking RMSE and QP failures are measured too. The expert and Gaitor are evaluated by this one
module.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

from gaitor_env import metrics
from gaitor_env.constants import CONTROL_DT_S, ENV_ID
from gaitor_env.parallel import (
    Executor,
    open_executor,
    single_threaded_children,  # noqa: F401 (its old home)
)
from gaitor_env.policy import TickRecord, last_tick
from gaitor_env.pushes import LateralPushes, PushPlayer
from gaitor_env.rotations import quat_to_matrix
from gaitor_env.terrain import TerrainSpec

FLAT_EPISODE_S = 20.0
SUCCESS_MARGIN_S = 5.0


@dataclasses.dataclass(frozen=True)
class EpisodeResult:
    """One evaluated episode."""

    seed: int
    success: bool  # reached the goal line (courses) or stood the whole time (flat ground)
    fell: bool
    termination_reason: str  # "" when nothing terminated the episode, "timeout" at the limit
    seconds: float
    distance_m: float  # along the start heading
    max_height_m: float  # highest pallet of the course
    mean_speed_mps: float  # distance over time
    commanded_speed_mps: float
    tracking_rmse_rad: float
    swing_heights_m: list
    swing_lengths_m: list
    torque_clipped: int  # joint-ticks at the drive limit
    qp_failures: int
    edge_clearances_m: list  # touchdowns within 0.3 m of a pallet edge
    duty_factors: list
    phase_lags: list
    policy_ms_per_tick: float  # wall time of the policy's predict
    lateral_m: float = 0.0  # [m] final sideways displacement, start heading frame, left > 0

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


class EpisodeLog:
    """Per-tick arrays of an episode."""

    def __init__(self):
        self.rows: dict[str, list] = {k: [] for k in (
            "base_pos", "foot_world", "foot_base", "contact", "planned", "commanded")}

    def add(self, obs: dict, tick: TickRecord | None) -> None:
        rot = quat_to_matrix(obs["base_quat"])
        self.rows["base_pos"].append(obs["base_pos"].copy())
        self.rows["foot_base"].append(obs["foot_pos_base"].copy())
        self.rows["foot_world"].append(obs["base_pos"] + obs["foot_pos_base"] @ rot.T)
        self.rows["contact"].append(obs["foot_contact"].copy())
        if tick is not None:
            self.rows["planned"].append(np.asarray(tick.planned_joint_pos))
            self.rows["commanded"].append(np.asarray(tick.commanded_joint_pos))

    def array(self, key: str) -> np.ndarray:
        return np.asarray(self.rows[key])


def episode_budget_s(terrain: TerrainSpec, command: np.ndarray) -> float:
    """Time allowed for a course: 1.5x its length at the commanded speed, plus a margin."""
    if not terrain.pallets:
        return FLAT_EPISODE_S
    speed = max(abs(float(command[0])), 0.05)
    return 1.5 * (terrain.goal_x - terrain.start[0]) / speed + SUCCESS_MARGIN_S


def run_episode(env: gym.Env, policy, seed: int, *, terrain=None, command=None,
                max_seconds: float | None = None,
                pushes: LateralPushes | None = None) -> tuple[EpisodeResult, EpisodeLog]:
    """Run ``policy`` for one episode of ``env`` (unwrapped GaitorPallet-v0, or a wrapper of it
    without a time limit) from ``seed``, pushed on the base by ``pushes``' plan for ``seed``
    if given."""
    options = {k: v for k, v in (("terrain", terrain), ("command", command)) if v is not None}
    obs, _ = env.reset(seed=seed, options=options or None)
    course = env.unwrapped.terrain
    cmd0 = obs["command"].copy()
    budget = max_seconds if max_seconds is not None else episode_budget_s(course, cmd0)
    log, clipped, info, start = EpisodeLog(), 0, {}, True
    terminated, policy_s = False, 0.0
    player = PushPlayer(pushes.plan(seed, budget, course.start[2]) if pushes else [])
    for k in range(int(round(budget / CONTROL_DT_S))):
        player.tick(env, k)
        tic = time.perf_counter()
        action, _ = policy.predict(obs, episode_start=np.array([start]))
        policy_s += time.perf_counter() - tic
        start = False
        obs, _, terminated, _, info = env.step(action)
        log.add(obs, last_tick(policy))
        clipped += info["torque_clipped"]
        if terminated:
            break
    result = _result(seed, course, cmd0, log, info, terminated, clipped, policy,
                     1e3 * policy_s / max(len(log.rows["base_pos"]), 1))
    return result, log


def _result(seed, course, cmd0, log, info, terminated, clipped, policy,
            policy_ms: float) -> EpisodeResult:
    reason = info.get("termination_reason", "") or ("" if terminated else "timeout")
    fell = bool(terminated and reason not in ("",))
    flat = not course.pallets
    success = bool(info.get("success", False)) or (flat and not fell)
    base = log.array("base_pos")
    seconds = len(base) * CONTROL_DT_S
    distance, lateral = (metrics.start_frame_displacement(base[:, :2], course.start[2])
                         if len(base) else (0.0, 0.0))
    contact = log.array("contact")
    heights, lengths = metrics.swing_statistics(log.array("foot_world"), log.array("foot_base"),
                                                contact)
    touchdowns = metrics.touchdown_points(log.array("foot_world"), contact)
    edges = course.edge_distance(touchdowns) if len(touchdowns) else np.zeros(0)
    tick = last_tick(policy)
    rmse = (metrics.tracking_rmse(log.array("planned"), log.array("commanded"))
            if log.rows["planned"] else float("nan"))
    return EpisodeResult(
        seed=seed, success=success, fell=fell, termination_reason=reason, seconds=seconds,
        distance_m=distance, max_height_m=course.max_height,
        mean_speed_mps=distance / seconds if seconds else 0.0,
        commanded_speed_mps=float(cmd0[0]), tracking_rmse_rad=rmse,
        swing_heights_m=heights.tolist(), swing_lengths_m=lengths.tolist(),
        torque_clipped=int(clipped), qp_failures=tick.qp_failures if tick is not None else 0,
        edge_clearances_m=edges[edges < 0.3].tolist(),
        duty_factors=metrics.duty_factors(contact).tolist() if len(contact) else [],
        phase_lags=metrics.phase_lags(contact).tolist() if len(contact) else [],
        policy_ms_per_tick=policy_ms, lateral_m=lateral)


def _worker(args) -> list[EpisodeResult]:
    make_policy, seeds, env_kwargs, terrain, command, max_seconds, pushes = args
    env = gym.make(ENV_ID, **env_kwargs).unwrapped
    policy = make_policy()
    return [run_episode(env, policy, s, terrain=per_seed(terrain, s),
                        command=per_seed(command, s), max_seconds=max_seconds,
                        pushes=pushes)[0] for s in seeds]


def per_seed(value: Any, seed: int) -> Any:
    """``value(seed)`` where ``value`` is callable (a per-seed terrain or command), else
    ``value`` itself."""
    return value(seed) if callable(value) else value


def evaluate(make_policy: Callable[[], Any], seeds, *, env_kwargs: dict | None = None,
             terrain=None, command=None, max_seconds: float | None = None,
             pushes: LateralPushes | None = None, workers: int = 1,
             executor: Executor | None = None) -> list[EpisodeResult]:
    """Evaluate a fresh policy from ``make_policy`` (picklable) over ``seeds`` (see
    :func:`run_episode` for the arguments; ``terrain`` and ``command`` may also be picklable
    callables of the seed, for episodes that differ per seed), in parallel: on ``executor``
    (e.g. Ray, see :mod:`gaitor_env.parallel`), else ``workers`` local processes. The
    results, in seed order, are the same on every executor."""
    results = map_seeds(lambda part: (make_policy, part, env_kwargs or {}, terrain, command,
                                      max_seconds, pushes), _worker, seeds, workers, executor)
    return sorted(results, key=lambda r: r.seed)


def map_seeds(make_job: Callable[[list], Any], worker: Callable[[Any], list], seeds,
              workers: int, executor: Executor | None = None) -> list:
    """Deal ``seeds`` into parts (:meth:`Executor.split`: one per worker process, round
    robin; on Ray one per seed) and run ``worker(make_job(part))``, which returns a list, for
    each part on ``executor``, else on ``workers`` spawned processes (one BLAS thread each);
    the lists are concatenated in the parts' order."""
    seeds = list(seeds)
    with contextlib.ExitStack() as stack:
        if executor is None:
            executor = stack.enter_context(open_executor(max(1, min(workers, len(seeds)))))
        jobs = [make_job(part) for part in executor.split(seeds)]
        return [r for part in executor.map(worker, jobs) for r in part]


def summarize(results: list[EpisodeResult]) -> dict:
    """The report of ``scripts/evaluate.py``: rates, means and per-episode records.

    The same results give the same report, byte for byte, except ``"timings"`` (wall-clock
    measurements, kept in that field of their own)."""
    n = len(results)
    cat = lambda key: np.concatenate([getattr(r, key) for r in results]) if n else []  # noqa
    by_bin: dict[str, list] = {}
    for r in results:
        by_bin.setdefault(metrics.height_bin(r.max_height_m), []).append(r.success)
    edges = cat("edge_clearances_m")
    rmse = [r.tracking_rmse_rad for r in results if not math.isnan(r.tracking_rmse_rad)]
    return {
        "episodes_run": n,
        "success_rate": float(np.mean([r.success for r in results])) if n else float("nan"),
        "fall_rate": float(np.mean([r.fell for r in results])) if n else float("nan"),
        "success_by_height": {k: {"success_rate": float(np.mean(v)), "episodes": len(v)}
                              for k, v in sorted(by_bin.items(),
                                                 key=lambda kv: metrics.height_bin_order(kv[0]))},
        "mean_speed_mps": float(np.mean([r.mean_speed_mps for r in results])) if n else 0.0,
        "commanded_speed_mps": float(np.mean([r.commanded_speed_mps for r in results]))
        if n else 0.0,
        "tracking_rmse_rad": float(np.mean(rmse)) if rmse else float("nan"),
        "swing_height_cm": _cm(metrics.mean_and_std(cat("swing_heights_m"))),
        "swing_length_cm": _cm(metrics.mean_and_std(cat("swing_lengths_m"))),
        "torque_limit_hits": int(sum(r.torque_clipped for r in results)),
        "qp_failures": int(sum(r.qp_failures for r in results)),
        "edge_clearance_cm": _cm(metrics.mean_and_std(edges)),
        "touchdowns_within_4cm_of_edge": int(np.sum(np.asarray(edges) < 0.04)),
        "duty_factors": np.nanmean([r.duty_factors for r in results], axis=0).tolist()
        if n else [],
        "timings": {"policy_ms_per_tick": float(np.mean([r.policy_ms_per_tick for r in results]))
                    if n else float("nan")},
        "episodes": [
            {"seed": r.seed, "success": r.success, "fell": r.fell,
             "termination_reason": r.termination_reason, "distance_m": round(r.distance_m, 3),
             "seconds": round(r.seconds, 3), "max_height_cm": round(100 * r.max_height_m, 1),
             "mean_speed_mps": round(r.mean_speed_mps, 3), "qp_failures": r.qp_failures}
            for r in results],
    }


def _cm(stats: dict) -> dict:
    return {k: (100 * v if k != "n" else v) for k, v in stats.items()}


def format_table(summary: dict, title: str = "") -> str:
    """A short human-readable table of a summary."""
    rows = [("episodes", summary["episodes_run"]),
            ("success rate", f"{100 * summary['success_rate']:.1f} %"),
            ("fall rate", f"{100 * summary['fall_rate']:.1f} %")]
    for name, entry in summary["success_by_height"].items():
        rows.append((f"  success {name}", f"{100 * entry['success_rate']:.1f} % "
                                         f"({entry['episodes']} episodes)"))
    rows += [("mean speed", f"{summary['mean_speed_mps']:.3f} m/s (commanded "
                            f"{summary['commanded_speed_mps']:.3f})"),
             ("tracking RMSE", f"{summary['tracking_rmse_rad']:.4f} rad"),
             ("swing height", _pm(summary["swing_height_cm"], "cm")),
             ("swing length", _pm(summary["swing_length_cm"], "cm")),
             ("edge clearance", _pm(summary["edge_clearance_cm"], "cm")),
             ("torque-limit hits", f"{summary['torque_limit_hits']} joint-ticks"),
             ("QP failures", summary["qp_failures"]),
             ("policy time", f"{summary['timings']['policy_ms_per_tick']:.3f} ms per tick")]
    width = max(len(k) for k, _ in rows)
    lines = [title] if title else []
    lines += [f"{k:<{width}}  {v}" for k, v in rows]
    return "\n".join(lines)


def side_by_side(summaries: dict[str, dict]) -> str:
    """A Markdown table comparing the summaries of several controllers."""
    names = list(summaries)
    rows = [("success rate", lambda s: f"{100 * s['success_rate']:.1f} %"),
            ("fall rate", lambda s: f"{100 * s['fall_rate']:.1f} %")]
    bins = sorted({b for s in summaries.values() for b in s["success_by_height"]},
                  key=metrics.height_bin_order)
    for b in bins:
        rows.append((f"success {b}", lambda s, b=b: (
            f"{100 * s['success_by_height'][b]['success_rate']:.1f} %"
            if b in s["success_by_height"] else "-")))
    rows += [("mean speed [m/s]", lambda s: f"{s['mean_speed_mps']:.3f}"),
             ("tracking RMSE [rad]", lambda s: f"{s['tracking_rmse_rad']:.4f}"),
             ("swing height [cm]", lambda s: _pm(s["swing_height_cm"], "")),
             ("swing length [cm]", lambda s: _pm(s["swing_length_cm"], "")),
             ("torque-limit hits [joint-ticks]", lambda s: str(s["torque_limit_hits"])),
             ("QP failures", lambda s: str(s["qp_failures"])),
             ("policy time [ms/tick]", lambda s: f"{s['timings']['policy_ms_per_tick']:.3f}")]
    lines = ["| metric | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
    lines += ["| " + label + " | " + " | ".join(fn(summaries[n]) for n in names) + " |"
              for label, fn in rows]
    return "\n".join(lines)


def _pm(stats: dict, unit: str) -> str:
    if not stats["n"]:
        return "-"
    return f"{stats['mean']:.2f} ± {stats['std']:.2f} {unit} ({stats['n']})"
