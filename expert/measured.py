"""What one observation tells the expert about the robot, in the forms its parts use."""

from __future__ import annotations

import dataclasses

import numpy as np

from expert.kinematics import Dynamics, RobotModel
from gaitor_env.rotations import roll_pitch_yaw
from gaitor_env.state import RobotState


@dataclasses.dataclass(frozen=True)
class Measured:
    """The robot at one tick, as the env's observation shows it."""

    robot: RobotState
    dyn: Dynamics  # rigid-body quantities at ``robot`` (world frame)
    yaw: float  # [rad] base yaw
    contact: np.ndarray  # (4,) bool measured foot contact

    @classmethod
    def from_observation(cls, obs: dict, model: RobotModel) -> Measured:
        """The robot of an env observation, with its dynamics from ``model``."""
        robot = RobotState.from_observation(obs)
        return cls(robot=robot, dyn=model.dynamics(robot),
                   yaw=float(roll_pitch_yaw(robot.base_quat)[2]),
                   contact=np.asarray(obs["foot_contact"], dtype=bool))

    @property
    def feet(self) -> np.ndarray:
        """(4, 3) [m] measured foot centres, world."""
        return self.dyn.foot_pos
