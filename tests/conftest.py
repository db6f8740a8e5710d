"""Shared fixtures. Rendering tests run headless through EGL unless the caller chose a backend."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
import pytest  # noqa: E402


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


TINY_DATASET = {"gait_mix": ("pace",), "pace_seconds": 5.0}  # 2 episodes of 5 s


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory):
    """A 10-second expert dataset (pace on flat ground), generated once per test session."""
    from expert.dataset import GenerationConfig, generate

    root = tmp_path_factory.mktemp("datasets")
    out = root / "gaitor" / "pallets-v0"
    summary = generate(GenerationConfig(minutes=10 / 60, seed=0, **TINY_DATASET), out,
                       workers=1, progress=False)
    return out, summary
