"""The WBC, the dynamics and the IK on recorded cases of a walking expert give the answers of
the formulation they replaced (tests/data/wbc_cases.npz, written by
benchmarks/record_wbc_cases.py with the code before the speed work)."""

import numpy as np
import pytest

from expert import WBCInfeasible
from expert.kinematics import Dynamics, RobotModel
from expert.wbc import WholeBodyController
from gaitor_env.state import RobotState

DYN_FIELDS = list(Dynamics.__dataclass_fields__)
TORQUE_TOL_NM = 1e-6
JOINT_TOL = 1e-9  # [rad], [rad/s]
FORCE_TOL_N = 1e-6


@pytest.fixture(scope="module")
def robot():
    return RobotModel()


def assert_same_command(cmd, data, name, k):
    np.testing.assert_allclose(cmd.torques, data[f"{name}_torques"][k], rtol=0,
                               atol=TORQUE_TOL_NM)
    np.testing.assert_allclose(cmd.forces, data[f"{name}_forces"][k], rtol=0, atol=FORCE_TOL_N)
    for field in ("joint_pos", "joint_vel"):
        np.testing.assert_allclose(getattr(cmd, field), data[f"{name}_{field}"][k], rtol=0,
                                   atol=JOINT_TOL)


def test_the_cases_cover_every_qp_shape_of_the_walk(wbc_case_data, wbc_cases, robot):
    data = wbc_case_data
    wbc = WholeBodyController(robot)
    shapes = {wbc.problem(dyn, ref).shape for dyn, ref in wbc_cases}
    assert {(24, 12, 26), (27, 15, 31), (30, 18, 36)} <= shapes
    assert not np.isnan(data["ref_max_normal_force"]).all(axis=1).all()  # some unloading
    assert np.isnan(data["strict_torques"]).any()  # and one infeasible strict QP


def test_dynamics_of_the_recorded_states_are_the_recorded_ones(wbc_case_data, robot):
    data = wbc_case_data
    for k in range(len(data["tick"])):
        got = robot.dynamics(RobotState.from_pinocchio(data["dyn_q"][k], data["dyn_v"][k]))
        for f in DYN_FIELDS:
            np.testing.assert_allclose(getattr(got, f), data[f"dyn_{f}"][k], rtol=0,
                                       atol=1e-12, err_msg=f)


def test_inverse_kinematics_gives_the_recorded_joints(wbc_case_data, robot):
    data = wbc_case_data
    for k in range(len(data["tick"])):
        joints = robot.inverse_kinematics(*(data[f"ik_{n}"][k]
                                            for n in ("base_pos", "base_rot", "feet", "guess")))
        np.testing.assert_allclose(joints, data["ik_joints"][k], rtol=0, atol=1e-12)


@pytest.mark.parametrize("name, relaxed", [("strict", False), ("relaxed", True)])
def test_cold_solves_give_the_recorded_commands(wbc_case_data, wbc_cases, robot, name,
                                                relaxed):
    for k, (dyn, ref) in enumerate(wbc_cases):
        wbc = WholeBodyController(robot)
        if np.isnan(wbc_case_data[f"{name}_torques"][k]).any():
            with pytest.raises(WBCInfeasible):
                wbc.solve(dyn, ref, relaxed=relaxed)
            continue
        assert_same_command(wbc.solve(dyn, ref, relaxed=relaxed), wbc_case_data, name, k)


def test_a_warm_started_controller_gives_the_recorded_commands_through_the_block(
        wbc_case_data, wbc_cases, robot):
    """Consecutive ticks across a stance change: the warm starts and the change of shape."""
    wbc = WholeBodyController(robot)
    for k in range(int(wbc_case_data["block"])):
        assert_same_command(wbc.solve(*wbc_cases[k]), wbc_case_data, "warm", k)
