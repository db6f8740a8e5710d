"""The per-gait numbers of the project, defined once: label, cadence and commanded speeds.

Commands, the foothold env, dataset generation, the evaluation's command line, the latent
analysis, the demo and the expert's gait schedules all read their per-gait defaults from
:data:`GAIT_TABLE`.
"""

from __future__ import annotations

import dataclasses
from typing import Literal, get_args

import numpy as np

GaitName = Literal["trot", "crawl", "pace"]
"""The three demonstrated gaits."""

GAIT_NAMES: tuple[GaitName, ...] = get_args(GaitName)


@dataclasses.dataclass(frozen=True)
class GaitSpec:
    """The defaults of one demonstrated gait."""

    name: GaitName
    label: float  # the paper's continuous gait label g: trot 1, crawl 0, pace -1
    cadence_hz: float  # default gait cycles per second
    speed_range_mps: tuple[float, float]  # forward speeds [m/s] commanded in the dataset and
    # drawn by the foothold env and by random commands
    evaluation_speed_mps: float  # forward speed [m/s] of the evaluation's default command
    analysis_speed_mps: float  # forward speed [m/s] the latent analysis decodes at
    on_pallets: bool  # its data cross pallets (else flat ground only)

    def __post_init__(self) -> None:
        low, high = self.speed_range_mps
        if not 0 < low <= high:
            raise ValueError(f"{self.name}: speed range must satisfy 0 < low <= high, got "
                             f"{self.speed_range_mps}")
        if self.cadence_hz <= 0:
            raise ValueError(f"{self.name}: cadence must be positive, got {self.cadence_hz}")

    @property
    def evaluation_command(self) -> dict[str, float]:
        """The evaluation's default command: straight ahead at the evaluation speed."""
        return {"vx": self.evaluation_speed_mps, "gait": self.label}


GAIT_TABLE: dict[GaitName, GaitSpec] = {
    # The trot swings 0.36 s at duty factor 0.5 (the paper's swing duration).
    "trot": GaitSpec("trot", label=1.0, cadence_hz=1 / 0.72, speed_range_mps=(0.3, 0.6),
                     evaluation_speed_mps=0.5, analysis_speed_mps=0.4, on_pallets=True),
    # The crawl's cycle of 2 s swings each leg for 0.4 s.
    "crawl": GaitSpec("crawl", label=0.0, cadence_hz=1 / 2.0, speed_range_mps=(0.1, 0.2),
                      evaluation_speed_mps=0.15, analysis_speed_mps=0.15, on_pallets=True),
    # The pace swings 0.2 s, which keeps its lateral sway small.
    "pace": GaitSpec("pace", label=-1.0, cadence_hz=1 / 0.4, speed_range_mps=(0.1, 0.3),
                     evaluation_speed_mps=0.3, analysis_speed_mps=0.25, on_pallets=False),
}
"""The demonstrated gaits by name, in the order trot, crawl, pace."""

GAIT_LABELS: dict[GaitName, float] = {name: spec.label for name, spec in GAIT_TABLE.items()}
"""The paper's continuous gait label g of each demonstrated gait."""

PALLET_GAITS: tuple[GaitName, ...] = tuple(n for n, s in GAIT_TABLE.items() if s.on_pallets)
"""The gaits that cross pallets (trot, crawl)."""


def gait_spec(name: str) -> GaitSpec:
    """The table's entry for a gait name.

    Raises:
        ValueError: if ``name`` is not one of the demonstrated gaits.
    """
    if name not in GAIT_TABLE:
        raise ValueError(f"unknown gait {name!r}; choose one of {list(GAIT_NAMES)}")
    return GAIT_TABLE[name]


_BY_LABEL = sorted(GAIT_NAMES, key=GAIT_LABELS.__getitem__)  # pace, crawl, trot
_BY_LABEL_LABELS = [GAIT_LABELS[g] for g in _BY_LABEL]


def between_gaits(label: float, values: dict[str, float]) -> float:
    """A per-gait value ``{"trot": .., "crawl": .., "pace": ..}`` at a continuous gait label,
    piecewise-linear between pace (-1), crawl (0) and trot (1)."""
    return float(np.interp(label, _BY_LABEL_LABELS, [values[g] for g in _BY_LABEL]))


def speed_ranges(gaits: tuple[GaitName, ...] = GAIT_NAMES) -> tuple[tuple[str, float, float], ...]:
    """``((name, low, high), ...)`` [m/s]: the commanded speed range of each of ``gaits``."""
    return tuple((name, *GAIT_TABLE[name].speed_range_mps) for name in gaits)


__all__ = ["GAIT_LABELS", "GAIT_NAMES", "GAIT_TABLE", "PALLET_GAITS", "GaitName", "GaitSpec",
           "between_gaits", "gait_spec", "speed_ranges"]
