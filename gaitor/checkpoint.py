"""A trained Gaitor (:class:`GaitorBundle`) and its checkpoint file.

A checkpoint holds state_dicts and plain configs only, and is read with
``torch.load(..., weights_only=True)``: loading one runs no code. The policy loads through this
module without importing the training code.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import torch

from expert.weights_file import read_weights_only
from gaitor.data import Normalizer, WindowConfig
from gaitor.model import GaitorConfig, GaitorVAE, LatentPlanner
from gaitor_env.io import atomic_path

if TYPE_CHECKING:  # (the training's; the policy does not import it)
    from gaitor.losses import LossConfig

CHECKPOINT_FORMAT = "gaitor.model/1"


@dataclasses.dataclass
class GaitorBundle:
    """A trained Gaitor: networks, normalisation and the latent layout."""

    vae: GaitorVAE
    planner: LatentPlanner
    normalizer: Normalizer
    latent_dims: tuple[int, int]  # (z0, z1): the two lowest-variance latent dimensions
    window: WindowConfig
    posterior_variance: np.ndarray  # (latent,) mean posterior variance per latent dimension
    metrics: dict


def save_checkpoint(path: str | Path, vae: GaitorVAE, planner: LatentPlanner,
                    norm: Normalizer, dims: tuple[int, int], window: WindowConfig,
                    model_config: GaitorConfig, loss: LossConfig, metrics: dict,
                    provenance: dict) -> Path:
    """Write a weights-only checkpoint atomically (to a temporary file, then renamed).

    Raises:
        ValueError: if ``model_config``'s sizes do not match ``window``'s.
    """
    model_config.check_window(window)
    data = {
        "format": CHECKPOINT_FORMAT, "vae": vae.state_dict(), "planner": planner.state_dict(),
        "normalizer": norm.state_dict(), "latent_dims": list(dims),
        "config": dataclasses.asdict(model_config), "window": dataclasses.asdict(window),
        "loss": dataclasses.asdict(loss), "metrics": metrics, "provenance": provenance,
    }
    path = Path(path)
    with atomic_path(path) as tmp:
        torch.save(data, tmp)
    return path


GAITOR_CHECKPOINT = "a Gaitor checkpoint (state_dicts + configs) written by scripts/train_gaitor.py"


def load_checkpoint(path: str | Path, device: str = "cpu") -> GaitorBundle:
    """Load a checkpoint of :func:`save_checkpoint` (``weights_only=True``: no code runs).

    Raises:
        FileNotFoundError: if there is no such file.
        ValueError: naming the file, if it is a directory, not a torch checkpoint, one with
            pickled objects (refused), not a Gaitor checkpoint, lacks a key, or its weights
            do not fit the model its config describes.
    """
    path = Path(path)
    data = read_weights_only(path, "Gaitor", GAITOR_CHECKPOINT, CHECKPOINT_FORMAT, device)
    try:
        return _bundle(data)
    except KeyError as err:
        raise ValueError(f"{path} lacks {err} (expected {GAITOR_CHECKPOINT})") from None
    except (TypeError, ValueError, RuntimeError, AttributeError, IndexError) as err:
        raise ValueError(f"{path}: {err} (the weights and configs of {GAITOR_CHECKPOINT} "
                         f"must fit together)") from None


def _bundle(data: dict) -> GaitorBundle:
    """The networks of a checkpoint's dict (raises as torch and the configs do)."""
    model_config = GaitorConfig(**data["config"])
    window = WindowConfig(**data["window"])
    model_config.check_window(window)
    vae = GaitorVAE(model_config)
    vae.load_state_dict(data["vae"])
    planner = LatentPlanner(model_config, float(data["planner"]["bins"][-1]))
    planner.load_state_dict(data["planner"])
    vae.eval()
    planner.eval()
    return GaitorBundle(vae=vae, planner=planner,
                        normalizer=Normalizer.from_state_dict(data["normalizer"]),
                        latent_dims=tuple(data["latent_dims"]), window=window,
                        posterior_variance=np.asarray(data["metrics"]["posterior_variance"]),
                        metrics=data["metrics"])

__all__ = ["CHECKPOINT_FORMAT", "GAITOR_CHECKPOINT", "GaitorBundle", "load_checkpoint",
           "save_checkpoint"]
