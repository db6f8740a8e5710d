"""Gaitor's checkpoint (gaitor.checkpoint) and the model sizes checked against the windows."""

import dataclasses
import subprocess
import sys

import numpy as np
import pytest
import torch

from gaitor.checkpoint import load_checkpoint, save_checkpoint
from gaitor.data import Normalizer, WindowConfig
from gaitor.losses import LossConfig
from gaitor.model import GaitorConfig, GaitorVAE, LatentPlanner
from gaitor.policy import DEFAULT_WEIGHTS
from gaitor.state import STATE_DIM
from gaitor.training import train_gaitor

TINY_WINDOW = WindowConfig(history=4, horizon=3, terrain_history=5)


def tiny_checkpoint(path, window=TINY_WINDOW, model_config=None):
    config = model_config or GaitorConfig.for_window(TINY_WINDOW, width=8)
    rng = np.random.default_rng(0)
    sizes = {"encoder": STATE_DIM, "terrain": 2, "command": 3, "decoder": STATE_DIM}
    norm = Normalizer({k: (rng.standard_normal(n), rng.uniform(0.5, 2, n))
                       for k, n in sizes.items()})
    torch.manual_seed(0)
    vae, planner = GaitorVAE(config), LatentPlanner(config, 2.5)
    metrics = {"posterior_variance": list(range(10))}
    data = dict(vae=vae, planner=planner, norm=norm, dims=(3, 7), window=window,
                model_config=config, loss=LossConfig(), metrics=metrics, provenance={"t": 1})
    return save_checkpoint(path, **data), data


def test_for_window_takes_the_window_s_sizes():
    config = GaitorConfig.for_window(TINY_WINDOW, width=8)
    assert (config.history, config.horizon, config.terrain_history, config.width) == (4, 3, 5, 8)
    config.check_window(TINY_WINDOW)
    with pytest.raises(ValueError, match="GaitorConfig.horizon is 3 but WindowConfig.horizon "
                                         "is 20"):
        config.check_window(WindowConfig(history=4, terrain_history=5))


def test_round_trip(tmp_path):
    path, saved = tiny_checkpoint(tmp_path / "g.pt")
    assert not (tmp_path / "g.pt.tmp").exists()
    bundle = load_checkpoint(path)
    assert bundle.latent_dims == (3, 7) and bundle.window == TINY_WINDOW
    assert bundle.vae.config == saved["model_config"]
    for key, value in saved["vae"].state_dict().items():
        torch.testing.assert_close(bundle.vae.state_dict()[key], value)
    assert float(bundle.planner.bins[-1]) == pytest.approx(2.5)
    np.testing.assert_allclose(bundle.normalizer.stats["command"][1],
                               saved["norm"].stats["command"][1], rtol=1e-6)
    np.testing.assert_array_equal(bundle.posterior_variance, np.arange(10))
    assert not bundle.vae.training and not bundle.planner.training


def test_a_checkpoint_whose_sizes_do_not_match_its_window_is_refused(tmp_path):
    data = torch.load(DEFAULT_WEIGHTS, weights_only=True)
    data["window"] = dict(data["window"], history=40)
    torch.save(data, tmp_path / "mismatched.pt")
    with pytest.raises(ValueError, match="mismatched.pt: GaitorConfig.history is 80 but "
                                         "WindowConfig.history is 40"):
        load_checkpoint(tmp_path / "mismatched.pt")
    with pytest.raises(ValueError, match="terrain_history is 5 but WindowConfig.terrain_hist"):
        tiny_checkpoint(tmp_path / "x.pt", dataclasses.replace(TINY_WINDOW, terrain_history=6))
    assert not (tmp_path / "x.pt").exists()


def test_training_refuses_a_model_config_of_other_sizes(tmp_path):
    with pytest.raises(ValueError, match="GaitorConfig.horizon is 20 but WindowConfig.horizon "
                                         "is 10"):
        train_gaitor(tmp_path / "no-dataset", tmp_path / "g.pt",
                     window=WindowConfig(horizon=10), model_config=GaitorConfig())


def test_the_policy_loads_without_the_training_code():
    code = ("import sys, gaitor.policy; "
            "print('gaitor.training' in sys.modules, 'gaitor.losses' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["False", "False"]
    from gaitor import GaitorBundle
    from gaitor import load_checkpoint as top_level

    assert top_level is load_checkpoint and GaitorBundle.__module__ == "gaitor.checkpoint"
