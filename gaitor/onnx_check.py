"""The ONNX models checked against the numpy runtime on inputs recorded in closed loop.

:func:`record_inputs` runs the numpy :class:`~gaitor.policy.GaitorPolicy` in GaitorPallet-v0
and keeps, at every tick, the input each network has or would have then (flat, normalised, as
the numpy networks take it); :func:`max_differences` evaluates both runtimes on them one input
at a time (batch 1, as the policy does).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import gaitor_env
from gaitor.checkpoint import GaitorBundle
from gaitor.numpy_mlp import from_torch
from gaitor.onnx_runtime import OnnxNetwork, OnnxPlanner
from gaitor.policy import GaitorPolicy
from gaitor_env.gaits import GAIT_TABLE

RECORDED = ("robot_encoder", "terrain_encoder", "decoder", "performance_predictor", "planner")


def _snapshot(policy: GaitorPolicy) -> dict[str, np.ndarray]:
    """Each network's flat input after the policy's last tick (float32)."""
    rt = policy.runtime
    z, z_g, context = policy.last_tick.latent, rt.z_g, rt.context
    phi = float(rt.phi)
    planner = np.concatenate([[np.sin(phi), np.cos(phi)], z_g])  # (sin, cos, z_g)
    return {"robot_encoder": policy.history.encoder_input(),
            "terrain_encoder": policy.terrain.encoder_input()[0],
            "decoder": np.concatenate([z, z_g, context]),
            "performance_predictor": np.concatenate([z, context]),
            "planner": planner.astype(np.float32)}


def record_inputs(bundle: GaitorBundle, ticks: int, seed: int,
                  command: dict | None = None) -> dict[str, np.ndarray]:
    """(ticks, inputs) float32 per network of :data:`RECORDED`: the inputs of the numpy policy
    walking the pallet course of ``seed`` (the evaluation's) with ``command`` (default the
    trot's evaluation command); an episode that ends is followed by the next seed's.

    Raises:
        ValueError: if ``ticks`` is not a positive int.
    """
    if not isinstance(ticks, int) or ticks < 1:
        raise ValueError(f"ticks must be a positive int, got {ticks!r}")
    command = GAIT_TABLE["trot"].evaluation_command if command is None else command
    env = gym.make(gaitor_env.ENV_ID, command=command, max_episode_steps=ticks + 1).unwrapped
    policy = GaitorPolicy(bundle)
    rows: dict[str, list[np.ndarray]] = {name: [] for name in RECORDED}
    obs, _ = env.reset(seed=seed)
    while len(rows["decoder"]) < ticks:
        obs, _, terminated, truncated, _ = env.step(policy.act(obs))
        for name, x in _snapshot(policy).items():
            rows[name].append(x)
        if terminated or truncated:
            seed += 1
            obs, _ = env.reset(seed=seed)
            policy.reset()
    env.close()
    return {name: np.asarray(x, dtype=np.float32) for name, x in rows.items()}


def _numpy_planner(bundle: GaitorBundle):
    """(logits, radius) of the planner on numpy for one (sin, cos, z_g) input."""
    net, bins = from_torch(bundle.planner.net), bundle.planner.bins.numpy().astype(np.float32)

    def planner(x: np.ndarray) -> tuple[np.ndarray, np.float32]:
        logits = net(x)
        p = np.exp(logits - logits.max())
        return logits, (p / p.sum()) @ bins

    return planner


def max_differences(bundle: GaitorBundle, inputs: dict[str, np.ndarray],
                    sessions: dict) -> dict[str, float]:
    """The largest absolute difference between each network's outputs on onnxruntime
    (``sessions``, :func:`gaitor.onnx_runtime.onnx_sessions`) and on numpy (all its outputs,
    in the networks' normalised units; logits for the performance predictor and the planner)
    over the rows of ``inputs`` (:func:`record_inputs`); ``"contact_probability"``: of the
    predictor's logits as the runtime passes them on (sigmoid), ``"planner_radius"``: of the
    planner's radius [latent units]."""
    vae, c = bundle.vae, bundle.vae.config
    pairs = {"robot_encoder": (from_torch(vae.encoder, slice(0, c.latent_dim)),
                               OnnxNetwork(sessions["robot_encoder"], "z_r_mean")),
             "terrain_encoder": (from_torch(vae.terrain_encoder),
                                 OnnxNetwork(sessions["terrain_encoder"], "z_g")),
             "decoder": (from_torch(vae.decoder), OnnxNetwork(sessions["decoder"], "states")),
             "performance_predictor": (from_torch(vae.performance_predictor),
                                       OnnxNetwork(sessions["performance_predictor"],
                                                   "contact_logits"))}
    out = {name: max(float(np.abs(ours(x) - theirs(x)).max()) for x in inputs[name])
           for name, (ours, theirs) in pairs.items()}
    ours, theirs = pairs["performance_predictor"]
    out["contact_probability"] = max(float(np.abs(_sigmoid(ours(x)) - _sigmoid(theirs(x))).max())
                                     for x in inputs["performance_predictor"])
    numpy_planner, onnx_planner = _numpy_planner(bundle), OnnxPlanner(sessions["planner"])
    radius = OnnxNetwork(sessions["planner"], "radius")
    logits, radii = [], []
    for x in inputs["planner"]:
        ours, r = numpy_planner(x)
        logits.append(float(np.abs(ours - onnx_planner(x)).max()))
        phase_z_g = np.concatenate([[np.arctan2(x[0], x[1])], x[2:]])
        radii.append(abs(float(r) - float(radius(phase_z_g)[0])))
    out["planner"], out["planner_radius"] = max(logits), max(radii)
    return out


def _sigmoid(logits: np.ndarray) -> np.ndarray:
    """The contact probabilities of logits, as :meth:`gaitor.runtime.GaitorRuntime.decode`
    gives them."""
    return 1.0 / (1.0 + np.exp(-logits))


__all__ = ["RECORDED", "max_differences", "record_inputs"]
