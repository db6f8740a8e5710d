"""DAgger-style aggregation: Gaitor drives, the expert takes over from the states it visits,
and the expert's motion from there becomes new training data.

One task (:func:`expert.dataset.make_task`: a course, a command schedule, a gait) runs twice
in a worker:

1. **the probe**: Gaitor alone, from the start to a fall or to the task's end;
2. **the hand-over**: the same start again, bit for bit the same states, Gaitor up to the
   tick ``t0`` and the expert from there (:meth:`expert.controller.ExpertController.hand_over`
   at Gaitor's gait-clock phase), for ``teacher_s`` seconds at most.

``t0`` lies ``before_fall_s`` (drawn) before the probe's fall; when the probe did not fall, at
a random tick or before its largest tilt (:attr:`HandoverRules.without_fall`). It is moved
back to the nearest tick where the measured foot contacts agree with the gait schedule at a
phase within ``max_phase_shift`` of Gaitor's, with no leg in the air far into its swing (so
the expert starts from a state its own legs' rules can hold); the expert's clock starts at
the nearest such phase. The episode is kept if the expert neither falls nor gives up;
its file holds every tick from the start (so it replays from its seed like any other
episode) and ``teacher_from_tick = t0``: training takes only windows that end at or after it
(:func:`gaitor.data.window_ends`), so its targets are the expert's and its histories
Gaitor's. A task's pushes (``push_interval_s``) act in both runs.

A round (``scripts/dagger.py``) collects such episodes with the current checkpoint into a
dataset folder of its own (crash-safe and resumable, :func:`expert.dataset.generate`), and
Gaitor is retrained on the reference dataset plus every round's folder.
"""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from expert.dataset import EpisodeTask
from expert.dataset.episode import EpisodeRecorder
from expert.dataset.generation import worker_env_and_expert, write_task_episode
from expert.gaits import Gait, nearest_gait
from gaitor.data import TEACHER_ATTR
from gaitor_env.action import decode_action
from gaitor_env.constants import CONTROL_DT_S
from gaitor_env.pushes import PushPlayer
from gaitor_env.rotations import roll_pitch_yaw

WITHOUT_FALL = ("random", "max_tilt")
PHASE_SHIFT_ATTR = "teacher_phase_shift"  # [cycles] the expert's clock against Gaitor's at t0


@dataclasses.dataclass(frozen=True)
class HandoverRules:
    """Where the expert takes over from Gaitor, and for how long.

    Raises:
        ValueError: for a negative or non-finite time, an empty or reversed range, a
            ``max_swing_progress`` outside (0, 1], a ``max_phase_shift`` outside [0, 0.5], or
            an unknown ``without_fall``.
    """

    before_fall_s: tuple[float, float] = (0.3, 1.0)  # [s] take over this long before a fall
    min_prefix_s: float = 1.0  # [s] Gaitor drives at least this long first
    teacher_s: float = 5.0  # [s] the expert drives at most this long
    search_back_s: float = 0.25  # [s] how far back t0 may move to a tick the expert can hold
    max_swing_progress: float = 0.4  # legs in the air at t0 are at most this far into a swing
    # Without a fall: "random", any tick; "max_tilt", before_fall_s before the tick where the
    # base was tilted most (|roll| + |pitch|): the probe's nearest miss.
    without_fall: str = "random"
    # [cycles] the expert's clock may start this far from Gaitor's phase, at the nearest phase
    # whose schedule the measured contacts follow (0: Gaitor's phase itself)
    max_phase_shift: float = 0.0

    def __post_init__(self) -> None:
        low, high = self.before_fall_s
        if not (0.0 <= low <= high < np.inf):
            raise ValueError(f"before_fall_s must be a range 0 <= low <= high of seconds, "
                             f"got {self.before_fall_s}")
        for name in ("min_prefix_s", "teacher_s", "search_back_s"):
            value = getattr(self, name)
            if not 0.0 <= value < np.inf or (name == "teacher_s" and value == 0):
                raise ValueError(f"{name} must be a finite number of seconds >= 0 (teacher_s "
                                 f"> 0), got {value}")
        if not 0.0 < self.max_swing_progress <= 1.0:
            raise ValueError(f"max_swing_progress must be in (0, 1], "
                             f"got {self.max_swing_progress}")
        if not 0.0 <= self.max_phase_shift <= 0.5:
            raise ValueError(f"max_phase_shift must be in [0, 0.5] cycles, "
                             f"got {self.max_phase_shift}")
        if self.without_fall not in WITHOUT_FALL:
            raise ValueError(f"without_fall must be one of {WITHOUT_FALL}, "
                             f"got {self.without_fall!r}")


@dataclasses.dataclass(frozen=True)
class DaggerRunner:
    """The task runner of a DAgger round (an :class:`expert.dataset.generation.TaskRunner`):
    Gaitor from ``checkpoint`` (None: the shipped weights) with the policy-config
    ``overrides``, then the expert, by ``rules``."""

    checkpoint: str | None = None
    overrides: str = "{}"  # GaitorPolicyConfig overrides, as a JSON object
    rules: HandoverRules = HandoverRules()

    def to_dict(self) -> dict:
        return {"kind": "dagger", "checkpoint": self.checkpoint,
                "overrides": json.loads(self.overrides),
                "rules": json.loads(json.dumps(dataclasses.asdict(self.rules)))}

    def __call__(self, task: EpisodeTask, episodes_dir: str) -> dict:
        started = time.perf_counter()
        env, expert = worker_env_and_expert(task.gait, task.planner, task.expert)
        gaitor = _worker_gaitor(self.checkpoint, self.overrides)
        probe = _probe(env, gaitor, task)
        handover = handover_tick(probe, task, self.rules)
        summary = {"index": task.index, "seed": task.seed, "gait": task.gait,
                   "probe_fell_at_tick": probe.fell_at, "probe_reason": probe.reason}
        if handover is None:
            return {**summary, "seconds": 0.0, "kept": False, "reason": "no_handover",
                    "wall_s": time.perf_counter() - started}
        t0, shift = handover
        recorder, reason, qp_failures = _handover_episode(env, gaitor, expert, task, t0,
                                                           shift, self.rules.teacher_s)
        seconds = recorder.steps * CONTROL_DT_S
        if not reason:
            write_task_episode(task, recorder, env, qp_failures, episodes_dir,
                               {TEACHER_ATTR: t0, "probe_fell_at_tick": (
                                   -1 if probe.fell_at is None else probe.fell_at),
                                "probe_reason": probe.reason, PHASE_SHIFT_ATTR: shift,
                                "gaitor_checkpoint": self.checkpoint or "shipped"})
        return {**summary, "seconds": seconds, "kept": not reason, "reason": reason,
                "teacher_from_tick": t0, PHASE_SHIFT_ATTR: shift,
                "teacher_s": seconds - t0 * CONTROL_DT_S,
                "wall_s": time.perf_counter() - started}


_GAITOR: dict = {}


def _worker_gaitor(checkpoint: str | None, overrides: str):
    """This worker's Gaitor policy for ``checkpoint`` and the JSON ``overrides`` (made once)."""
    key = (checkpoint, overrides)
    if key not in _GAITOR:
        from gaitor.policy import GaitorPolicy, GaitorPolicyConfig

        config = GaitorPolicyConfig().with_overrides(json.loads(overrides))
        _GAITOR.clear()
        _GAITOR[key] = GaitorPolicy.load(checkpoint, config)
    return _GAITOR[key]


@dataclasses.dataclass
class Probe:
    """Gaitor's run alone: per tick, its gait-clock phase before the tick, the measured
    foot contacts and the base's tilt; the tick it fell at (None: it did not) and why."""

    phase: np.ndarray  # (T,) in [0, 1)
    contact: np.ndarray  # (T, 4) bool
    label: np.ndarray  # (T,) commanded gait label
    fell_at: int | None
    reason: str
    tilt: np.ndarray  # (T,) [rad] |roll| + |pitch| of the base


def _reset(env, task: EpisodeTask) -> dict:
    obs, _ = env.reset(seed=task.seed, options={"terrain": task.terrain, "command": task.commands})
    return obs


def _probe(env, gaitor, task: EpisodeTask) -> Probe:
    obs = _reset(env, task)
    gaitor.reset()
    ticks = int(round(task.seconds / CONTROL_DT_S))
    phase, contact, label = np.zeros(ticks), np.zeros((ticks, 4), bool), np.zeros(ticks)
    tilt = np.zeros(ticks)
    fell_at, reason, k = None, "", 0
    pushes = PushPlayer(task.pushes)
    for k in range(ticks):  # the clock's phase before the tick: what hand_over would get
        pushes.tick(env, k)
        phase[k] = gaitor.clock.phi if k else 0.0
        contact[k], label[k] = obs["foot_contact"] > 0.5, obs["command"][3]
        tilt[k] = np.abs(roll_pitch_yaw(obs["base_quat"])[:2]).sum()
        action, _ = gaitor.predict(obs)
        obs, _, terminated, _, info = env.step(action.astype(env.action_space.dtype))
        if terminated:  # a fall (termination_reason) or the goal
            reason = info["termination_reason"] or "success"
            fell_at = None if info["success"] else k
            break
    return Probe(phase[:k + 1], contact[:k + 1], label[:k + 1], fell_at, reason,
                 tilt[:k + 1])


def handover_tick(probe: Probe, task: EpisodeTask,
                  rules: HandoverRules) -> tuple[int, float] | None:
    """Where the expert takes over, ``(t0, shift)`` (None: no tick qualifies): ``t0`` drawn
    from the task's seed, ``before_fall_s`` before the probe's fall (or, without one, anywhere
    in its run or before its largest tilt, by ``without_fall``), then moved back by at most
    ``search_back_s`` to a tick whose contacts a schedule follows; the expert's clock starts
    at Gaitor's phase + ``shift`` [cycles], ``|shift| <= max_phase_shift``, the smallest that
    gives such a schedule (see :func:`holdable_phase_shift`)."""
    rng = np.random.default_rng([task.seed, 0xDA66])
    first = int(round(rules.min_prefix_s / CONTROL_DT_S))
    last = len(probe.phase) - int(round(rules.teacher_s / CONTROL_DT_S))
    if probe.fell_at is None and last <= first:  # no room for the expert's time
        return None
    if probe.fell_at is not None or rules.without_fall == "max_tilt":
        before = int(round(rng.uniform(*rules.before_fall_s) / CONTROL_DT_S))
        if probe.fell_at is not None:
            wanted = probe.fell_at - before
        else:  # the largest tilt from which the expert has its time left
            wanted = first + int(np.argmax(probe.tilt[first + before:last + before]))
    else:
        wanted = int(rng.integers(first, last))
    back = int(round(rules.search_back_s / CONTROL_DT_S))
    shifts = _phase_shifts(rules.max_phase_shift)
    for k in range(wanted, max(first, wanted - back) - 1, -1):
        shift = holdable_phase_shift(nearest_gait(float(probe.label[k])), probe.phase[k],
                                     probe.contact[k], shifts, rules.max_swing_progress)
        if shift is not None:
            return k, shift
    return None


_PHASE_STEP = 1.0 / 400  # [cycles] the grid of phase shifts tried


def _phase_shifts(max_shift: float) -> np.ndarray:
    """The shifts tried, nearest first: 0, +s, -s, +2s, -2s, ... up to ``max_shift``."""
    steps = np.arange(1, int(np.floor(max_shift / _PHASE_STEP + 1e-9)) + 1) * _PHASE_STEP
    return np.concatenate([[0.0], np.stack([steps, -steps], axis=1).ravel()])


def holdable_phase_shift(gait: Gait, phase: float, contact: np.ndarray, shifts: np.ndarray,
                         max_swing_progress: float) -> float | None:
    """The first of ``shifts`` [cycles] at which ``gait``'s schedule, at ``phase + shift``,
    is the measured ``contact`` (4,) bool with no leg in the air past ``max_swing_progress``
    of its swing; None if none is."""
    legs = (((phase + shifts) % 1.0)[:, None] - np.asarray(gait.offsets)) % 1.0  # (S, 4)
    duty = gait.duty_factor
    swing = np.where(legs >= duty, (legs - duty) / (1 - duty), 0.0).max(axis=1)
    ok = ((legs < duty) == contact).all(axis=1) & (swing <= max_swing_progress)
    return float(shifts[np.argmax(ok)]) if ok.any() else None


def _gaitor_row(tick, action: np.ndarray, phase: float, label: float,
                foot_radius: float) -> SimpleNamespace:
    """Gaitor's tick in the fields the episode recorder reads of an expert tick."""
    _, qd_des, tau = decode_action(action)
    return SimpleNamespace(
        phase=phase, gait_label=label, contact_schedule=nearest_gait(label).in_stance(phase),
        stance=tick.stance, footholds=tick.footholds,
        foothold_terrain=tick.footholds[:, 2] - foot_radius,
        planned_joint_pos=tick.planned_joint_pos, commanded_joint_pos=tick.commanded_joint_pos,
        commanded_joint_vel=qd_des, torques=tau, qp_failed=tick.qp_failed)


def _handover_episode(env, gaitor, expert, task: EpisodeTask, t0: int, shift: float,
                      teacher_s: float) -> tuple[EpisodeRecorder, str, int]:
    """Gaitor to tick ``t0``, the expert from there (its clock at Gaitor's phase +
    ``shift``) for ``teacher_s`` at most: the recorder, the reason the episode is not kept
    ("" if it is) and the expert's QP failures."""
    obs = _reset(env, task)
    gaitor.reset()
    expert.reset()
    ticks = min(int(round(task.seconds / CONTROL_DT_S)), t0 + int(round(teacher_s / CONTROL_DT_S)))
    recorder = EpisodeRecorder(env.observation_space, ticks)
    recorder.start(obs)
    reason, pushes = "", PushPlayer(task.pushes)
    for k in range(ticks):
        pushes.tick(env, k)
        if k < t0:  # the tick's phase: the clock's after the tick, as the expert records
            action, _ = gaitor.predict(obs)
            row = _gaitor_row(gaitor.last_tick, action, gaitor.clock.phi,
                              float(obs["command"][3]), gaitor.foot_radius)
        else:
            if k == t0:
                expert.hand_over((gaitor.clock.phi + shift) % 1.0)
            action, _ = expert.predict(obs)
            row = expert.last_tick
        action = action.astype(env.action_space.dtype)
        next_obs, reward, terminated, truncated, info = env.step(action)
        recorder.record(obs, row, action, next_obs, reward, terminated, truncated, info)
        obs = next_obs
        if terminated:
            if k < t0:  # not the probe's states: the hand-over would be elsewhere
                reason = "gaitor_" + (info["termination_reason"] or "success")
            else:
                reason = info["termination_reason"]  # "" at the goal
            break
    if not reason and expert.last_tick is not None and expert.last_tick.gave_up:
        reason = "gave_up"
    failures = expert.last_tick.qp_failures if expert.last_tick is not None else 0
    return recorder, reason, failures


def teacher_seconds(path: str | Path) -> float:
    """[s] the expert's part of a DAgger folder's episodes (from each episode's attributes)."""
    from gaitor_env.dataset import DatasetReader

    reader = DatasetReader(path)
    total = 0.0
    for i in range(len(reader)):
        attrs = reader.episode(i, observations=(), infos=())["attrs"]
        total += float(attrs["seconds"]) - int(attrs.get(TEACHER_ATTR, 0)) * CONTROL_DT_S
    return total


__all__ = ["DaggerRunner", "HandoverRules", "PHASE_SHIFT_ATTR", "Probe", "TEACHER_ATTR",
           "handover_tick", "holdable_phase_shift", "teacher_seconds"]
