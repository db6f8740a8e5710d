"""Gaitor's networks at the control rate: the staged robot encoder, the terrain encoder, the
latent planner's radius table and phase, the decoder and the performance predictor.

Per tick the planner overwrites z0, z1 of the robot latent with R sin(phi), R sin(phi + pi/2)
(paper, Sec. 3.4), R the planner's radius at the latent phase phi and the terrain latent z_g.
The robot encoder's evaluation is spread over ``encoder_stages`` ticks
(:class:`gaitor.numpy_mlp.StagedMLP`), the next one starting on the history of the tick after
the last one ends; z_g is refreshed once per encoder evaluation, half-way through it, and the
planner's radius for it tabulated round the circle (docs/experiments.md#encoder-stages).
The networks run on numpy (the default) or on onnxruntime (:mod:`gaitor.onnx_runtime`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np

from gaitor.checkpoint import GaitorBundle
from gaitor.history import StateHistory, TerrainHistory, standardize
from gaitor.numpy_mlp import StagedMLP, from_torch
from gaitor.policy_config import RUNTIMES, Runtime
from gaitor.state import STATE_SLICES
from gaitor_env.constants import CONTROL_DT_S, NUM_LEGS

RADIUS_TABLE = 64  # phases at which the planner's radius is evaluated for each z_g
DECODED_STEPS = 8  # decoded states (20 ms) whose feet the policy reads


def decoded_outputs(state_dim: int) -> np.ndarray:
    """Indices of the decoder outputs the policy reads: the whole next state, then the feet of
    the first DECODED_STEPS states (the rest of the horizon is not evaluated)."""
    feet = np.arange(state_dim)[STATE_SLICES["ee"]]
    return np.concatenate([np.arange(state_dim)]
                          + [k * state_dim + feet for k in range(DECODED_STEPS)])


@dataclasses.dataclass(frozen=True)
class RuntimeNetworks:
    """The networks of a :class:`GaitorRuntime`, each called with a float32 array of its
    inputs side by side in the last axis (normalised as in training) and giving its outputs."""

    # history (N * 62,) -> posterior mean of z_r (10,) over its stages (or a stand-in with
    # the same calls, gaitor.onnx_runtime.OnnxStaged)
    encoder: StagedMLP
    terrain_encoder: Callable[[np.ndarray], np.ndarray]  # X_g (1, N_t * 2) -> z_g (1, 10)
    decoder: Callable[[np.ndarray], np.ndarray]  # (z_r, z_g, context) -> decoded_outputs
    foot_decoder: Callable[[np.ndarray], np.ndarray]  # the same -> feet of tick 1 (12,)
    predictor: Callable[[np.ndarray], np.ndarray]  # (z_r, context) -> logits (M * 4,)
    planner: Callable[[np.ndarray], np.ndarray]  # (..., (sin, cos, z_g)) -> logits (..., C)


def numpy_networks(bundle: GaitorBundle, encoder_stages: int) -> RuntimeNetworks:
    """The networks of ``bundle`` on numpy (:mod:`gaitor.numpy_mlp`), float32, the robot
    encoder spread over ``encoder_stages`` ticks, the decoder evaluating only the outputs the
    policy reads."""
    vae, c = bundle.vae, bundle.vae.config
    decoder = from_torch(vae.decoder)
    # Only the posterior mean is used at deployment.
    return RuntimeNetworks(
        encoder=StagedMLP(from_torch(vae.encoder, slice(0, c.latent_dim)), encoder_stages),
        terrain_encoder=from_torch(vae.terrain_encoder),
        decoder=decoder.select(decoded_outputs(c.state_dim)),
        foot_decoder=decoder.select(STATE_SLICES["ee"]),  # the feet of tick 1
        predictor=from_torch(vae.performance_predictor),
        planner=from_torch(bundle.planner.net))


@dataclasses.dataclass(frozen=True)
class DecodedMotion:
    """What the decoder and the performance predictor give for one tick."""

    state: np.ndarray  # (62,) float32 the next state x_{k+1}, physical units
    feet: np.ndarray  # (DECODED_STEPS, 4, 3) float32 [m] feet of the next states, base frame
    contacts: np.ndarray  # (M, 4) contact probabilities of the next M ticks


class GaitorRuntime:
    """The trained networks of ``bundle`` in numpy, and the latent state between ticks.

    Between ticks it holds the posterior mean of z_r (:attr:`mean`), z_g (:attr:`z_g`), the
    latent phase :attr:`phi` [rad] with the radius :attr:`radius` there, and the normalised
    command context (:attr:`context`: base-heading action (3,) and gait label).

    Args:
        bundle: the trained Gaitor.
        encoder_stages: ticks one evaluation of the robot encoder is spread over (on
            onnxruntime the encoder runs whole at the last of them).
        runtime: what runs the networks: "numpy" (:func:`numpy_networks`) or "onnx"
            (:func:`gaitor.onnx_runtime.onnx_networks`, which needs the ``onnx`` extra).
        onnx_dir: with "onnx", the folder of ``scripts/export_onnx.py``'s files of this
            checkpoint; "" exports them from ``bundle`` at construction.

    Raises:
        ValueError: for an unknown ``runtime``, or ONNX files of other weights.
    """

    def __init__(self, bundle: GaitorBundle, encoder_stages: int, runtime: Runtime = "numpy",
                 onnx_dir: str = ""):
        c = bundle.vae.config
        self.model_config = c
        self.dims = bundle.latent_dims  # (d0, d1) of z0, z1 in z_r
        if runtime == "numpy":
            nets = numpy_networks(bundle, encoder_stages)
        elif runtime == "onnx":
            from gaitor.onnx_runtime import onnx_networks

            nets = onnx_networks(bundle, encoder_stages, onnx_dir)
        else:
            raise ValueError(f"runtime must be one of {RUNTIMES}, got {runtime!r}")
        self.networks = nets
        self.encoder, self.terrain_encoder = nets.encoder, nets.terrain_encoder
        self.decoder, self.foot_decoder = nets.decoder, nets.foot_decoder
        self.predictor, self.planner = nets.predictor, nets.planner
        self.bins = bundle.planner.bins.numpy().astype(np.float32)  # (C,) radius bin values
        phases = 2 * np.pi * np.arange(RADIUS_TABLE) / RADIUS_TABLE
        self._table_input = np.zeros((RADIUS_TABLE, 2 + c.terrain_latent_dim),
                                     dtype=np.float32)  # (sin, cos, z_g) of each table phase
        self._table_input[:, 0], self._table_input[:, 1] = np.sin(phases), np.cos(phases)
        self.stats = {k: (m.astype(np.float32), s.astype(np.float32))
                      for k, (m, s) in bundle.normalizer.stats.items()}
        feet = STATE_SLICES["ee"]
        self._decoded_stats = [np.concatenate([v, np.tile(v[feet], DECODED_STEPS)])
                               for v in self.stats["decoder"]]  # of the decoder's outputs
        # of each foot's own horizontal position in the foot decoder's output
        self._foot_stats = [v[feet].reshape(NUM_LEGS, 3)[:, :2] for v in self.stats["decoder"]]
        self.mean = np.zeros(c.latent_dim, dtype=np.float32)
        self.z_g: np.ndarray | None = None
        self.phi: float | None = None
        self.radius = 0.0
        self.context: np.ndarray | None = None
        self._context_key: tuple[bytes, float] | None = None  # the command of the context
        self._radius_table: list[float] = []

    def reset(self, history: StateHistory) -> None:
        """Start an episode: encode ``history`` at once; the phase starts at the next
        :meth:`latents`, where the encoding is."""
        self.encoder.reset()
        self.mean = self.encoder(history.encoder_input())
        self.z_g, self.phi, self.radius, self.context = None, None, 0.0, None

    def latents(self, tick: int, history: StateHistory,
                terrain: TerrainHistory) -> tuple[np.ndarray, np.ndarray]:
        """(z_r (10,), z_g (10,)) float32 for episode tick ``tick``: one encoder stage, z_g
        refreshed at its ticks, z0, z1 overwritten by the planner at the phase :attr:`phi`."""
        mean = self._encode(history)
        stages = self.encoder.stages
        if self.z_g is None or tick % stages == stages // 2:
            self.refresh_terrain(terrain)
        z_g = self.z_g
        d0, d1 = self.dims
        if self.phi is None:  # start the phase where the encoding is
            self.phi = math.atan2(float(mean[d0]), float(mean[d1]))
        self.radius = self.radius_at(self.phi)
        z = mean.copy()  # float32, as the networks give it
        z[d0] = self.radius * math.sin(self.phi)
        z[d1] = self.radius * math.sin(self.phi + math.pi / 2)
        return z, z_g

    def advance(self, cadence_hz: float) -> None:
        """Advance the latent phase by one tick of the cadence [Hz]."""
        self.phi += 2 * math.pi * cadence_hz * CONTROL_DT_S

    def _encode(self, history: StateHistory) -> np.ndarray:
        """The posterior mean of z_r (10,) after one stage of the encoder's evaluation."""
        if not self.encoder.busy:
            self.encoder.start(history.encoder_input())
        out = self.encoder.step()
        if out is not None:
            self.mean = out
        return self.mean

    def refresh_terrain(self, terrain: TerrainHistory) -> None:
        """z_g from the terrain history, and the planner's radius for it at RADIUS_TABLE
        phases round the circle (one batched evaluation; :meth:`radius_at` interpolates)."""
        self.z_g = self.terrain_encoder(terrain.encoder_input())[0]
        self._table_input[:, 2:] = self.z_g
        logits = self.planner(self._table_input)
        p = np.exp(logits - logits.max(axis=1, keepdims=True))
        self._radius_table = ((p / p.sum(axis=1, keepdims=True)) @ self.bins).tolist()

    def radius_at(self, phi: float) -> float:
        """The planner's radius at the phase ``phi`` [rad], interpolated linearly in the table
        of :meth:`refresh_terrain` (plain floats: numpy's per-call cost is most of this)."""
        x = (float(phi) / (2 * math.pi)) % 1.0 * RADIUS_TABLE
        i = int(x)
        f = x - i
        table = self._radius_table
        return (1.0 - f) * table[i % RADIUS_TABLE] + f * table[(i + 1) % RADIUS_TABLE]

    def command_context(self, command: np.ndarray, gait: np.float32) -> np.ndarray:
        """(4,) float32 the decoder's context, kept as :attr:`context`: the base-heading action
        ``command`` (3,) (v_x, v_y [m/s], yaw rate [rad/s], base frame) normalised, then the
        gait label."""
        key = (command.tobytes(), float(gait))
        if self.context is None or key != self._context_key:  # else the command stayed
            self.context = np.concatenate([standardize(command, self.stats["command"]), [gait]])
            self._context_key = key
        return self.context

    def decode(self, z: np.ndarray, z_g: np.ndarray, context: np.ndarray) -> DecodedMotion:
        """The decoded next state and feet, and the predicted contacts, for z_r (10,), z_g (10,)
        and ``context`` (4,)."""
        c = self.model_config
        mean, std = self._decoded_stats
        out = self.decoder(np.concatenate([z, z_g, context]))
        out = out * std + mean
        state, feet = out[:c.state_dim], out[c.state_dim:]
        logits = self.predictor(np.concatenate([z, context]))
        return DecodedMotion(state, feet.reshape(DECODED_STEPS, NUM_LEGS, 3),
                             1.0 / (1.0 + np.exp(-logits.reshape(c.horizon, c.contacts))))

    def own_feet_at(self, phi: np.ndarray) -> np.ndarray:
        """(4, 2) [m] base frame: each foot's horizontal position at tick 1 decoded with the
        latent phase ``phi`` (4,) [rad] of that foot (the planner's radius there), and the last
        tick's other latents and context."""
        radius = np.array([self.radius_at(p) for p in phi])
        x = np.tile(np.concatenate([self.mean, self.z_g, self.context]), (NUM_LEGS, 1))
        d0, d1 = self.dims
        x[:, d0], x[:, d1] = radius * np.sin(phi), radius * np.cos(phi)
        legs = np.arange(NUM_LEGS)
        mean, std = self._foot_stats
        return self.foot_decoder(x).reshape(NUM_LEGS, NUM_LEGS, 3)[legs, legs, :2] * std + mean


__all__ = ["DECODED_STEPS", "RADIUS_TABLE", "DecodedMotion", "GaitorRuntime", "RuntimeNetworks",
           "decoded_outputs", "numpy_networks"]
