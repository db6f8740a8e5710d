"""The expert's gait timing: the start delay, then the gait clock, which waits for a late foot.

:class:`GaitTimer` is the stateful part (reset at every episode start); each tick it returns a
:class:`GaitTiming`, the value the other parts read: gait, phase, cycle period, scheduled
stance and how far the start delay has gone. :class:`CadenceSchedule` turns the commanded
cadence into the one the clock runs at, by the commanded speed.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np

from expert.gaits import TROT, Gait, GaitClock
from gaitor_env.constants import CONTROL_DT_S, NUM_LEGS


@dataclasses.dataclass(frozen=True)
class CadenceSchedule:
    """The gait cycle's period by the commanded planar speed, as a factor on the period of the
    commanded cadence: piecewise-linear through ``(speeds_mps[i], period_factors[i])``, held
    beyond the ends; the gaits not in ``gaits`` keep the commanded cadence.

    The default shortens the trot's cycle below 0.5 m/s, where its gains and timing were
    tuned (factor 1 there and above): 0.6 s instead of 0.72 s at 0.3 m/s
    (docs/experiments.md#speed-schedule).
    """

    speeds_mps: tuple[float, ...] = (0.3, 0.5)
    period_factors: tuple[float, ...] = (0.6 / 0.72, 1.0)
    gaits: tuple[str, ...] = ("trot",)

    def __post_init__(self) -> None:
        speeds, factors = self.speeds_mps, self.period_factors
        if len(speeds) != len(factors) or not speeds:
            raise ValueError(f"CadenceSchedule needs one period factor per speed, got "
                             f"speeds {speeds!r} and factors {factors!r}")
        if any(b <= a for a, b in zip(speeds, speeds[1:], strict=False)) or speeds[0] < 0:
            raise ValueError(f"CadenceSchedule.speeds_mps must be >= 0 and increasing, got "
                             f"{speeds!r}")
        if not all(0.2 <= f <= 5.0 for f in factors):
            raise ValueError(f"CadenceSchedule.period_factors must be in [0.2, 5], got "
                             f"{factors!r}")

    def period_factor(self, speed_mps: float) -> float:
        """The factor on the cycle period at the planar speed ``speed_mps`` [m/s]."""
        return float(np.interp(speed_mps, self.speeds_mps, self.period_factors))

    def cadence_hz(self, gait: Gait, command: np.ndarray) -> float:
        """[Hz] the cadence the clock runs at for the (5,) env ``command`` (v_x, v_y, yaw
        rate, gait label, cadence) in ``gait``: the commanded one where the factor is 1."""
        vx, vy, _, _, cadence = command.tolist()
        if gait.name not in self.gaits:
            return cadence
        factor = self.period_factor(math.hypot(vx, vy))
        return cadence if factor == 1.0 else cadence / factor


LateFootTest = Callable[[np.ndarray], bool]
"""Next tick's scheduled stance (4,) bool -> whether a lift-off into it must wait for a late
foot (see :meth:`expert.legs.LegStates.waits_for_late_foot`)."""


@dataclasses.dataclass(frozen=True)
class GaitTiming:
    """The gait timing of one tick."""

    gait: Gait
    phase: float  # gait phase phi in [0, 1)
    period_s: float  # [s] gait cycle duration, 1 / commanded cadence
    elapsed_s: float  # [s] since the episode started
    start_delay_s: float  # [s] standing (pace: swaying) before the first step
    schedule: np.ndarray  # (4,) bool scheduled stance; all True while standing

    @property
    def standing(self) -> bool:
        """Still in the start delay: every foot is scheduled down."""
        return self.elapsed_s <= self.start_delay_s

    @property
    def start_progress(self) -> float | None:
        """Fraction of the start delay gone by; None once stepping."""
        return self.elapsed_s / self.start_delay_s if self.standing else None

    @property
    def swing_duration_s(self) -> float:
        """[s] duration of a scheduled swing."""
        return (1.0 - self.gait.duty_factor) * self.period_s

    def time_to_liftoff(self) -> np.ndarray:
        """(4,) [s] until each leg's next scheduled lift-off. While standing, the legs that
        swing first lift off when the start delay ends, and the others a cycle later than
        the gait clock says."""
        return np.array(self.time_to_liftoff_list())

    def time_to_liftoff_list(self) -> list[float]:
        """:meth:`time_to_liftoff` as 4 floats."""
        to_liftoff = self.gait.time_to_liftoff_list(self.phase, self.period_s)
        if self.standing:
            duty, wait = self.gait.duty_factor, self.start_delay_s - self.elapsed_s
            to_liftoff = [t + 1.0 if p < duty else wait  # the legs in stance lift off later
                          for t, p in zip(to_liftoff, self.gait.leg_phase_list(self.phase),
                                          strict=True)]
        return to_liftoff


class GaitTimer:
    """Stands for ``start_delay_s``, then advances the gait phase by the commanded cadence;
    it holds the phase (at most ``max_wait_s`` in a row) where advancing would lift a foot
    off while a foot that should be down by then is still in the air, so the legs that would
    lift next keep carrying the robot.

    Args:
        start_delay_s: [s] standing before the first step.
        max_wait_s: [s] longest the clock waits for a late foot.
    """

    def __init__(self, start_delay_s: float, max_wait_s: float) -> None:
        self.start_delay_s = start_delay_s
        self.max_wait_s = max_wait_s
        self.reset(TROT)

    def reset(self, gait: Gait) -> None:
        """Start an episode in ``gait``: phase 0, standing."""
        self.gait = gait
        self.clock = GaitClock(0.0)
        self.elapsed_s = 0.0  # [s] since the episode started
        self._waited_s = 0.0  # [s] the clock has held the phase for a late foot, in a row

    def resume(self, gait: Gait, phase: float) -> None:
        """Start an episode already under way in ``gait`` at ``phase`` in [0, 1): stepping at
        the next tick, with no start delay (a hand-over from another controller)."""
        if not 0.0 <= phase < 1.0:
            raise ValueError(f"a gait phase is in [0, 1), got {phase}")
        self.reset(gait)
        self.clock.phi = float(phase)
        self.elapsed_s = self.start_delay_s

    @property
    def stepping(self) -> bool:
        """The start delay was over at the last tick (``>=``: at the tick that ends the delay
        the velocity correction starts while the timing of that tick still counts as
        :attr:`GaitTiming.standing`, as the expert always did)."""
        return self.elapsed_s >= self.start_delay_s

    def advance(self, cadence_hz: float, waits_for_late_foot: LateFootTest) -> GaitTiming:
        """One tick at ``cadence_hz`` [1/s]: the timing of this tick."""
        cadence_hz = float(cadence_hz)
        period_s = 1.0 / cadence_hz
        self.elapsed_s += CONTROL_DT_S
        if self.elapsed_s <= self.start_delay_s:  # standing
            schedule = np.ones(NUM_LEGS, dtype=bool)
        else:
            schedule = self._advance_clock(cadence_hz, waits_for_late_foot)
        return GaitTiming(gait=self.gait, phase=self.clock.phi, period_s=period_s,
                          elapsed_s=self.elapsed_s, start_delay_s=self.start_delay_s,
                          schedule=schedule)

    def _advance_clock(self, cadence_hz: float, waits_for_late_foot: LateFootTest) -> np.ndarray:
        """Move the clock on unless it waits for a late foot; the scheduled stance (4,) bool
        of the phase it ends on."""
        nxt = (self.clock.phi + cadence_hz * CONTROL_DT_S) % 1.0
        schedule = self.gait.in_stance(nxt)
        if waits_for_late_foot(schedule) and self._waited_s < self.max_wait_s:
            self._waited_s += CONTROL_DT_S
            return self.gait.in_stance(self.clock.phi)
        self._waited_s = 0.0
        self.clock.phi = nxt
        return schedule
