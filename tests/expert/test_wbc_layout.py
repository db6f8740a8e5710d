"""The in-place QP of each stance pattern: the same bits as the tasks' cost terms summed by
``WBCProblem.from_terms``, problems that are copies, and no state carried between ticks."""

import dataclasses

import numpy as np
import pytest

from expert import WBCInfeasible
from expert.kinematics import RobotModel
from expert.wbc import WBCConfig, WholeBodyController
from expert.wbc.qp import WBCProblem
from expert.wbc.tasks import (
    COM_ROWS,
    FOOT_ROWS,
    NV,
    ORIENTATION_ROWS,
    POSTURE_ROWS,
    CostTerm,
    TrackingTargets,
)
from gaitor_env import constants as C
from gaitor_env.constants import GRAVITY_MPS2

PROBLEM_FIELDS = [f.name for f in dataclasses.fields(WBCProblem)]


@pytest.fixture(scope="module")
def cases(wbc_cases):
    return wbc_cases


@pytest.fixture(scope="module")
def robot():
    return RobotModel()


def task_terms(wbc, dyn, ref, relaxed, strict_eq):
    """The cost terms of the QP as each task gives them, in the controller's order."""
    stance = np.flatnonzero(ref.stance)
    com = wbc.com_task if ref.com_xy_stiff else wbc.dynamic_com_task
    terms = [com.cost(dyn, ref.com_pos, ref.com_vel, ref.com_acc),
             wbc.orientation_task.cost(dyn, ref.base_rot, ref.base_ang_vel, ref.base_ang_acc),
             wbc.swing_task.cost(dyn, np.flatnonzero(~ref.stance), ref.foot_pos, ref.foot_vel,
                                 ref.foot_acc),
             wbc.posture_task.cost(dyn, ref.joint_pos), wbc.acceleration_task.cost()]
    if len(stance):
        terms.append(wbc.force_task.cost(len(stance), wbc.robot.mass * GRAVITY_MPS2))
    if relaxed and len(stance):
        matrix, vector = strict_eq
        terms.append(CostTerm(matrix[6:, :NV], vector[6:], wbc.config.relaxed_contact_weight))
    return terms


def test_tracking_targets_are_each_tasks_own_targets_bit_for_bit(robot, cases):
    wbc = WholeBodyController(robot)
    all_feet = np.arange(4)
    for dyn, ref in cases:
        for com in (wbc.com_task, wbc.dynamic_com_task):
            targets = TrackingTargets(com, wbc.orientation_task, wbc.swing_task,
                                      wbc.posture_task)(
                dyn, (ref.com_pos, ref.com_vel, ref.com_acc),
                (ref.base_rot, ref.base_ang_vel, ref.base_ang_acc),
                (ref.foot_pos, ref.foot_vel, ref.foot_acc), ref.joint_pos)
            for rows, term in (
                    (COM_ROWS, com.cost(dyn, ref.com_pos, ref.com_vel, ref.com_acc)),
                    (ORIENTATION_ROWS, wbc.orientation_task.cost(
                        dyn, ref.base_rot, ref.base_ang_vel, ref.base_ang_acc)),
                    (FOOT_ROWS, wbc.swing_task.cost(dyn, all_feet, ref.foot_pos, ref.foot_vel,
                                                    ref.foot_acc)),
                    (POSTURE_ROWS, wbc.posture_task.cost(dyn, ref.joint_pos))):
                np.testing.assert_array_equal(targets[rows], term.target)
                # the same bits, signed zeros included
                assert np.array_equal(np.signbit(targets[rows]), np.signbit(term.target))


def test_the_cost_is_the_tasks_terms_summed_in_order_bit_for_bit(robot, cases):
    wbc = WholeBodyController(robot)
    assert len(cases) > 30
    for dyn, ref in cases:
        for relaxed in (False, True):
            strict = wbc.problem(dyn, ref)
            p = wbc.problem(dyn, ref, relaxed)
            terms = task_terms(wbc, dyn, ref, relaxed, (strict.eq_matrix, strict.eq_vector))
            want = WBCProblem.from_terms(p.shape[0], terms, None, None, None, None, None)
            np.testing.assert_array_equal(p.hessian, want.hessian)
            np.testing.assert_array_equal(p.gradient, want.gradient)


def test_problems_are_copies_that_later_ticks_leave_alone(robot, cases):
    wbc = WholeBodyController(robot)
    (dyn_a, ref_a), (dyn_b, ref_b) = cases[0], cases[1]  # the same stance pattern
    first = wbc.problem(dyn_a, ref_a)
    kept = first.copy()
    wbc.solve(dyn_b, ref_b)
    second = wbc.problem(dyn_b, ref_b)
    assert first.shape == second.shape
    for name in PROBLEM_FIELDS:
        np.testing.assert_array_equal(getattr(first, name), getattr(kept, name))
        assert not np.shares_memory(getattr(first, name), getattr(second, name))
    assert not np.array_equal(first.gradient, second.gradient)


def test_a_layout_carries_nothing_from_one_tick_to_the_next(robot, cases):
    """Every case, filled after all the others, is the problem a fresh controller builds."""
    used = WholeBodyController(robot)
    for dyn, ref in cases:
        used.problem(dyn, ref, relaxed=True)
        used.problem(dyn, ref)
    for dyn, ref in cases[::-1]:
        for relaxed in (False, True):
            got = used.problem(dyn, ref, relaxed)
            want = WholeBodyController(robot).problem(dyn, ref, relaxed)
            for name in PROBLEM_FIELDS:
                np.testing.assert_array_equal(getattr(got, name), getattr(want, name))


def test_an_infeasible_problem_keeps_its_arrays_after_later_ticks(robot, cases):
    wbc = WholeBodyController(robot, WBCConfig(torque_limit_nm=0.5))
    dyn, ref = cases[-2]
    with pytest.raises(WBCInfeasible) as err:
        wbc.solve(dyn, ref)
    failed = err.value.problem
    kept = [failed.P.copy(), failed.q.copy(), failed.A.copy(), failed.b.copy()]
    moved = dataclasses.replace(ref, com_acc=ref.com_acc + 1.0,
                                joint_pos=C.NOMINAL_JOINT_POS.copy())
    with pytest.raises(WBCInfeasible):
        wbc.solve(dyn, moved)  # the same layout, refilled
    for now, then in zip((failed.P, failed.q, failed.A, failed.b), kept, strict=True):
        np.testing.assert_array_equal(now, then)


def test_the_unloading_caps_reach_the_normal_force_rows(robot, cases):
    wbc = WholeBodyController(robot)
    dyn, ref = next(c for c in cases if c[1].max_normal_force is not None)
    p = wbc.problem(dyn, ref)
    stance = np.flatnonzero(ref.stance)
    caps = np.maximum(ref.max_normal_force[stance], wbc.config.min_normal_force_n)
    np.testing.assert_array_equal(p.ineq_upper[4:5 * len(stance):5], caps)
    assert caps.min() < wbc.config.max_normal_force_n  # a foot is unloading
    uncapped = wbc.problem(dyn, dataclasses.replace(ref, max_normal_force=None))
    np.testing.assert_array_equal(uncapped.ineq_upper[4:5 * len(stance):5],
                                  wbc.config.max_normal_force_n)
