"""Tasks of the whole-body QP. Each returns a cost term ``weight * |A x - b|^2``.

The decision variable is ``x = [qdd (18), f (3 nc)]``: pinocchio generalised accelerations
(base twist derivative in the base frame, then joints) and the world-frame contact forces of
the ``nc`` stance feet. Task-space references are turned into desired accelerations by PD laws
whose gains each task carries.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from expert.kinematics import Dynamics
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
