"""The expert: Dynamic-Gaits-style motion planning and a whole-body QP controller for ANYmal C."""

from expert.controller import ExpertConfig, ExpertController, ExpertTick
from expert.errors import ControllerGaveUp, ExpertError, WBCInfeasible
from expert.footstep import FootstepPlanner, FootstepState, HeuristicFootstepPlanner
from expert.gaits import CRAWL, GAITS, PACE, TROT, Gait

__all__ = ["CRAWL", "ControllerGaveUp", "ExpertConfig", "ExpertController", "ExpertError",
           "ExpertTick", "FootstepPlanner", "FootstepState", "GAITS", "Gait",
           "HeuristicFootstepPlanner", "PACE", "TROT", "WBCInfeasible"]
