"""`ExpertController`: footstep planner -> gait schedule, swing and base motion -> whole-body QP.

It sees only the env's observation and follows the stable-baselines3 policy protocol
(:class:`gaitor_env.policy.Policy`), so
``stable_baselines3.common.evaluation.evaluate_policy`` runs it. After every tick,
:attr:`ExpertController.last_tick` says what it decided (planned joints, commanded joints,
footholds, contact schedule, ...): the dataset and the metrics read it.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from expert.base_motion import BaseMotionConfig, BaseMotionPlanner
from expert.footstep import FootstepPlanner, FootstepState
from expert.rl_footstep import planner_by_name
from expert.gaits import Gait, GaitClock, gait_by_name, nearest_gait
from expert.kinematics import RobotModel
from expert.swing import SwingConfig, swing_apex, swing_reference
from gaitor_env.policy import Policy, TickRecord
from expert.wbc import WBCConfig, WBCReference, WholeBodyController, unloading_caps
from expert.wbc.guarded import GuardedWBC
from gaitor_env.action import encode_action
from gaitor_env.constants import CONTROL_DT_S, NUM_LEGS
from gaitor_env.height_map import HeightMapCache, HeightMapConfig
from gaitor_env.robot import urdf_facts
from gaitor_env.rotations import roll_pitch_yaw
from gaitor_env.state import RobotState


@dataclasses.dataclass(frozen=True)
class ExpertConfig:
    """Timing rules of the expert and the configs of its parts."""

    start_delay_s: float = 0.4  # stand still (pace: sway) this long before the first step
    replan_ticks: int = 8  # footholds are re-planned at 50 Hz
    freeze_progress: float = 0.7  # a swing's foothold is fixed from this progress on
    height_lock_progress: float = 0.4  # from here on a new foothold must keep the height
    height_lock_tol_m: float = 0.02  # ... within this: the base has no time left to adapt
    early_touchdown_progress: float = 0.55  # contact after this progress ends the swing
    max_wait_s: float = 0.2  # the gait clock waits this long at most for a late foot
    unload_s: float = 0.06  # a foot hands its load to the others over this time before
    # lift-off (when at least two other feet are down to take it)
    # Raibert stepping holds any speed about equally well, so friction and impacts leave a
    # steady-state error: a leaky integral of the velocity error corrects the command the
    # planners see.
    velocity_integral_gain: float = 1.0  # [1/s]
    velocity_integral_leak_s: float = 10.0
    max_velocity_correction_mps: float = 0.2
    max_qp_failures: int = 40  # infeasible QPs in a row (0.1 s) before the controller gives up
    wbc: WBCConfig = WBCConfig()
    base: BaseMotionConfig = BaseMotionConfig()
    swing: SwingConfig = SwingConfig()
    height_map: HeightMapConfig = HeightMapConfig()


@dataclasses.dataclass(frozen=True)
class ExpertTick(TickRecord):
    """What the expert decided at one control tick."""

    phase: float  # gait phase in [0, 1)
    gait_label: float
    contact_schedule: np.ndarray  # (4,) bool, scheduled stance
    stance: np.ndarray  # (4,) bool, feet the WBC loaded this tick
    swing_progress: np.ndarray  # (4,), 0 in stance
    footholds: np.ndarray  # (4, 3) [m] next touchdown of each foot centre, world
    foothold_terrain: np.ndarray  # (4,) [m] sensed terrain height under the footholds
    control_pitch: float  # [rad]
    commanded_joint_vel: np.ndarray  # (12,) [rad/s]
    torques: np.ndarray  # (12,) [N·m] feed-forward


class ExpertController(Policy):
    """The expert of the paper's dataset: Dynamic-Gaits-style planning and whole-body control.

    Args:
        gait: "trot", "crawl", "pace", or None to take the demonstrated gait nearest to the
            command's gait label at each episode start.
        planner: a :class:`~expert.footstep.FootstepPlanner`, or a name ("auto", "rl",
            "heuristic"); default "auto": the shipped RL planner when its weights are
            present, else the heuristic one (100 courses: trot 98 % against 97 %, crawl 99 %
            against 96 %, with feet further from pallet edges).
        config: timing rules and the configs of the parts.
    """

    def __init__(self, gait: str | None = "trot", planner: FootstepPlanner | str = "auto",
                 config: ExpertConfig = ExpertConfig()):
        self.fixed_gait = None if gait is None else gait_by_name(gait)
        self.planner = planner_by_name(planner) if isinstance(planner, str) else planner
        self.config = config
        self.robot = RobotModel()
        self.wbc = WholeBodyController(self.robot, config.wbc)
        self.base_planner = BaseMotionPlanner(config.base, CONTROL_DT_S, config.start_delay_s)
        self.foot_radius = urdf_facts().foot_radius_m
        self.last_tick: ExpertTick | None = None
        self._maps = HeightMapCache(config.height_map)
        self._guard = GuardedWBC(self.wbc, config.max_qp_failures)

    # --- one tick ----------------------------------------------------------------------------

    def act(self, obs: dict) -> np.ndarray:
        robot = RobotState.from_observation(obs)
        command = np.asarray(obs["command"], dtype=float)
        if not self._started:
            self._start(obs, robot, command)
        command = self._corrected(command, robot)
        dyn = self.robot.dynamics(robot)
        gait, cfg = self.gait, self.config
        period = 1.0 / command[4]
        self._elapsed += CONTROL_DT_S
        standing = self._elapsed <= cfg.start_delay_s
        if not standing:
            self._advance_clock(command[4])
        phase = self.clock.phi
        schedule = np.ones(NUM_LEGS, dtype=bool) if standing else gait.in_stance(phase)
        contact = np.asarray(obs["foot_contact"], dtype=bool)
        lifted = self._update_legs(schedule, contact, dyn.foot_pos, period)

        height_map = self._maps.get(obs)
        yaw = float(roll_pitch_yaw(robot.base_quat)[2])
        self._ticks += 1
        if lifted.any() or self._ticks % cfg.replan_ticks == 0:
            fs = FootstepState(robot, yaw, dyn.foot_pos, gait, phase, period,
                               self.foot_radius, gait.base_height_m, self._sway[1],
                               self._sway[0])
            plan = self.planner.plan(fs, command, height_map)
            locked = self.swinging & (self.progress >= cfg.height_lock_progress) & (
                np.abs(plan[:, 2] - self.footholds[:, 2]) > cfg.height_lock_tol_m)
            movable = (~self.swinging | (self.progress < cfg.freeze_progress)) & ~locked
            self.footholds[movable] = plan[movable]
            self._set_apex(height_map, self.swinging & movable)

        feet_ref, feet_vel, feet_acc = self._feet_reference(dyn.foot_pos)
        com_offset = dyn.com - robot.base_pos
        base = self.base_planner.update(
            base_pos=robot.base_pos, yaw=yaw, command=command, gait=gait, phase=phase,
            period_s=period, feet=dyn.foot_pos, footholds=self.footholds, stance=~self.swinging,
            com_offset=com_offset, foot_radius_m=self.foot_radius,
            start_progress=self._elapsed / cfg.start_delay_s if standing else None)
        self._sway = (base.sway_offset, base.sway_velocity)
        self.q_plan = self.robot.inverse_kinematics(base.base_pos, base.rot, feet_ref,
                                                    self.q_plan)
        ref = WBCReference(stance=~self.swinging, com_pos=base.com_pos, com_vel=base.com_vel,
                           com_acc=base.com_acc, base_rot=base.rot, base_ang_vel=base.ang_vel,
                           base_ang_acc=np.zeros(3), foot_pos=feet_ref, foot_vel=feet_vel,
                           foot_acc=feet_acc, joint_pos=self.q_plan,
                           max_normal_force=self._unloading(phase, period, standing),
                           com_xy_stiff=gait.name == "crawl",
                           friction_coefficient=gait.friction_coefficient)
        q_des, qd_des, tau, failed = self._guard.command(dyn, ref, robot.joint_pos)
        self.last_tick = ExpertTick(
            phase=phase, gait_label=gait.label, contact_schedule=schedule,
            stance=~self.swinging, swing_progress=np.where(self.swinging, self.progress, 0.0),
            footholds=self.footholds.copy(),
            foothold_terrain=self.footholds[:, 2] - self.foot_radius,
            control_pitch=base.control_pitch, planned_joint_pos=self.q_plan.copy(),
            commanded_joint_pos=q_des, commanded_joint_vel=qd_des, torques=tau,
            qp_failed=failed, qp_failures=self._guard.failures, gave_up=self._guard.gave_up)
        return encode_action(q_des, qd_des, tau)

    def _start(self, obs: dict, robot: RobotState, command: np.ndarray) -> None:
        self.gait: Gait = self.fixed_gait or nearest_gait(float(command[3]))
        # Nothing carries over from the last episode (warm starts, failure counts).
        self._guard.reset(robot.joint_pos)
        self.clock = GaitClock(0.0)
        self._elapsed = 0.0
        self._waited = 0.0
        self._ticks = 0
        feet = self.robot.dynamics(robot).foot_pos
        self.swinging = np.zeros(NUM_LEGS, dtype=bool)
        self._schedule = np.ones(NUM_LEGS, dtype=bool)  # last tick's scheduled stance
        self.progress = np.zeros(NUM_LEGS)  # swing progress (may exceed 1 when late)
        self.swing_start = feet.copy()
        self.swing_duration = np.ones(NUM_LEGS)
        self.apex = feet[:, 2].copy()
        self.footholds = feet.copy()
        self.stance_pos = feet.copy()
        yaw = float(roll_pitch_yaw(robot.base_quat)[2])
        self.base_planner.reset(robot.base_pos, yaw, feet[:, 2].mean() - self.foot_radius)
        self.q_plan = robot.joint_pos.copy()
        self._sway = (np.zeros(2), np.zeros(2))  # planned COM sway offset and velocity
        self._vel_integral = np.zeros(2)  # [m/s] base frame
        self._started = True

    def _corrected(self, command: np.ndarray, robot: RobotState) -> np.ndarray:
        """The command with the integral velocity correction (base frame) while stepping."""
        cfg = self.config
        if self._elapsed < cfg.start_delay_s:
            return command
        error = command[:2] - robot.base_lin_vel[:2]
        self._vel_integral += CONTROL_DT_S * (cfg.velocity_integral_gain * error
                                              - self._vel_integral / cfg.velocity_integral_leak_s)
        limit = cfg.max_velocity_correction_mps
        self._vel_integral = np.clip(self._vel_integral, -limit, limit)
        corrected = command.copy()
        corrected[:2] += self._vel_integral
        return corrected

    def _unloading(self, phase: float, period: float, standing: bool) -> np.ndarray | None:
        """(4,) [N] normal-force caps that ramp down before each scheduled lift-off."""
        cfg, wbc = self.config, self.config.wbc
        to_liftoff = self.gait.time_to_liftoff(phase, period)
        if standing:  # the legs that lift first do so when the start delay ends
            first = ~self.gait.in_stance(phase)
            to_liftoff = np.where(first, cfg.start_delay_s - self._elapsed, to_liftoff + 1.0)
        return unloading_caps(~self.swinging, to_liftoff, cfg.unload_s, wbc)

    def _advance_clock(self, cadence_hz: float) -> None:
        """Advance the gait phase, except into a lift-off while a foot that should be down by
        then is still in the air: the schedule waits for a late foot (at most max_wait_s),
        so the legs that would lift next keep carrying the robot."""
        nxt = (self.clock.phi + cadence_hz * CONTROL_DT_S) % 1.0
        schedule = self.gait.in_stance(nxt)
        lifting = ~self.swinging & self._schedule & ~schedule
        late = self.swinging & schedule & (self.progress >= self.config.early_touchdown_progress)
        if lifting.any() and late.any() and self._waited < self.config.max_wait_s:
            self._waited += CONTROL_DT_S
            return
        self._waited = 0.0
        self.clock.phi = nxt

    def _update_legs(self, schedule: np.ndarray, contact: np.ndarray, feet: np.ndarray,
                     period: float) -> np.ndarray:
        """Advance each leg's swing/stance state; returns (4,) legs that lifted off now."""
        cfg = self.config
        # Lift-off happens where the schedule turns from stance to swing, not wherever it says
        # swing: a foot that landed early stays down until its next scheduled swing.
        lifted = ~self.swinging & self._schedule & ~schedule
        self._schedule = schedule
        if lifted.any():
            self.swinging |= lifted
            self.progress[lifted] = 0.0
            self.swing_start[lifted] = feet[lifted]
            self.swing_duration[lifted] = (1.0 - self.gait.duty_factor) * period
        self.progress[self.swinging] += CONTROL_DT_S / self.swing_duration[self.swinging]
        # A late foot keeps lowering (swing_reference) until it finds the ground.
        landed = self.swinging & ~lifted & contact & (self.progress >= cfg.early_touchdown_progress)
        if landed.any():
            self.swinging &= ~landed
            self.stance_pos[landed] = feet[landed]
        return lifted

    def _set_apex(self, height_map, legs: np.ndarray) -> None:
        if legs.any():
            self.apex[legs] = swing_apex(self.swing_start[legs], self.footholds[legs],
                                         self.gait.swing_height_m, height_map.height_at,
                                         self.foot_radius, self.config.swing)

    def _feet_reference(self, feet: np.ndarray):
        """Reference positions, velocities, accelerations (4, 3) of all feet, world."""
        pos, vel, acc = feet.copy(), np.zeros((NUM_LEGS, 3)), np.zeros((NUM_LEGS, 3))
        pos[~self.swinging] = self.stance_pos[~self.swinging]
        legs = np.flatnonzero(self.swinging)
        if len(legs):
            p, v, a = swing_reference(self.swing_start[legs], self.footholds[legs],
                                      self.apex[legs], self.progress[legs],
                                      self.swing_duration[legs], self.config.swing)
            pos[legs], vel[legs], acc[legs] = p, v, a
        return pos, vel, acc
