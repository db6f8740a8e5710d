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
_ACCELERATION = pin.KinematicLevel.ACCELERATION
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
        nv = self.model.nv
        row, col = np.indices((nv, nv))
        # Flat index of each entry of the symmetric mass matrix in the transpose of pinocchio's
        # (column-major) upper triangle.
        self._symmetric = np.where(row <= col, col * nv + row, row * nv + col)
        leg, row, col = np.indices((C.NUM_LEGS, 3, 3))
        # Flat index into the (4, 6, 18) frame Jacobians of each foot's linear rows on its
        # own leg's joints.
        self._leg_blocks = (leg * 6 + row) * nv + 6 + 3 * leg + col
        self._eye3 = np.eye(3)

    def dynamics(self, state: RobotState) -> Dynamics:
        """Mass matrix, nonlinear terms, foot and COM kinematics at ``state``.

        One pinocchio pass: ``computeAllTerms`` leaves the spatial accelerations of zero joint
        acceleration in its data, so the drift terms J̇ v of the feet and of the COM are read
        from the same pass.
        """
        m, d, feet = self.model, self.data, self.feet
        q, v = state.to_pinocchio()
        pin.computeAllTerms(m, d, q, v)  # M (upper triangle), nle, joint Jacobians, com, Jcom
        # getFrameJacobian also places its frame (d.oMf), which the positions read.
        jac = np.array([pin.getFrameJacobian(m, d, f, _WORLD)[:3] for f in feet])  # (4, 3, 18)
        placements = d.oMf
        pos = np.array([placements[f].translation for f in feet])
        drift = np.array([pin.getFrameClassicalAcceleration(m, d, f, _WORLD).linear
                          for f in feet])
        com_jac = d.Jcom.copy()
        pin.centerOfMass(m, d, _ACCELERATION, False)  # from the same pass
        rot = state.base_rot
        return Dynamics(
            q=q, v=v, mass_matrix=np.take(d.M.T, self._symmetric), nonlinear=d.nle.copy(),
            base_rot=rot, base_ang_vel_world=rot @ state.base_ang_vel, foot_pos=pos,
            foot_vel=jac @ v, foot_jac=jac, foot_drift=drift, com=d.com[0].copy(),
            com_vel=d.vcom[0].copy(), com_jac=com_jac, com_drift=d.acom[0].copy())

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
        m, d, feet = self.model, self._ik_data, self.feet
        config = _configuration(base_pos, base_rot, joint_guess)
        joints = config[7:]  # a view: the steps move the configuration too
        for _ in range(iterations):
            pin.computeJointJacobians(m, d, config)
            # getFrameJacobian also places its frame (d.oMf), which the errors read.
            frame_jacs = np.array([pin.getFrameJacobian(m, d, f, _WORLD) for f in feet])
            placements = d.oMf
            err = feet_world - np.array([placements[f].translation for f in feet])  # (4, 3)
            jac = frame_jacs.take(self._leg_blocks)  # (4, 3, 3): each foot on its own joints
            jt = np.swapaxes(jac, 1, 2)
            step = jt @ np.linalg.solve(jac @ jt + damping * self._eye3, err[..., None])
            joints += step.reshape(C.NUM_JOINTS)
            bend = np.maximum(KNEE_BEND_SIGN * joints[KNEE_JOINTS], min_knee_bend_rad)
            joints[KNEE_JOINTS] = KNEE_BEND_SIGN * bend
        return joints


def _configuration(base_pos: np.ndarray, base_rot: np.ndarray, joint_pos: np.ndarray):
    quat = pin.Quaternion(base_rot)  # xyzw coefficients
    return np.concatenate([base_pos, quat.coeffs(), joint_pos])
