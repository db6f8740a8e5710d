"""Slip detection from the expert's own sensing, and the friction it then assumes.

The controller is not told the ground's friction. It watches its stance feet instead: a foot
that has been down a while (past its landing) and keeps moving over the ground faster than
:attr:`SlipConfig.speed_mps` for :attr:`SlipConfig.ticks` ticks in a row is slipping. From a
slip on, the whole-body QP's friction pyramid uses :attr:`SlipConfig.slippery_friction`
instead of the gait's coefficient, until :attr:`SlipConfig.recover_s` pass without a slip
(docs/experiments.md#slip-friction).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from gaitor_env.constants import CONTROL_DT_S, NUM_LEGS


@dataclasses.dataclass(frozen=True)
class SlipConfig:
    """When a stance foot counts as slipping, and what the controller does about it."""

    speed_mps: float = 0.2  # [m/s] horizontal speed of a stance foot centre that slips (a
    # rolling foot moves its centre too: up to 0.17 m/s in the crawl's and the pace's first steps)
    ticks: int = 6  # ... for this many control ticks in a row (15 ms)
    settle_ticks: int = 12  # ticks after a touchdown that are not judged (the landing)
    slippery_friction: float = 0.25  # the friction pyramid's coefficient while slipping
    recover_s: float = 10.0  # [s] without a slip before the gait's coefficient returns

    def __post_init__(self) -> None:
        for name in ("speed_mps", "slippery_friction", "recover_s"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"SlipConfig.{name} must be a finite number > 0, got {value!r}")
        for name in ("ticks", "settle_ticks"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"SlipConfig.{name} must be a whole number >= 1, got {value!r}")


class SlipDetector:
    """Watches the stance feet, tick by tick (see the module docstring)."""

    def __init__(self, config: SlipConfig = SlipConfig(), dt_s: float = CONTROL_DT_S):
        self.config, self.dt_s = config, dt_s
        self.reset()

    def reset(self) -> None:
        """Forget the last episode: no slip seen, no foot down."""
        self._last: np.ndarray | None = None
        self._down = [0] * NUM_LEGS  # ticks each foot has been in stance
        self._run = [0] * NUM_LEGS  # ticks in a row each has moved too fast since
        self.slips = 0  # slips detected this episode
        self._quiet_s = math.inf  # [s] since the last slip

    @property
    def slipping(self) -> bool:
        """True from a slip until ``recover_s`` have passed without one."""
        return self._quiet_s < self.config.recover_s

    def update(self, feet: np.ndarray, stance: np.ndarray) -> bool:
        """One tick: ``feet`` (4, 3) [m] measured foot centres (world), ``stance`` (4,) bool
        the feet that are down and loaded. True when a slip is detected at this tick."""
        c = self.config
        detected = False
        if self._last is not None:
            step = feet[:, :2] - self._last[:, :2]
            limit = c.speed_mps * self.dt_s
            moved = (np.hypot(step[:, 0], step[:, 1]) > limit).tolist()
            for leg, down in enumerate(stance.tolist()):
                self._down[leg] = self._down[leg] + 1 if down else 0
                judged = self._down[leg] > c.settle_ticks
                self._run[leg] = self._run[leg] + 1 if judged and moved[leg] else 0
                if self._run[leg] == c.ticks:
                    detected = True
        self._last = feet.copy()
        if detected:
            self.slips += 1
            self._quiet_s = 0.0
        else:
            self._quiet_s += self.dt_s
        return detected

    def friction_coefficient(self, nominal: float, least: float = 0.0) -> float:
        """The friction pyramid's coefficient to use now, given the gait's ``nominal`` one and
        the ``least`` it still walks with (the slippery coefficient is raised to it)."""
        if not self.slipping:
            return nominal
        return min(nominal, max(least, self.config.slippery_friction))


__all__ = ["SlipConfig", "SlipDetector"]
