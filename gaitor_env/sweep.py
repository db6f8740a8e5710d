"""The robustness sweep: one controller over the same seeded random courses under each of a set
of conditions (commanded speed, ground friction, payload, pushes), one row per condition.

The conditions are data (:class:`Condition`); :func:`robustness_conditions` lists the sweep's
default cells. :func:`run_sweep` evaluates them with :func:`gaitor_env.evaluation.evaluate` and
:func:`sweep_markdown` writes the table. Controllers come from a factory ``make_policy(gait)``,
so the sweep stays controller-agnostic. A condition also names its episodes' terrain and
length and builds its own row, which is how the evaluation suite's categories
(:mod:`gaitor_env.suite`) extend it.
"""

from __future__ import annotations

import dataclasses
import math
from collections import Counter
from collections.abc import Callable, Iterable
from typing import Any

from gaitor_env.evaluation import EpisodeResult, evaluate, summarize
from gaitor_env.gaits import GAIT_TABLE, GaitName, gait_spec
from gaitor_env.parallel import Executor
from gaitor_env.pushes import LateralPushes
from gaitor_env.terrain import RandomCourseConfig

SWEEP_SPEEDS_MPS: dict[GaitName, tuple[float, ...]] = {"trot": (0.3, 0.45, 0.6),
                                                       "crawl": (0.1, 0.15, 0.2)}
"""The commanded forward speeds of the speed cells, per gait."""
SWEEP_FRICTIONS = (0.4, 0.5, 0.7, 1.0, 1.2)
"""Ground (and pallet) sliding friction of the friction cells."""
SWEEP_PAYLOADS_KG = (-5.0, 5.0, 10.0)
"""Mass added to the base [kg] in the payload cells (< 0: a lighter base)."""
SWEEP_PUSHES_N = (50.0, 100.0)
"""Lateral push forces [N] of the push cells, 0.2 s each, every 2-4 s."""
FALL_CAUSES = ("base_low", "tilt", "body_contact", "diverged")


@dataclasses.dataclass(frozen=True)
class Condition:
    """One cell of the sweep: a gait at a forward speed on random courses, with the ground's
    friction, a payload and pushes changed from the nominal (friction 1, no payload, none)."""

    group: str  # "speed", "friction", "payload" or "push"
    gait: GaitName
    speed_mps: float
    friction: float = 1.0
    added_mass_kg: float = 0.0
    push_n: float = 0.0

    def __post_init__(self) -> None:
        gait_spec(self.gait)
        if not 0 < self.speed_mps <= 2.0 or not 0 < self.friction <= 10.0:
            raise ValueError(f"Condition: speed in (0, 2] m/s and friction in (0, 10], got "
                             f"{self.speed_mps!r} and {self.friction!r}")

    @property
    def name(self) -> str:
        """The row's label, e.g. ``trot 0.5 m/s, friction 0.4``."""
        label = f"{self.gait} {self.speed_mps:g} m/s"
        if self.friction != 1.0:
            label += f", friction {self.friction:g}"
        if self.added_mass_kg:
            label += f", payload {self.added_mass_kg:+g} kg"
        if self.push_n:
            label += f", pushes {self.push_n:g} N"
        return label

    @property
    def command(self) -> dict[str, float]:
        return {"vx": self.speed_mps, "gait": GAIT_TABLE[self.gait].label}

    @property
    def env_kwargs(self) -> dict[str, Any]:
        return {"added_base_mass_kg": self.added_mass_kg,
                "random_course": RandomCourseConfig(friction=self.friction)}

    @property
    def pushes(self) -> LateralPushes | None:
        return LateralPushes(self.push_n) if self.push_n else None

    @property
    def terrain(self) -> Any:
        """The episodes' course (see :func:`~gaitor_env.evaluation.evaluate`): None, a course
        drawn from each seed with :attr:`env_kwargs`' generator."""
        return None

    @property
    def max_seconds(self) -> float | None:
        """[s] the episodes' length; None: the course's budget."""
        return None

    @property
    def seeds(self) -> list[int] | None:
        """The condition's own seeds; None: the sweep's (see :func:`run_sweep`)."""
        return None

    def row(self, results: list[EpisodeResult]) -> dict:
        """The table's row of this condition from its episodes (see :func:`sweep_row`)."""
        return sweep_row(self, summarize(results))


def robustness_conditions(gaits: Iterable[GaitName] = ("trot", "crawl")) -> list[Condition]:
    """The sweep's cells for ``gaits``: each gait at the speeds of :data:`SWEEP_SPEEDS_MPS`;
    then at its evaluation speed under each friction, payload and push (friction 1 there is
    the nominal cell, left out where it is one of the speed cells already)."""
    cells = []
    for gait in gaits:
        cells += [Condition("speed", gait, v) for v in SWEEP_SPEEDS_MPS[gait]]
    for gait in gaits:
        speed = GAIT_TABLE[gait].evaluation_speed_mps
        cells += [Condition("friction", gait, speed, friction=mu) for mu in SWEEP_FRICTIONS
                  if mu != 1.0 or speed not in SWEEP_SPEEDS_MPS[gait]]  # not twice
        cells += [Condition("payload", gait, speed, added_mass_kg=m) for m in SWEEP_PAYLOADS_KG]
        cells += [Condition("push", gait, speed, push_n=f) for f in SWEEP_PUSHES_N]
    return cells


def run_sweep(make_policy: Callable[[GaitName], Callable[[], Any]], conditions: list[Condition],
              seeds: list[int] | None, *, workers: int = 1, executor: Executor | None = None,
              on_row: Callable[[dict], None] | None = None) -> list[dict]:
    """Evaluate the controller of ``make_policy(gait)`` (a picklable factory) on ``seeds``
    (None: each condition's own ``seeds``) under each condition, on ``executor`` or
    ``workers`` local processes (see :func:`~gaitor_env.evaluation.evaluate`); one row per
    condition (its :meth:`Condition.row`), also passed to ``on_row`` as it is done."""
    rows = []
    for condition in conditions:
        chosen = condition.seeds if seeds is None else seeds
        if chosen is None:
            raise ValueError(f"run_sweep: {condition.name!r} has no seeds of its own; pass seeds")
        results = evaluate(make_policy(condition.gait), chosen,
                           env_kwargs=condition.env_kwargs, terrain=condition.terrain,
                           command=condition.command, max_seconds=condition.max_seconds,
                           pushes=condition.pushes, workers=workers, executor=executor)
        rows.append(condition.row(results))
        if on_row is not None:
            on_row(rows[-1])
    return rows


def sweep_row(condition: Condition, summary: dict) -> dict:
    """The table's row of ``condition`` from its evaluation summary: success, falls by cause,
    timeouts, tracking RMSE, speed, torque-limit hits and QP failures, and the episodes."""
    episodes = summary["episodes"]
    causes = Counter(e["termination_reason"] for e in episodes if e["fell"])
    return {"condition": condition.name, **dataclasses.asdict(condition),
            "episodes": len(episodes), "success_rate": summary["success_rate"],
            "falls": {cause: causes.get(cause, 0) for cause in FALL_CAUSES},
            "timeouts": sum(1 for e in episodes if not e["fell"] and not e["success"]),
            "tracking_rmse_rad": summary["tracking_rmse_rad"],
            "mean_speed_mps": summary["mean_speed_mps"],
            "torque_limit_hits": summary["torque_limit_hits"],
            "qp_failures": summary["qp_failures"],
            "failed_seeds": [e["seed"] for e in episodes if not e["success"]]}


Column = tuple[str, Callable[[dict], str]]
"""A table column: its header and the cell of a row."""


def _rmse_cell(row: dict) -> str:
    rmse = row["tracking_rmse_rad"]
    return "-" if rmse is None or math.isnan(rmse) else f"{rmse:.3f}"


SWEEP_COLUMNS: tuple[Column, ...] = (
    ("success", lambda row: f"{100 * row['success_rate']:.0f} % of {row['episodes']}"),
    ("falls: low / tilt / body / diverged",
     lambda row: " / ".join(str(row["falls"][c]) for c in FALL_CAUSES)),
    ("timeouts", lambda row: str(row["timeouts"])),
    ("RMSE [rad]", _rmse_cell),
    ("speed [m/s]", lambda row: f"{row['mean_speed_mps']:.2f}"),
    ("torque-limit hits", lambda row: str(row["torque_limit_hits"])),
    ("QP failures", lambda row: str(row["qp_failures"])))
"""The sweep table's columns after the condition and the controller."""


def sweep_markdown(tables: dict[str, list[dict]], columns: tuple[Column, ...] = SWEEP_COLUMNS,
                   extra_rows: Callable[[int], list[tuple[str, list[str]]]] | None = None,
                   first_header: str = "condition", titles: list[str] | None = None) -> str:
    """A Markdown table of the sweep: one row per condition and controller, the controllers of
    ``tables`` (label -> rows, the same conditions in the same order) one under the other, in
    ``columns``; ``extra_rows(i)``: (label, cells) rows to add under condition ``i``'s;
    ``titles``: the conditions' first cells (default: the first controller's row names)."""
    head = (first_header, "controller", *(header for header, _ in columns))
    lines = ["| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
    names = list(tables)
    for i, first in enumerate(tables[names[0]]):
        title = first["condition"] if titles is None else titles[i]
        for name in names:
            row = tables[name][i]
            cells = (title if name == names[0] else "", name,
                     *(cell(row) for _, cell in columns))
            lines.append("| " + " | ".join(cells) + " |")
        for label, cells in (extra_rows(i) if extra_rows is not None else []):
            lines.append("| " + " | ".join(("", label, *cells)) + " |")
    return "\n".join(lines)


__all__ = ["Column", "Condition", "FALL_CAUSES", "SWEEP_COLUMNS", "robustness_conditions",
           "run_sweep", "sweep_markdown", "sweep_row"]
