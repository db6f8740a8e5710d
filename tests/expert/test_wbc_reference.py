import numpy as np
import pytest

from expert.base_motion import BaseMotionConfig
from expert.gait_timing import GaitTiming
from expert.gaits import CRAWL, PACE, TROT
from expert.kinematics import RobotModel
from expert.legs import LegStates
from expert.measured import Measured
from expert.swing import SwingConfig
from expert.wbc import WBCConfig
from expert.wbc_reference import WBCReferenceBuilder
from gaitor_env import constants as C
from gaitor_env.state import RobotState

DELAY_S, UNLOAD_S, RADIUS_M = 0.4, 0.06, 0.03
COMMAND = np.array([0.3, 0.0, 0.0, 1.0, 2.0])


@pytest.fixture(scope="module")
def robot():
    return RobotModel()


def standing(robot):
    state = RobotState(np.array([0.0, 0.0, 0.55]), np.array([1.0, 0, 0, 0]), np.zeros(3),
                       np.zeros(3), C.NOMINAL_JOINT_POS.copy(), np.zeros(12))
    return Measured(state, robot.dynamics(state), 0.0, np.ones(4, dtype=bool))


def parts(robot, measured):
    builder = WBCReferenceBuilder(robot, BaseMotionConfig(), DELAY_S, UNLOAD_S, WBCConfig(),
                                  RADIUS_M)
    builder.reset(measured.robot, measured.yaw, measured.feet)
    legs = LegStates(0.55, RADIUS_M, SwingConfig())
    legs.reset(measured.feet)
    return builder, legs


def timing(gait, elapsed_s):
    return GaitTiming(gait=gait, phase=0.0, period_s=0.5, elapsed_s=elapsed_s,
                      start_delay_s=DELAY_S, schedule=np.ones(4, dtype=bool))


def test_standing_reference_holds_the_feet_with_full_load(robot):
    measured = standing(robot)
    builder, legs = parts(robot, measured)
    ref = builder.update(measured, COMMAND, timing(TROT, 0.0025), legs).reference
    np.testing.assert_array_equal(ref.stance, [True] * 4)
    np.testing.assert_array_equal(ref.foot_pos, measured.feet)
    np.testing.assert_array_equal(ref.foot_vel, 0.0)
    assert ref.max_normal_force is None  # the first lift-off is 0.3975 s away
    assert not ref.com_xy_stiff and ref.friction_coefficient == TROT.friction_coefficient
    assert ref.joint_pos is builder.joint_pos  # the next tick's inverse-kinematics guess
    # The planned base sinks toward TROT's base height (below the 0.55 m it stands at): the
    # IK bends every knee further, the legs stay upright.
    knees = ref.joint_pos.reshape(4, 3)[:, 2]
    assert (np.abs(knees) > 0.9).all() and np.abs(ref.joint_pos.reshape(4, 3)[:, 0]).max() < 1e-3
    assert ref.com_pos[2] < measured.dyn.com[2] - 0.01
    crawl = builder.update(measured, COMMAND, timing(CRAWL, 0.005), legs).reference
    assert crawl.com_xy_stiff


def test_feet_unload_over_the_last_unload_s_before_the_first_lift_off(robot):
    measured = standing(robot)
    builder, legs = parts(robot, measured)
    caps = builder.update(measured, COMMAND, timing(TROT, DELAY_S - 0.02), legs).reference
    wbc = WBCConfig()
    ramp = wbc.min_normal_force_n + (wbc.max_normal_force_n - wbc.min_normal_force_n) / 3
    # TROT's LH and RF lift off first, 0.02 s from now: a third of the way down the ramp
    np.testing.assert_allclose(caps.max_normal_force,
                               [wbc.max_normal_force_n, ramp, ramp, wbc.max_normal_force_n])


def test_footstep_state_carries_the_last_planned_sway(robot):
    measured = standing(robot)
    builder, legs = parts(robot, measured)
    before = builder.footstep_state(measured, timing(PACE, 0.2))
    np.testing.assert_array_equal(before.sway_offset, 0.0)
    builder.update(measured, COMMAND, timing(PACE, 0.2), legs)  # half way through the pre-sway
    after = builder.footstep_state(measured, timing(PACE, 0.2))
    assert np.abs(after.sway_offset).max() > 1e-3 and np.abs(after.sway_velocity).max() > 0.01
    assert after.sway_offset is builder.sway[0] and after.sway_velocity is builder.sway[1]
    assert after.gait is PACE and after.period_s == 0.5 and after.foot_radius_m == RADIUS_M


def test_vertical_feedforward_adds_to_the_planned_com_acceleration_only(robot):
    measured = standing(robot)
    plain, legs = parts(robot, measured)
    fed, fed_legs = parts(robot, measured)
    a = plain.update(measured, COMMAND, timing(TROT, 0.0025), legs).reference
    b = fed.update(measured, COMMAND, timing(TROT, 0.0025), fed_legs,
                   vertical_feedforward_mps2=0.6).reference
    np.testing.assert_allclose(b.com_acc - a.com_acc, [0.0, 0.0, 0.6])
    np.testing.assert_array_equal(b.com_pos, a.com_pos)
    np.testing.assert_array_equal(b.joint_pos, a.joint_pos)
