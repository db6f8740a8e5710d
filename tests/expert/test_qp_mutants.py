"""The qpsolvers backend of the WBC's QP solver gives proxsuite's answers and its failures."""

import numpy as np
import pytest

from expert.errors import WBCInfeasible
from expert.wbc.qp import QPSolver, WBCProblem
from expert.wbc.tasks import CostTerm


def box_problem(upper):
    """min |x - (1, 2)|^2  s.t.  x0 + x1 = 1,  -10 <= x <= upper."""
    return WBCProblem.from_terms(2, [CostTerm(None, np.array([1.0, 2.0]), 1.0)],
                                 np.ones((1, 2)), np.array([1.0]), np.eye(2),
                                 np.full(2, -10.0), np.asarray(upper, dtype=float))


def test_both_backends_solve_a_small_qp_to_its_exact_answer():
    for backend in ("qpsolvers", "proxsuite"):
        x = QPSolver(backend, eps_abs=1e-9).solve(box_problem([10.0, 0.4]))
        np.testing.assert_allclose(x, [0.6, 0.4], atol=1e-7)
        x = QPSolver(backend, eps_abs=1e-9).solve(box_problem([10.0, 10.0]))
        np.testing.assert_allclose(x, [0.0, 1.0], atol=1e-7)


def test_the_qpsolvers_backend_raises_with_the_problem_when_infeasible():
    with pytest.raises(WBCInfeasible, match="qpsolvers/proxqp found no solution") as err:
        QPSolver("qpsolvers").solve(box_problem([0.2, 0.2]))  # x0 + x1 = 1 is out of reach
    assert err.value.problem is not None and err.value.problem.A.shape == (1, 2)


def test_cost_terms_add_up_in_order_past_empty_ones():
    """None, an identity term on x1..x2, then two matrix terms that overlap at x1."""
    terms = [None, CostTerm(None, np.array([1.0, 2.0]), 2.0, start=1),
             CostTerm(np.array([[1.0, 1.0]]), np.array([3.0]), 1.0),
             CostTerm(np.array([[0.0, 2.0]]), np.array([1.0]), 0.5, start=1)]
    p = WBCProblem.from_terms(3, terms, np.zeros((0, 3)), np.zeros(0), np.zeros((0, 3)),
                              np.zeros(0), np.zeros(0))
    np.testing.assert_array_equal(p.hessian, [[1, 1, 0], [1, 3, 0], [0, 0, 4]])
    np.testing.assert_array_equal(p.gradient, [-3, -5, -5])
    assert p.shape == (3, 0, 0)


def test_solver_defaults_and_the_unknown_backend_message():
    solver = QPSolver()
    assert (solver.backend, solver.eps_abs, solver.max_iter) == ("proxsuite", 1e-6, 200)
    with pytest.raises(ValueError, match=r"^backend must be one of \('proxsuite', 'qpsolvers'\), "
                       "got 'gurobi'$"):
        QPSolver("gurobi")


def test_the_proxsuite_backend_keeps_one_warm_solver_per_shape_and_drops_a_failed_one():
    solver = QPSolver(eps_abs=1e-9)
    problem = box_problem([10.0, 0.4])
    solver.solve(problem)
    kept = solver._solvers[problem.shape]
    assert kept is not None
    np.testing.assert_allclose(solver.solve(box_problem([10.0, 0.4])), [0.6, 0.4], atol=1e-7)
    assert solver._solvers[problem.shape] is kept  # warm-started, not rebuilt
    with pytest.raises(WBCInfeasible, match=r"^proxsuite: \w+ after \d+ iterations$") as err:
        solver.solve(box_problem([0.2, 0.2]))
    assert problem.shape not in solver._solvers and err.value.problem.A.shape == (1, 2)
    solver.solve(problem)
    solver.reset()
    assert solver._solvers == {}


@pytest.mark.xfail(strict=True, reason="proxsuite checks primal and dual residuals only: the "
                   "previous solution with its multipliers passes them when only a bound moves "
                   "off an active constraint, so the warm start returns it (0 iterations)")
def test_a_warm_start_after_a_bound_is_released_finds_the_new_optimum():
    solver = QPSolver(eps_abs=1e-9)
    solver.solve(box_problem([10.0, 0.4]))
    np.testing.assert_allclose(solver.solve(box_problem([10.0, 10.0])), [0.0, 1.0], atol=1e-6)


def test_one_stance_foot_is_pulled_toward_the_whole_weight():
    from expert.wbc.tasks import ForceTask

    np.testing.assert_array_equal(ForceTask(1e-4).cost(1, 500.0).target, [0.0, 0.0, 500.0])


def test_to_qpsolvers_keeps_only_the_finite_sides_of_the_inequalities():
    problem = WBCProblem.from_terms(2, [CostTerm(None, np.array([1.0, 2.0]), 1.0)],
                                    np.ones((1, 2)), np.array([1.0]), np.eye(2),
                                    np.array([-1e20, -10.0]), np.array([1e20, 0.4]))
    qp = problem.to_qpsolvers()
    np.testing.assert_array_equal(qp.G, [[0.0, 1.0], [0.0, -1.0]])
    np.testing.assert_array_equal(qp.h, [0.4, 10.0])


def test_the_qpsolvers_backend_refuses_a_non_finite_solution(monkeypatch):
    import qpsolvers

    found = qpsolvers.Solution(qpsolvers.Problem(np.eye(2), np.zeros(2)))
    found.found, found.x = True, np.array([np.nan, 0.0])
    monkeypatch.setattr(qpsolvers, "solve_problem", lambda *args, **kwargs: found)
    with pytest.raises(WBCInfeasible, match="qpsolvers/proxqp found no solution"):
        QPSolver("qpsolvers").solve(box_problem([10.0, 10.0]))
