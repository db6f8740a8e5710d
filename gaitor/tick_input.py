"""What one tick of :class:`gaitor.policy.GaitorPolicy` reads of its observation."""

from __future__ import annotations

import dataclasses

import numpy as np

from expert.kinematics import Dynamics, RobotModel
from expert.measured import Measured
from gaitor.state import instant_features_of
from gaitor_env.height_map import HeightMap, HeightMapCache
from gaitor_env.rotations import quat_to_matrix
from gaitor_env.state import RobotState


@dataclasses.dataclass(frozen=True)
class TickInput:
    """One observation, as the parts of the policy read it."""

    robot: RobotState  # the measured floating-base state
    rot: np.ndarray  # (3, 3) base to world
    dyn: Dynamics  # the robot's kinematics and dynamics at ``robot`` (world frame)
    yaw: float  # [rad] base yaw
    instant: np.ndarray  # (56,) float32 the instantaneous part of x_k
    command: np.ndarray  # (5,) float32 (v_x, v_y [m/s], yaw rate [rad/s], gait label, cadence [Hz])
    gait: np.float32  # the gait label clipped to [-1, 1]
    height_map: HeightMap  # the latest scan

    @classmethod
    def from_observation(cls, obs: dict, model: RobotModel, maps: HeightMapCache) -> TickInput:
        """Read a ``GaitorPallet-v0`` observation; ``model`` gives the dynamics, ``maps`` the
        height map (rebuilt only when a new scan arrives)."""
        measured = Measured.from_observation(obs, model)
        robot = measured.robot
        command = np.asarray(obs["command"], dtype=np.float32)
        rot = quat_to_matrix(robot.base_quat)
        label = float(command[3])  # clipped to [-1, 1] on plain floats (NaN stays NaN)
        return cls(robot=robot, rot=rot, dyn=measured.dyn, yaw=measured.yaw,
                   instant=instant_features_of(obs, rot), command=command,
                   gait=np.float32(min(max(label, -1.0), 1.0)), height_map=maps.get(obs))


__all__ = ["TickInput"]
