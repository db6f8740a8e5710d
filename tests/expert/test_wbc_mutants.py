"""The whole-body QP row by row: the friction pyramid, the contact and torque rows, the knee
bounds, the cost terms of the tasks, and the joint command integrated from the QP's answer."""

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from expert.kinematics import RobotModel
from expert.wbc import WBCConfig, WBCReference, WholeBodyController
from expert.wbc.controller import _pyramid
from expert.wbc.qp import QPSolver
from expert.wbc.tasks import BaseOrientationTask, ComTask, ForceTask, PostureTask, SwingFootTask
from gaitor_env import constants as C
from gaitor_env.state import RobotState

NV = 18
KNEE_COLS = [8, 11, 14, 17]  # 6 base columns, then KFE is the third joint of each leg
MOVING_JOINT_VEL = np.array([0.4, -0.3, 0.5, -0.2, 0.6, -0.4, 0.3, 0.2, -0.5, 0.1, -0.6, 0.4])


@pytest.fixture(scope="module")
def robot():
    return RobotModel()


@pytest.fixture(scope="module")
def moving(robot):
    """Dynamics of a robot that moves: non-zero velocities, so drifts and velocity terms count."""
    state = RobotState(np.array([0.0, 0.0, 0.52]), np.array([1.0, 0, 0, 0]),
                       np.array([0.3, -0.1, 0.05]), np.array([0.2, -0.1, 0.3]),
                       C.NOMINAL_JOINT_POS.copy(), MOVING_JOINT_VEL.copy())
    return robot.dynamics(state)


def reference(dyn, stance=(True, True, True, True), **changes):
    ref = WBCReference(stance=np.array(stance), com_pos=dyn.com, com_vel=np.zeros(3),
                       com_acc=np.zeros(3), base_rot=np.eye(3), base_ang_vel=np.zeros(3),
                       base_ang_acc=np.zeros(3), foot_pos=dyn.foot_pos,
                       foot_vel=np.zeros((4, 3)), foot_acc=np.zeros((4, 3)),
                       joint_pos=C.NOMINAL_JOINT_POS.copy())
    return dataclasses.replace(ref, **changes)


def test_pyramid_rows_are_the_four_faces_and_the_normal():
    cone = _pyramid(0.7)
    assert cone.dtype == np.float64
    np.testing.assert_array_equal(cone, [[1, 0, -0.7], [-1, 0, -0.7], [0, 1, -0.7],
                                         [0, -1, -0.7], [0, 0, 1]])


def test_contact_rows_of_the_inequalities(robot, moving):
    """Per stance foot: the pyramid on its force columns, normal force in [10, cap] N, where a
    cap below 10 N is raised to 10 N; the reference's friction replaces the config's."""
    wbc = WholeBodyController(robot)
    ref = reference(moving, (True, False, True, True), friction_coefficient=0.9,
                    max_normal_force=np.array([300.0, 800.0, 5.0, 800.0]))
    p = wbc.problem(moving, ref)
    assert p.ineq_matrix.shape == (5 * 3 + 12 + 4, NV + 9)
    for k, cap in enumerate([300.0, 10.0, 800.0]):
        block = p.ineq_matrix[5 * k:5 * k + 5]
        np.testing.assert_array_equal(block[:, NV + 3 * k:NV + 3 * k + 3], _pyramid(0.9))
        assert not np.delete(block, np.s_[NV + 3 * k:NV + 3 * k + 3], axis=1).any()
        np.testing.assert_array_equal(p.ineq_lower[5 * k:5 * k + 4], -1e20)
        np.testing.assert_array_equal(p.ineq_upper[5 * k:5 * k + 4], 0.0)
        assert (p.ineq_lower[5 * k + 4], p.ineq_upper[5 * k + 4]) == (10.0, cap)
    default = wbc.problem(moving, reference(moving, (True, False, True, True)))
    np.testing.assert_array_equal(default.ineq_matrix[:5, NV:NV + 3], _pyramid(0.5))
    np.testing.assert_array_equal(default.ineq_upper[[4, 9, 14]], 800.0)


def test_torque_rows_bound_the_joint_rows_of_the_equations_of_motion(robot, moving):
    wbc = WholeBodyController(robot, WBCConfig(torque_limit_nm=60.0))
    stance = np.array([0, 2, 3])
    p = wbc.problem(moving, reference(moving, (True, False, True, True)))
    rows = slice(15, 27)
    jac = moving.foot_jac[stance].reshape(9, NV)
    np.testing.assert_array_equal(p.ineq_matrix[rows, :NV], moving.mass_matrix[6:])
    np.testing.assert_array_equal(p.ineq_matrix[rows, NV:], -jac[:, 6:].T)
    assert np.abs(moving.nonlinear[6:]).max() > 1.0  # gravity loads the joints
    np.testing.assert_allclose(p.ineq_lower[rows], -60.0 - moving.nonlinear[6:], rtol=0, atol=0)
    np.testing.assert_allclose(p.ineq_upper[rows], 60.0 - moving.nonlinear[6:], rtol=0, atol=0)


def test_knee_rows_act_on_the_knee_columns_with_the_bend_sign(robot, moving):
    """Each knee row has its own knee's column, and only knee columns, each with its bend sign
    (true of the per-knee rows the module docstring describes and of the rows built today)."""
    p = WholeBodyController(robot).problem(moving, reference(moving))
    knees = p.ineq_matrix[-4:]
    sign = np.array([-1.0, 1.0, -1.0, 1.0])  # front knees bend with KFE < 0
    assert not np.delete(knees, KNEE_COLS, axis=1).any()
    np.testing.assert_array_equal(knees[range(4), KNEE_COLS], sign)
    for row in knees[:, KNEE_COLS]:
        np.testing.assert_array_equal(row[row != 0], sign[row != 0])


@pytest.mark.xfail(strict=True, reason="rows[knees, cols] = sign broadcasts: every knee row "
                   "bounds the sum of the four knees' bend accelerations (docs/results.md)")
def test_each_knee_row_bounds_its_own_knee_only(robot, moving):
    knees = WholeBodyController(robot).problem(moving, reference(moving)).ineq_matrix[-4:]
    np.testing.assert_array_equal(knees[:, KNEE_COLS], np.diag([-1.0, 1.0, -1.0, 1.0]))


def knee_dynamics(bend, bend_vel):
    """q and v with the knees' bends (s * KFE, s = -1 front, +1 hind) and their rates."""
    sign = np.array([-1.0, 1.0, -1.0, 1.0])
    q, v = np.zeros(19), np.zeros(18)
    q[7 + np.array([2, 5, 8, 11])] = sign * np.asarray(bend)
    v[6 + np.array([2, 5, 8, 11])] = sign * np.asarray(bend_vel)
    return SimpleNamespace(q=q, v=v)


def test_knee_acceleration_bounds_keep_the_bend_in_range_over_the_horizon(robot):
    """low = 2 (0.3 - b - b' h) / h^2, high = 2 (2.5 - b - b' h) / h^2 with h = 0.1, the
    lower bound capped at +300 and the upper at -300 (so the bounds stay feasible)."""
    config = WBCConfig(knee_min_bend_rad=0.3, knee_max_bend_rad=2.5, joint_limit_horizon_s=0.1,
                       max_limit_acceleration=300.0)
    wbc = WholeBodyController(robot, config)
    low, high = wbc._knee_acceleration_bounds(knee_dynamics([1.0, 0.25, 2.6, -1.0],
                                                            [1.0, 0.0, 2.0, 0.0]))
    # (0.3 - 1.0 - 0.1) * 200 = -160;  (0.3 - 0.25) * 200 = 10;  (0.3 - 2.6 - 0.2) * 200 = -500;
    # (0.3 + 1.0) * 200 = 260
    np.testing.assert_allclose(low, [-160.0, 10.0, -500.0, 260.0], atol=1e-9)
    # (2.5 - 1.1) * 200 = 280;  (2.5 - 0.25) * 200 = 450;  (2.5 - 2.8) * 200 = -60;  700
    np.testing.assert_allclose(high, [280.0, 450.0, -60.0, 700.0], atol=1e-9)
    low, high = wbc._knee_acceleration_bounds(knee_dynamics([-2.0, 0.0, 4.5, 1.0], np.zeros(4)))
    np.testing.assert_allclose(low, [300.0, 60.0, -840.0, -140.0], atol=1e-9)  # 460 capped
    np.testing.assert_allclose(high, [900.0, 500.0, -300.0, 300.0], atol=1e-9)  # -400 capped


def test_knee_bounds_of_the_problem_come_from_the_measured_knees(robot, moving):
    wbc = WholeBodyController(robot)
    p = wbc.problem(moving, reference(moving))
    low, high = wbc._knee_acceleration_bounds(moving)
    np.testing.assert_array_equal(p.ineq_lower[-4:], low)
    np.testing.assert_array_equal(p.ineq_upper[-4:], high)


def test_contact_equalities_hold_the_stance_feet_against_their_drift(robot, moving):
    p = WholeBodyController(robot).problem(moving, reference(moving, (True, True, False, True)))
    stance = [0, 1, 3]
    assert p.eq_matrix.shape == (6 + 9, NV + 9)  # strict by default
    np.testing.assert_array_equal(p.eq_matrix[6:, :NV], moving.foot_jac[stance].reshape(9, NV))
    assert np.abs(moving.foot_drift[stance]).max() > 1e-3
    np.testing.assert_array_equal(p.eq_vector[6:], -moving.foot_drift[stance].ravel())
    np.testing.assert_array_equal(p.eq_vector[:6], -moving.nonlinear[:6])


def test_relaxed_problem_moves_the_contact_rows_into_a_weighted_cost(robot, moving):
    wbc = WholeBodyController(robot, WBCConfig(relaxed_contact_weight=500.0))
    ref = reference(moving, (True, True, False, True))
    strict, relaxed = wbc.problem(moving, ref), wbc.problem(moving, ref, relaxed=True)
    assert relaxed.eq_matrix.shape == (6, NV + 9)
    jac, target = strict.eq_matrix[6:, :NV], strict.eq_vector[6:]
    np.testing.assert_allclose(relaxed.hessian - strict.hessian,
                               np.pad(500.0 * jac.T @ jac, ((0, 9), (0, 9))), atol=1e-9)
    np.testing.assert_allclose(relaxed.gradient - strict.gradient,
                               np.pad(-500.0 * jac.T @ target, (0, 9)), atol=1e-9)


def test_force_regularisation_pulls_toward_an_even_share_of_the_weight(robot, moving):
    wbc = WholeBodyController(robot, WBCConfig(force_weight=2e-4))
    p = wbc.problem(moving, reference(moving, (True, False, True, True)))
    np.testing.assert_array_equal(p.hessian[NV:, NV:], 2e-4 * np.eye(9))
    share = robot.mass * C.GRAVITY_MPS2 / 3
    assert 150.0 < share < 175.0  # about 50 kg on three feet
    np.testing.assert_allclose(p.gradient[NV:], np.tile([0.0, 0.0, -2e-4 * share], 3),
                               rtol=1e-12)


def test_an_integer_stance_makes_the_same_problem_as_a_boolean_one(robot, moving):
    wbc = WholeBodyController(robot)
    boolean = wbc.problem(moving, reference(moving, (True, False, False, True)))
    integer = wbc.problem(moving, dataclasses.replace(reference(moving),
                                                      stance=np.array([1, 0, 0, 1])))
    np.testing.assert_array_equal(integer.hessian, boolean.hessian)
    np.testing.assert_array_equal(integer.gradient, boolean.gradient)


def test_dynamic_gaits_ignore_the_horizontal_com_position_error(robot, moving):
    wbc = WholeBodyController(robot)
    offset = moving.com + np.array([0.05, -0.04, 0.0])
    for stiff, changes in ((False, False), (True, True)):
        ref = reference(moving, com_xy_stiff=stiff)
        moved = dataclasses.replace(ref, com_pos=offset)
        differs = not np.array_equal(wbc.problem(moving, ref).gradient,
                                     wbc.problem(moving, moved).gradient)
        assert differs == changes


def test_relaxed_solve_lets_the_stance_feet_slip_under_an_impossible_pull(robot, moving):
    """6 m/s^2 sideways with mu = 0.2: the strict QP holds the feet; the relaxed one trades a
    small foot acceleration for the COM task."""
    wbc = WholeBodyController(robot, WBCConfig(friction_coefficient=0.2,
                                               relaxed_contact_weight=10.0))
    ref = reference(moving, com_acc=np.array([6.0, 0.0, 0.0]))
    jac, drift = moving.foot_jac.reshape(12, NV), moving.foot_drift.ravel()
    foot_acc = {}
    for relaxed in (False, True):
        cmd = wbc.solve(moving, ref, relaxed=relaxed)
        foot_acc[relaxed] = np.abs(jac @ np.concatenate([cmd.base_acc, cmd.joint_acc])
                                   + drift).max()
        x = QPSolver().solve(wbc.problem(moving, ref, relaxed=relaxed))
        np.testing.assert_allclose(cmd.joint_acc, x[6:NV], atol=1e-3)
    assert foot_acc[False] < 1e-5 and foot_acc[True] > 1e-2


def test_joint_command_integrates_the_qp_acceleration_over_one_tick(robot, moving):
    wbc = WholeBodyController(robot, WBCConfig(control_dt_s=0.01))
    cmd = wbc.solve(moving, reference(moving, (True, False, False, True)))
    q, v, a = moving.q[7:], MOVING_JOINT_VEL, cmd.joint_acc
    assert np.abs(a).min() > 0.1
    np.testing.assert_allclose(cmd.joint_vel, v + 0.01 * a, rtol=1e-12)
    np.testing.assert_allclose(cmd.joint_pos, q + 0.01 * v + 5e-5 * a, rtol=1e-12)
    assert cmd.forces.shape == (4, 3) and not cmd.forces[[1, 2]].any()


def fake_dyn(**fields):
    return SimpleNamespace(**fields)


def test_com_task_targets_a_pd_acceleration_minus_the_drift():
    jac = np.arange(54.0).reshape(3, NV)
    dyn = fake_dyn(com=np.array([0.1, 0.2, 0.5]), com_vel=np.array([0.4, -0.2, 0.1]),
                   com_jac=jac, com_drift=np.array([0.3, 0.0, -0.1]))
    task = ComTask(np.array([10.0, 20.0, 30.0]), np.array([2.0, 3.0, 4.0]), 7.0)
    term = task.cost(dyn, np.array([0.2, 0.1, 0.5]), np.array([0.0, 0.0, 0.3]),
                     np.array([1.0, 0.0, 0.0]))
    # acc + kp (pos - com) + kd (vel - com_vel) - drift
    np.testing.assert_allclose(term.target, [1.0 + 1.0 - 0.8 - 0.3, -2.0 + 0.6, 0.8 + 0.1])
    assert term.matrix is jac and term.weight == 7.0 and term.start == 0


def test_base_orientation_task_targets_the_rotation_error_and_damps_the_rate():
    yaw = 0.1
    rot = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    dyn = fake_dyn(base_rot=rot, base_ang_vel_world=np.array([0.5, 0.0, -0.2]))
    task = BaseOrientationTask(np.array([1.0, 2.0, 30.0]), np.array([4.0, 5.0, 6.0]), 3.0)
    term = task.cost(dyn, np.eye(3), np.array([0.0, 0.1, 0.0]), np.array([0.0, 0.0, 2.0]))
    # error -0.1 about z: 2 - 3 + 6 * 0.2;  kd (w_ref - w)
    np.testing.assert_allclose(term.target, [-2.0, 0.5, 2.0 - 3.0 + 1.2], atol=1e-12)
    assert term.matrix is rot and term.weight == 3.0 and term.start == 3


def test_swing_foot_task_tracks_one_swing_foot():
    jac = np.arange(4 * 3 * NV, dtype=float).reshape(4, 3, NV)
    dyn = fake_dyn(foot_pos=np.full((4, 3), 0.005), foot_vel=np.full((4, 3), 0.5), foot_jac=jac,
                   foot_drift=np.full((4, 3), 0.25))
    task = SwingFootTask(100.0, 10.0, 2.0)
    pos, vel, acc = np.full((4, 3), 0.015), np.full((4, 3), 0.2), np.full((4, 3), 1.0)
    term = task.cost(dyn, np.array([2]), pos, vel, acc)
    # 1 + 100 * (0.015 - 0.005) + 10 * (0.2 - 0.5) - 0.25
    np.testing.assert_allclose(term.target, np.full(3, -1.25), atol=1e-12)
    np.testing.assert_array_equal(term.matrix, jac[2])
    assert task.cost(dyn, np.array([], int), pos, vel, acc) is None


def test_posture_task_and_force_task_targets():
    dyn = fake_dyn(q=np.concatenate([np.zeros(7), np.full(12, 0.1)]),
                   v=np.concatenate([np.zeros(6), np.full(12, 2.0)]))
    term = PostureTask(40.0, 8.0, 0.02).cost(dyn, np.full(12, 0.2))
    np.testing.assert_allclose(term.target, np.full(12, 40.0 * 0.1 - 16.0))
    assert term.matrix is None and term.start == 6
    force = ForceTask(1e-4).cost(2, 400.0)
    np.testing.assert_array_equal(force.target, [0, 0, 200.0, 0, 0, 200.0])
    assert force.start == NV
