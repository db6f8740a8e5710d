"""What the expert does once it has felt a slip: footholds further from pallet edges, and (in
the WBC) a COM acceleration that friction can give."""

import dataclasses

import numpy as np
import pytest

from expert import ExpertConfig
from expert.footstep import HeuristicFootstepPlanner, HeuristicPlannerConfig
from expert.kinematics import RobotModel
from expert.rl_footstep import RLFootstepPlanner
from expert.wbc import WBCConfig, WholeBodyController
from gaitor_env import constants as C
from gaitor_env.terrain import Pallet, TerrainSpec
from tests.expert.test_footstep import sensed, state
from tests.expert.test_wbc import check_physics, reference, standing_state

COMMAND = np.array([0, 0, 0, 1, 1 / 0.72])
# A pallet edge at x = 0.46, right where the front feet would step (the robot stands at x = 0).
EDGE = TerrainSpec(pallets=(Pallet((1.06, 0.0), (1.2, 2.0), 0.1),), goal_x=3.0,
                   start=(-1.0, 0.0, 0.0))


@pytest.mark.parametrize("planner_cls", [HeuristicFootstepPlanner, "rl"])
def test_slipping_moves_footholds_further_from_pallet_edges_and_only_then(planner_cls):
    config = HeuristicPlannerConfig(slippery_edge_margin_m=0.16)
    if planner_cls == "rl":
        if not RLFootstepPlanner.available():
            pytest.skip("no shipped footstep-planner weights")
        planner, default = RLFootstepPlanner.load(), RLFootstepPlanner.load()
        planner._heuristic = HeuristicFootstepPlanner(config)
    else:
        planner, default = HeuristicFootstepPlanner(config), HeuristicFootstepPlanner()
    hmap = sensed(EDGE)
    walking = planner.plan(state(), COMMAND, hmap)
    np.testing.assert_array_equal(walking, default.plan(state(), COMMAND, hmap))
    slipping = planner.plan(dataclasses.replace(state(), slipping=True), COMMAND, hmap)
    front = C.LEG_IS_FRONT
    assert EDGE.edge_distance(walking[front, :2]).max() < 0.125
    assert EDGE.edge_distance(slipping[front, :2]).min() >= 0.16 - 0.02
    np.testing.assert_array_equal(slipping[~front], walking[~front])  # hind feet: flat ground


def test_the_shipped_slippery_margin_is_wider_than_the_walking_one():
    c = HeuristicPlannerConfig()
    assert c.slippery_edge_margin_m > c.edge_margin_m


@pytest.fixture(scope="module")
def robot():
    return RobotModel()


def test_the_com_acceleration_cap_keeps_forces_off_the_pyramid_corners(robot):
    """A 20 m/s^2 diagonal pull asks for forces at the pyramid's corners (|f_t| = 0.71 f_n at
    mu 0.5); capped at half of mu g, every foot stays inside the cone."""
    dyn = robot.dynamics(standing_state())
    ref = dataclasses.replace(reference(dyn), com_acc=np.array([14.0, 14.0, 0.0]))
    uncapped = WholeBodyController(robot).solve(dyn, ref).forces
    capped = WholeBodyController(robot, WBCConfig(com_acc_friction_fraction=0.5)).solve(dyn, ref)
    check_physics(robot, dyn, capped, 0.5)
    ratio = lambda f: np.hypot(f[:, 0], f[:, 1]) / f[:, 2]  # noqa: E731
    assert ratio(uncapped).max() > 0.69
    assert ratio(capped.forces).max() < 0.45
    total = capped.forces.sum(axis=0)
    assert np.hypot(total[0], total[1]) / total[2] == pytest.approx(0.25, abs=0.03)


def test_the_cap_scales_with_the_ticks_friction_and_leaves_small_pulls_alone(robot):
    dyn = robot.dynamics(standing_state())
    wbc = WholeBodyController(robot, WBCConfig(com_acc_friction_fraction=0.5))
    small = dataclasses.replace(reference(dyn), com_acc=np.array([1.0, 0.5, 0.0]))
    np.testing.assert_array_equal(wbc.problem(dyn, small).gradient,
                                  WholeBodyController(robot).problem(dyn, small).gradient)
    slippery = dataclasses.replace(reference(dyn), com_acc=np.array([6.0, 0.0, 0.0]),
                                   friction_coefficient=0.25)
    total = wbc.solve(dyn, slippery).forces.sum(axis=0)
    assert total[0] / total[2] == pytest.approx(0.125, abs=0.02)


def test_the_expert_caps_its_com_acceleration():
    assert ExpertConfig().wbc.com_acc_friction_fraction == 0.5


@pytest.mark.parametrize("bad", [0.0, -1.0, float("inf"), True, "0.5"])
def test_bad_cap_is_refused(bad):
    with pytest.raises(ValueError, match="com_acc_friction_fraction"):
        WBCConfig(com_acc_friction_fraction=bad)
