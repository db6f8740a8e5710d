"""Gaits as data: duty factor and per-leg phase offsets, and the phase clock that runs them.

Each leg's cycle starts at its touchdown: leg phase ``p = (phi - offset) mod 1`` is in stance
for ``p < duty`` and in swing for ``p >= duty``. ``phi`` advances by ``cadence * dt`` per tick,
with the cadence taken from the operator's command.

The offsets give the paper's phase relations to LF: trot LH 0.5 (diagonal pairs), pace LH 0
(lateral pairs), crawl LH 0.78 (the lateral-sequence walk LF, RH, RF, LH: one leg at a time,
the most stable order for walking forward), so the LF-LH lag moves 0.5 -> 0.78 -> 1 (= 0)
from trot through crawl to pace.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from gaitor_env.constants import LEGS
from gaitor_env.gaits import GaitName, between_gaits, gait_spec


@dataclasses.dataclass(frozen=True)
class Gait:
    """A periodic contact schedule.

    ``name`` and ``label`` of the demonstrated gaits come from :data:`gaitor_env.gaits.GAIT_TABLE`
    (:func:`scheduled` builds them so); the defaults of cadence and speeds live there too.
    """

    name: str
    label: float  # the paper's gait label g
    duty_factor: float  # fraction of the cycle each leg is in stance
    offsets: tuple[float, float, float, float]  # phase of each leg's touchdown, LEGS order
    base_height_m: float  # nominal base height above the terrain under the feet
    swing_height_m: float  # nominal apex of a swing above the higher of its two ends
    foot_y_m: float = 0.30  # nominal |y| of the feet in the base frame (half stance width)
    friction_coefficient: float = 0.5  # what the WBC may use of the ground's friction
    # the smallest friction pyramid the gait still walks with: a slipping foot shrinks the
    # pyramid (expert.slip) no further (docs/experiments.md#pace-slip)
    least_friction_coefficient: float = 0.0

    def __post_init__(self) -> None:
        if not 0 < self.duty_factor < 1:
            raise ValueError(f"duty_factor must be in (0, 1), got {self.duty_factor}")
        if len(self.offsets) != len(LEGS):
            raise ValueError(f"one offset per leg {LEGS}, got {self.offsets}")
        least, mu = self.least_friction_coefficient, self.friction_coefficient
        if not 0 <= least <= mu:
            raise ValueError(f"least_friction_coefficient must be in [0, friction_coefficient "
                             f"= {mu}], got {least}")

    def leg_phase_list(self, phi: float) -> list[float]:
        """Each leg's phase within its own cycle (see :meth:`leg_phases`), as 4 floats: the
        form the per-tick planners compute with."""
        return [(phi - offset) % 1.0 for offset in self.offsets]

    def leg_phases(self, phi: float) -> np.ndarray:
        """(4,) phase of each leg within its own cycle, in [0, 1), 0 at touchdown."""
        return np.array(self.leg_phase_list(phi))

    def in_stance(self, phi: float) -> np.ndarray:
        """(4,) bool: scheduled stance."""
        duty = self.duty_factor
        return np.array([p < duty for p in self.leg_phase_list(phi)])

    def swing_progress(self, phi: float) -> np.ndarray:
        """(4,) progress through the swing in [0, 1) (0 during stance)."""
        p = self.leg_phases(phi)
        return np.where(p >= self.duty_factor, (p - self.duty_factor) / (1 - self.duty_factor), 0.0)

    def stance_progress(self, phi: float) -> np.ndarray:
        """(4,) progress through the stance in [0, 1) (1 during swing)."""
        p = self.leg_phases(phi)
        return np.where(p < self.duty_factor, p / self.duty_factor, 1.0)

    def time_to_touchdown(self, phi: float, period_s: float) -> np.ndarray:
        """(4,) [s] until each leg's next touchdown."""
        return np.array([(1.0 - p) * period_s for p in self.leg_phase_list(phi)])

    def time_to_liftoff_list(self, phi: float, period_s: float) -> list[float]:
        """[s] until each leg's next lift-off (see :meth:`time_to_liftoff`), as 4 floats."""
        duty = self.duty_factor
        return [((duty - p) % 1.0) * period_s for p in self.leg_phase_list(phi)]

    def time_to_liftoff(self, phi: float, period_s: float) -> np.ndarray:
        """(4,) [s] until each leg's next lift-off."""
        return np.array(self.time_to_liftoff_list(phi, period_s))


def scheduled(name: GaitName, duty_factor: float, offsets: tuple[float, float, float, float],
              base_height_m: float, swing_height_m: float, **options: float) -> Gait:
    """The contact schedule of a demonstrated gait, labelled as in the gait table; ``options``
    are the other :class:`Gait` fields."""
    return Gait(name, gait_spec(name).label, duty_factor, offsets, base_height_m, swing_height_m,
                **options)


TROT = scheduled("trot", 0.5, (0.0, 0.5, 0.5, 0.0), 0.50, 0.085)
# Crawl: after each front touchdown the four-leg phase is long (0.08 of the cycle), because the
# COM has to cross a support diagonal there; after each hind touchdown it is short (0.02).
CRAWL = scheduled("crawl", 0.8, (0.0, 0.78, 0.5, 0.28), 0.48, 0.06)
# Pace: on a lateral pair the leg force must point from the feet through the COM, sideways by
# (half stance width) / (COM height): 0.45 with the narrow stance, 0.67 on the first step from
# the nominal one. The pace therefore needs ground friction of at least 0.75 (its data are on
# flat ground with friction 1), and a smaller pyramid while slipping makes it fall.
PACE = scheduled("pace", 0.5, (0.0, 0.0, 0.5, 0.5), 0.52, 0.05, foot_y_m=0.20,
                 friction_coefficient=0.75, least_friction_coefficient=0.75)
GAITS: dict[GaitName, Gait] = {g.name: g for g in (TROT, CRAWL, PACE)}


def gait_by_name(name: str) -> Gait:
    """The contact schedule of a demonstrated gait.

    Raises:
        ValueError: if ``name`` is not one of the demonstrated gaits.
    """
    return GAITS[gait_spec(name).name]


def blended(label: float, attribute: str) -> float:
    """A numeric gait attribute at a continuous label g, piecewise-linear between pace (-1),
    crawl (0) and trot (1): references that change smoothly through a gait transition."""
    return between_gaits(label, {g.name: getattr(g, attribute) for g in GAITS.values()})


def nearest_gait(label: float) -> Gait:
    """The demonstrated gait whose label is closest to a continuous label g."""
    return min(GAITS.values(), key=lambda g: abs(g.label - label))


@dataclasses.dataclass
class GaitClock:
    """The gait phase phi in [0, 1), advanced by the commanded cadence."""

    phi: float = 0.0

    def advance(self, cadence_hz: float, dt_s: float) -> float:
        """Move phi on by ``cadence_hz * dt_s`` cycles; returns the new phi."""
        self.phi = (self.phi + cadence_hz * dt_s) % 1.0
        return self.phi
