"""When the expert re-plans its footholds, and which of the new ones it takes.

The footstep planner runs at every lift-off and every ``replan_ticks`` ticks (50 Hz). A
swinging foot's foothold is frozen late in its swing, and from mid-swing on a new foothold must
keep the old one's height: the base has no time left to adapt to another.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from expert.footstep import FootstepPlanner, FootstepState
from expert.legs import LegStates
from gaitor_env.height_map import HeightMap


@dataclasses.dataclass(frozen=True)
class FootholdRules:
    """When footholds are re-planned and which new ones are taken."""

    replan_ticks: int = 8  # re-plan every this many ticks (and at every lift-off)
    freeze_progress: float = 0.7  # a swing's foothold is fixed from this swing progress on
    height_lock_progress: float = 0.4  # from here on a new foothold must keep the height ...
    height_lock_tol_m: float = 0.02  # [m] ... within this


class FootholdScheduler:
    """Re-plans the footholds of :class:`~expert.legs.LegStates` with ``planner`` by
    ``rules``; :meth:`reset` at every episode start."""

    def __init__(self, planner: FootstepPlanner, rules: FootholdRules) -> None:
        self.planner = planner
        self.rules = rules
        self.reset()

    def reset(self, replan_at_once: bool = False) -> None:
        """Restart the tick count; with ``replan_at_once`` the next tick re-plans (a
        hand-over: the legs in the air have no footholds yet)."""
        self.ticks = 0  # ticks since the episode started
        self._replan_at_once = replan_at_once

    def tick(self, lifted: np.ndarray) -> bool:
        """Count this tick; whether to re-plan now (a leg in ``lifted`` (4,) bool lifted off
        this tick, the re-planning period is up, or a re-plan at once is pending)."""
        self.ticks += 1
        if self._replan_at_once:
            self._replan_at_once = False
            return True
        return True in lifted.tolist() or self.ticks % self.rules.replan_ticks == 0

    def replan(self, state: FootstepState, command: np.ndarray, height_map: HeightMap,
               legs: LegStates) -> None:
        """Plan footholds for ``state`` and ``command`` (5,) over ``height_map`` and move
        those of ``legs`` that may still move."""
        plan = self.planner.plan(state, command, height_map)  # (4, 3) [m] world
        legs.retarget(plan, self.movable(plan, legs), height_map.height_at,
                      state.gait.swing_height_m)

    def movable(self, plan: np.ndarray, legs: LegStates) -> np.ndarray:
        """(4,) bool: the legs whose foothold may move to ``plan`` (4, 3) [m]: stance legs,
        and swinging legs before the freeze whose new foothold keeps the height once the
        height lock is on."""
        rules = self.rules
        movable = []
        for swinging, progress, new_z, old_z in zip(
                legs.swinging.tolist(), legs.progress.tolist(), plan[:, 2].tolist(),
                legs.footholds[:, 2].tolist(), strict=True):
            locked = swinging and progress >= rules.height_lock_progress and abs(
                new_z - old_z) > rules.height_lock_tol_m
            movable.append((not swinging or progress < rules.freeze_progress) and not locked)
        return np.array(movable)
