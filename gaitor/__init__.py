"""Gaitor: a unified latent representation across trot, crawl and pace, and the closed-loop
controller built on it (Mitchell et al., CoRL 2024)."""

import importlib

# Imported on first use: the model and checkpoints need torch, the policy pulls in the whole
# expert (pinocchio, the WBC) and needs none of the training code, and the command lines of
# gaitor.cli need none of it to start.
_LAZY = {"GaitorBundle": "gaitor.checkpoint", "load_checkpoint": "gaitor.checkpoint",
         "save_checkpoint": "gaitor.checkpoint", "GaitorConfig": "gaitor.model",
         "GaitorVAE": "gaitor.model", "LatentPlanner": "gaitor.model",
         "GaitorPolicy": "gaitor.policy", "GaitorPolicyConfig": "gaitor.policy_config",
         "GaitorTick": "gaitor.policy", "TrainConfig": "gaitor.training",
         "train_gaitor": "gaitor.training"}


def __getattr__(name: str) -> object:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'gaitor' has no attribute {name!r}")


__all__ = ["GaitorBundle", "GaitorConfig", "GaitorPolicy", "GaitorPolicyConfig", "GaitorTick",
           "GaitorVAE", "LatentPlanner", "TrainConfig", "load_checkpoint", "save_checkpoint",
           "train_gaitor"]
