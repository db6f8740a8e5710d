"""Shared fixtures. Rendering tests run headless through EGL unless the caller chose a backend."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from hypothesis import settings  # noqa: E402

import gaitor_env  # noqa: E402
from gaitor_env.evaluation import run_episode  # noqa: E402
from gaitor_env.terrain import TerrainSpec  # noqa: E402

# Property tests draw the same examples on every run and every machine (derandomize: a failure
# in CI is a failure on a laptop) and keep no example database in the worktree; 50 examples a
# test keep all of them together a few seconds on two cores (the costlier ones take a fraction
# of the profile's count). HYPOTHESIS_PROFILE=explore draws fresh examples, twenty times as many.
settings.register_profile("ci", derandomize=True, database=None, deadline=None,
                          max_examples=50, print_blob=True)
settings.register_profile("explore", derandomize=False, database=None, deadline=None,
                          max_examples=1000, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture
def make_env():
    """``make_env(terrain=flat, **kwargs)``: an unwrapped GaitorPallet-v0 (no time limit)."""
    def make(terrain=None, **kwargs) -> gaitor_env.GaitorPalletEnv:
        terrain = TerrainSpec.flat() if terrain is None else terrain
        return gym.make(gaitor_env.ENV_ID, terrain=terrain, **kwargs).unwrapped
    return make


@pytest.fixture
def run_controller(make_env):
    """``run_controller(policy, command, seconds=None, terrain=flat, seed=0, **env_kwargs)``:
    one episode through the evaluation's own loop; returns (EpisodeResult, EpisodeLog)."""
    def run(policy, command: dict, seconds: float | None = None, terrain=None, seed: int = 0,
            **env_kwargs):
        return run_episode(make_env(terrain, **env_kwargs), policy, seed, command=command,
                           max_seconds=seconds)
    return run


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


@pytest.fixture
def run_validator(capsys):
    """``run_validator(argv)``: scripts/validate_dataset.py with ``argv`` in this process;
    (exit code, stdout, stderr)."""
    import runpy
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "scripts" / "validate_dataset.py"

    def run(argv) -> tuple[int, str, str]:
        saved = sys.argv
        sys.argv = ["validate_dataset.py", *map(str, argv)]
        try:
            runpy.run_path(str(script), run_name="__main__")
            code = 0
        except SystemExit as exit_:
            code = exit_.code if isinstance(exit_.code, int) else 1
            print(exit_.code, file=sys.stderr)
        finally:
            sys.argv = saved
        out, err = capsys.readouterr()
        return code, out, err

    return run
