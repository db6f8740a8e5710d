"""Gaitor's networks in ONNX (gaitor.onnx_export, gaitor.onnx_runtime, gaitor.onnx_check) and
GaitorPolicy on onnxruntime, on the shipped weights."""

import json
import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("onnx")
pytest.importorskip("onnxruntime")

import onnx  # noqa: E402

import gaitor_env  # noqa: E402
from gaitor.checkpoint import load_checkpoint  # noqa: E402
from gaitor.numpy_mlp import from_torch  # noqa: E402
from gaitor.onnx_check import max_differences, record_inputs  # noqa: E402
from gaitor.onnx_export import (  # noqa: E402
    MANIFEST,
    NETWORKS,
    ONNX_OPSET,
    export_onnx,
    onnx_models,
    read_models,
    require,
)
from gaitor.onnx_runtime import (  # noqa: E402
    OnnxNetwork,
    OnnxPlanner,
    OnnxStaged,
    selected_outputs,
    session,
)
from gaitor.policy import DEFAULT_WEIGHTS, GaitorPolicy, GaitorPolicyConfig  # noqa: E402
from gaitor.runtime import GaitorRuntime, decoded_outputs  # noqa: E402
from gaitor_env.gaits import GAIT_TABLE  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
COMMAND = GAIT_TABLE["trot"].evaluation_command  # the demo's
SEED = 1  # the demo course


@pytest.fixture(scope="module")
def bundle():
    return load_checkpoint(DEFAULT_WEIGHTS)


@pytest.fixture(scope="module")
def exported(bundle, tmp_path_factory):
    out = tmp_path_factory.mktemp("onnx")
    return out, export_onnx(bundle, out)


@pytest.fixture(scope="module")
def sessions(bundle, exported):
    return {name: session(model) for name, model in read_models(exported[0], bundle).items()}


@pytest.fixture(scope="module")
def inputs(bundle):
    return record_inputs(bundle, 200, SEED, COMMAND)


def test_onnxruntime_matches_numpy_on_recorded_inputs(bundle, sessions, inputs):
    """Each network's outputs on onnxruntime are the numpy runtime's within 1e-5 on inputs of
    a closed-loop run; the raw logits (magnitude ~25) within 2e-6 of their largest (float32
    sums in another order; docs/deployment.md#measured)."""
    assert {k: v.shape[0] for k, v in inputs.items()} == dict.fromkeys(NETWORKS, 200)
    assert np.ptp(inputs["decoder"], axis=0).max() > 1.0  # the inputs do vary
    diff = max_differences(bundle, inputs, sessions)
    for name in ("robot_encoder", "terrain_encoder", "decoder", "contact_probability",
                 "planner_radius"):
        assert diff[name] <= 1e-5, (name, diff)
    predictor = from_torch(bundle.vae.performance_predictor)
    planner = from_torch(bundle.planner.net)
    for name, net in (("performance_predictor", predictor), ("planner", planner)):
        scale = np.abs(net(inputs[name])).max()
        assert scale > 1.0 and diff[name] <= 2e-6 * scale, (name, diff[name], scale)


def test_export_writes_the_models_and_their_manifest(bundle, exported):
    out, paths = exported
    assert sorted(p.name for p in out.iterdir()) == sorted([f"{n}.onnx" for n in NETWORKS]
                                                           + [MANIFEST])  # no temporary left
    info = json.loads(paths["manifest"].read_text())
    shapes = {n: (info["networks"][n]["inputs"], info["networks"][n]["outputs"]) for n in NETWORKS}
    assert shapes["robot_encoder"] == ({"history": ["batch", 80, 62]},
                                       {"z_r_mean": ["batch", 10]})
    assert shapes["decoder"] == ({"z_r": ["batch", 10], "z_g": ["batch", 10],
                                  "command": ["batch", 3], "gait": ["batch", 1]},
                                 {"states": ["batch", 20, 62]})
    assert shapes["planner"] == ({"phase": ["batch"], "z_g": ["batch", 10]},
                                 {"radius": ["batch"], "logits": ["batch", 32]})
    assert info["latent_dims"] == list(bundle.latent_dims) and info["opset"] == ONNX_OPSET
    mean, std = bundle.normalizer.stats["decoder"]
    np.testing.assert_array_equal(info["normalizer"]["decoder"]["std"], std.astype(np.float32))
    for name in NETWORKS:
        model = onnx.load(paths[name])
        assert [o.version for o in model.opset_import if o.domain in ("", "ai.onnx")] == [17]


def test_the_files_of_other_weights_or_none_are_refused(bundle, exported, tmp_path):
    out, paths = exported
    with pytest.raises(FileNotFoundError, match="no gaitor_onnx.json in"):
        read_models(tmp_path, bundle)
    info = json.loads(paths["manifest"].read_text())
    (tmp_path / MANIFEST).write_text(json.dumps({**info, "fingerprint": "0" * 64}))
    with pytest.raises(ValueError, match="exported from other weights"):
        read_models(tmp_path, bundle)
    (tmp_path / MANIFEST).write_text(json.dumps(info))
    with pytest.raises(FileNotFoundError, match="lacks robot_encoder.onnx"):
        read_models(tmp_path, bundle)
    (tmp_path / MANIFEST).write_text("not json")
    with pytest.raises(ValueError, match="is not a manifest of gaitor.onnx/1"):
        read_models(tmp_path, bundle)
    with pytest.raises(ValueError, match="is a file; expected a folder"):
        export_onnx(bundle, paths["manifest"])


def test_selected_outputs_are_the_whole_decoder_s(bundle, inputs):
    model = onnx_models(bundle)["decoder"]
    keep = decoded_outputs(bundle.vae.config.state_dim)
    whole = OnnxNetwork(session(model), "states")
    part = OnnxNetwork(session(selected_outputs(model, "states", keep)), "states")
    x = inputs["decoder"][:20]
    assert part(x).shape == (20, len(keep)) and whole(x).shape == (20, 20 * 62)
    np.testing.assert_allclose(part(x), whole(x)[:, keep], rtol=0, atol=1e-6)
    with pytest.raises(ValueError, match="is not the Reshape of a Linear's Gemm"):
        selected_outputs(onnx_models(bundle)["planner"], "logits", keep)


def test_the_bound_buffers_give_new_outputs_for_any_rows(sessions, inputs):
    """Outputs are new arrays (a later call leaves them be); one row or several, the same
    numbers; the planner's (sin, cos, z_g) rows as one at a time."""
    for net, x in ((OnnxNetwork(sessions["decoder"], "states"), inputs["decoder"][:5]),
                   (OnnxPlanner(sessions["planner"]), inputs["planner"][:64])):
        first = net(x[0])
        kept = first.copy()
        rows = np.stack([net(row) for row in x])
        np.testing.assert_array_equal(first, kept)
        np.testing.assert_allclose(net(x), rows, rtol=0, atol=1e-5)
        assert net(x).shape == rows.shape and not np.shares_memory(net(x), net(x))
        with pytest.raises(ValueError, match=f"expected inputs of size {x.shape[1]}"):
            net(x[:, 1:])


def test_the_staged_stand_in_gives_the_output_at_the_numpy_encoder_s_tick(bundle, sessions,
                                                                          inputs):
    ours = GaitorRuntime(bundle, 4).encoder
    theirs = OnnxStaged(OnnxNetwork(sessions["robot_encoder"], "z_r_mean"), 4)
    x = inputs["robot_encoder"][-1]
    ours.start(x), theirs.start(x)
    for _ in range(3):
        assert ours.step() is None and theirs.step() is None and theirs.busy
    np.testing.assert_allclose(theirs.step(), ours.step(), rtol=0, atol=1e-5)
    assert not theirs.busy
    with pytest.raises(RuntimeError, match="before start"):
        theirs.step()
    with pytest.raises(ValueError, match="stages must be a positive int"):
        OnnxStaged(theirs.network, 0)


def test_the_runtime_option_is_checked():
    assert GaitorPolicyConfig().runtime == "numpy"
    assert GaitorPolicyConfig().with_overrides({"runtime": "onnx"}).runtime == "onnx"
    with pytest.raises(ValueError, match="runtime must be one of"):
        GaitorPolicyConfig(runtime="tflite")
    with pytest.raises(ValueError, match="onnx_dir .* is read only with runtime='onnx'"):
        GaitorPolicyConfig(onnx_dir="outputs/onnx")


def _actions(policy, ticks):
    env = gym.make(gaitor_env.ENV_ID, command=COMMAND, max_episode_steps=ticks + 1).unwrapped
    obs, _ = env.reset(seed=SEED)
    out = []
    for _ in range(ticks):
        out.append(policy.act(obs))
        obs, *_ = env.step(out[-1])
    return np.asarray(out)


def test_gaitor_on_onnxruntime_acts_as_on_numpy(bundle, exported):
    """From the exported files, the actions (about 1 in magnitude) of 100 ticks on the demo
    course are numpy's within float32 rounding carried through the loop."""
    onnx_policy = GaitorPolicy(bundle, GaitorPolicyConfig(runtime="onnx",
                                                          onnx_dir=str(exported[0])))
    assert isinstance(onnx_policy.runtime.decoder, OnnxNetwork)
    numpy_actions = _actions(GaitorPolicy(bundle), 100)
    diff = np.abs(_actions(onnx_policy, 100) - numpy_actions)
    assert np.isfinite(diff).all() and diff.max() < 1e-4


def test_a_missing_package_names_the_extra(monkeypatch):
    import importlib

    def missing(name):
        raise ImportError(f"No module named {name!r}")

    monkeypatch.setattr(importlib, "import_module", missing)
    with pytest.raises(ImportError, match=r'need the onnxruntime package.*pip install -e "\.\['
                                          r'onnx\]"'):
        require("onnxruntime")


def test_the_core_imports_without_onnx_and_the_script_exports(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    blocked = ("import sys; sys.modules['onnx'] = sys.modules['onnxruntime'] = None; "
               "import gaitor.policy, gaitor.onnx_export, gaitor.onnx_runtime; "
               "from gaitor.policy import GaitorPolicy; GaitorPolicy.load()")
    subprocess.run([sys.executable, "-c", blocked], check=True, env=env, cwd=ROOT)
    run = subprocess.run([sys.executable, "scripts/export_onnx.py", "--out", str(tmp_path)],
                         env=env, cwd=ROOT, capture_output=True, text=True, check=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [f"{n}.onnx" for n in NETWORKS] + [MANIFEST])
    assert "robot_encoder" in run.stdout
