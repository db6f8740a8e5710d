"""The heuristic planner's foothold search on hand-made terrain: the cheapest flat candidate,
within reach, along the direction of travel, at the flatness tolerance, and never the bottom
of a crack when nothing is flat."""

import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import pytest

from expert.footstep import (
    FootstepState,
    HeuristicFootstepPlanner,
    HeuristicPlannerConfig,
    neutral_points,
    nominal_footholds,
    travel_direction,
)
from gaitor_env.state import RobotState

NOMINAL = np.array([[0.0, 0.0], [1.0, 0.5], [2.0, -0.5], [3.0, 1.0]])


def flat(points):
    return np.full(points.shape[:-1], 0.3)


def away_from_nominal(candidates):
    """Reach that leaves out a band of +-5 cm across the direction of travel (x)."""
    return np.abs(candidates[..., 0] - NOMINAL[:, None, 0]) > 0.05


def test_on_flat_ground_the_nominal_footholds_are_kept():
    np.testing.assert_allclose(HeuristicFootstepPlanner().flat_nearest(NOMINAL, 0.0, flat),
                               NOMINAL, atol=1e-12)


@pytest.mark.parametrize("direction, step", [(0.0, (0.06, 0.0)), (np.pi / 2, (0.0, 0.06))])
def test_out_of_reach_the_cheapest_reachable_spot_is_ahead(direction, step):
    """Stepping 6 cm ahead costs less than 6 cm behind (behind_cost 1.5)."""
    def reach(candidates):
        axis = 0 if direction == 0.0 else 1
        return np.abs(candidates[..., axis] - NOMINAL[:, None, axis]) > 0.05

    xy = HeuristicFootstepPlanner().flat_nearest(NOMINAL, direction, flat, reach)
    np.testing.assert_allclose(xy, NOMINAL + step, atol=1e-12)


def test_a_disk_that_spans_exactly_the_flatness_tolerance_is_flat():
    """A 2^-7 m step 5 cm ahead of each nominal foothold on ground 0.5 m up: its 7 cm disk
    spans exactly the tolerance (binary fractions: no rounding), which is accepted."""
    def step(points):
        return 0.5 + np.where(points[..., 0] > NOMINAL[:, None, None, 0] + 0.05, 2**-7, 0.0)

    planner = HeuristicFootstepPlanner(HeuristicPlannerConfig(flatness_tol_m=2**-7))
    np.testing.assert_allclose(planner.flat_nearest(NOMINAL, 0.0, step), NOMINAL, atol=1e-12)


def test_where_nothing_is_flat_the_foothold_is_not_the_bottom_of_a_crack():
    """A V-groove (20 % sides) across the direction of travel under each nominal foothold: no
    disk is flat; the groove's bottom spans least (1.4 cm) but is a crack, and so are the
    spots 3 and 6 cm up its side; 9 cm ahead is the cheapest spot that is not."""
    planner = HeuristicFootstepPlanner()

    def groove(points):
        return 0.5 + 0.2 * np.abs(points[..., 0] - NOMINAL[:, None, None, 0])

    np.testing.assert_allclose(planner.flat_nearest(NOMINAL, 0.0, groove),
                               NOMINAL + [0.09, 0.0], atol=1e-12)
    reached = planner.flat_nearest(NOMINAL, 0.0, groove, away_from_nominal)
    np.testing.assert_allclose(reached, NOMINAL + [0.09, 0.0], atol=1e-12)


GAIT = SimpleNamespace(time_to_touchdown=lambda phase, period: np.array([0.1, 0.2, 0.3, 0.4]),
                       duty_factor=0.5, foot_y_m=0.2)
FOOT_XY = np.array([[0.45, 0.2], [-0.45, 0.2], [0.45, -0.2], [-0.45, -0.2]])  # LF LH RF RH
COMMAND = np.array([0.4, 0.0, 0.5, 1.0, 0.0])  # vx, vy, yaw rate, ...


def footstep_state(lin_vel=(0.5, 0.1, 0.0)):
    robot = RobotState(np.array([1.0, 2.0, 0.5]), np.array([1.0, 0, 0, 0]), np.array(lin_vel),
                       np.zeros(3), np.zeros(12), np.zeros(12))
    return FootstepState(robot, 0.0, np.zeros((4, 3)), GAIT, 0.0, 0.8, 0.02, 0.49,
                         sway_velocity=np.array([0.0, 0.2]), sway_offset=np.array([0.0, 0.03]))


def rotated(yaw, xy):
    return np.array([math.cos(yaw) * xy[0] - math.sin(yaw) * xy[1],
                     math.sin(yaw) * xy[0] + math.cos(yaw) * xy[1]])


def test_neutral_points_at_touchdown_and_at_the_lift_off_that_follows():
    """From the centre line (base minus the sway offset) with the mean velocity (measured minus
    sway) over each leg's time to touchdown, the nominal foot turned by the yaw rate over that
    time; the lift-off point is a stance (0.4 s) of commanded velocity further."""
    at_td, at_lo = neutral_points(footstep_state(), COMMAND)
    for k, t in enumerate([0.1, 0.2, 0.3, 0.4]):
        expected = np.array([1.0, 1.97]) + np.array([0.5, -0.1]) * t + rotated(0.5 * t, FOOT_XY[k])
        np.testing.assert_allclose(at_td[k], expected, atol=1e-12)
    np.testing.assert_allclose(at_lo - at_td, np.tile([0.16, 0.0], (4, 1)), atol=1e-12)


def test_nominal_footholds_add_half_a_stance_and_the_velocity_feedback():
    state = footstep_state()
    at_td, _ = neutral_points(state, COMMAND)
    # error = measured - commanded - sway = (0.1, -0.1); half a stance of command = (0.08, 0)
    np.testing.assert_allclose(nominal_footholds(state, COMMAND, 0.3) - at_td,
                               np.tile([0.08 + 0.03, -0.03], (4, 1)), atol=1e-12)
    gain = math.sqrt(0.49 / 9.81)
    np.testing.assert_allclose(nominal_footholds(state, COMMAND) - at_td,
                               np.tile([0.08 + 0.1 * gain, -0.1 * gain], (4, 1)), atol=1e-12)
    planner = HeuristicFootstepPlanner(HeuristicPlannerConfig(feedback_gain=0.3))
    heights = planner.plan(state, COMMAND, flat)
    np.testing.assert_allclose(heights[:, :2], nominal_footholds(state, COMMAND, 0.3), atol=1e-12)
    np.testing.assert_allclose(heights[:, 2], 0.32)  # ground 0.3 plus the foot radius


@pytest.mark.parametrize("command, direction", [
    ((0.3, 0.01), 0.2 + math.atan2(0.01, 0.3)), ((0.0, -0.3), 0.2 - math.pi / 2),
    ((0.04, 0.0), 0.2), ((0.03, 0.04), 0.2 + math.atan2(0.04, 0.03))])
def test_travel_direction_is_the_commanded_velocity_or_the_heading_below_5_cm_s(command,
                                                                               direction):
    assert travel_direction(0.2, np.array([*command, 0.0])) == pytest.approx(direction)


@pytest.mark.parametrize("offset, reachable", [
    ((0.199, 0.0), True), ((0.0, 0.099), True), ((0.15, 0.08), False), ((-0.21, 0.0), False),
    ((0.0, -0.11), False), ((0.25, 0.0), False), ((0.3, 0.0), False)])
def test_reach_is_an_ellipse_around_both_neutral_points(offset, reachable):
    """Half axes 0.2 m along, 0.1 m across; standing still the two neutral points coincide."""
    config = HeuristicPlannerConfig(reach_along_m=0.2, reach_across_m=0.1)
    state = dataclasses.replace(footstep_state((0.0, 0.0, 0.0)), sway_velocity=np.zeros(2),
                                sway_offset=np.zeros(2))
    still = np.zeros(5)
    neutral, _ = neutral_points(state, still)
    mask = HeuristicFootstepPlanner(config).reachable(state, still)
    assert (mask((neutral + offset)[:, None, :]) == reachable).all()


def test_moving_a_foothold_must_be_in_reach_at_touchdown_and_at_lift_off():
    config = HeuristicPlannerConfig(reach_along_m=0.2, reach_across_m=0.1)
    state = dataclasses.replace(footstep_state((0.0, 0.0, 0.0)), sway_velocity=np.zeros(2),
                                sway_offset=np.zeros(2))
    moving = np.array([0.5, 0.0, 0.0, 1.0, 0.0])  # lift-off point 0.2 m ahead
    at_td, _ = neutral_points(state, moving)
    mask = HeuristicFootstepPlanner(config).reachable(state, moving)
    assert mask((at_td + [0.1, 0.0])[:, None, :]).all()
    assert not mask((at_td + [0.25, 0.0])[:, None, :]).any()  # only the lift-off reaches it


def test_a_candidate_spanning_exactly_the_flatness_tolerance_is_acceptable():
    state = dataclasses.replace(footstep_state((0.0, 0.0, 0.0)), sway_velocity=np.zeros(2),
                                sway_offset=np.zeros(2))
    neutral, _ = neutral_points(state, np.zeros(5))

    def step(points):
        return 0.5 + np.where(points[..., 0] > neutral[:, None, None, 0] + 0.05, 2**-7, 0.0)

    planner = HeuristicFootstepPlanner(HeuristicPlannerConfig(flatness_tol_m=2**-7))
    assert planner.acceptable(neutral[:, None, :], state, np.zeros(5), step).all()
    assert not planner.acceptable(neutral[:, None, :] + [0.0, 0.3], state, np.zeros(5),
                                  step).any()  # flat there, but out of reach
