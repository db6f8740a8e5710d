"""The whole-body QP: assembled from cost terms and constraints, solved with proxsuite.

``min ½ xᵀ P x + gᵀ x  s.t.  A x = b,  l <= C x <= u`` is kept in proxsuite's two-sided form.
:meth:`WBCProblem.to_qpsolvers` gives the same problem as a ``qpsolvers.Problem`` (one-sided
inequalities), which is what a failure carries and what the ``"qpsolvers"`` backend solves.
The default backend keeps one warm-started ``proxsuite.proxqp.dense.QP`` per problem shape: the
same solver qpsolvers calls "proxqp", without rebuilding it every tick.

proxsuite ships three builds and, on import, takes the AVX-512 or AVX2 one where the CPU has
it. Those give solutions that differ in the last bits between solves of the same problem,
depending on where their buffers happen to lie in memory, and a closed loop amplifies that
into different runs. This module loads the baseline build, which gives the same bits every
time (docs/experiments.md#deterministic-qp).
"""

from __future__ import annotations

import dataclasses
import sys
import types
import warnings
from typing import Literal, get_args

import numpy as np

from expert.errors import WBCInfeasible

BASELINE_BUILD = "proxsuite_pywrap"  # proxsuite's build without AVX2 / AVX-512 kernels

QPBackend = Literal["proxsuite", "qpsolvers"]
"""How :class:`QPSolver` solves: proxsuite's dense QP, warm-started, or through qpsolvers."""


def _import_baseline_proxsuite() -> types.ModuleType:
    """``proxsuite`` with its baseline build: its build chooser is told the CPU has no AVX2
    or AVX-512 while the package loads. Only the first import in a process can choose (two
    builds cannot live in one process); a later one gets what was loaded, with a warning."""
    if "proxsuite" not in sys.modules:
        chooser = types.ModuleType("proxsuite.instructionset")
        chooser.has_AVX512F = chooser.has_AVX2 = lambda: False
        sys.modules[chooser.__name__] = chooser
        try:
            import proxsuite
        finally:
            del sys.modules[chooser.__name__]
    import proxsuite

    build = getattr(getattr(proxsuite, "_submodule", None), "__name__", "").rsplit(".", 1)[-1]
    if build != BASELINE_BUILD:
        warnings.warn(f"proxsuite was imported before expert.wbc and loaded its {build!r} "
                      "build, whose solutions vary in the last bits from run to run; import "
                      "expert before proxsuite or qpsolvers for reproducible runs",
                      RuntimeWarning, stacklevel=2)
    return proxsuite


proxsuite = _import_baseline_proxsuite()
import qpsolvers  # noqa: E402  (after proxsuite: qpsolvers imports it too)

_INF = 1e20
_SOLVED = proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED


@dataclasses.dataclass(frozen=True)
class WBCProblem:
    hessian: np.ndarray  # (n, n)
    gradient: np.ndarray  # (n,)
    eq_matrix: np.ndarray  # (neq, n)
    eq_vector: np.ndarray  # (neq,)
    ineq_matrix: np.ndarray  # (nin, n)
    ineq_lower: np.ndarray  # (nin,)
    ineq_upper: np.ndarray  # (nin,)

    @classmethod
    def from_terms(cls, n: int, terms, eq_matrix, eq_vector, ineq_matrix, ineq_lower,
                   ineq_upper) -> WBCProblem:
        hessian = np.zeros((n, n))
        gradient = np.zeros(n)
        accumulate_terms(hessian, gradient, terms)
        return cls(hessian, gradient, eq_matrix, eq_vector, ineq_matrix, ineq_lower, ineq_upper)

    def copy(self) -> WBCProblem:
        """The same problem in arrays of its own."""
        return WBCProblem(*(np.array(getattr(self, f.name)) for f in dataclasses.fields(self)))

    @property
    def shape(self) -> tuple[int, int, int]:
        return self.hessian.shape[0], self.eq_matrix.shape[0], self.ineq_matrix.shape[0]

    def to_qpsolvers(self) -> qpsolvers.Problem:
        lower_finite = self.ineq_lower > -_INF / 2
        upper_finite = self.ineq_upper < _INF / 2
        G = np.vstack([self.ineq_matrix[upper_finite], -self.ineq_matrix[lower_finite]])
        h = np.concatenate([self.ineq_upper[upper_finite], -self.ineq_lower[lower_finite]])
        # Copies: the controller refills its problem's arrays every tick.
        return qpsolvers.Problem(self.hessian.copy(), self.gradient.copy(), G, h,
                                 self.eq_matrix.copy(), self.eq_vector.copy())


def accumulate_terms(hessian: np.ndarray, gradient: np.ndarray, terms) -> None:
    """Add each cost term's ``weight * |A x[cols] - b|^2`` (None: skipped), in order, to
    ``½ xᵀ hessian x + gradientᵀ x`` in place (constants dropped): ``hessian[cols, cols] +=
    w AᵀA`` and ``gradient[cols] -= w Aᵀ b``."""
    n = hessian.shape[0]
    diagonal = hessian.reshape(-1)[:: n + 1]  # a view on the diagonal
    for term in terms:
        if term is None:
            continue
        if term.matrix is None:
            cols = slice(term.start, term.start + len(term.target))
            diagonal[cols] += term.weight
            gradient[cols] -= term.weight * term.target
            continue
        cols = slice(term.start, term.start + term.matrix.shape[1])
        weighted = term.weight * term.matrix.T
        hessian[cols, cols] += weighted @ term.matrix
        gradient[cols] -= weighted @ term.target


class QPSolver:
    """Solves WBC problems; raises :class:`WBCInfeasible` (carrying the problem) on failure."""

    def __init__(self, backend: QPBackend = "proxsuite", eps_abs: float = 1e-6,
                 max_iter: int = 200):
        if backend not in get_args(QPBackend):
            raise ValueError(f"backend must be one of {get_args(QPBackend)}, got {backend!r}")
        self.backend = backend
        self.eps_abs = eps_abs
        self.max_iter = max_iter
        self._solvers: dict[tuple[int, int, int], proxsuite.proxqp.dense.QP] = {}

    def reset(self) -> None:
        """Drop the warm-started solvers."""
        self._solvers.clear()

    def solve(self, problem: WBCProblem) -> np.ndarray:
        if self.backend == "qpsolvers":
            return self._solve_qpsolvers(problem)
        shape = problem.shape
        args = (problem.hessian, problem.gradient, problem.eq_matrix, problem.eq_vector,
                problem.ineq_matrix, problem.ineq_lower, problem.ineq_upper)
        qp = self._solvers.get(shape)
        if qp is not None:
            qp.update(*args)
            qp.solve()
            x = self._solution(qp)
            if x is not None:
                return x
        # A new shape, or the warm start failed (with the first problem's preconditioner it
        # can report false infeasibility once the forces have moved far): solve from scratch.
        qp = proxsuite.proxqp.dense.QP(*shape)
        qp.settings.eps_abs = self.eps_abs
        qp.settings.max_iter = self.max_iter
        qp.settings.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        qp.init(*args)
        qp.solve()
        x = self._solution(qp)
        if x is None:
            self._solvers.pop(shape, None)
            raise WBCInfeasible(f"proxsuite: {qp.results.info.status.name} after "
                                f"{qp.results.info.iter} iterations", problem.to_qpsolvers())
        self._solvers[shape] = qp
        return x

    @staticmethod
    def _solution(qp) -> np.ndarray | None:
        """A copy of the QP's solution if it solved to finite values, else None."""
        results = qp.results
        if results.info.status != _SOLVED:
            return None
        x = results.x.copy()
        return x if np.isfinite(x).all() else None

    def _solve_qpsolvers(self, problem: WBCProblem) -> np.ndarray:
        qp_problem = problem.to_qpsolvers()
        solution = qpsolvers.solve_problem(qp_problem, solver="proxqp", eps_abs=self.eps_abs)
        if not solution.found or solution.x is None or not np.isfinite(solution.x).all():
            raise WBCInfeasible("qpsolvers/proxqp found no solution", qp_problem)
        return solution.x
