"""Gaitor's networks (paper, Sec. 3 and appendix): VAE with a 10-D robot latent, terrain
autoencoder, contact performance predictor, and the polar latent planner.

All networks are 256 units wide and three layers deep (two hidden layers of 256 and the output
layer), with ELU activations.
"""

from __future__ import annotations

import dataclasses

import torch
from torch import nn

from gaitor.data import WindowConfig
from gaitor.state import STATE_DIM


@dataclasses.dataclass(frozen=True)
class GaitorConfig:
    state_dim: int = STATE_DIM  # x_k
    # the window's sizes (checked against the window at training and loading)
    history: int = WindowConfig.history  # N encoder states (50 Hz)
    horizon: int = WindowConfig.horizon  # M decoder states (400 Hz)
    terrain_history: int = WindowConfig.terrain_history  # X_g samples (400 Hz)
    terrain_dim: int = 2  # X_g channels
    latent_dim: int = 10  # z_r
    terrain_latent_dim: int = 10  # z_g
    action_dim: int = 3  # (vx, vy, yaw_rate)
    contacts: int = 4
    width: int = 256
    depth: int = 3
    planner_bins: int = 32  # C radius bins

    @classmethod
    def for_window(cls, window: WindowConfig, **fields) -> GaitorConfig:
        """The config whose window sizes (:data:`WINDOW_SIZES`) are ``window``'s; ``fields``
        set the others."""
        return cls(**{name: getattr(window, name) for name in WINDOW_SIZES}, **fields)

    def check_window(self, window: WindowConfig) -> None:
        """Check that the networks' sizes fit the windows they are given.

        Raises:
            ValueError: naming the first of :data:`WINDOW_SIZES` where this config and
                ``window`` differ, and both values.
        """
        for name in WINDOW_SIZES:
            ours, theirs = getattr(self, name), getattr(window, name)
            if ours != theirs:
                raise ValueError(f"GaitorConfig.{name} is {ours} but WindowConfig.{name} is "
                                 f"{theirs}: the networks' sizes must match the windows (build "
                                 f"the model config with GaitorConfig.for_window(window))")


# The fields GaitorConfig shares with WindowConfig: the number of encoder states, decoder
# states and terrain samples.
WINDOW_SIZES = ("history", "horizon", "terrain_history")


def mlp(inputs: int, outputs: int, width: int, depth: int) -> nn.Sequential:
    """``depth`` linear layers: inputs -> width -> ... -> outputs, ELU between."""
    sizes = [inputs] + [width] * (depth - 1) + [outputs]
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:], strict=True)):
        layers.append(nn.Linear(a, b))
        if i < depth - 1:
            layers.append(nn.ELU())
    return nn.Sequential(*layers)


class GaitorVAE(nn.Module):
    """Encoder, decoder, terrain autoencoder and performance predictor."""

    def __init__(self, config: GaitorConfig = GaitorConfig()):
        super().__init__()
        c = config
        self.config = c
        self.encoder = mlp(c.history * c.state_dim, 2 * c.latent_dim, c.width, c.depth)
        self.terrain_encoder = mlp(c.terrain_history * c.terrain_dim, c.terrain_latent_dim,
                                   c.width, c.depth)
        self.terrain_decoder = mlp(c.terrain_latent_dim, c.terrain_history * c.terrain_dim,
                                   c.width, c.depth)  # training only
        context = c.action_dim + 1  # base-heading action and gait label
        self.decoder = mlp(c.latent_dim + c.terrain_latent_dim + context,
                           c.horizon * c.state_dim, c.width, c.depth)
        self.performance_predictor = mlp(c.latent_dim + context, c.horizon * c.contacts,
                                         c.width, c.depth)

    def encode(self, history: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(mean, log-variance) of q(z_r | X_r), each (B, latent), from (B, N, state)."""
        out = self.encoder(history.flatten(1))
        mean, logvar = out.chunk(2, dim=-1)
        return mean, logvar.clamp(-12.0, 6.0)

    def encode_terrain(self, terrain: torch.Tensor) -> torch.Tensor:
        """z_g (B, terrain latent) from X_g history (B, N_t, 2)."""
        return self.terrain_encoder(terrain.flatten(1))

    def decode(self, z: torch.Tensor, z_g: torch.Tensor, command: torch.Tensor,
               gait: torch.Tensor) -> torch.Tensor:
        """(B, M, state) future states from z_r, z_g, action (B, 3) and gait label (B, 1)."""
        out = self.decoder(torch.cat([z, z_g, command, gait], dim=-1))
        return out.view(-1, self.config.horizon, self.config.state_dim)

    def contact_logits(self, z: torch.Tensor, command: torch.Tensor,
                       gait: torch.Tensor) -> torch.Tensor:
        """(B, M, 4) contact logits of the performance predictor."""
        out = self.performance_predictor(torch.cat([z, command, gait], dim=-1))
        return out.view(-1, self.config.horizon, self.config.contacts)

    def forward(self, batch: dict, sample: bool = True) -> dict:
        mean, logvar = self.encode(batch["encoder"])
        z = mean + torch.randn_like(mean) * torch.exp(0.5 * logvar) if sample else mean
        z_g = self.encode_terrain(batch["terrain"])
        terrain_recon = self.terrain_decoder(z_g).view_as(batch["terrain"])
        return {"mean": mean, "logvar": logvar, "z": z, "z_g": z_g,
                "recon": self.decode(z, z_g, batch["command"], batch["gait"]),
                "contact_logits": self.contact_logits(z, batch["command"], batch["gait"]),
                "terrain_recon": terrain_recon}


class LatentPlanner(nn.Module):
    """Radius of the latent ellipse from the phase and the terrain latent (paper, Sec. 3.4).

    A softmax over ``C`` radius bins; the radius is the bins' centres weighted by it.
    """

    def __init__(self, config: GaitorConfig, max_radius: float):
        super().__init__()
        self.net = mlp(2 + config.terrain_latent_dim, config.planner_bins, config.width,
                       config.depth)
        self.register_buffer("bins", torch.linspace(0.0, max_radius, config.planner_bins))

    def forward(self, phase: torch.Tensor, z_g: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(radius (B,), logits (B, C)) for phase (B,) [rad] and z_g (B, terrain latent)."""
        logits = self.net(torch.cat([torch.sin(phase)[:, None], torch.cos(phase)[:, None], z_g],
                                    dim=-1))
        radius = (torch.softmax(logits, dim=-1) * self.bins).sum(dim=-1)
        return radius, logits

    def bin_of(self, radius: torch.Tensor) -> torch.Tensor:
        """Index of the bin nearest to each radius (B,)."""
        return torch.argmin((radius[:, None] - self.bins[None, :]).abs(), dim=-1)


def latent_phase_radius(z0: torch.Tensor, z1: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """The paper's polar coordinates: phi = atan2(z0, z1), R = |(z0, z1)|."""
    return torch.atan2(z0, z1), torch.sqrt(z0 * z0 + z1 * z1)


def planner_latents(radius: torch.Tensor, phase: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """The planner's overwrite of z0, z1: R sin(phi), R sin(phi + pi/2)."""
    return radius * torch.sin(phase), radius * torch.sin(phase + torch.pi / 2)
