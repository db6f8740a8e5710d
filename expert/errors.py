"""Exceptions of the expert controller."""

from __future__ import annotations

from gaitor_env.errors import DatasetError  # noqa: F401  (the dataset's error, re-exported)


class ExpertError(RuntimeError):
    """Base class of the expert's errors."""


class WBCInfeasible(ExpertError):
    """The whole-body QP has no solution (or the solver failed); carries the problem."""

    def __init__(self, message: str, problem=None):
        super().__init__(message)
        self.problem = problem  # the qpsolvers.Problem that failed


class ControllerGaveUp(ExpertError):
    """The whole-body QP failed too many ticks in a row; the controller stops commanding."""
