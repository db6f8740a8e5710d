"""``GaitorPolicy``: the trained Gaitor as a closed-loop controller (paper, Sec. 3.6).

Every 400 Hz tick, from the observation:

1. the state history takes the tick (:class:`gaitor.history.StateHistory`);
2. the next footholds are predicted (:class:`gaitor.footholds.FootholdPredictor`), and the
   control pitch of the ground there, filtered, extends the terrain history X_g
   (:class:`gaitor.history.TerrainHistory`);
3. the encoders and the latent planner give z_r, with z0, z1 set by the planner's radius at
   the latent phase, and z_g (:class:`gaitor.runtime.GaitorRuntime`);
4. the decoder, given the operator's base heading and the continuous gait label, predicts the
   next states and the performance predictor the contacts;
5. the WBC reference is built from them (:class:`gaitor.reference.ReferenceBuilder`) and the
   expert's whole-body controller tracks it, giving the env action;
6. the gait clock follows the predicted contacts (:class:`gaitor.gait_clock.ContactSyncedClock`),
   and the latent phase, the clock and the yaw reference advance by the command.

With ``velocity_integral_gain`` > 0 (default 0: off), every part reads the command with the
expert's leaky velocity integral added to its (v_x, v_y)
(:class:`expert.velocity_correction.VelocityCorrection`, by default on the measured world
velocity in the heading of the yaw reference; docs/experiments.md#gaitor-velocity-integral).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from expert.kinematics import RobotModel
from expert.velocity_correction import VelocityCorrection
from expert.wbc import WholeBodyController
from expert.wbc.guarded import GuardedWBC
from gaitor.checkpoint import GaitorBundle, load_checkpoint
from gaitor.footholds import FootholdPredictor
from gaitor.gait_clock import ContactSyncedClock
from gaitor.history import StateHistory, TerrainHistory
from gaitor.policy_config import GaitorPolicyConfig
from gaitor.reference import ReferenceBuilder
from gaitor.runtime import DecodedMotion, GaitorRuntime
from gaitor.state import STATE_SLICES
from gaitor.tick_input import TickInput
from gaitor_env.action import encode_action
from gaitor_env.constants import CONTROL_DT_S
from gaitor_env.height_map import HeightMapCache
from gaitor_env.policy import Policy, TickRecord
from gaitor_env.robot import urdf_facts

DEFAULT_WEIGHTS = Path(__file__).parent / "weights" / "gaitor.pt"


@dataclasses.dataclass(frozen=True)
class GaitorTick(TickRecord):
    """What Gaitor decided at one tick (the same fields the evaluation reads of the expert)."""

    phase: float  # latent phase phi [rad] in [0, 2 pi), after this tick's advance
    radius: float  # planner radius R
    latent: np.ndarray  # (10,) z_r after the planner's overwrite
    contact_probability: np.ndarray  # (4,) for the next tick
    stance: np.ndarray  # (4,) bool
    footholds: np.ndarray  # (4, 3) [m] world frame, predicted next footholds (terrain input)
    terrain_signal: np.ndarray  # (2,) X_g [m]


class GaitorPolicy(Policy):
    """Gaitor in the loop of GaitorPallet-v0 (stable-baselines3 ``predict`` protocol).

    Args:
        bundle: the trained networks (:func:`gaitor.checkpoint.load_checkpoint`).
        config: how their outputs become the WBC's references (default
            ``GaitorPolicyConfig()``).
    """

    def __init__(self, bundle: GaitorBundle, config: GaitorPolicyConfig | None = None):
        config = GaitorPolicyConfig() if config is None else config
        self.bundle = bundle
        self.config = config
        self.window = bundle.window
        self.foot_radius = urdf_facts().foot_radius_m
        self.robot = RobotModel()
        self.runtime = GaitorRuntime(bundle, config.encoder_stages, config.runtime,
                                     config.onnx_dir)
        stats = self.runtime.stats
        self.history = StateHistory(self.window, stats["encoder"])
        self.terrain = TerrainHistory(self.window.terrain_history, config.terrain_filter,
                                      stats["terrain"])
        self.clock = ContactSyncedClock()
        self.footholds = FootholdPredictor(config.footholds, self.runtime, self.clock,
                                           self.window.history_stride, self.foot_radius)
        self.reference = ReferenceBuilder(config, self.foot_radius)
        self.wbc = GuardedWBC(WholeBodyController(self.robot, config.wbc),
                              config.max_qp_failures)
        # (v_x, v_y) corrections: v_x of the first, v_y of the second (its own leak)
        self.velocity = VelocityCorrection(config.velocity_integral_gain,
                                           config.velocity_integral_leak_s,
                                           config.max_velocity_correction_mps)
        self.lateral = VelocityCorrection(config.velocity_integral_gain,
                                          config.lateral_integral_leak_s,
                                          config.max_velocity_correction_mps)
        self._maps = HeightMapCache()
        self._ticks = 0  # ticks of the episode so far
        self.last_tick: GaitorTick | None = None

    @classmethod
    def load(cls, path: str | Path | None = None,
             config: GaitorPolicyConfig | None = None) -> GaitorPolicy:
        """The policy from a checkpoint (``None``: the weights shipped in the package).

        Raises:
            FileNotFoundError, ValueError: as :func:`gaitor.checkpoint.load_checkpoint`; also
                ValueError for an empty path.
        """
        if isinstance(path, str) and not path.strip():
            raise ValueError("Gaitor checkpoint path is empty; give a file, or None for the "
                             "shipped weights")
        return cls(load_checkpoint(DEFAULT_WEIGHTS if path is None else path), config)

    def act(self, obs: dict) -> np.ndarray:
        """The action (36,) (:func:`gaitor_env.action.encode_action`) for one observation."""
        tick = TickInput.from_observation(obs, self.robot, self._maps)
        if not self._started:
            self._start(tick)
        tick = self._corrected(tick)
        self.history.push(tick.instant, tick.robot.base_pos, tick.rot)
        footholds = self.footholds.predict(tick, self._ticks)
        xg = self.terrain.step(footholds[:, 2] - self.foot_radius)
        z, z_g = self.runtime.latents(self._ticks, self.history, self.terrain)
        context = self.runtime.command_context(tick.command[:3], tick.gait)
        motion = self.runtime.decode(z, z_g, context)
        ref, stance = self.reference.build(tick, motion, footholds)
        q_des, qd_des, tau, failed = self.wbc.command(tick.dyn, ref, tick.robot.joint_pos)
        self.footholds.observe_stance(stance)
        cadence_hz = float(tick.command[4])
        self.clock.sync(motion.contacts > self.config.stance_threshold, float(tick.command[3]),
                        cadence_hz)
        self.clock.advance(cadence_hz, CONTROL_DT_S)
        self.reference.advance(float(tick.command[2]))
        self.runtime.advance(cadence_hz)
        self.last_tick = self._record(z, motion, stance, footholds, xg, q_des, failed)
        self._ticks += 1
        return encode_action(q_des, qd_des, tau)

    def _corrected(self, tick: TickInput) -> TickInput:
        """``tick`` with the velocity integrals added to its commanded (v_x, v_y): v_x that of
        :attr:`velocity`, v_y that of :attr:`lateral` (the lateral leak); ``tick`` itself
        while they are off. The error is taken in the frame that
        ``velocity_integral_frame`` names: "heading", the measured world velocity turned into
        the yaw reference's heading; "base", the measured base-frame velocity (the expert's)."""
        if self.config.velocity_integral_gain == 0:
            return tick
        measured = tick.robot.base_lin_vel
        if self.config.velocity_integral_frame == "heading":
            # the world velocity in the frame of the yaw reference (the commanded heading)
            vx, vy = (tick.rot[:2] @ measured).tolist()
            c, s = math.cos(self.reference.yaw), math.sin(self.reference.yaw)
            measured = np.array([c * vx + s * vy, c * vy - s * vx])
        command = tick.command.astype(float)
        corrected = self.velocity.corrected(command, measured, active=True)
        corrected[1] = self.lateral.corrected(command, measured, active=True)[1]
        return dataclasses.replace(tick, command=corrected.astype(np.float32))

    def _start(self, tick: TickInput) -> None:
        """Reset every part at an episode's first observation."""
        self.history.reset(tick.instant, tick.robot.base_pos, tick.rot)
        self.terrain.reset()
        self.clock.reset()
        self.footholds.reset()
        self.runtime.reset(self.history)
        self.reference.reset(tick)
        self.wbc.reset(tick.robot.joint_pos)
        self.velocity.reset()
        self.lateral.reset()
        self._ticks = 0
        self._started = True

    def _record(self, z: np.ndarray, motion: DecodedMotion, stance: np.ndarray,
                footholds: np.ndarray, xg: np.ndarray, q_des: np.ndarray,
                failed: bool) -> GaitorTick:
        """This tick's :class:`GaitorTick`."""
        return GaitorTick(
            phase=float(self.runtime.phi % (2 * math.pi)), radius=float(self.runtime.radius),
            latent=z.copy(), contact_probability=motion.contacts[0], stance=stance,
            footholds=footholds, terrain_signal=xg,
            planned_joint_pos=motion.state[STATE_SLICES["q"]].astype(float),
            commanded_joint_pos=q_des, qp_failed=failed, qp_failures=self.wbc.failures,
            gave_up=self.wbc.gave_up)


__all__ = ["DEFAULT_WEIGHTS", "GaitorPolicy", "GaitorPolicyConfig", "GaitorTick"]
