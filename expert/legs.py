"""Each leg's swing/stance state, and the foot references that follow from it.

A leg lifts off where its schedule turns from stance to swing, swings from its lift-off
position to its foothold over an apex, and is in stance again when it touches the ground late
enough in the swing; a foot in stance holds where it landed. All positions are foot-sphere
centres in the world frame [m].
"""

from __future__ import annotations

import numpy as np

from expert.footstep import HeightFn
from expert.gait_timing import GaitTiming
from expert.swing import SwingConfig, swing_apex, swing_point
from gaitor_env.constants import CONTROL_DT_S, NUM_LEGS

Vectors3 = tuple[np.ndarray, np.ndarray, np.ndarray]
MIN_RESUMED_SWING_S = 0.1  # [s] shortest swing of a foot taken over in the air


class LegStates:
    """Swing and stance of the four legs; :meth:`reset` at every episode start.

    Args:
        early_touchdown_progress: a contact from this swing progress on ends the swing.
        foot_radius_m: [m] radius of the foot sphere.
        swing: shape of the swing trajectories.
    """

    def __init__(self, early_touchdown_progress: float, foot_radius_m: float,
                 swing: SwingConfig) -> None:
        self.early_touchdown_progress = early_touchdown_progress
        self.foot_radius_m = foot_radius_m
        self.swing = swing
        self.reset(np.zeros((NUM_LEGS, 3)))

    def reset(self, feet: np.ndarray) -> None:
        """All four feet in stance at ``feet`` (4, 3) [m], world; their footholds there."""
        self.swinging = np.zeros(NUM_LEGS, dtype=bool)  # (4,)
        self._schedule = np.ones(NUM_LEGS, dtype=bool)  # (4,) last tick's scheduled stance
        self.progress = np.zeros(NUM_LEGS)  # (4,) swing progress (may exceed 1 when late)
        self.swing_start = feet.copy()  # (4, 3) [m] where each swing lifted off
        self.swing_duration = np.ones(NUM_LEGS)  # (4,) [s] of each leg's current swing
        self.apex = feet[:, 2].copy()  # (4,) [m] apex height of each swing, world z
        self.footholds = feet.copy()  # (4, 3) [m] next touchdown of each foot
        self.stance_pos = feet.copy()  # (4, 3) [m] where each stance foot landed

    def resume(self, feet: np.ndarray, schedule: np.ndarray, airborne: np.ndarray,
               swing_left_s: np.ndarray) -> None:
        """Take over legs already walking: the feet at ``feet`` (4, 3) [m], world, in
        ``airborne`` (4,) bool swing on from where they are, over ``swing_left_s`` (4,) [s]
        each (at least :data:`MIN_RESUMED_SWING_S`); the others stand where they are. The
        gait schedule of the hand-over tick is ``schedule`` (4,) bool (lift-offs happen where
        it turns to swing). The swinging feet's footholds and apexes are where they are
        until the next :meth:`retarget`."""
        self.reset(feet)
        self._schedule = np.asarray(schedule, dtype=bool).copy()
        self.swinging[:] = airborne
        self.swing_duration[:] = np.maximum(swing_left_s, MIN_RESUMED_SWING_S)

    @property
    def stance(self) -> np.ndarray:
        """(4,) bool: legs in stance (a fresh array)."""
        return ~self.swinging

    @property
    def swing_progress(self) -> np.ndarray:
        """(4,) swing progress of each leg, 0 in stance."""
        return np.where(self.swinging, self.progress, 0.0)

    def waits_for_late_foot(self, next_schedule: np.ndarray) -> bool:
        """Whether moving to ``next_schedule`` (4,) bool would lift a stance foot off while
        a foot scheduled down by then is still swinging late in its swing."""
        swinging, now, nxt = (self.swinging.tolist(), self._schedule.tolist(),
                              next_schedule.tolist())
        for leg in range(NUM_LEGS):
            if not swinging[leg] and now[leg] and not nxt[leg]:  # a stance foot would lift
                break
        else:
            return False
        progress, late_from = self.progress.tolist(), self.early_touchdown_progress
        for leg in range(NUM_LEGS):
            if swinging[leg] and nxt[leg] and progress[leg] >= late_from:
                return True
        return False

    def update(self, timing: GaitTiming, contact: np.ndarray, feet: np.ndarray) -> np.ndarray:
        """Advance one tick: lift-offs where the schedule turns to swing, swing progress,
        touchdowns where a late-enough swing foot has contact.

        Args:
            timing: this tick's gait timing.
            contact: (4,) bool measured foot contact.
            feet: (4, 3) [m] measured foot centres, world.

        Returns:
            (4,) bool: the legs that lifted off this tick.
        """
        # Lift-off happens where the schedule turns from stance to swing, not wherever it says
        # swing: a foot that landed early stays down until its next scheduled swing.
        swinging, before, now = (self.swinging.tolist(), self._schedule.tolist(),
                                 timing.schedule.tolist())
        lifted = [not swinging[leg] and before[leg] and not now[leg] for leg in range(NUM_LEGS)]
        self._schedule = timing.schedule
        progress, durations = self.progress.tolist(), self.swing_duration.tolist()
        late_from = self.early_touchdown_progress
        touching = contact.tolist()
        for leg in range(NUM_LEGS):
            if lifted[leg]:
                swinging[leg], progress[leg] = True, 0.0
                durations[leg] = self.swing_duration[leg] = timing.swing_duration_s
                self.swing_start[leg] = feet[leg]
            if swinging[leg]:
                progress[leg] += CONTROL_DT_S / durations[leg]
                # A late foot keeps lowering (swing_reference) until it finds the ground.
                if not lifted[leg] and touching[leg] and progress[leg] >= late_from:
                    swinging[leg] = False
                    self.stance_pos[leg] = feet[leg]
        self.progress[:] = progress
        self.swinging[:] = swinging
        return np.array(lifted)

    def retarget(self, footholds: np.ndarray, legs: np.ndarray, height_at: HeightFn,
                 nominal_height_m: float) -> None:
        """Move the footholds of ``legs`` (4,) bool to ``footholds`` (4, 3) [m], world, and
        re-plan the apex of those that are swinging over the terrain of ``height_at``
        (world points (..., 2) -> heights (...)), ``nominal_height_m`` above their ends."""
        self.footholds[legs] = footholds[legs]
        swinging = self.swinging & legs
        if swinging.any():
            self.apex[swinging] = swing_apex(self.swing_start[swinging], self.footholds[swinging],
                                             nominal_height_m, height_at, self.foot_radius_m,
                                             self.swing)

    def reference(self, feet: np.ndarray) -> Vectors3:
        """Reference positions [m], velocities [m/s] and accelerations [m/s^2], each (4, 3),
        world, of all feet: stance feet hold where they landed, swing feet follow their
        swing; ``feet`` (4, 3) [m] are the measured ones."""
        pos, vel, acc = self.stance_pos.tolist(), [[0.0] * 3] * NUM_LEGS, [[0.0] * 3] * NUM_LEGS
        swinging = self.swinging.tolist()
        if any(swinging):
            start, target = self.swing_start.tolist(), self.footholds.tolist()
            apex, progress = self.apex.tolist(), self.progress.tolist()
            duration = self.swing_duration.tolist()
            for leg in (leg for leg in range(NUM_LEGS) if swinging[leg]):
                pos[leg], vel[leg], acc[leg] = swing_point(start[leg], target[leg], apex[leg],
                                                           progress[leg], duration[leg],
                                                           self.swing)
        return np.array(pos), np.array(vel), np.array(acc)
