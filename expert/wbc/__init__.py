"""Whole-body control of ANYmal C: a weighted QP over accelerations and contact forces."""

from expert.wbc.controller import (
    PYRAMID_SHAPES,
    PyramidShape,
    WBCCommand,
    WBCConfig,
    WBCReference,
    WholeBodyController,
)
from expert.wbc.qp import QPBackend, QPSolver, WBCProblem
from expert.wbc.unloading import unloading_caps

__all__ = ["PYRAMID_SHAPES", "PyramidShape", "QPBackend", "QPSolver", "WBCCommand", "WBCConfig",
           "WBCProblem", "WBCReference", "WholeBodyController", "unloading_caps"]
