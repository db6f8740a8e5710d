"""RobotModel's one pinocchio pass: the drift terms and the COM acceleration it reads from
computeAllTerms are those of a second pass with zero joint acceleration, bit for bit; every
call gives arrays of its own."""

import numpy as np
import pinocchio as pin
import pytest

from expert.kinematics import Dynamics, RobotModel
from gaitor_env.state import RobotState


@pytest.fixture(scope="module")
def robot():
    return RobotModel()


def random_states(robot, rng, count=25):
    for _ in range(count):
        q = pin.randomConfiguration(robot.model, -np.ones(19), np.ones(19))
        q[:3] = rng.normal(size=3)
        yield RobotState.from_pinocchio(q, 3.0 * rng.normal(size=18))


def test_drifts_are_those_of_a_zero_acceleration_pass(robot, rng):
    m, d = robot.model, robot.model.createData()
    zero = np.zeros(m.nv)
    for state in random_states(robot, rng):
        dyn = robot.dynamics(state)
        q, v = state.to_pinocchio()
        pin.forwardKinematics(m, d, q, v, zero)
        drift = [pin.getFrameClassicalAcceleration(m, d, f, pin.LOCAL_WORLD_ALIGNED).linear
                 for f in robot.feet]
        pin.centerOfMass(m, d, q, v, zero, False)
        assert np.abs(dyn.foot_drift).max() > 0.1  # the velocities make them non-trivial
        np.testing.assert_array_equal(dyn.foot_drift, drift)
        np.testing.assert_array_equal(dyn.com_drift, d.acom[0])
        np.testing.assert_array_equal(dyn.com, d.com[0])
        np.testing.assert_array_equal(dyn.com_vel, d.vcom[0])


def test_mass_matrix_is_pinocchios_upper_triangle_made_symmetric(robot, rng):
    m, d = robot.model, robot.model.createData()
    for state in random_states(robot, rng, 5):
        dyn = robot.dynamics(state)
        pin.computeAllTerms(m, d, *state.to_pinocchio())
        upper = np.triu(d.M)
        np.testing.assert_allclose(upper, np.triu(pin.crba(m, d, state.to_pinocchio()[0])),
                                   rtol=0, atol=1e-12)
        np.testing.assert_array_equal(np.triu(dyn.mass_matrix), upper)
        np.testing.assert_array_equal(dyn.mass_matrix, dyn.mass_matrix.T)


def test_each_call_gives_arrays_of_its_own(robot, rng):
    first, second = (robot.dynamics(s) for s in random_states(robot, rng, 2))
    for field in Dynamics.__dataclass_fields__:
        assert not np.shares_memory(getattr(first, field), getattr(second, field)), field
    assert not np.array_equal(first.foot_jac, second.foot_jac)


def test_inverse_kinematics_gives_a_new_array_and_leaves_its_guess(robot):
    base, rot = np.array([0.0, 0.0, 0.5]), np.eye(3)
    guess = np.array([0.1, 0.7, -1.2, -0.1, -0.7, 1.2, 0.1, 0.7, -1.2, -0.1, -0.7, 1.2])
    kept = guess.copy()
    target = robot.foot_positions(base, rot, guess + 0.05)
    joints = robot.inverse_kinematics(base, rot, target, guess)
    np.testing.assert_array_equal(guess, kept)
    assert not np.shares_memory(joints, guess)
    assert np.abs(joints - guess).max() > 0.01
