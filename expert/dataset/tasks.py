"""What the dataset contains: the generation config and its task stream.

Task ``i`` has seed ``config.seed + i``; its gait follows ``config.gait_mix`` cyclically and
everything else (course, command schedule, pushes) is drawn from its seed, so a task means the
same episode in every run (:func:`make_task`).
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np

from expert.rl_footstep import PlannerName
from gaitor_env.gaits import GAIT_LABELS, GAIT_TABLE, GaitName, speed_ranges
from gaitor_env.terrain import TerrainSpec


@dataclasses.dataclass(frozen=True)
class GenerationConfig:
    """What the dataset contains (the paper: ~30 min of trot and crawl over pallets up to
    12.5 cm, pace on flat ground)."""

    minutes: float = 30.0
    seed: int = 0
    planner: PlannerName = "rl"  # the expert's footstep planner (the paper's data: an RL planner)
    gait_mix: tuple[GaitName, ...] = ("trot", "crawl", "trot", "crawl", "pace")
    # (gait, low, high) [m/s]: every gait's commanded speed range of the gait table
    speeds: tuple[tuple[str, float, float], ...] = speed_ranges()
    segment_s: tuple[float, float] = (2.0, 4.0)  # command segments
    lateral_probability: float = 0.2
    lateral_mps: tuple[float, float] = (0.05, 0.12)
    yaw_probability: float = 0.2  # a yaw segment is followed by the opposite one
    yaw_rate: tuple[float, float] = (0.1, 0.25)
    pace_seconds: float = 15.0
    trot_course_length_m: float = 8.0
    crawl_course_length_m: float = 4.5
    time_margin: float = 1.5  # a course may take this times its nominal duration (+5 s)
    # Random horizontal pushes on the base put the expert's recoveries from states off its
    # nominal motion into the data. Off by default: the shipped Gaitor is trained without
    # them (docs/experiments.md#model-and-data).
    push_interval_s: tuple[float, float] = (0.0, 0.0)  # between pushes; (0, 0): none
    push_force_n: tuple[float, float] = (20.0, 50.0)
    push_seconds: tuple[float, float] = (0.1, 0.2)
    # The expert that makes the data: overrides of ExpertConfig's fields, as JSON (the
    # evaluation's --expert-config); {} is the default expert.
    expert: dict = dataclasses.field(default_factory=dict)

    def to_dict(self) -> dict:
        return json.loads(json.dumps(dataclasses.asdict(self)))


@dataclasses.dataclass(frozen=True)
class EpisodeTask:
    index: int
    seed: int
    gait: GaitName
    terrain: dict
    commands: list  # schedule: dicts with "t"
    seconds: float  # time budget
    pushes: list = dataclasses.field(default_factory=list)  # dicts "t", "force" [N], "seconds"
    planner: PlannerName = "rl"
    expert: dict = dataclasses.field(default_factory=dict)  # ExpertConfig overrides


def make_task(config: GenerationConfig, index: int) -> EpisodeTask:
    """Task ``index`` of the stream (deterministic)."""
    seed = config.seed + index
    gait = config.gait_mix[index % len(config.gait_mix)]
    rng = np.random.default_rng(seed)
    low, high = next((lo, hi) for name, lo, hi in config.speeds if name == gait)
    speed = float(rng.uniform(low, high))
    if not GAIT_TABLE[gait].on_pallets:
        terrain, seconds = TerrainSpec.flat(goal_x=1000.0), config.pace_seconds
    else:
        length = config.trot_course_length_m if gait == "trot" else config.crawl_course_length_m
        terrain = TerrainSpec.random(rng, max_course_length_m=length)
        seconds = config.time_margin * terrain.goal_x / speed + 5.0
    commands = _schedule(config, rng, gait, speed, seconds)
    pushes = _pushes(config, rng, seconds)
    return EpisodeTask(index, seed, gait, terrain.to_dict(), commands, seconds, pushes,
                       config.planner, dict(config.expert))


def _pushes(config: GenerationConfig, rng, seconds: float) -> list:
    pushes, (low, high) = [], config.push_interval_s
    if high <= 0:
        return pushes
    t = float(rng.uniform(low, high))
    while t < seconds - 1.0:
        angle = float(rng.uniform(-np.pi, np.pi))
        force = float(rng.uniform(*config.push_force_n))
        pushes.append({"t": round(t, 4), "force": [round(force * np.cos(angle), 2),
                                                   round(force * np.sin(angle), 2)],
                       "seconds": round(float(rng.uniform(*config.push_seconds)), 3)})
        t += float(rng.uniform(low, high))
    return pushes


def _schedule(config: GenerationConfig, rng, gait: GaitName, speed: float, seconds: float) -> list:
    label = GAIT_LABELS[gait]
    commands, t, pending_yaw = [], 0.0, None
    while t < seconds:
        entry = {"t": round(t, 4), "vx": speed, "vy": 0.0, "yaw_rate": 0.0, "gait": label}
        duration = float(rng.uniform(*config.segment_s))
        if pending_yaw is not None:
            entry["yaw_rate"], duration = -pending_yaw[0], pending_yaw[1]
            pending_yaw = None
        elif t > 0 and rng.random() < config.yaw_probability:
            entry["yaw_rate"] = float(rng.choice([-1, 1]) * rng.uniform(*config.yaw_rate))
            pending_yaw = (entry["yaw_rate"], duration)
        elif t > 0 and rng.random() < config.lateral_probability:
            entry["vy"] = float(rng.choice([-1, 1]) * rng.uniform(*config.lateral_mps))
        commands.append(entry)
        t += duration
    return commands


__all__ = ["EpisodeTask", "GenerationConfig", "make_task"]
