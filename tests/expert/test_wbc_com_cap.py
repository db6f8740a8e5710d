"""The expert's WBC asks a static gait's COM for no more horizontal acceleration than friction
can give (WBCConfig.com_acc_friction_fraction)."""

import dataclasses

import numpy as np
import pytest

from expert import ExpertConfig
from expert.kinematics import RobotModel
from expert.wbc import WBCConfig, WholeBodyController
from tests.expert.test_wbc import check_physics, reference, standing_state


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


def test_the_cap_leaves_dynamic_gaits_alone(robot):
    """Trot and pace only damp the COM velocity (com_xy_stiff False): no cap there."""
    dyn = robot.dynamics(standing_state())
    ref = dataclasses.replace(reference(dyn), com_acc=np.array([6.0, 0.0, 0.0]),
                              com_xy_stiff=False)
    capped = WholeBodyController(robot, WBCConfig(com_acc_friction_fraction=0.5))
    np.testing.assert_array_equal(capped.problem(dyn, ref).gradient,
                                  WholeBodyController(robot).problem(dyn, ref).gradient)


def test_the_expert_caps_its_com_acceleration():
    assert ExpertConfig().wbc.com_acc_friction_fraction == 1.0


@pytest.mark.parametrize("bad", [0.0, -1.0, float("inf"), True, "0.5"])
def test_bad_cap_is_refused(bad):
    with pytest.raises(ValueError, match="com_acc_friction_fraction"):
        WBCConfig(com_acc_friction_fraction=bad)
