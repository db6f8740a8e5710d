"""Slip detection from the expert's own sensing, and the friction it then assumes.

The controller is not told the ground's friction. It watches its stance feet instead: a foot
that has been down a while (past its landing) and keeps moving over the ground faster than
:attr:`SlipConfig.speed_mps` for :attr:`SlipConfig.ticks` ticks in a row is slipping, if it
moves against the horizontal force of the ground on it, as friction acts
(:attr:`SlipConfig.min_opposition`; a loaded foot that moves along that force, off a pallet
edge or pushed by its own leg, tells nothing about the friction). From a slip on, until
:attr:`SlipConfig.recover_s` pass without one, the whole-body QP's friction pyramid is
smaller than the gait's:

- with :attr:`SlipConfig.estimate_friction`, the ground's friction is read off the sliding
  foot: while a foot slides, its measured contact force lies on the boundary of the ground's
  friction region, ``(|f_x| + |f_y|) / f_z = mu`` for the simulated ground (MuJoCo's
  pyramidal cone, tangent axes x and y of the world on level ground). The median of that
  ratio over the slip's ticks is the estimate (the smallest of the estimates since the
  slipping began); the WBC's square pyramid (``|f_x|, |f_y| <= c f_z``) then takes
  ``c`` = :attr:`SlipConfig.friction_margin` times it: with the margin of 0.5 its corners
  lie on the ground's region, ``|f_x| + |f_y| <= mu f_z``;
- without it (or when the sliding foot carried too little load to read), the coefficient
  :attr:`SlipConfig.slippery_friction`.

While slipping the WBC's stance feet may also be damped (:attr:`SlipConfig.slipping_foot_damping`,
:attr:`expert.wbc.WBCConfig.stance_foot_damping`): a foot that lands moving on slippery
ground slides on, unless the controller itself brings it to rest.

(docs/experiments.md#slip-friction, #friction-estimate).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from expert.wbc.controller import check_damping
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
    estimate_friction: bool = True  # the pyramid from the sliding foot's forces (above)
    friction_margin: float = 0.5  # the square pyramid's coefficient over the estimate
    estimate_min_force_n: float = 50.0  # [N] a sliding foot's force is read above this load
    min_estimate: float = 0.1  # estimates are clipped to [min_estimate, max_estimate]
    max_estimate: float = 1.5
    # [1/s] (x, y, z) the WBC's stance-foot damping while slipping (WBCConfig's otherwise)
    slipping_foot_damping: tuple[float, float, float] = (50.0, 50.0, 50.0)
    # A loaded foot (above estimate_min_force_n) slides on the ground's friction only where its
    # horizontal force opposes its motion: cos(force, motion) <= -min_opposition. One that
    # moves along its force (off a pallet edge, pushed by its own leg) is not judged slipping;
    # -1 turns the check off.
    min_opposition: float = 0.3

    def __post_init__(self) -> None:
        if not isinstance(self.estimate_friction, bool):
            raise ValueError(f"SlipConfig.estimate_friction must be a bool, got "
                             f"{self.estimate_friction!r}")
        check_damping(self.slipping_foot_damping, "SlipConfig.slipping_foot_damping")
        if not (isinstance(self.min_opposition, (int, float)) and -1 <= self.min_opposition <= 1):
            raise ValueError(f"SlipConfig.min_opposition must be a cosine in [-1, 1], got "
                             f"{self.min_opposition!r}")
        if not 0 < self.min_estimate <= self.max_estimate:
            raise ValueError(f"SlipConfig needs 0 < min_estimate <= max_estimate, got "
                             f"{self.min_estimate!r} and {self.max_estimate!r}")
        for name in ("speed_mps", "slippery_friction", "recover_s", "friction_margin",
                     "estimate_min_force_n", "min_estimate", "max_estimate"):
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
        damping = np.array(config.slipping_foot_damping, float)
        self._slipping_damping = damping if damping.any() else None
        self.reset()

    def reset(self) -> None:
        """Forget the last episode: no slip seen, no foot down."""
        self._last: np.ndarray | None = None
        self._down = [0] * NUM_LEGS  # ticks each foot has been in stance
        self._run = [0] * NUM_LEGS  # ticks in a row each has moved too fast since
        self._ratios: list[list[float]] = [[] for _ in range(NUM_LEGS)]  # ... and its forces
        self.slips = 0  # slips detected this episode
        self.estimate: float | None = None  # the ground's friction read off the slips
        self._quiet_s = math.inf  # [s] since the last slip

    @property
    def slipping(self) -> bool:
        """True from a slip until ``recover_s`` have passed without one."""
        return self._quiet_s < self.config.recover_s

    def update(self, feet: np.ndarray, stance: np.ndarray,
               forces: np.ndarray | None = None) -> bool:
        """One tick: ``feet`` (4, 3) [m] measured foot centres (world), ``stance`` (4,) bool
        the feet that are down and loaded, ``forces`` (4, 3) [N] the measured contact forces
        of the ground on the feet (world; None: no friction estimate). True when a slip is
        detected at this tick."""
        c = self.config
        detected = False
        if not self.slipping:
            self.estimate = None
        if self._last is not None:
            step = feet[:, :2] - self._last[:, :2]
            limit = c.speed_mps * self.dt_s
            moved = (np.hypot(step[:, 0], step[:, 1]) > limit).tolist()
            for leg, down in enumerate(stance.tolist()):
                self._down[leg] = self._down[leg] + 1 if down else 0
                judged = self._down[leg] > c.settle_ticks
                sliding = judged and moved[leg] and (
                    forces is None or self._against_friction(step[leg], forces[leg]))
                self._run[leg] = self._run[leg] + 1 if sliding else 0
                if self._run[leg] == 0:
                    self._ratios[leg].clear()
                elif forces is not None and c.estimate_friction:
                    self._read(leg, forces[leg])
                if self._run[leg] == c.ticks:
                    detected = True
                    self._estimate_from(leg)
        self._last = feet.copy()
        if detected:
            self.slips += 1
            self._quiet_s = 0.0
        else:
            self._quiet_s += self.dt_s
        return detected

    def _against_friction(self, step: np.ndarray, force: np.ndarray) -> bool:
        """Whether a foot that moved by the (2,) horizontal ``step`` [m] under the (3,)
        ``force`` [N] of the ground moved against it, as a foot sliding on the ground's
        friction does (a lightly loaded foot is not judged: True)."""
        fx, fy, fz = force.tolist()
        if fz <= self.config.estimate_min_force_n:
            return True
        sx, sy = step.tolist()
        opposed = -(sx * fx + sy * fy)
        return opposed >= self.config.min_opposition * math.hypot(sx, sy) * math.hypot(fx, fy)

    def _read(self, leg: int, force: np.ndarray) -> None:
        """Keep the friction ratio of ``leg``'s (3,) force [N] at this tick of its slide."""
        fx, fy, fz = force.tolist()
        if fz > self.config.estimate_min_force_n:
            self._ratios[leg].append((abs(fx) + abs(fy)) / fz)

    def _estimate_from(self, leg: int) -> None:
        """A slip of ``leg`` detected: the estimate from its slide's ratios (if it has any)."""
        c = self.config
        ratios = self._ratios[leg]
        if not ratios:
            return
        mu = min(max(float(np.median(ratios)), c.min_estimate), c.max_estimate)
        self.estimate = mu if self.estimate is None else min(self.estimate, mu)

    def friction_coefficient(self, nominal: float, least: float = 0.0) -> float:
        """The friction pyramid's coefficient to use now, given the gait's ``nominal`` one and
        the ``least`` it still walks with: the nominal unless slipping; while slipping, the
        margin times the estimate where there is one, else the slippery coefficient, never
        above the nominal nor below ``least``."""
        if not self.slipping:
            return nominal
        mu = (self.config.slippery_friction if self.estimate is None
              else self.config.friction_margin * self.estimate)
        return min(nominal, max(least, mu))

    def foot_damping(self) -> np.ndarray | None:
        """(3,) [1/s] the stance-foot damping to use now: the slipping one while slipping (if
        it is set), else None (the WBC's own)."""
        if self.slipping and self._slipping_damping is not None:
            return self._slipping_damping
        return None


__all__ = ["SlipConfig", "SlipDetector"]
