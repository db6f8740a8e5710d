"""The WBC, the dynamics and the IK on recorded cases of a walking expert give the answers of
the formulation they replaced (tests/data/wbc_cases.npz, written by
benchmarks/record_wbc_cases.py with the code before the speed work)."""

import pathlib

import numpy as np
import pytest

from expert import WBCInfeasible
from expert.kinematics import Dynamics, RobotModel
from expert.wbc import WBCReference, WholeBodyController
from gaitor_env.state import RobotState

CASES = pathlib.Path(__file__).parents[1] / "data" / "wbc_cases.npz"
DYN_FIELDS = [f.name for f in Dynamics.__dataclass_fields__.values()]
TORQUE_TOL_NM = 1e-6
JOINT_TOL = 1e-9  # [rad], [rad/s]
FORCE_TOL_N = 1e-6


@pytest.fixture(scope="module")
def data():
    with np.load(CASES) as npz:
        return dict(npz)


@pytest.fixture(scope="module")
def robot():
    return RobotModel()


def case(data, k):
    """The recorded (Dynamics, WBCReference) of case ``k``."""
    dyn = Dynamics(**{f: data[f"dyn_{f}"][k] for f in DYN_FIELDS})
    cap = data["ref_max_normal_force"][k]
    mu = float(data["ref_friction_coefficient"][k])
    ref = WBCReference(
        **{f: data[f"ref_{f}"][k] for f in ("stance", "com_pos", "com_vel", "com_acc",
                                             "base_rot", "base_ang_vel", "base_ang_acc",
                                             "foot_pos", "foot_vel", "foot_acc", "joint_pos")},
        max_normal_force=None if np.isnan(cap).all() else cap,
        com_xy_stiff=bool(data["ref_com_xy_stiff"][k]),
        friction_coefficient=None if np.isnan(mu) else mu)
    return dyn, ref


def assert_same_command(cmd, data, name, k):
    np.testing.assert_allclose(cmd.torques, data[f"{name}_torques"][k], rtol=0,
                               atol=TORQUE_TOL_NM)
    np.testing.assert_allclose(cmd.forces, data[f"{name}_forces"][k], rtol=0, atol=FORCE_TOL_N)
    for field in ("joint_pos", "joint_vel"):
        np.testing.assert_allclose(getattr(cmd, field), data[f"{name}_{field}"][k], rtol=0,
                                   atol=JOINT_TOL)


def test_the_cases_cover_every_qp_shape_of_the_walk(data, robot):
    wbc = WholeBodyController(robot)
    shapes = {wbc.problem(*case(data, k)).shape for k in range(len(data["tick"]))}
    assert {(24, 12, 26), (27, 15, 31), (30, 18, 36)} <= shapes
    assert not np.isnan(data["ref_max_normal_force"]).all(axis=1).all()  # some unloading
    assert np.isnan(data["strict_torques"]).any()  # and one infeasible strict QP


def test_dynamics_of_the_recorded_states_are_the_recorded_ones(data, robot):
    for k in range(len(data["tick"])):
        got = robot.dynamics(RobotState.from_pinocchio(data["dyn_q"][k], data["dyn_v"][k]))
        for f in DYN_FIELDS:
            np.testing.assert_allclose(getattr(got, f), data[f"dyn_{f}"][k], rtol=0,
                                       atol=1e-12, err_msg=f)


def test_inverse_kinematics_gives_the_recorded_joints(data, robot):
    for k in range(len(data["tick"])):
        joints = robot.inverse_kinematics(*(data[f"ik_{n}"][k]
                                            for n in ("base_pos", "base_rot", "feet", "guess")))
        np.testing.assert_allclose(joints, data["ik_joints"][k], rtol=0, atol=1e-12)


@pytest.mark.parametrize("name, relaxed", [("strict", False), ("relaxed", True)])
def test_cold_solves_give_the_recorded_commands(data, robot, name, relaxed):
    for k in range(len(data["tick"])):
        wbc = WholeBodyController(robot)
        if np.isnan(data[f"{name}_torques"][k]).any():
            with pytest.raises(WBCInfeasible):
                wbc.solve(*case(data, k), relaxed=relaxed)
            continue
        assert_same_command(wbc.solve(*case(data, k), relaxed=relaxed), data, name, k)


def test_a_warm_started_controller_gives_the_recorded_commands_through_the_block(data, robot):
    """Consecutive ticks across a stance change: the warm starts and the change of shape."""
    wbc = WholeBodyController(robot)
    for k in range(int(data["block"])):
        assert_same_command(wbc.solve(*case(data, k)), data, "warm", k)
