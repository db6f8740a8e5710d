"""Gaitor: a unified latent representation across trot, crawl and pace, and the closed-loop
controller built on it (Mitchell et al., CoRL 2024)."""

from gaitor.checkpoint import GaitorBundle, load_checkpoint, save_checkpoint
from gaitor.model import GaitorConfig, GaitorVAE, LatentPlanner
from gaitor.training import TrainConfig, train_gaitor


def __getattr__(name: str):
    # GaitorPolicy pulls in the whole expert (pinocchio, the WBC): import it on first use.
    if name in ("GaitorPolicy", "GaitorPolicyConfig", "GaitorTick"):
        from gaitor import policy

        return getattr(policy, name)
    raise AttributeError(f"module 'gaitor' has no attribute {name!r}")


__all__ = ["GaitorBundle", "GaitorConfig", "GaitorPolicy", "GaitorPolicyConfig", "GaitorTick",
           "GaitorVAE", "LatentPlanner", "TrainConfig", "load_checkpoint", "save_checkpoint",
           "train_gaitor"]
