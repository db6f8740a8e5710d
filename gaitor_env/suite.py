"""The evaluation suite: the project's instrument of truth, a fixed list of categories of
episodes, each run by every controller on the same seeds, one row per category and controller.

A category (:class:`Category`, a :class:`~gaitor_env.sweep.Condition` with its own terrain,
command, length and seeds) is controller-agnostic data: a gait, a command (straight, with
lateral and yaw-rate segments, or stepped gait labels), a terrain source (the random
generator's course of each seed, a hand-made shape of :mod:`gaitor_env.shapes` drawn from
each seed, or flat ground of a given length), a friction and an episode count.
:data:`CATEGORIES` lists them (:data:`CATEGORY_KEYS` their names); :func:`suite` gives one
part of the suite, ``"validation"`` (seeds 1000 and up: tune here) or ``"test"`` (seeds 0 and
up: report only), whose seeds, and so whose courses and shapes, are disjoint.

Each category's row (:meth:`Category.row`) holds the sweep's numbers (success, falls by cause,
timeouts, tracking RMSE, torque-limit hits, QP failures, :func:`~gaitor_env.sweep.sweep_row`)
and the suite's own: the mean forward speed's ratio to the command and the lateral drift per
metre travelled (:func:`~gaitor_env.metrics.lateral_drift_per_m`). :func:`ratio_row` divides
one controller's row by another's; :func:`suite_markdown` writes a report as one table.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import Any

import numpy as np

from gaitor_env import metrics
from gaitor_env.commands import CommandSchedule
from gaitor_env.evaluation import FLAT_EPISODE_S, EpisodeResult, summarize
from gaitor_env.gaits import GAIT_TABLE
from gaitor_env.shapes import SHAPE_FAMILIES, shape_course
from gaitor_env.sweep import SWEEP_COLUMNS, Column, Condition, sweep_markdown, sweep_row
from gaitor_env.terrain import TerrainSpec

SUITE_PARTS: dict[str, int] = {"validation": 1000, "test": 0}
"""The suite's parts and their first seeds; a category's seeds run on from there."""
TERRAIN_SOURCES = ("random", "flat", "shape")
COMMAND_KINDS = ("straight", "turns", "stepped_labels", "stepped_speeds")
STEPPED_KEYFRAMES = ((0.0, 0.3, 1.0), (5.0, 0.2375, 0.5), (10.0, 0.175, 0.0),
                     (15.0, 0.1125, -0.5), (20.0, 0.05, -1.0))
"""(start [s], vx [m/s], gait label) of the stepped labels (the keyframes of
:mod:`gaitor.transition`'s ramp, held instead of ramped): 1 -> 0.5 -> 0 -> -0.5 -> -1, 5 s
each, the speed stepping from 0.3 to 0.05 m/s with them."""
STEPPED_SECONDS = 25.0
LATERAL_MPS = (0.05, 0.12)
"""[m/s] |vy| of the turns' lateral segment: the dataset's range (``GenerationConfig``)."""
YAW_RATE_RPS = (0.1, 0.25)
"""[rad/s] |yaw rate| of the turns' yaw segments: the dataset's range."""
TURNS_KEYFRAMES_S = (0.0, 3.0, 8.0, 10.0, 14.0, 18.0)
"""[s] starts of the turns' segments: straight, lateral, straight, yaw, opposite yaw,
straight (to :data:`~gaitor_env.evaluation.FLAT_EPISODE_S`)."""
_TURNS_STREAM = 0x7E25  # keeps the turns' draws apart from any other default_rng(seed) stream
SHAPE_TITLES = {"long": "long pallets at 12.5 cm", "turned": "pallets turned 0.25-0.5 rad",
                "step_up": "touching step-ups", "step_down": "touching step-downs"}


@dataclasses.dataclass(frozen=True)
class Category(Condition):
    """One category of the suite: ``episodes`` episodes from ``first_seed`` on, of the
    controller walking ``gait`` at ``speed_mps`` (the first command's, for stepped labels) on
    ``terrain_source`` ("random": the generator's course of each seed; "shape": the
    ``shape`` family's course of each seed; "flat": flat ground ending at a goal line
    ``flat_length_m`` ahead) under ``commands`` ("straight"; "turns": a lateral and two yaw
    segments drawn per seed; "stepped_labels": :data:`STEPPED_KEYFRAMES`; "stepped_speeds":
    their speeds with the category's gait label throughout, see :meth:`for_controller`),
    ``seconds`` long (None: the course's budget)."""

    key: str = ""
    terrain_source: str = "random"
    shape: str = ""
    commands: str = "straight"
    flat_length_m: float = 100.0
    seconds: float | None = None
    episodes: int = 10
    first_seed: int = 0

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.key or self.terrain_source not in TERRAIN_SOURCES \
                or self.commands not in COMMAND_KINDS:
            raise ValueError(f"Category: a key, terrain_source in {TERRAIN_SOURCES} and commands "
                             f"in {COMMAND_KINDS}, got {self.key!r}, {self.terrain_source!r}, "
                             f"{self.commands!r}")
        if (self.terrain_source == "shape") != (self.shape in SHAPE_FAMILIES):
            raise ValueError(f"Category {self.key}: a shape in {SHAPE_FAMILIES} with "
                             f"terrain_source 'shape' and none otherwise, got {self.shape!r}")
        if not (isinstance(self.episodes, int) and self.episodes >= 1
                and isinstance(self.first_seed, int) and self.first_seed >= 0):
            raise ValueError(f"Category {self.key}: episodes >= 1 and first_seed >= 0, got "
                             f"{self.episodes!r} and {self.first_seed!r}")
        if not self.flat_length_m > 0 or not (self.seconds is None or 0 < self.seconds <= 3600):
            raise ValueError(f"Category {self.key}: flat_length_m > 0 and seconds in (0, 3600] "
                             f"or None, got {self.flat_length_m!r} and {self.seconds!r}")

    @property
    def name(self) -> str:
        """The row's label, e.g. ``trot 0.3 m/s, random courses``."""
        if self.commands == "stepped_labels":
            return "stepped gait labels 1 to -1, 0.3 to 0.05 m/s, flat"
        if self.commands == "stepped_speeds":
            return f"{self.gait} at the stepped labels' speeds, 0.3 to 0.05 m/s, flat"
        label = super().name
        if self.terrain_source == "random":
            label += ", random courses"
        elif self.terrain_source == "shape":
            label += f", {SHAPE_TITLES[self.shape]}"
        else:
            label += ", flat" + (f" {self.flat_length_m:g} m" if self.flat_length_m < 100 else "")
        return label + (", lateral and yaw commands" if self.commands == "turns" else "")

    @property
    def seeds(self) -> list[int]:
        return list(range(self.first_seed, self.first_seed + self.episodes))

    def for_controller(self, controller: str) -> Category:
        """The category as ``controller`` ("expert" or "gaitor") runs it: the expert has no
        gaits between its three, so under stepped labels it walks the category's gait at the
        stepped speeds (its gait's label and cadence throughout; at another label's cadence
        a trot's swing would last up to 1 s); every other category as it is."""
        if controller == "expert" and self.commands == "stepped_labels":
            return dataclasses.replace(self, commands="stepped_speeds")
        return self

    @property
    def straight(self) -> bool:
        """Whether every command has vy = 0 and yaw rate 0 (where lateral drift is measured)."""
        return self.commands != "turns"

    @property
    def command(self) -> Any:
        """The episodes' command: a dict, a schedule (list of dicts with "t"), or a picklable
        callable of the seed giving one."""
        if self.commands == "stepped_labels":
            return stepped_labels_command()
        if self.commands == "stepped_speeds":
            return stepped_labels_command(label=GAIT_TABLE[self.gait].label)
        if self.commands == "turns":
            return functools.partial(turns_command, self.speed_mps, GAIT_TABLE[self.gait].label)
        return super().command

    @property
    def terrain(self) -> Any:
        """None (the generator's course of each seed), flat ground's dict, or a picklable
        callable of the seed giving the shape's course dict."""
        if self.terrain_source == "flat":
            return TerrainSpec.flat(goal_x=self.flat_length_m, friction=self.friction).to_dict()
        if self.terrain_source == "shape":
            return functools.partial(shape_terrain, self.shape, self.friction)
        return None

    @property
    def max_seconds(self) -> float | None:
        return self.seconds

    def commanded_speed_mps(self, seconds: float) -> float:
        """[m/s] the commanded forward speed averaged over an episode's first ``seconds``."""
        if self.commands in ("stepped_labels", "stepped_speeds"):
            return mean_scheduled_vx(self.command, seconds)
        return self.speed_mps

    def row(self, results: list[EpisodeResult]) -> dict:
        """The sweep's row (:func:`~gaitor_env.sweep.sweep_row`) plus the seeds, the mean
        commanded forward speed and the mean speed's ratio to it (None under turns, where
        the distance along the start heading is no forward speed), the lateral drift per
        metre (the mean over the episodes that went at least
        :data:`~gaitor_env.metrics.MIN_DRIFT_DISTANCE_M`; None under turns or without such an
        episode) and each episode's record (:func:`~gaitor_env.evaluation.summarize`'s, with
        its lateral displacement ``lateral_m`` [m], start heading frame)."""
        summary = summarize(results)
        row = {**sweep_row(self, summary), "key": self.key, "seeds": self.seeds}
        commanded = (float(np.mean([self.commanded_speed_mps(r.seconds) for r in results]))
                     if self.straight and results else None)
        drifts = [metrics.lateral_drift_per_m(r.lateral_m, r.distance_m) for r in results]
        drifts = [d for d in drifts if not math.isnan(d)]
        row.update(commanded_speed_mps=commanded,
                   speed_ratio=row["mean_speed_mps"] / commanded if commanded else None,
                   lateral_drift_per_m=float(np.mean(drifts)) if self.straight and drifts
                   else None,
                   by_seed=[{**e, "lateral_m": round(r.lateral_m, 3)}
                            for e, r in zip(summary["episodes"], results, strict=True)])
        return row


def shape_terrain(family: str, friction: float, seed: int) -> dict:
    """The ``family`` shape's course of ``seed`` with ``friction``, as a dict."""
    return dataclasses.replace(shape_course(family, seed), friction=friction).to_dict()


def stepped_labels_command(keyframes=STEPPED_KEYFRAMES, label: float | None = None) -> list[dict]:
    """The stepped labels' schedule: ``keyframes`` (start [s], vx [m/s], gait label) held;
    with ``label``, that gait label (and so its default cadence) in every keyframe instead."""
    return [{"t": t, "vx": vx, "gait": g if label is None else label}
            for t, vx, g in keyframes]


def turns_command(vx: float, gait: float, seed: int) -> list[dict]:
    """The turns' schedule of ``seed`` at forward speed ``vx`` [m/s] and gait label ``gait``:
    straight, lateral (|vy| in :data:`LATERAL_MPS`, either side), straight, a yaw segment
    (|yaw rate| in :data:`YAW_RATE_RPS`, either way), the opposite one, straight; starting at
    :data:`TURNS_KEYFRAMES_S`."""
    rng = np.random.default_rng([_TURNS_STREAM, int(seed)])
    vy = float(rng.choice([-1.0, 1.0]) * rng.uniform(*LATERAL_MPS))
    yaw = float(rng.choice([-1.0, 1.0]) * rng.uniform(*YAW_RATE_RPS))
    segments = ((0.0, 0.0), (vy, 0.0), (0.0, 0.0), (0.0, yaw), (0.0, -yaw), (0.0, 0.0))
    return [{"t": t, "vx": vx, "vy": v, "yaw_rate": w, "gait": gait}
            for t, (v, w) in zip(TURNS_KEYFRAMES_S, segments, strict=True)]


def mean_scheduled_vx(command: list[dict], seconds: float) -> float:
    """[m/s] the time average of a held schedule's vx over its first ``seconds`` (> 0)."""
    schedule = CommandSchedule.coerce(command)
    if not seconds > 0:
        return float(schedule.at(0.0)[0])
    ends = (*schedule.times[1:], math.inf)
    total = sum(c.vx * max(0.0, min(end, seconds) - t)
                for t, end, c in zip(schedule.times, ends, schedule.commands, strict=True))
    return total / seconds


def _courses(gait: str, speeds: tuple[float, ...], episodes: int) -> list[Category]:
    return [Category("courses", gait, v, key=f"{gait}-{v:g}", episodes=episodes) for v in speeds]


def _shapes(episodes: int) -> list[Category]:
    speed = 0.45
    return [Category("shapes", "trot", speed, key="shape-" + family.replace("_", "-"),
                     terrain_source="shape", shape=family, episodes=episodes)
            for family in SHAPE_FAMILIES]


CATEGORIES: tuple[Category, ...] = (
    *_courses("trot", (0.3, 0.45, 0.6), 30),
    *_courses("crawl", (0.1, 0.15, 0.2), 20),
    *(Category("pace", "pace", v, key=f"pace-{v:g}", terrain_source="flat",
               seconds=FLAT_EPISODE_S, episodes=10) for v in (0.1, 0.2, 0.3)),
    *_shapes(10),
    Category("commands", "trot", 0.45, key="flat-turns", terrain_source="flat", commands="turns",
             seconds=FLAT_EPISODE_S, episodes=10),
    Category("labels", "trot", STEPPED_KEYFRAMES[0][1], key="stepped-labels",
             terrain_source="flat", commands="stepped_labels", seconds=STEPPED_SECONDS,
             episodes=10),
    Category("friction", "trot", 0.5, friction=0.7, key="friction-0.7", episodes=30),
    Category("straight", "trot", 0.5, key="straight-10m", terrain_source="flat",
             flat_length_m=10.0, seconds=1.5 * 10.0 / 0.5 + 5.0, episodes=10),
)
"""The suite's categories (first seed 0; :func:`suite` moves them to a part's seeds)."""
CATEGORY_KEYS: tuple[str, ...] = tuple(c.key for c in CATEGORIES)


def suite(part: str, keys: list[str] | None = None,
          max_episodes: int | None = None) -> list[Category]:
    """The categories of ``part`` (a key of :data:`SUITE_PARTS`), those named in ``keys``
    (default all) in the suite's order, each with at most ``max_episodes`` episodes.

    Raises:
        ValueError: on an unknown part or key, or ``max_episodes`` < 1.
    """
    if part not in SUITE_PARTS:
        raise ValueError(f"unknown suite part {part!r}; choose one of {list(SUITE_PARTS)}")
    unknown = sorted(set(keys or ()) - set(CATEGORY_KEYS))
    if unknown:
        raise ValueError(f"unknown categories {unknown}; choose from {list(CATEGORY_KEYS)}")
    if max_episodes is not None and max_episodes < 1:
        raise ValueError(f"max_episodes must be >= 1 or None, got {max_episodes!r}")
    return [dataclasses.replace(c, first_seed=SUITE_PARTS[part],
                                episodes=min(c.episodes, max_episodes or c.episodes))
            for c in CATEGORIES if keys is None or c.key in keys]


RATIO_FIELDS = ("success_rate", "tracking_rmse_rad", "lateral_drift_per_m", "mean_speed_mps",
                "torque_limit_hits", "qp_failures")
"""The row entries :func:`ratio_row` divides."""


def ratio_row(row: dict, reference: dict) -> dict:
    """``row[f] / reference[f]`` for each of :data:`RATIO_FIELDS`; None where either is
    missing or not a finite number, or the reference is 0 (0 / 0 counts as 1: both none)."""
    ratios = {}
    for field in RATIO_FIELDS:
        a, b = row.get(field), reference.get(field)
        if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in (a, b)):
            ratios[field] = None
        elif b == 0:
            ratios[field] = 1.0 if a == 0 else None
        else:
            ratios[field] = a / b
    return ratios


def _number(value: Any, fmt: str, scale: float = 1.0) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "n/a"
    return format(scale * value, fmt)


def _speed_cell(row: dict) -> str:
    ratio = row.get("speed_ratio")
    return (f"{row['mean_speed_mps']:.2f} "
            f"({'n/a' if ratio is None else format(100 * ratio, '.0f') + ' %'})")


SUITE_COLUMNS: tuple[Column, ...] = (
    *SWEEP_COLUMNS[:4],
    ("drift [cm/m]", lambda row: _number(row.get("lateral_drift_per_m"), ".1f", 100.0)),
    ("speed [m/s] (of command)", _speed_cell),
    *SWEEP_COLUMNS[5:])
"""The suite table's columns after the category and the controller."""
_RATIO_CELLS = ("success_rate", None, None, "tracking_rmse_rad", "lateral_drift_per_m",
                "mean_speed_mps", "torque_limit_hits", "qp_failures")  # one per column


def suite_markdown(report: dict) -> str:
    """One Markdown table of a suite report (``report["controllers"]``: label -> category key
    -> row; ``report["ratios"]``: key -> :func:`ratio_row`, named ``report["ratio_label"]``):
    the categories every controller finished, in the report's order, a row per controller and
    one of the ratios."""
    tables = report["controllers"]
    keys = [k for k in report["categories"] if all(k in rows for rows in tables.values())]
    ratios = report.get("ratios", {})

    def ratio_cells(i: int) -> list[tuple[str, list[str]]]:
        ratio = ratios.get(keys[i])
        if ratio is None:
            return []
        return [(report["ratio_label"], [_number(ratio[f], ".2f") if f else ""
                                         for f in _RATIO_CELLS])]

    names = {c.key: c.name for c in CATEGORIES}
    return sweep_markdown({label: [rows[k] for k in keys] for label, rows in tables.items()},
                          SUITE_COLUMNS, ratio_cells, first_header="category",
                          titles=[names[k] for k in keys])


__all__ = ["CATEGORIES", "CATEGORY_KEYS", "Category", "RATIO_FIELDS", "SUITE_PARTS",
           "STEPPED_KEYFRAMES", "mean_scheduled_vx", "ratio_row", "stepped_labels_command",
           "suite", "suite_markdown", "turns_command"]
