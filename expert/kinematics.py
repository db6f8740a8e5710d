"""Rigid-body quantities of ANYmal C from pinocchio: what the WBC, the IK and the planners use.

All world-frame quantities are in pinocchio's LOCAL_WORLD_ALIGNED convention: expressed in
world axes, taken at the point concerned. Generalised velocities are pinocchio's (base twist
in the base frame, then the 12 joints in ``JOINT_NAMES`` order).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin

from gaitor_env import constants as C
from gaitor_env.robot import build_pinocchio_model
from gaitor_env.state import RobotState

_WORLD = pin.LOCAL_WORLD_ALIGNED
KNEE_JOINTS = np.array([3 * leg + 2 for leg in range(C.NUM_LEGS)])  # KFE indices in the joints
KNEE_BEND_SIGN = np.where(C.LEG_IS_FRONT, -1.0, 1.0)  # front knees bend with KFE < 0


@dataclasses.dataclass(frozen=True)
class Dynamics:
    """Everything the whole-body QP needs about the robot at one instant."""

    q: np.ndarray  # (19,) pinocchio configuration
    v: np.ndarray  # (18,) pinocchio velocity
    mass_matrix: np.ndarray  # (18, 18)
    nonlinear: np.ndarray  # (18,) Coriolis, centrifugal and gravity terms
    base_rot: np.ndarray  # (3, 3) base to world
    base_ang_vel_world: np.ndarray  # (3,) [rad/s]
    foot_pos: np.ndarray  # (4, 3) [m], world
    foot_vel: np.ndarray  # (4, 3) [m/s], world
    foot_jac: np.ndarray  # (4, 3, 18) linear Jacobians, world axes
    foot_drift: np.ndarray  # (4, 3) [m/s^2], J̇ v of each foot
    com: np.ndarray  # (3,) [m], world
    com_vel: np.ndarray  # (3,) [m/s]
    com_jac: np.ndarray  # (3, 18)
    com_drift: np.ndarray  # (3,) [m/s^2]


class RobotModel:
    """Pinocchio model of ANYmal C with the per-tick computations of the expert."""

    def __init__(self):
        self.model, self.feet = build_pinocchio_model()
        self.data = self.model.createData()
        self._ik_data = self.model.createData()
        self.mass = float(pin.computeTotalMass(self.model))
        self._zero_a = np.zeros(self.model.nv)
        self._lower = np.tril_indices(self.model.nv, -1)

    def dynamics(self, state: RobotState) -> Dynamics:
        """Mass matrix, nonlinear terms, foot and COM kinematics at ``state``."""
        m, d = self.model, self.data
        q, v = state.to_pinocchio()
        pin.computeAllTerms(m, d, q, v)  # M (upper triangle), nle, joint Jacobians, com, Jcom
        pin.updateFramePlacements(m, d)
        mass = d.M.copy()
        mass[self._lower] = mass.T[self._lower]
        jac = np.empty((C.NUM_LEGS, 3, m.nv))
        pos = np.empty((C.NUM_LEGS, 3))
        for i, f in enumerate(self.feet):
            jac[i] = pin.getFrameJacobian(m, d, f, _WORLD)[:3]
            pos[i] = d.oMf[f].translation
        com_jac = d.Jcom.copy()
        # Drift terms J̇ v: kinematics again with zero acceleration.
        pin.forwardKinematics(m, d, q, v, self._zero_a)
        drift = np.empty((C.NUM_LEGS, 3))
        for i, f in enumerate(self.feet):
            drift[i] = pin.getFrameClassicalAcceleration(m, d, f, _WORLD).linear
        pin.centerOfMass(m, d, q, v, self._zero_a, False)
        rot = state.base_rot
        return Dynamics(
            q=q, v=v, mass_matrix=mass, nonlinear=d.nle.copy(), base_rot=rot,
            base_ang_vel_world=rot @ state.base_ang_vel, foot_pos=pos, foot_vel=jac @ v,
            foot_jac=jac, foot_drift=drift, com=d.com[0].copy(), com_vel=d.vcom[0].copy(),
            com_jac=com_jac, com_drift=d.acom[0].copy())

    def foot_positions(self, base_pos: np.ndarray, base_rot: np.ndarray,
                       joint_pos: np.ndarray) -> np.ndarray:
        """(4, 3) [m] world foot positions for a base pose and joint angles."""
        d = self._ik_data
        pin.framesForwardKinematics(self.model, d, _configuration(base_pos, base_rot, joint_pos))
        return np.stack([d.oMf[f].translation for f in self.feet])

    def inverse_kinematics(self, base_pos: np.ndarray, base_rot: np.ndarray,
                           feet_world: np.ndarray, joint_guess: np.ndarray,
                           iterations: int = 1, damping: float = 1e-4,
                           min_knee_bend_rad: float = 0.25) -> np.ndarray:
        """Joint angles (12,) that put the feet at ``feet_world`` (4, 3) for a base pose.

        Damped Gauss-Newton on each leg from ``joint_guess``. Called every tick with the last
        answer as the guess, one iteration follows a smoothly moving target to a few microns;
        from a cold start use more. Knees stay bent by at least ``min_knee_bend_rad`` on their
        own side (front KFE < 0, hind KFE > 0): near a stretched leg the Newton step would
        otherwise jump to the mirrored knee.
        """
        m, d = self.model, self._ik_data
        joints = np.array(joint_guess, dtype=float)
        jac = np.empty((C.NUM_LEGS, 3, 3))
        err = np.empty((C.NUM_LEGS, 3))
        for _ in range(iterations):
            pin.computeJointJacobians(m, d, _configuration(base_pos, base_rot, joints))
            pin.updateFramePlacements(m, d)
            for i, f in enumerate(self.feet):
                err[i] = feet_world[i] - d.oMf[f].translation
                jac[i] = pin.getFrameJacobian(m, d, f, _WORLD)[:3, 6 + 3 * i: 9 + 3 * i]
            jt = np.swapaxes(jac, 1, 2)
            step = jt @ np.linalg.solve(jac @ jt + damping * np.eye(3), err[..., None])
            joints += step.reshape(C.NUM_JOINTS)
            bend = np.maximum(KNEE_BEND_SIGN * joints[KNEE_JOINTS], min_knee_bend_rad)
            joints[KNEE_JOINTS] = KNEE_BEND_SIGN * bend
        return joints


def _configuration(base_pos: np.ndarray, base_rot: np.ndarray, joint_pos: np.ndarray):
    quat = pin.Quaternion(base_rot)  # xyzw coefficients
    return np.concatenate([base_pos, quat.coeffs(), joint_pos])
