"""The WBC reference from the decoded motion (gaitor.reference)."""

import dataclasses

import numpy as np
import pytest

from expert.gaits import TROT
from expert.kinematics import RobotModel
from gaitor.policy_config import GaitorPolicyConfig
from gaitor.reference import ReferenceBuilder, parabola_fit, roll_matrix
from gaitor.runtime import DECODED_STEPS, DecodedMotion
from gaitor.state import STATE_DIM, STATE_SLICES
from gaitor.tick_input import TickInput
from gaitor_env.constants import CONTROL_DT_S as DT
from gaitor_env.constants import NOMINAL_JOINT_POS
from gaitor_env.height_map import HeightMap, HeightMapConfig
from gaitor_env.robot import urdf_facts
from gaitor_env.rotations import rot2d, so3_exp
from gaitor_env.state import RobotState

R = urdf_facts().foot_radius_m
COMMAND = (0.3, 0.1, 0.2, 1.0, 1.25)  # v_x, v_y [m/s], yaw rate [rad/s], trot, cadence [Hz]


@pytest.fixture(scope="module")
def model():
    return RobotModel()


def tick_input(model, heights=None):
    robot = RobotState(np.array([0.0, 0.0, 0.6]), np.array([1.0, 0, 0, 0]), np.zeros(3),
                       np.zeros(3), NOMINAL_JOINT_POS.copy(), np.zeros(12))
    heights = np.zeros(HeightMapConfig().shape) if heights is None else heights
    return TickInput(robot=robot, rot=np.eye(3), dyn=model.dynamics(robot), yaw=0.0,
                     instant=np.zeros(56, np.float32),
                     command=np.asarray(COMMAND, dtype=np.float32), gait=np.float32(1.0),
                     height_map=HeightMap(heights, np.zeros(2), 0.0))


def standing_motion(tick, contacts):
    """The decoded feet where they are now (base frame) at every decoded tick."""
    feet_base = (tick.dyn.foot_pos - tick.robot.base_pos).astype(np.float32)
    return DecodedMotion(np.zeros(STATE_DIM, np.float32),
                         np.tile(feet_base, (DECODED_STEPS, 1, 1)), contacts)


def test_parabola_fit_is_exact_on_a_parabola():
    t = np.arange(1, 9) * DT
    samples = 0.3 + 1.5 * t - 4.0 * t ** 2  # position [m] at ticks 1..8 ahead
    pos, vel, acc = parabola_fit(8).astype(float) @ samples
    assert pos == pytest.approx(0.3 + 1.5 * DT - 4.0 * DT ** 2, abs=1e-6)
    assert vel == pytest.approx(1.5 - 8.0 * DT, abs=1e-3)
    assert acc == pytest.approx(-8.0, rel=1e-2)


def test_references_from_outside_the_decoder(model):
    """The base velocity is the command's, the height the gait's over the loaded feet, the
    yaw the integral of the yaw rate; the feet move on with the base."""
    builder, tick = ReferenceBuilder(GaitorPolicyConfig(), R), tick_input(model)
    builder.reset(tick)
    assert builder.yaw == 0.0
    assert builder.support.terrain_z == pytest.approx(tick.dyn.foot_pos[:, 2].mean() - R)
    contacts = np.full((20, 4), 0.9)
    motion = standing_motion(tick, contacts)
    ref, stance = builder.build(tick, motion, tick.dyn.foot_pos)
    assert stance.all() and ref.max_normal_force is None  # no foot lifts within 40 ms
    np.testing.assert_allclose(ref.com_vel, [0.3, 0.1, 0.0], atol=1e-6)
    base_z = tick.dyn.foot_pos[:, 2].mean() - R + TROT.base_height_m
    np.testing.assert_allclose(ref.com_pos, [0, 0, base_z] + (tick.dyn.com - [0, 0, 0.6]))
    np.testing.assert_allclose(ref.base_rot, np.eye(3), atol=1e-9)
    feet_now = tick.dyn.foot_pos + [0, 0, base_z - 0.6]  # the feet under the reference base
    np.testing.assert_allclose(ref.foot_pos, feet_now, atol=1e-5)
    np.testing.assert_allclose(ref.foot_vel, np.tile([0.3, 0.1, 0.0], (4, 1)), atol=1e-3)
    np.testing.assert_allclose(ref.foot_acc, 0.0, atol=0.5)
    np.testing.assert_array_equal(ref.joint_pos, motion.state[STATE_SLICES["q"]])
    assert ref.friction_coefficient == TROT.friction_coefficient
    builder.advance(0.2)
    assert builder.yaw == pytest.approx(0.2 * DT)
    ref, _ = builder.build(tick, motion, tick.dyn.foot_pos)
    np.testing.assert_allclose(ref.com_vel[:2], rot2d(np.array(0.2 * DT)) @ [0.3, 0.1])


def test_a_foot_about_to_lift_hands_its_load_over(model):
    builder, tick = ReferenceBuilder(GaitorPolicyConfig(), R), tick_input(model)
    builder.reset(tick)
    contacts = np.full((20, 4), 0.9)
    contacts[3:, 0] = 0.1  # LF lifts in 3 ticks (7.5 ms, within unload_s)
    ref, stance = builder.build(tick, standing_motion(tick, contacts), tick.dyn.foot_pos)
    assert stance.all()
    caps = ref.max_normal_force
    assert caps is not None and caps[0] < caps[1] and caps[1] == caps[2] == caps[3]


def test_a_swing_foot_before_a_riser_is_held_and_lifted(model):
    """The riser guard acts on the reference: LF in swing below a 12 cm step just ahead,
    its foothold on top, keeps its place and is lifted over the top."""
    heights = np.where(HeightMapConfig().local_points()[..., 0] > 0.5, 0.12, 0.0)
    builder, tick = ReferenceBuilder(GaitorPolicyConfig(), R), tick_input(model, heights)
    builder.reset(tick)
    contacts = np.full((20, 4), 0.9)
    contacts[:, 0] = 0.1  # LF in swing
    footholds = tick.dyn.foot_pos.copy()
    footholds[0] = [0.65, footholds[0, 1], 0.12 + R]
    ref, stance = builder.build(tick, standing_motion(tick, contacts), footholds)
    assert stance.tolist() == [False, True, True, True]
    np.testing.assert_allclose(ref.foot_pos[0, :2], tick.dyn.foot_pos[0, :2])
    assert ref.foot_pos[0, 2] == pytest.approx(0.12 + R + GaitorPolicyConfig().riser_clearance_m)
    np.testing.assert_allclose(ref.foot_vel[0, :2], 0.0)
    free = ReferenceBuilder(GaitorPolicyConfig(riser_clearance_m=0.0), R)
    free.reset(tick)
    ref, _ = free.build(tick, standing_motion(tick, contacts), footholds)
    assert ref.foot_pos[0, 2] < 0.12  # without the guard it stays where decoded


def test_the_landing_guard_acts_only_where_feet_stand_on_different_heights(model):
    """LF in swing, decoded 10 cm up and predicted to land in 5 ticks. On flat ground (feet
    and footholds at one height) its reference stays where decoded; with RH's next foothold
    on a 12 cm pallet it is brought down under the landing ceiling."""
    cfg = GaitorPolicyConfig()
    contacts = np.full((20, 4), 0.9)
    contacts[:5, 0] = 0.1  # LF lands in 5 ticks
    heights = np.where(HeightMapConfig().local_points()[..., 0] < -0.6, 0.12, 0.0)
    refs = {}
    off = dataclasses.replace(cfg, landing_speed_mps=0.0)
    for name, grid, config in (("flat", None, cfg), ("pallet", heights, cfg),
                               ("unguarded", None, off)):
        builder, tick = ReferenceBuilder(config, R), tick_input(model, grid)
        builder.reset(tick)
        motion = standing_motion(tick, contacts)
        motion.feet[:, 0, 2] += 0.10
        footholds = tick.dyn.foot_pos.copy()
        footholds[:, 2] = R
        if name == "pallet":
            footholds[3] = [-0.7, footholds[3, 1], 0.12 + R]
        refs[name], _ = builder.build(tick, motion, footholds)
    decoded_z = refs["unguarded"].foot_pos[0, 2]
    np.testing.assert_array_equal(refs["flat"].foot_pos, refs["unguarded"].foot_pos)
    ceiling = R - cfg.landing_depth_m + cfg.landing_speed_mps * 5 * DT
    assert decoded_z > ceiling + 0.05
    assert refs["pallet"].foot_pos[0, 2] == pytest.approx(ceiling, abs=1e-6)
    assert refs["pallet"].foot_vel[0, 2] <= -cfg.landing_speed_mps


def test_roll_matrix_is_so3_exp_of_the_roll_bit_for_bit():
    """The reference's roll rotation is the floats of so3_exp([roll, 0, 0]), entry for entry,
    through its small-angle branch too (the WBC sees the same base reference)."""
    rng = np.random.default_rng(0)
    rolls = np.concatenate([rng.uniform(-0.8, 0.8, 3000), rng.uniform(-2e-8, 2e-8, 200),
                            [0.0, -0.0, 1e-8, -1e-8, 3.0, -3.1]])
    for roll in rolls:
        assert roll_matrix(float(roll)).tobytes() == so3_exp(np.array([roll, 0, 0])).tobytes()
    np.testing.assert_allclose(roll_matrix(0.3), [[1, 0, 0], [0, np.cos(0.3), -np.sin(0.3)],
                                                  [0, np.sin(0.3), np.cos(0.3)]], atol=1e-15)
