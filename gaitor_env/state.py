"""`RobotState`: the one value that carries the robot's state between env and controllers.

MuJoCo and pinocchio store a floating base differently:

=============  ==========================  ==========================
quantity       MuJoCo (free joint)         pinocchio (free flyer)
=============  ==========================  ==========================
orientation    qpos[3:7] = (w, x, y, z)    q[3:7] = (x, y, z, w)
linear vel.    qvel[0:3], world frame      v[0:3], base frame
angular vel.   qvel[3:6], base frame       v[3:6], base frame
joints         the model's file order      the URDF's alphabetical order
=============  ==========================  ==========================

Every conversion between them goes through this module.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from gaitor_env import constants as C
from gaitor_env.rotations import quat_to_matrix


@dataclasses.dataclass(frozen=True)
class RobotState:
    """Floating-base state of ANYmal C in the project's conventions."""

    base_pos: np.ndarray  # (3,) [m], world frame
    base_quat: np.ndarray  # (4,) wxyz, base-to-world rotation
    base_lin_vel: np.ndarray  # (3,) [m/s], base frame
    base_ang_vel: np.ndarray  # (3,) [rad/s], base frame
    joint_pos: np.ndarray  # (12,) [rad], JOINT_NAMES order
    joint_vel: np.ndarray  # (12,) [rad/s], JOINT_NAMES order

    @property
    def base_rot(self) -> np.ndarray:
        """(3, 3) base-to-world rotation matrix."""
        return quat_to_matrix(self.base_quat)

    @classmethod
    def from_observation(cls, obs: dict) -> RobotState:
        """State carried by a ``GaitorPallet-v0`` observation."""
        return cls(*(np.asarray(obs[key], dtype=float) for key in (
            "base_pos", "base_quat", "base_lin_vel", "base_ang_vel", "joint_pos", "joint_vel")))

    def to_pinocchio(self) -> tuple[np.ndarray, np.ndarray]:
        """(q (19,), v (18,)) for a pinocchio model with a free-flyer root."""
        w, x, y, z = self.base_quat
        q = np.concatenate([self.base_pos, [x, y, z, w], self.joint_pos])
        v = np.concatenate([self.base_lin_vel, self.base_ang_vel, self.joint_vel])
        return q, v

    @classmethod
    def from_pinocchio(cls, q: np.ndarray, v: np.ndarray) -> RobotState:
        """Inverse of :meth:`to_pinocchio`."""
        x, y, z, w = q[3:7]
        return cls(q[:3].copy(), np.array([w, x, y, z]), v[:3].copy(), v[3:6].copy(),
                   q[7:].copy(), v[6:].copy())


@dataclasses.dataclass(frozen=True)
class MujocoLayout:
    """Where the project's quantities live in a compiled MuJoCo model of the robot."""

    free_qpos: int  # first qpos address of the free joint
    free_qvel: int  # first qvel address of the free joint
    joint_qpos: np.ndarray  # (12,) qpos addresses, JOINT_NAMES order
    joint_qvel: np.ndarray  # (12,) qvel addresses, JOINT_NAMES order
    actuators: np.ndarray  # (12,) actuator ids, JOINT_NAMES order
    foot_sites: np.ndarray  # (4,) site ids of FOOT_POINTS
    foot_sensor_adr: np.ndarray  # (4,) sensordata addresses of the foot contact sensors
    base_body: int

    @classmethod
    def of(cls, model: mujoco.MjModel) -> MujocoLayout:
        """Look every index up by name, so MuJoCo's own body order never matters."""
        joint = lambda name: model.joint(name)  # noqa: E731
        free = joint(C.FREE_JOINT)
        return cls(
            free_qpos=int(free.qposadr[0]),
            free_qvel=int(free.dofadr[0]),
            joint_qpos=np.array([joint(n).qposadr[0] for n in C.JOINT_NAMES]),
            joint_qvel=np.array([joint(n).dofadr[0] for n in C.JOINT_NAMES]),
            actuators=np.array([model.actuator(n).id for n in C.JOINT_NAMES]),
            foot_sites=np.array([model.site(n).id for n in C.FOOT_POINTS]),
            foot_sensor_adr=np.array([model.sensor(n).adr[0] for n in C.FOOT_GEOMS]),
            base_body=model.body(C.BASE_LINK).id,
        )

    def state(self, qpos: np.ndarray, qvel: np.ndarray) -> RobotState:
        """RobotState from MuJoCo's qpos/qvel."""
        p, v = self.free_qpos, self.free_qvel
        quat = qpos[p + 3:p + 7].copy()
        lin_world = qvel[v:v + 3]
        return RobotState(
            base_pos=qpos[p:p + 3].copy(),
            base_quat=quat,
            base_lin_vel=quat_to_matrix(quat).T @ lin_world,
            base_ang_vel=qvel[v + 3:v + 6].copy(),
            joint_pos=qpos[self.joint_qpos],
            joint_vel=qvel[self.joint_qvel],
        )

    def write(self, state: RobotState, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """Write ``state`` into MuJoCo's qpos/qvel in place (inverse of :meth:`state`)."""
        p, v = self.free_qpos, self.free_qvel
        quat = state.base_quat / np.linalg.norm(state.base_quat)
        qpos[p:p + 3] = state.base_pos
        qpos[p + 3:p + 7] = quat
        qvel[v:v + 3] = quat_to_matrix(quat) @ state.base_lin_vel
        qvel[v + 3:v + 6] = state.base_ang_vel
        qpos[self.joint_qpos] = state.joint_pos
        qvel[self.joint_qvel] = state.joint_vel
