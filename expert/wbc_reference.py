"""The expert's motion for one tick as the whole-body controller's reference.

:class:`WBCReferenceBuilder` plans the base (COM, orientation, the pace's sway, the crawl's
shifts) with :class:`~expert.base_motion.BaseMotionPlanner`, solves the planned joints by
inverse kinematics (warm-started from the last tick's), caps the normal forces of feet about
to lift off, and assembles the :class:`~expert.wbc.WBCReference`.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from expert.base_motion import BaseMotionConfig, BaseMotionPlanner, BaseReference
from expert.footstep import FootstepState
from expert.gait_timing import GaitTiming
from expert.kinematics import RobotModel
from expert.legs import LegStates
from expert.measured import Measured
from expert.wbc import WBCConfig, WBCReference, unloading_caps
from gaitor_env.constants import CONTROL_DT_S
from gaitor_env.state import RobotState


@dataclasses.dataclass(frozen=True)
class PlannedMotion:
    """What the expert planned for one tick."""

    reference: WBCReference  # for the WBC; its joint_pos (12,) [rad] are the planned joints
    foothold_pitch: float  # [rad] front minus hind support heights over their distance


class WBCReferenceBuilder:
    """Base motion, planned joints and the WBC reference; :meth:`reset` at every episode
    start.

    Args:
        robot: the pinocchio model (for the inverse kinematics).
        base: the base-motion planner's config.
        start_delay_s: [s] standing before the first step.
        unload_s: [s] a foot hands its load to the others over this time before lift-off
            (when at least two other feet are down to take it).
        wbc: the WBC's config (its normal-force bounds).
        foot_radius_m: [m] radius of the foot sphere.
    """

    def __init__(self, robot: RobotModel, base: BaseMotionConfig, start_delay_s: float,
                 unload_s: float, wbc: WBCConfig, foot_radius_m: float) -> None:
        self.robot = robot
        self.base_planner = BaseMotionPlanner(base, CONTROL_DT_S, start_delay_s)
        self.unload_s = unload_s
        self.wbc = wbc
        self.foot_radius_m = foot_radius_m

    def reset(self, robot: RobotState, yaw: float, feet: np.ndarray,
              moving: bool = False) -> None:
        """Start from the robot standing on ``feet`` (4, 3) [m], world, at ``yaw`` [rad];
        ``moving``: already walking (a hand-over), so the command applies at once, unramped."""
        self.base_planner.reset(robot.base_pos, yaw, feet[:, 2].mean() - self.foot_radius_m,
                                moving)
        self.joint_pos = robot.joint_pos.copy()  # (12,) [rad] the planned joints
        self.sway = (np.zeros(2), np.zeros(2))  # (2,) [m], (2,) [m/s] planned COM sway offset
        # and velocity, world (pace)

    def footstep_state(self, measured: Measured, timing: GaitTiming) -> FootstepState:
        """What the footstep planner may know now, with the sway of the last tick's plan."""
        gait = timing.gait
        return FootstepState(measured.robot, measured.yaw, measured.feet, gait, timing.phase,
                             timing.period_s, self.foot_radius_m, gait.base_height_m,
                             self.sway[1], self.sway[0])

    def update(self, measured: Measured, command: np.ndarray, timing: GaitTiming,
               legs: LegStates, friction_coefficient: float | None = None,
               vertical_feedforward_mps2: float = 0.0,
               stance_foot_damping: np.ndarray | None = None) -> PlannedMotion:
        """Plan this tick's motion for the (5,) ``command``, the gait ``timing`` and the
        legs' swing/stance state; the WBC's friction pyramid uses ``friction_coefficient``
        (None: the gait's), its stance feet ``stance_foot_damping``
        ((3,) [1/s], None: the WBC config's); ``vertical_feedforward_mps2`` [m/s^2] is
        added to the COM's planned upward acceleration (a payload the model lacks,
        :mod:`expert.payload`)."""
        feet_ref, feet_vel, feet_acc = legs.reference(measured.feet)
        stance = legs.stance
        base = self._base(measured, command, timing, legs.footholds, stance)
        self.joint_pos = self.robot.inverse_kinematics(base.base_pos, base.rot, feet_ref,
                                                       self.joint_pos)
        gait = timing.gait
        com_acc = base.com_acc
        if vertical_feedforward_mps2:
            com_acc = com_acc + np.array([0.0, 0.0, vertical_feedforward_mps2])
        ref = WBCReference(stance=stance, com_pos=base.com_pos, com_vel=base.com_vel,
                           com_acc=com_acc, base_rot=base.rot, base_ang_vel=base.ang_vel,
                           base_ang_acc=np.zeros(3), foot_pos=feet_ref, foot_vel=feet_vel,
                           foot_acc=feet_acc, joint_pos=self.joint_pos,
                           max_normal_force=self._caps(stance, timing),
                           com_xy_stiff=gait.name == "crawl",
                           friction_coefficient=(gait.friction_coefficient
                                                 if friction_coefficient is None
                                                 else friction_coefficient),
                           stance_foot_damping=stance_foot_damping)
        return PlannedMotion(reference=ref, foothold_pitch=base.foothold_pitch)

    def _caps(self, stance: np.ndarray, timing: GaitTiming) -> np.ndarray | None:
        """The WBC's (4,) [N] normal-force caps of feet about to lift off (or None)."""
        to_liftoff = timing.time_to_liftoff_list()
        # unloading_caps says None unless a stance foot is within unload_s of its lift-off
        for down, t in zip(stance.tolist(), to_liftoff, strict=True):
            if down and t < self.unload_s:
                return unloading_caps(stance, np.array(to_liftoff), self.unload_s, self.wbc)
        return None

    def _base(self, measured: Measured, command: np.ndarray, timing: GaitTiming,
              footholds: np.ndarray, stance: np.ndarray) -> BaseReference:
        robot = measured.robot
        com_offset = measured.dyn.com - robot.base_pos  # (3,) [m] world
        base = self.base_planner.update(
            base_pos=robot.base_pos, yaw=measured.yaw, command=command, gait=timing.gait,
            phase=timing.phase, period_s=timing.period_s, feet=measured.feet,
            footholds=footholds, stance=stance, com_offset=com_offset,
            foot_radius_m=self.foot_radius_m, start_progress=timing.start_progress)
        self.sway = (base.sway_offset, base.sway_velocity)
        return base
