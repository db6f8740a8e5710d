"""Gaitor's five deployed networks as ONNX models (opset :data:`ONNX_OPSET`), for running them
outside Python (docs/deployment.md).

Each model is exported with ``torch.onnx.export`` from the trained torch modules of a
:class:`~gaitor.checkpoint.GaitorBundle`, float32, with a dynamic batch axis ``batch``:

==========================  =================================  ================================
file                        inputs (float32)                   outputs (float32)
==========================  =================================  ================================
robot_encoder.onnx          history (batch, N, 62)             z_r_mean (batch, 10)
terrain_encoder.onnx        terrain (batch, N_t, 2)            z_g (batch, 10)
decoder.onnx                z_r, z_g (batch, 10), command      states (batch, M, 62)
                            (batch, 3), gait (batch, 1)
performance_predictor.onnx  z_r (batch, 10), command, gait     contact_logits (batch, M, 4)
planner.onnx                phase (batch,) [rad], z_g          radius (batch,), logits
                                                               (batch, C)
==========================  =================================  ================================

``history``, ``terrain``, ``command`` and ``states`` are standardised with the checkpoint's
normaliser (``(x - mean) / std``), which the manifest :data:`MANIFEST` carries beside the
models with the latent layout and the checkpoint's fingerprint.
"""

from __future__ import annotations

import hashlib
import importlib
import io
import json
import warnings
from pathlib import Path
from types import ModuleType

import numpy as np
import torch
from torch import nn

from gaitor.checkpoint import GaitorBundle
from gaitor_env.io import atomic_path, atomic_write_text

ONNX_OPSET = 17  # ONNX 1.12's operator set, run by the onnx extra's onnxruntime >= 1.18
MANIFEST = "gaitor_onnx.json"
ONNX_FORMAT = "gaitor.onnx/1"
NETWORKS = ("robot_encoder", "terrain_encoder", "decoder", "performance_predictor", "planner")
ONNX_EXTRA = 'pip install -e ".[onnx]"'


def require(module: str) -> ModuleType:
    """Import the optional package ``module`` (``onnx`` or ``onnxruntime``).

    Raises:
        ImportError: naming the package and the pip extra that installs it.
    """
    try:
        return importlib.import_module(module)
    except ImportError:
        raise ImportError(f"Gaitor's ONNX export and runtime need the {module} package, "
                          f"which is not installed: {ONNX_EXTRA}") from None


class _RobotEncoder(nn.Module):
    """The posterior mean of z_r (B, latent) from the normalised history (B, N, 62)."""

    def __init__(self, vae: nn.Module):
        super().__init__()
        self.vae = vae

    def forward(self, history: torch.Tensor) -> torch.Tensor:
        return self.vae.encode(history)[0]


class _Method(nn.Module):
    """One method of the VAE (``encode_terrain``, ``decode``, ``contact_logits``) as a module."""

    def __init__(self, vae: nn.Module, method: str):
        super().__init__()
        self.vae, self.method = vae, method

    def forward(self, *inputs: torch.Tensor) -> torch.Tensor:
        return getattr(self.vae, self.method)(*inputs)


def _specs(bundle: GaitorBundle) -> dict[str, tuple[nn.Module, dict, dict]]:
    """Per network: the module to export, its example inputs by name, and its outputs' shapes
    after the batch axis by name."""
    vae, c = bundle.vae, bundle.vae.config
    z, z_g = torch.zeros(1, c.latent_dim), torch.zeros(1, c.terrain_latent_dim)
    command, gait = torch.zeros(1, c.action_dim), torch.zeros(1, 1)
    return {
        "robot_encoder": (_RobotEncoder(vae), {"history": torch.zeros(1, c.history,
                                                                      c.state_dim)},
                          {"z_r_mean": (c.latent_dim,)}),
        "terrain_encoder": (_Method(vae, "encode_terrain"),
                            {"terrain": torch.zeros(1, c.terrain_history, c.terrain_dim)},
                            {"z_g": (c.terrain_latent_dim,)}),
        "decoder": (_Method(vae, "decode"),
                    {"z_r": z, "z_g": z_g, "command": command, "gait": gait},
                    {"states": (c.horizon, c.state_dim)}),
        "performance_predictor": (_Method(vae, "contact_logits"),
                                  {"z_r": z, "command": command, "gait": gait},
                                  {"contact_logits": (c.horizon, c.contacts)}),
        "planner": (bundle.planner, {"phase": torch.zeros(1), "z_g": z_g},
                    {"radius": (), "logits": (c.planner_bins,)}),
    }


def onnx_models(bundle: GaitorBundle) -> dict[str, bytes]:
    """The serialised ONNX model of each of :data:`NETWORKS`, checked by ``onnx.checker``.

    Raises:
        ImportError: if the ``onnx`` package is missing (it names the pip extra).
    """
    onnx = require("onnx")
    models = {}
    for name, (module, example, outputs) in _specs(bundle).items():
        buffer = io.BytesIO()
        axes = {n: {0: "batch"} for n in (*example, *outputs)}
        with torch.no_grad(), warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the TorchScript exporter's deprecation notice
            torch.onnx.export(module.eval(), tuple(example.values()), buffer, dynamo=False,
                              opset_version=ONNX_OPSET, input_names=list(example),
                              output_names=list(outputs), dynamic_axes=axes)
        model = onnx.load_from_string(buffer.getvalue())
        model.doc_string = f"Gaitor {name} ({ONNX_FORMAT}), docs/deployment.md"
        for value in model.graph.output:  # the exporter leaves reshaped sizes symbolic
            dims = value.type.tensor_type.shape.dim
            for dim, size in zip(dims[1:], outputs[value.name], strict=True):
                dim.dim_value = size
        onnx.checker.check_model(model)
        models[name] = model.SerializeToString()
    return models


def fingerprint(bundle: GaitorBundle) -> str:
    """sha256 (hex) of the networks' weights: the ONNX files of one checkpoint share it."""
    digest = hashlib.sha256()
    for prefix, module in (("vae.", bundle.vae), ("planner.", bundle.planner)):
        for key, tensor in sorted(module.state_dict().items()):
            digest.update((prefix + key).encode())
            digest.update(tensor.detach().cpu().numpy().astype(np.float32).tobytes())
    return digest.hexdigest()


def manifest(bundle: GaitorBundle, models: dict[str, bytes]) -> dict:
    """What a deployment needs beside the models: their inputs and outputs, the normaliser's
    (mean, std) per key, the latent layout, the radius bins and the weights' fingerprint."""
    c = bundle.vae.config
    onnx = require("onnx")
    networks = {}
    for name, data in models.items():
        graph = onnx.load_from_string(data).graph
        networks[name] = {
            "file": f"{name}.onnx",
            **{side: {v.name: [d.dim_param or d.dim_value for d in v.type.tensor_type.shape.dim]
                      for v in values}
               for side, values in (("inputs", graph.input), ("outputs", graph.output))}}
    return {"format": ONNX_FORMAT, "opset": ONNX_OPSET, "fingerprint": fingerprint(bundle),
            "networks": networks,
            "normalizer": {k: {"mean": np.asarray(m, np.float32).tolist(),
                               "std": np.asarray(s, np.float32).tolist()}
                           for k, (m, s) in bundle.normalizer.stats.items()},
            "latent_dims": list(bundle.latent_dims), "state_dim": c.state_dim,
            "history": c.history, "history_stride": bundle.window.history_stride,
            "horizon": c.horizon, "terrain_history": c.terrain_history,
            "radius_bins": bundle.planner.bins.numpy().astype(float).tolist()}


def export_onnx(bundle: GaitorBundle, out_dir: str | Path) -> dict[str, Path]:
    """Write ``<network>.onnx`` for each of :data:`NETWORKS` and the manifest :data:`MANIFEST`
    into ``out_dir`` (created if missing), each file atomically, the manifest last.

    Returns:
        The path of each file by network name, and of the manifest under ``"manifest"``.

    Raises:
        ImportError: if the ``onnx`` package is missing.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"the ONNX output {out} is a file; expected a folder (or none)")
    models = onnx_models(bundle)
    paths = {}
    for name, data in models.items():
        with atomic_path(out / f"{name}.onnx") as tmp:
            tmp.write_bytes(data)
        paths[name] = out / f"{name}.onnx"
    paths["manifest"] = atomic_write_text(out / MANIFEST,
                                          json.dumps(manifest(bundle, models), indent=1) + "\n")
    return paths


def read_models(onnx_dir: str | Path, bundle: GaitorBundle) -> dict[str, bytes]:
    """The models :func:`export_onnx` wrote into ``onnx_dir``, checked to be ``bundle``'s.

    Raises:
        FileNotFoundError: if the folder, its manifest or a model file is missing.
        ValueError: if the manifest is not one of :func:`export_onnx`, or its fingerprint is
            not the one of ``bundle``'s weights (the files of another checkpoint).
    """
    folder = Path(onnx_dir)
    path = folder / MANIFEST
    if not path.is_file():
        raise FileNotFoundError(f"no {MANIFEST} in {folder}: expected a folder written by "
                                f"scripts/export_onnx.py")
    try:
        info = json.loads(path.read_text())
        ok = isinstance(info, dict) and info.get("format") == ONNX_FORMAT
    except (json.JSONDecodeError, UnicodeDecodeError):
        ok = False
    if not ok:
        raise ValueError(f"{path} is not a manifest of {ONNX_FORMAT} (scripts/export_onnx.py)")
    if info.get("fingerprint") != fingerprint(bundle):
        raise ValueError(f"the ONNX files in {folder} were exported from other weights than the "
                         f"checkpoint given: export them again from it (scripts/export_onnx.py)")
    missing = [n for n in NETWORKS if not (folder / f"{n}.onnx").is_file()]
    if missing:
        raise FileNotFoundError(f"{folder} lacks {', '.join(f'{n}.onnx' for n in missing)}")
    return {name: (folder / f"{name}.onnx").read_bytes() for name in NETWORKS}


__all__ = ["MANIFEST", "NETWORKS", "ONNX_FORMAT", "ONNX_OPSET", "export_onnx", "fingerprint",
           "manifest", "onnx_models", "read_models", "require"]
