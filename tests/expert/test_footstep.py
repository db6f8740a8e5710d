import numpy as np
import pytest

from expert.footstep import (
    FootstepState,
    HeuristicFootstepPlanner,
    nominal_footholds,
    travel_direction,
)
from expert.gaits import TROT
from gaitor_env import constants as C
from gaitor_env.height_map import HeightMap, HeightMapSensor
from gaitor_env.state import RobotState
from gaitor_env.terrain import Pallet, TerrainSpec


def state(vx=0.0, phase=0.25):
    robot = RobotState(np.array([0.0, 0.0, 0.5]), np.array([1.0, 0, 0, 0]), np.array([vx, 0, 0]),
                       np.zeros(3), C.NOMINAL_JOINT_POS.copy(), np.zeros(12))
    feet = np.array([[0.45, 0.3, 0.03], [-0.45, 0.3, 0.03], [0.45, -0.3, 0.03],
                     [-0.45, -0.3, 0.03]])
    return FootstepState(robot, 0.0, feet, TROT, phase, 0.72, 0.03, 0.5)


def sensed(terrain):
    heights = HeightMapSensor().measure(terrain, np.zeros(2), 0.0)
    return HeightMap(heights, np.zeros(2), 0.0)


def test_standing_on_flat_ground_steps_under_the_hips():
    planner = HeuristicFootstepPlanner()
    footholds = planner.plan(state(), np.array([0, 0, 0, 1, 1 / 0.72]), sensed(TerrainSpec.flat()))
    np.testing.assert_allclose(footholds[:, :2], [[0.45, 0.3], [-0.45, 0.3], [0.45, -0.3],
                                                  [-0.45, -0.3]], atol=1e-9)
    np.testing.assert_allclose(footholds[:, 2], 0.03)


def test_raibert_feedback_direction():
    command = np.array([0.5, 0, 0, 1, 1 / 0.72])
    on_speed = nominal_footholds(state(vx=0.5), command)
    too_slow = nominal_footholds(state(vx=0.2), command)
    # Slower than commanded: feet land further back (relative to where the base will be).
    t_td = TROT.time_to_touchdown(0.25, 0.72)
    back = (too_slow[:, 0] - 0.2 * t_td) - (on_speed[:, 0] - 0.5 * t_td)
    assert (back < 0).all()
    assert travel_direction(0.3, np.array([0.0, 0.2, 0, 0, 1])) == pytest.approx(0.3 + np.pi / 2)


def test_footholds_keep_a_margin_from_pallet_edges():
    # A pallet edge at x = 0.46, right where the front feet would step.
    terrain = TerrainSpec(pallets=(Pallet((1.06, 0.0), (1.2, 2.0), 0.1),), goal_x=3.0,
                          start=(-1.0, 0.0, 0.0))  # the robot under test stands at x = 0
    planner = HeuristicFootstepPlanner()
    footholds = planner.plan(state(), np.array([0, 0, 0, 1, 1 / 0.72]), sensed(terrain))
    front = footholds[C.LEG_IS_FRONT]
    clearance = terrain.edge_distance(front[:, :2])
    assert (clearance >= planner.config.edge_margin_m - 0.02).all()
    # Each foothold's height is the sensed terrain under it plus the foot radius.
    np.testing.assert_allclose(front[:, 2], terrain.height_at(front[:, :2]) + 0.03, atol=0.005)


def test_plain_callable_and_height_map_agree_on_flat_spots():
    terrain = TerrainSpec(pallets=(Pallet((1.06, 0.0), (1.2, 2.0), 0.1),), goal_x=3.0,
                          start=(-1.0, 0.0, 0.0))  # the robot under test stands at x = 0
    hmap = sensed(terrain)
    planner = HeuristicFootstepPlanner()
    command = np.array([0, 0, 0, 1, 1 / 0.72])
    a = planner.plan(state(), command, hmap)
    b = planner.plan(state(), command, lambda xy: hmap.height_at(xy))
    assert terrain.edge_distance(b[:, :2]).min() >= planner.config.edge_margin_m - 0.02
    np.testing.assert_allclose(a[~C.LEG_IS_FRONT], b[~C.LEG_IS_FRONT])


def test_acceptable_footholds_are_flat_and_within_reach():
    # The same pallet edge at x = 0.46: a front foot on it is refused, one 10 cm before it or
    # on the pallet is taken, and one a metre ahead is out of reach.
    terrain = TerrainSpec(pallets=(Pallet((1.06, 0.0), (1.2, 2.0), 0.1),), goal_x=3.0,
                          start=(-1.0, 0.0, 0.0))
    planner = HeuristicFootstepPlanner()
    xs = np.array([0.46, 0.36, 0.58, 1.45])
    candidates = np.zeros((C.NUM_LEGS, len(xs), 2))
    candidates[:, :, 0], candidates[:, :, 1] = xs, 0.3  # every leg gets the same candidates
    ok = planner.acceptable(candidates, state(), np.array([0, 0, 0, 1, 1 / 0.72]),
                            sensed(terrain))
    assert ok[0].tolist() == [False, True, True, False]  # LF


def test_neutral_points_are_the_array_formula_to_the_bit():
    """neutral_points on floats gives the batched formula (rot2d, einsum) exactly."""
    import dataclasses

    from expert.footstep import neutral_points, nominal_foot_xy
    from gaitor_env.rotations import rot2d

    rng = np.random.default_rng(0)
    for _ in range(100):
        base = state(vx=rng.uniform(0, 0.6), phase=rng.uniform(0, 1))
        robot = dataclasses.replace(base.robot, base_pos=rng.normal(0, 1, 3),
                                    base_lin_vel=rng.normal(0, 0.3, 3))
        s = dataclasses.replace(base, robot=robot, yaw=rng.uniform(-3, 3),
                                sway_velocity=rng.normal(0, 0.1, 2),
                                sway_offset=rng.normal(0, 0.05, 2))
        command = np.array([*rng.normal(0, 0.4, 3), 1.0, 1 / 0.72])
        t_td = s.time_to_touchdown()
        rot = rot2d(np.array(s.yaw))
        mean_vel = rot @ s.robot.base_lin_vel[:2] - s.sway_velocity
        at_td = (s.robot.base_pos[:2] - s.sway_offset + mean_vel * t_td[:, None]
                 + np.einsum("kij,kj->ki", rot2d(s.yaw + command[2] * t_td),
                             nominal_foot_xy(s.gait)))
        got_td, got_lo = neutral_points(s, command)
        np.testing.assert_array_equal(got_td, at_td)
        np.testing.assert_array_equal(got_lo, at_td + (rot @ command[:2]) * s.stance_duration_s)


def test_looking_at_the_cheapest_candidates_first_finds_the_full_searchs_footholds():
    """The search's first look at a few candidates changes nothing: the same footholds and
    heights as the search over all of them, over pallet edges where it looks further."""
    terrain = TerrainSpec(pallets=(Pallet((0.55, 0.1), (0.5, 0.7), 0.1, yaw=0.4),
                                   Pallet((-0.6, -0.35), (0.4, 0.5), 0.05)), goal_x=3.0,
                          start=(-2.0, 0.0, 0.0))
    hmap = sensed(terrain)
    quick, full = HeuristicFootstepPlanner(), HeuristicFootstepPlanner()
    full.FIRST_LOOK = len(full._offsets)
    rng = np.random.default_rng(0)
    further = 0
    for _ in range(60):
        nominal = np.array([[0.45, 0.3], [-0.45, 0.3], [0.45, -0.3], [-0.45, -0.3]]) + \
            rng.uniform(-0.25, 0.25, (4, 2))
        direction = rng.uniform(-0.5, 0.5)
        for reach in (None, lambda c: np.abs(c[..., 1]) < 0.34):
            got = quick._flat_nearest(nominal, direction, hmap, reach)
            want = full._flat_nearest(nominal, direction, hmap, reach)
            np.testing.assert_array_equal(got[0], want[0])
            np.testing.assert_array_equal(got[1], want[1])
            np.testing.assert_array_equal(got[1], hmap.height_at(got[0]))
            moved = np.linalg.norm(got[0] - nominal, axis=1)
            further += int(moved.max() > 0.1)  # beyond the first look's offsets
    assert further > 5
