"""Whole-body control of ANYmal C: a weighted QP over accelerations and contact forces."""

from expert.wbc.controller import WBCCommand, WBCConfig, WBCReference, WholeBodyController
from expert.wbc.qp import QPBackend, QPSolver, WBCProblem
from expert.wbc.unloading import unloading_caps

__all__ = ["QPBackend", "QPSolver", "WBCCommand", "WBCConfig", "WBCProblem", "WBCReference",
           "WholeBodyController", "unloading_caps"]
