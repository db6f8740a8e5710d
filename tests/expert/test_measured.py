import numpy as np
import pytest

from expert.kinematics import RobotModel
from expert.measured import Measured
from gaitor_env.rotations import roll_pitch_yaw


def test_measured_is_the_observations_robot_with_its_dynamics(make_env):
    env = make_env()
    obs, _ = env.reset(seed=0)
    model = RobotModel()
    measured = Measured.from_observation(obs, model)
    assert measured.contact.dtype == bool and measured.contact.shape == (4,)
    np.testing.assert_array_equal(measured.robot.base_pos, obs["base_pos"])
    assert measured.yaw == pytest.approx(float(roll_pitch_yaw(obs["base_quat"])[2]))
    np.testing.assert_array_equal(measured.feet, model.dynamics(measured.robot).foot_pos)
    assert measured.feet.shape == (4, 3) and (measured.feet[:, 2] < 0.1).all()  # on the ground
