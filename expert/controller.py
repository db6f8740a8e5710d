"""`ExpertController`: footstep planner -> gait schedule, swing and base motion -> whole-body QP.

It sees only the env's observation and follows the stable-baselines3 policy protocol
(:class:`gaitor_env.policy.Policy`), so
``stable_baselines3.common.evaluation.evaluate_policy`` runs it. After every tick,
:attr:`ExpertController.last_tick` says what it decided (planned joints, commanded joints,
footholds, contact schedule, ...): the dataset and the metrics read it.

A tick runs through small stateful parts, each reset at the episode start: the velocity
correction (:mod:`expert.velocity_correction`), the gait timing (:mod:`expert.gait_timing`),
the legs' swing/stance state (:mod:`expert.legs`), the foothold re-planning
(:mod:`expert.foothold_schedule`), the base motion and WBC reference
(:mod:`expert.wbc_reference`) and the guarded whole-body QP (:mod:`expert.wbc.guarded`).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from expert.base_motion import BaseMotionConfig
from expert.foothold_schedule import FootholdRules, FootholdScheduler
from expert.footstep import FootstepPlanner
from expert.gait_timing import CadenceSchedule, GaitTimer, GaitTiming
from expert.gaits import Gait, gait_by_name, nearest_gait
from expert.kinematics import RobotModel
from expert.legs import LegStates
from expert.measured import Measured
from expert.payload import PayloadConfig, PayloadEstimator
from expert.rl_footstep import PlannerName, planner_by_name
from expert.slip import SlipConfig, SlipDetector
from expert.swing import SwingConfig
from expert.velocity_correction import VelocityCorrection
from expert.wbc import WBCConfig, WholeBodyController
from expert.wbc.guarded import GuardedWBC
from expert.wbc_reference import PlannedMotion, WBCReferenceBuilder
from gaitor_env.action import encode_action
from gaitor_env.config import with_finite_overrides
from gaitor_env.gaits import GaitName
from gaitor_env.height_map import HeightMapCache, HeightMapConfig
from gaitor_env.policy import Policy, TickRecord
from gaitor_env.robot import urdf_facts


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
    # A leaky integral of the velocity error corrects the command the planners see
    # (docs/experiments.md#velocity-integral).
    velocity_integral_gain: float = 1.0  # [1/s]
    velocity_integral_leak_s: float = 10.0
    max_velocity_correction_mps: float = 0.2
    max_corrected_speed_mps: float | None = 0.7  # the correction never asks for more forward
    # speed than this (docs/experiments.md#speed-schedule); None: no bound
    # the cadence the gait clock runs at, by the commanded speed (None: the command's). Off:
    # the command (and the dataset's record of it) would no longer give the cadence walked,
    # and its validation gain was within noise (docs/experiments.md#speed-schedule)
    cadence_schedule: CadenceSchedule | None = None
    max_qp_failures: int = 40  # infeasible QPs in a row (0.1 s) before the controller gives up
    slip: SlipConfig = SlipConfig()  # slipping stance feet -> a smaller friction pyramid
    payload: PayloadConfig = PayloadConfig()  # from the feet's forces (COM feed-forward: off)
    # the crawl's COM task asks no more horizontal acceleration than the friction pyramid gives
    wbc: WBCConfig = WBCConfig(com_acc_friction_fraction=1.0)
    base: BaseMotionConfig = BaseMotionConfig()
    swing: SwingConfig = SwingConfig()
    height_map: HeightMapConfig = HeightMapConfig()

    def with_overrides(self, overrides: dict[str, Any]) -> ExpertConfig:
        """A copy with ``overrides`` in place of the fields they name
        (:func:`gaitor_env.config.with_finite_overrides`); a field that may be None takes
        null, e.g. ``{"slip": {"speed_mps": 0.3}, "max_corrected_speed_mps": null}``."""
        return with_finite_overrides(self, overrides)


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
    foothold_pitch: float  # [rad] nose-up angle of the support (base_motion.foothold_pitch)
    commanded_joint_vel: np.ndarray  # (12,) [rad/s]
    torques: np.ndarray  # (12,) [N·m] feed-forward


class ExpertController(Policy):
    """The expert of the paper's dataset: Dynamic-Gaits-style planning and whole-body control.

    Args:
        gait: "trot", "crawl", "pace", or None to take the demonstrated gait nearest to the
            command's gait label at each episode start.
        planner: a :class:`~expert.footstep.FootstepPlanner`, or a name ("auto", "rl",
            "heuristic"); default "auto": the shipped RL planner when its weights are
            present, else the heuristic one (docs/experiments.md#rl-footstep-planner).
        config: timing rules and the configs of the parts.
    """

    def __init__(self, gait: GaitName | None = "trot",
                 planner: FootstepPlanner | PlannerName = "auto",
                 config: ExpertConfig = ExpertConfig()) -> None:
        self.fixed_gait = None if gait is None else gait_by_name(gait)
        self.config = c = config
        self.robot = RobotModel()
        self.wbc = WholeBodyController(self.robot, c.wbc)
        self.foot_radius = urdf_facts().foot_radius_m
        self.last_tick: ExpertTick | None = None
        self._maps = HeightMapCache(c.height_map)
        self._velocity = VelocityCorrection(c.velocity_integral_gain, c.velocity_integral_leak_s,
                                            c.max_velocity_correction_mps,
                                            c.max_corrected_speed_mps)
        self._timer = GaitTimer(c.start_delay_s, c.max_wait_s)
        self._legs = LegStates(c.early_touchdown_progress, self.foot_radius, c.swing)
        self._footholds = FootholdScheduler(
            planner_by_name(planner) if isinstance(planner, str) else planner,
            FootholdRules(c.replan_ticks, c.freeze_progress, c.height_lock_progress,
                          c.height_lock_tol_m))
        self._motion = WBCReferenceBuilder(self.robot, c.base, c.start_delay_s, c.unload_s,
                                           c.wbc, self.foot_radius)
        self._guard = GuardedWBC(self.wbc, c.max_qp_failures)
        self.slip = SlipDetector(c.slip)
        self.payload = PayloadEstimator(c.payload, self.robot.mass)
        self._handover_phase: float | None = None  # set by hand_over, used at the next start

    def hand_over(self, phase: float) -> None:
        """Take over an episode already under way (from another controller) at the next
        observation, instead of starting one from standing: the gait clock starts at
        ``phase`` in [0, 1) (of this controller's gait at that tick), stepping at once with
        the command unramped; the feet in the air swing on from where they are to new
        footholds, over the rest of their scheduled swing; the others stand where they are.

        Raises:
            ValueError: if ``phase`` is not in [0, 1).
        """
        if not 0.0 <= phase < 1.0:
            raise ValueError(f"a gait phase is in [0, 1), got {phase}")
        self._handover_phase = float(phase)
        self._started = False

    def reset(self) -> None:
        """Forget the episode (and a pending hand-over): the next observation starts a new
        one from standing."""
        super().reset()
        self._handover_phase = None

    @property
    def planner(self) -> FootstepPlanner:
        """The footstep planner."""
        return self._footholds.planner

    @property
    def gait(self) -> Gait:
        """The gait of the episode (the one it last started)."""
        return self._timer.gait

    # --- one tick ----------------------------------------------------------------------------

    def act(self, obs: dict) -> np.ndarray:
        """One control tick: the (36,) action (see :mod:`gaitor_env.action`) for ``obs``."""
        measured = Measured.from_observation(obs, self.robot)
        command = np.asarray(obs["command"], dtype=float)  # (5,) see gaitor_env.commands
        if not self._started:
            self._start(measured, command)
        self.payload.update(obs["foot_force"])
        cadence = (command[4] if self.config.cadence_schedule is None
                   else self.config.cadence_schedule.cadence_hz(self._timer.gait, command))
        command = self._velocity.corrected(command, measured.robot.base_lin_vel,
                                           active=self._timer.stepping)
        timing = self._timer.advance(cadence, self._legs.waits_for_late_foot)
        self.slip.update(measured.feet, measured.contact & self._legs.stance, obs["foot_force"])
        lifted = self._legs.update(timing, measured.contact, measured.feet)
        if self._footholds.tick(lifted):
            state = self._motion.footstep_state(measured, timing)
            self._footholds.replan(state, command, self._maps.get(obs), self._legs)
        mu = self.slip.friction_coefficient(timing.gait.friction_coefficient,
                                            timing.gait.least_friction_coefficient)
        motion = self._motion.update(measured, command, timing, self._legs, mu,
                                     self.payload.vertical_feedforward(),
                                     self.slip.foot_damping())
        q_des, qd_des, tau, failed = self._guard.command(measured.dyn, motion.reference,
                                                         measured.robot.joint_pos)
        self.last_tick = self._record(timing, motion, (q_des, qd_des, tau, failed))
        return encode_action(q_des, qd_des, tau)

    def _start(self, measured: Measured, command: np.ndarray) -> None:
        # Nothing carries over from the last episode (warm starts, failure counts).
        self._guard.reset(measured.robot.joint_pos)
        gait = self.fixed_gait or nearest_gait(float(command[3]))
        phase, self._handover_phase = self._handover_phase, None
        if phase is None:
            self._timer.reset(gait)
            self._legs.reset(measured.feet)
        else:  # a hand-over: walking already
            self._timer.resume(gait, phase)
            period_s = 1.0 / float(command[4])
            swing_left = (1.0 - gait.swing_progress(phase)) * (1.0 - gait.duty_factor) * period_s
            self._legs.resume(measured.feet, gait.in_stance(phase), ~measured.contact,
                              swing_left)
        self._footholds.reset(replan_at_once=phase is not None)
        self._motion.reset(measured.robot, measured.yaw, measured.feet, moving=phase is not None)
        self._velocity.reset()
        self.slip.reset()
        self.payload.reset()
        self._started = True

    def _record(self, timing: GaitTiming, motion: PlannedMotion,
                wbc_command: tuple[np.ndarray, np.ndarray, np.ndarray, bool]) -> ExpertTick:
        """The tick's record from its timing, its planned motion and the guarded WBC's
        command (q_des, qd_des, tau_ff, failed)."""
        q_des, qd_des, tau, failed = wbc_command
        legs = self._legs
        return ExpertTick(
            phase=timing.phase, gait_label=timing.gait.label, contact_schedule=timing.schedule,
            stance=legs.stance, swing_progress=legs.swing_progress,
            footholds=legs.footholds.copy(),
            foothold_terrain=legs.footholds[:, 2] - self.foot_radius,
            foothold_pitch=motion.foothold_pitch,
            planned_joint_pos=motion.reference.joint_pos.copy(), commanded_joint_pos=q_des,
            commanded_joint_vel=qd_des, torques=tau, qp_failed=failed,
            qp_failures=self._guard.failures, gave_up=self._guard.gave_up)
