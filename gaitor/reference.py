"""The whole-body controller's reference from Gaitor's decoded motion.

From the decoder: the joint posture, the feet (the first DECODED_STEPS decoded ticks, fitted by
a parabola for velocity and acceleration), the base roll and angular velocity; from the
performance predictor which feet carry load, the load handed over before a predicted lift-off
(:func:`expert.wbc.unloading_caps`). Three references come from outside the decoder
(docs/experiments.md#references-outside-the-decoder): the horizontal base velocity is the
operator's command, the base yaw is the heading its yaw rate integrates to, and the base height
is the gait's nominal height over the loaded feet. The base pitch follows the average control
pitch of the support, as the expert's does (docs/experiments.md#support-pitch). Two guards from
the height map act on the swing feet (:mod:`gaitor.swing_guards`).
"""

from __future__ import annotations

import math

import numpy as np

from expert.base_motion import SupportTerrain
from expert.gaits import blended
from expert.wbc import WBCReference, unloading_caps
from gaitor.policy_config import GaitorPolicyConfig
from gaitor.runtime import DECODED_STEPS, DecodedMotion
from gaitor.state import STATE_SLICES
from gaitor.swing_guards import RISER_M, land_on_sensed_ground, lift_before_travel
from gaitor.tick_input import TickInput
from gaitor_env.constants import CONTROL_DT_S, NUM_LEGS
from gaitor_env.height_map import HeightMap
from gaitor_env.rotations import rotation_yaw_pitch

FootTargets = tuple[np.ndarray, np.ndarray, np.ndarray]  # (4, 3) each: pos, vel, acc (world)


def parabola_fit(steps: int) -> np.ndarray:
    """(3, steps) float32 least-squares map from samples at ticks 1..steps ahead to the value,
    the velocity [/s] and the acceleration [/s^2] at tick 1 of the parabola through them:
    smooth derivatives of decoded trajectories (finite differences of single ticks amplify the
    decoder's noise)."""
    t = np.arange(1, steps + 1, dtype=float)
    coef = np.linalg.pinv(np.stack([np.ones_like(t), t, t ** 2], axis=1))  # (3, steps): a, b, c
    dt = CONTROL_DT_S
    at_one = np.array([[1.0, 1.0, 1.0], [0.0, 1.0 / dt, 2.0 / dt], [0.0, 0.0, 2.0 / dt ** 2]])
    return (at_one @ coef).astype(np.float32)


def roll_matrix(roll: float) -> np.ndarray:
    """(3, 3) the rotation by ``roll`` [rad] about the base's x axis, entry for entry the
    floats of ``gaitor_env.rotations.so3_exp([roll, 0, 0])`` (its Rodrigues formula on plain
    floats: the per-tick call, without the batched function's array overhead)."""
    angle = math.sqrt(roll * roll)
    if angle < 1e-8:
        a, b = 1.0, 0.5
    else:
        a, b = math.sin(angle) / angle, (1 - math.cos(angle)) / (angle * angle)
    diagonal = 1.0 + b * -(roll * roll)
    return np.array([[1.0, 0.0, 0.0], [0.0, diagonal, 0.0 + a * -roll],
                     [0.0, 0.0 + a * roll, diagonal]])


class ReferenceBuilder:
    """Builds each tick's :class:`expert.wbc.WBCReference` (world frame) from the decoded motion.

    Between ticks it holds the base yaw reference :attr:`yaw` [rad] (the integral of the
    commanded yaw rate) and the filtered support pitch (:class:`expert.base_motion.SupportTerrain`).

    Args:
        config: the policy's (stance threshold, unloading, guards, base-pitch filter, WBC).
        foot_radius: [m] of the foot spheres.
    """

    def __init__(self, config: GaitorPolicyConfig, foot_radius: float):
        self.config = config
        self.foot_radius = foot_radius
        self.support = SupportTerrain(config.base, CONTROL_DT_S)
        self._fit = parabola_fit(DECODED_STEPS)  # (3, K): value, velocity, acceleration
        self._ticks = np.arange(DECODED_STEPS)[:, None, None]  # (K, 1, 1) ticks ahead of 1
        self._gait: tuple[float, float, float] | None = None  # (label, height, friction)
        self.yaw = 0.0

    def reset(self, tick: TickInput) -> None:
        """Start an episode at the observation ``tick``: the yaw reference at the base's, the
        support terrain under the feet."""
        self.yaw = tick.yaw
        self.support.reset(float(tick.dyn.foot_pos[:, 2].mean()) - self.foot_radius)

    def advance(self, yaw_rate: float) -> None:
        """Integrate the commanded yaw rate [rad/s] over one tick."""
        self.yaw += yaw_rate * CONTROL_DT_S

    def build(self, tick: TickInput, motion: DecodedMotion,
              footholds: np.ndarray) -> tuple[WBCReference, np.ndarray]:
        """The reference for the observation ``tick``, the decoded ``motion`` and the next
        ``footholds`` (4, 3) [m]; with the stance (4,) bool it gives the WBC."""
        cfg, s, dyn = self.config, STATE_SLICES, tick.dyn
        loaded = motion.contacts > cfg.stance_threshold  # (M, 4)
        stance = loaded[0]
        # Ticks until each stance foot is predicted to lift (M when not within the horizon).
        unloaded = ~loaded
        lift = np.where(unloaded.any(axis=0), unloaded.argmax(axis=0), len(loaded))
        caps = unloading_caps(stance, lift * CONTROL_DT_S, cfg.unload_s, cfg.wbc)
        base_rot, base_pos, lin = self._base(tick, motion, footholds, stance)
        feet = self._feet(base_pos, base_rot, lin, motion.feet)
        self._guard_swings(tick.height_map, dyn.foot_pos, loaded, footholds, feet)
        foot_pos, foot_vel, foot_acc = feet
        ref = WBCReference(
            stance=stance, com_pos=base_pos + (dyn.com - tick.robot.base_pos), com_vel=lin,
            com_acc=np.zeros(3), base_rot=base_rot,
            base_ang_vel=tick.rot @ motion.state[s["c_dot"]][3:].astype(float),
            base_ang_acc=np.zeros(3), foot_pos=foot_pos, foot_vel=foot_vel, foot_acc=foot_acc,
            joint_pos=motion.state[s["q"]].astype(float), max_normal_force=caps,
            com_xy_stiff=False, friction_coefficient=self._blended(float(tick.gait))[1])
        return ref, stance

    def _blended(self, label: float) -> tuple[float, float]:
        """(base height [m], friction coefficient) blended at the gait label ``label``
        (:func:`expert.gaits.blended`), kept while the label stays the same."""
        if self._gait is None or self._gait[0] != label:
            self._gait = (label, blended(label, "base_height_m"),
                          blended(label, "friction_coefficient"))
        return self._gait[1:]

    def _base(self, tick: TickInput, motion: DecodedMotion, footholds: np.ndarray,
              stance: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(base rotation (3, 3), base position (3,) [m], base linear velocity (3,) [m/s]) of
        the reference, world frame."""
        dyn, state, s = tick.dyn, motion.state, STATE_SLICES
        roll = float(state[s["roll_pitch"]][0])
        # The stance feet where they stand, the swing feet where they land.
        self.support.update(dyn.foot_pos, footholds, stance, self.foot_radius)
        base_rot = rotation_yaw_pitch(self.yaw, self.support.pitch) @ roll_matrix(roll)
        base_pos = tick.robot.base_pos.copy()
        if stance.any():  # the gait's nominal height over the loaded feet, blended between
            # the gaits so that it does not jump as g passes between them
            base_pos[2] = float(dyn.foot_pos[stance, 2].mean() - self.foot_radius
                                + self._blended(float(tick.gait))[0])
        lin = tick.rot @ state[s["c_dot"]][:3].astype(float)
        lin[:2] = rotation_yaw_pitch(self.yaw, 0.0)[:2, :2] @ tick.command[:2].astype(float)
        return base_rot, base_pos, lin

    def _feet(self, base_pos: np.ndarray, base_rot: np.ndarray, lin: np.ndarray,
              feet_base: np.ndarray) -> FootTargets:
        """The decoded feet ``feet_base`` (K, 4, 3) [m] (base frame) in the world, the base
        moving on with ``lin`` [m/s], fitted by a parabola at the next tick."""
        ee = feet_base.astype(float)
        feet = (base_pos + np.einsum("ij,ktj->kti", base_rot, ee)
                + lin * CONTROL_DT_S * self._ticks[:len(ee)])
        foot_pos, foot_vel, foot_acc = np.einsum("dk,kfi->dfi", self._fit, feet)
        return foot_pos, foot_vel, foot_acc

    def _guard_swings(self, height_map: HeightMap, measured: np.ndarray, loaded: np.ndarray,
                      footholds: np.ndarray, feet: FootTargets) -> None:
        """The swing guards on ``feet`` (changed in place): lift before travel
        (docs/experiments.md#riser-guard) and land on the sensed ground where the feet stand
        or land on different heights (docs/experiments.md#landing-guard). ``measured`` (4, 3)
        [m] are the foot centres, ``loaded`` (M, 4) the predicted stance."""
        cfg, r, stance = self.config, self.foot_radius, loaded[0]
        ground = height_map.height_at(measured[:, :2])  # (4,) under the feet
        held = np.zeros(NUM_LEGS, dtype=bool)
        if cfg.riser_clearance_m > 0:
            held = lift_before_travel(height_map, measured, ground, ~stance, footholds, *feet,
                                      radius=r, clearance=cfg.riser_clearance_m,
                                      lookahead=cfg.riser_lookahead_m)
        heights = np.concatenate([ground, footholds[:, 2] - r])  # under and at the feet
        if cfg.landing_speed_mps > 0 and heights.max() - heights.min() > RISER_M:
            land_on_sensed_ground(height_map, loaded, ~stance & ~held, *feet, radius=r,
                                  speed=cfg.landing_speed_mps, depth=cfg.landing_depth_m)


__all__ = ["FootTargets", "ReferenceBuilder", "parabola_fit", "roll_matrix"]
