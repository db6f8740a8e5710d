"""Gaitor's losses: ELBO with GECO-tuned beta, contact BCE, terrain autoencoder, planner."""

from __future__ import annotations

import dataclasses
import math

import torch
import torch.nn.functional as F


@dataclasses.dataclass(frozen=True)
class LossConfig:
    contact_weight: float = 1.0  # gamma of the BCE term
    # GECO's tolerance on the normalised MSE: loose enough that most latent dimensions
    # collapse to the prior and the gait phase runs round the other two, as in the paper
    # (docs/experiments.md#geco-tolerance).
    reconstruction_target: float = 0.4
    beta_init: float = 1e-3
    beta_min: float = 1e-6
    beta_max: float = 1.0
    geco_step: float = 0.05  # step size of log(beta)
    geco_smoothing: float = 0.99  # moving average of the constraint
    # Weight of the phase-consistency term of the fine-tuning stage (beyond the paper; see
    # :func:`phase_rotation_loss` and docs/experiments.md#phase-stage); 0 leaves it out.
    phase_weight: float = 1.0


class GECO:
    """Generalised ELBO with Constrained Optimisation (Rezende & Viola, 2018).

    The reconstruction error is a constraint ``MSE <= target``; beta multiplies the KL term
    and plays the inverse of the Lagrange multiplier. While the (smoothed) constraint is
    violated beta shrinks, so reconstruction gets more weight; once it is met beta grows and
    the posterior is pushed toward the prior.
    """

    def __init__(self, config: LossConfig = LossConfig()):
        self.config = config
        self.beta = config.beta_init
        self.constraint = None  # moving average of MSE - target

    def update(self, mse: float) -> float:
        c = self.config
        value = mse - c.reconstruction_target
        self.constraint = value if self.constraint is None else (
            c.geco_smoothing * self.constraint + (1 - c.geco_smoothing) * value)
        self.beta = float(min(max(self.beta * math.exp(-c.geco_step * self.constraint
                                                       / c.reconstruction_target),
                                  c.beta_min), c.beta_max))
        return self.beta

    def state_dict(self) -> dict:
        return {"beta": self.beta, "constraint": self.constraint}


def kl_divergence(mean: torch.Tensor, logvar: torch.Tensor) -> torch.Tensor:
    """KL(q(z|x) || N(0, I)) summed over the latent and averaged over the batch."""
    return 0.5 * (mean.pow(2) + logvar.exp() - 1.0 - logvar).sum(dim=-1).mean()


def vae_losses(out: dict, batch: dict, beta: float, config: LossConfig = LossConfig()) -> dict:
    """Loss terms of one batch; ``total`` is what the optimiser minimises.

    ``total = MSE + beta KL + gamma BCE + MSE(X_g)``: the terrain encoder gets gradients from
    the decoder's MSE (through z_g) and from its own decoder (the paper's L_TER).
    """
    mse = F.mse_loss(out["recon"], batch["decoder"])
    kl = kl_divergence(out["mean"], out["logvar"])
    bce = F.binary_cross_entropy_with_logits(out["contact_logits"], batch["contact"])
    terrain = F.mse_loss(out["terrain_recon"], batch["terrain"])
    total = mse + beta * kl + config.contact_weight * bce + terrain
    return {"total": total, "mse": mse, "kl": kl, "bce": bce, "terrain": terrain}


def rotate_phase(z0: torch.Tensor, z1: torch.Tensor,
                 angle: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(z0, z1) turned by ``angle`` [rad] in phi = atan2(z0, z1): R sin(phi + a), R cos(phi + a)."""
    c, s = torch.cos(angle), torch.sin(angle)
    return z0 * c + z1 * s, z1 * c - z0 * s


def phase_rotation_loss(early: torch.Tensor, late: torch.Tensor,
                        advance: torch.Tensor) -> torch.Tensor:
    """Phase consistency (beyond the paper): the (z0, z1) posterior means of a window and of
    one ``advance`` [rad] of gait phase later, (B, 2) each, should differ by that rotation.

    The deployed planner turns phi at the cadence; this asks the encoder for the same. The
    squared error is divided by the batch's mean squared radius (not differentiated), so
    shrinking the ring does not satisfy it.
    """
    z0, z1 = rotate_phase(early[:, 0], early[:, 1], advance)
    error = (late[:, 0] - z0) ** 2 + (late[:, 1] - z1) ** 2
    scale = 0.5 * (early.pow(2).sum(-1) + late.pow(2).sum(-1)).mean().detach()
    return error.mean() / scale.clamp_min(1e-6)


def contact_accuracy(logits: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Fraction of (tick, foot) contact states predicted right."""
    return ((logits > 0).float() == target).float().mean()


def planner_loss(radius: torch.Tensor, logits: torch.Tensor, target_radius: torch.Tensor,
                 target_bin: torch.Tensor) -> torch.Tensor:
    """MSE on the radius plus cross-entropy against the target's bin (paper, L_PLAN)."""
    return F.mse_loss(radius, target_radius) + F.cross_entropy(logits, target_bin)
