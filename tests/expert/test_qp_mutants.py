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
