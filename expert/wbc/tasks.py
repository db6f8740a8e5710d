"""Tasks of the whole-body QP. Each returns a cost term ``weight * |A x - b|^2``.

The decision variable is ``x = [qdd (18), f (3 nc)]``: pinocchio generalised accelerations
(base twist derivative in the base frame, then joints) and the world-frame contact forces of
the ``nc`` stance feet. Task-space references are turned into desired accelerations by PD laws
whose gains each task carries. Each task's ``cost`` is its definition; the controller
evaluates the targets of the four tracking tasks (COM, orientation, all four feet, posture) at
once with :class:`TrackingTargets`, in the same arithmetic (tests/expert/test_wbc_layout.py
holds the two to the same bits).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from expert.kinematics import Dynamics
from gaitor_env.constants import NUM_JOINTS, NUM_LEGS
from gaitor_env.rotations import so3_log

NV = 18


@dataclasses.dataclass(frozen=True)
class CostTerm:
    """``weight * |matrix @ x[start:start + m] - target|^2``; ``matrix=None`` is the identity."""

    matrix: np.ndarray | None  # (k, m), or None for the (k, k) identity
    target: np.ndarray  # (k,)
    weight: float
    start: int = 0  # first variable the matrix acts on


@dataclasses.dataclass(frozen=True)
class ComTask:
    """Centre-of-mass position tracking (world frame)."""

    kp: np.ndarray  # (3,) [1/s^2]
    kd: np.ndarray  # (3,) [1/s]
    weight: float

    def cost(self, dyn: Dynamics, pos, vel, acc) -> CostTerm:
        desired = acc + self.kp * (pos - dyn.com) + self.kd * (vel - dyn.com_vel)
        return CostTerm(dyn.com_jac, desired - dyn.com_drift, self.weight)


@dataclasses.dataclass(frozen=True)
class BaseOrientationTask:
    """Base orientation tracking; the error is the tangent vector of R_ref R^T (world)."""

    kp: np.ndarray  # (3,)
    kd: np.ndarray  # (3,)
    weight: float

    def cost(self, dyn: Dynamics, rot, ang_vel, ang_acc) -> CostTerm:
        err = so3_log(rot @ dyn.base_rot.T)
        desired = ang_acc + self.kp * err + self.kd * (ang_vel - dyn.base_ang_vel_world)
        # For a free flyer the world angular acceleration is R times qdd[3:6].
        return CostTerm(dyn.base_rot, desired, self.weight, start=3)


@dataclasses.dataclass(frozen=True)
class SwingFootTask:
    """Foot position tracking for legs in swing (world frame)."""

    kp: float
    kd: float
    weight: float

    def cost(self, dyn: Dynamics, legs: np.ndarray, pos, vel, acc) -> CostTerm | None:
        if len(legs) == 0:
            return None
        desired = acc[legs] + self.kp * (pos[legs] - dyn.foot_pos[legs]) \
            + self.kd * (vel[legs] - dyn.foot_vel[legs])
        rows = dyn.foot_jac[legs].reshape(-1, NV)
        return CostTerm(rows, (desired - dyn.foot_drift[legs]).ravel(), self.weight)


@dataclasses.dataclass(frozen=True)
class PostureTask:
    """Joint posture regularisation toward a reference configuration."""

    kp: float
    kd: float
    weight: float

    def cost(self, dyn: Dynamics, joint_ref: np.ndarray) -> CostTerm:
        desired = self.kp * (joint_ref - dyn.q[7:]) - self.kd * dyn.v[6:]
        return CostTerm(None, desired, self.weight, start=6)


@dataclasses.dataclass(frozen=True)
class ForceTask:
    """Contact-force regularisation toward an even share of the weight."""

    weight: float

    def cost(self, nc: int, weight_n: float) -> CostTerm:
        target = np.zeros(3 * nc)
        target[2::3] = weight_n / max(nc, 1)
        return CostTerm(None, target, self.weight, start=NV)


@dataclasses.dataclass(frozen=True)
class AccelerationTask:
    """Small damping of all accelerations: keeps the QP strictly convex."""

    weight: float

    def cost(self) -> CostTerm:
        return CostTerm(None, np.zeros(NV), self.weight)


# Rows of the stacked tracking targets: COM, base orientation, the four feet, the joints.
COM_ROWS, ORIENTATION_ROWS = slice(0, 3), slice(3, 6)
FOOT_ROWS = slice(6, 6 + 3 * NUM_LEGS)
POSTURE_ROWS = slice(FOOT_ROWS.stop, FOOT_ROWS.stop + NUM_JOINTS)
_ZERO_3, _ZERO_J = np.zeros(3), np.zeros(NUM_JOINTS)
_ZEROS = np.zeros(POSTURE_ROWS.stop)
_NEG_ZERO_J, _NEG_ZEROS = np.full(NUM_JOINTS, -0.0), np.full(POSTURE_ROWS.stop, -0.0)


class TrackingTargets:
    """The targets of the COM, orientation, swing-foot (all four feet) and posture tasks in
    one (30,) vector: rows COM_ROWS, ORIENTATION_ROWS, FOOT_ROWS (leg-major) and POSTURE_ROWS.

    Every row is ``acc + kp (pos - x) + kd (vel - xd) - drift`` with its task's gains, which
    is each task's own PD law in the same order of operations: the orientation's position
    error is ``so3_log`` against a zero and it has no drift; the posture has ``-0.0`` for its
    reference velocity and acceleration (``-0.0 + a`` is ``a`` and ``kd (-0.0 - qd)`` is
    exactly ``-kd qd``). Evaluated as ``sum_i g_i (r_i - y_i)`` over four rows: ``(acc - 0)``,
    ``kp (pos - x)``, ``kd (vel - xd)``, ``(-0.0 - drift)``, added in that order.
    """

    def __init__(self, com: ComTask, orientation: BaseOrientationTask, swing: SwingFootTask,
                 posture: PostureTask):
        def row(com_gain, orientation_gain, swing_gain, posture_gain):
            return np.concatenate([com_gain, orientation_gain, np.full(3 * NUM_LEGS, swing_gain),
                                   np.full(NUM_JOINTS, posture_gain)])

        ones = np.ones(POSTURE_ROWS.stop)
        self.gains = np.stack([ones, row(com.kp, orientation.kp, swing.kp, posture.kp),
                               row(com.kd, orientation.kd, swing.kd, posture.kd), ones])

    def __call__(self, dyn: Dynamics, com_ref: tuple, orientation_ref: tuple,
                 feet_ref: tuple, joint_ref: np.ndarray) -> np.ndarray:
        """(30,) the targets; ``com_ref`` (pos, vel, acc), ``orientation_ref`` (rot, ang_vel,
        ang_acc), ``feet_ref`` (pos, vel, acc) each (4, 3), ``joint_ref`` (12,)."""
        rot, ang_vel, ang_acc = orientation_ref
        (com_pos, com_vel, com_acc), (foot_pos, foot_vel, foot_acc) = com_ref, feet_ref
        ref = np.concatenate([
            com_acc, ang_acc, foot_acc, _NEG_ZERO_J,
            com_pos, so3_log(rot @ dyn.base_rot.T), foot_pos, joint_ref,
            com_vel, ang_vel, foot_vel, _NEG_ZERO_J, _NEG_ZEROS], axis=None).reshape(4, -1)
        now = np.concatenate([
            _ZEROS,
            dyn.com, _ZERO_3, dyn.foot_pos, dyn.q[7:],
            dyn.com_vel, dyn.base_ang_vel_world, dyn.foot_vel, dyn.v[6:],
            dyn.com_drift, _ZERO_3, dyn.foot_drift, _ZERO_J], axis=None).reshape(4, -1)
        acc, pd_pos, pd_vel, neg_drift = self.gains * (ref - now)
        return acc + pd_pos + pd_vel + neg_drift
