"""Gaitor: a unified latent representation across trot, crawl and pace, and the closed-loop
controller built on it (Mitchell et al., CoRL 2024)."""

import importlib

from gaitor.checkpoint import GaitorBundle, load_checkpoint, save_checkpoint
from gaitor.model import GaitorConfig, GaitorVAE, LatentPlanner

# Imported on first use: the policy pulls in the whole expert (pinocchio, the WBC), and the
# policy itself needs none of the training code.
_LAZY = {"GaitorPolicy": "gaitor.policy", "GaitorPolicyConfig": "gaitor.policy",
         "GaitorTick": "gaitor.policy", "TrainConfig": "gaitor.training",
         "train_gaitor": "gaitor.training"}


def __getattr__(name: str) -> object:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'gaitor' has no attribute {name!r}")


__all__ = ["GaitorBundle", "GaitorConfig", "GaitorPolicy", "GaitorPolicyConfig", "GaitorTick",
           "GaitorVAE", "LatentPlanner", "TrainConfig", "load_checkpoint", "save_checkpoint",
           "train_gaitor"]
