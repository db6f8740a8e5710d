"""Bad checkpoints: both loaders name the file, say what was expected, never advise unsafe
loading (torch's own message does) and run no code."""

import os
import pickle
from pathlib import Path

import pytest
import torch

from expert.rl_footstep import DEFAULT_WEIGHTS as PLANNER_WEIGHTS
from expert.rl_footstep import RLFootstepPlanner
from gaitor.checkpoint import load_checkpoint
from gaitor.policy import DEFAULT_WEIGHTS as GAITOR_WEIGHTS
from gaitor.policy import GaitorPolicy

PLANNER = torch.load(PLANNER_WEIGHTS, weights_only=True)
GAITOR = torch.load(GAITOR_WEIGHTS, weights_only=True)


class Hostile:
    """Unpickling this would run a shell command."""

    def __reduce__(self):
        return (os.system, ("echo loaded > /dev/null",))


def without(data: dict, *keys) -> dict:
    """``data`` with the nested key path ``keys`` removed (copies, the original is kept)."""
    out = dict(data)
    inner = out
    for key in keys[:-1]:
        inner[key] = dict(inner[key])
        inner = inner[key]
    inner.pop(keys[-1], None)
    return out


def replaced(data: dict, keys: tuple, value) -> dict:
    out = without(data, *keys)
    inner = out
    for key in keys[:-1]:
        inner = inner[key]
    inner[keys[-1]] = value
    return out


def write(tmp_path: Path, content) -> Path:
    """A file holding ``content``: bytes as they are, anything else through torch.save."""
    path = tmp_path / "bad.pt"
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        torch.save(content, path)
    return path


FIRST_WEIGHT = next(k for k in GAITOR["vae"] if k.endswith("weight"))
COMMON = [  # (id, file content or a path kind, error, substring)
    ("missing", "missing", FileNotFoundError, "missing.pt"),
    ("directory", "directory", ValueError, "is a directory"),
    ("text-file", b"not a checkpoint at all\n", ValueError, "is not a torch checkpoint"),
    ("empty-file", b"", ValueError, "is not a torch checkpoint"),
    ("zip-not-torch", b"PK\x03\x04" + b"\0" * 60, ValueError, "is not a torch checkpoint"),
    ("pickled-code", {"format": "x", "payload": Hostile()}, ValueError,
     "is refused by the weights-only reader"),
    ("raw-pickled-code", pickle.dumps({"format": "x", "payload": Hostile()}), ValueError,
     "is not a torch checkpoint"),
    ("a-tensor", torch.zeros(3), ValueError, "its format is 'Tensor'"),
    ("no-format", {"state_dict": {}}, ValueError, "its format is None"),
]
PLANNER_ONLY = [
    ("gaitor-checkpoint", GAITOR, ValueError, "its format is 'gaitor.model/1'"),
    ("no-state-dict", without(PLANNER, "state_dict"), ValueError, "lacks 'state_dict'"),
    ("no-config", without(PLANNER, "config"), ValueError, "lacks 'config'"),
    ("missing-layer", without(PLANNER, "state_dict", "1.bias"), ValueError, "lacks '1.bias'"),
    ("wrong-shape", replaced(PLANNER, ("state_dict", "0.weight"), torch.zeros(64, 3)),
     ValueError, "does not fit the planner"),
    ("unknown-env-field", replaced(PLANNER, ("config", "env", "warp_factor"), 9), ValueError,
     "warp_factor"),
    ("weights-not-tensors", replaced(PLANNER, ("state_dict", "0.bias"), [0.0]), ValueError,
     "does not fit the planner"),
]
GAITOR_ONLY = [
    ("planner-checkpoint", PLANNER, ValueError, "its format is 'gaitor.footstep_planner/1'"),
    ("no-vae", without(GAITOR, "vae"), ValueError, "lacks 'vae'"),
    ("no-window", without(GAITOR, "window"), ValueError, "lacks 'window'"),
    ("no-metrics", without(GAITOR, "metrics"), ValueError, "lacks 'metrics'"),
    ("wrong-shape", replaced(GAITOR, ("vae", FIRST_WEIGHT), torch.zeros(1, 1)), ValueError,
     "size mismatch"),
    ("missing-weight", without(GAITOR, "vae", FIRST_WEIGHT), ValueError, "Missing key"),
    ("unknown-config-field", replaced(GAITOR, ("config", "warp_factor"), 9), ValueError,
     "warp_factor"),
]


def bad_file(tmp_path: Path, content) -> Path:
    if isinstance(content, str) and content == "missing":
        return tmp_path / "missing.pt"
    if isinstance(content, str):
        return tmp_path
    return write(tmp_path, content)


def check(load, path: Path, error, message) -> str:
    """The message of the ``error`` that loading ``path`` raises, checked for what it must
    and must not say."""
    with pytest.raises(error) as info:
        load(path)
    text = str(info.value)
    assert message in text and str(path) in text
    assert "weights_only" not in text and "trusted source" not in text
    assert info.value.__cause__ is None  # torch's advice is not chained in either
    return text


@pytest.mark.parametrize("case", COMMON + PLANNER_ONLY, ids=lambda c: c[0])
def test_planner_loader(tmp_path, case):
    _, content, error, message = case
    check(RLFootstepPlanner.load, bad_file(tmp_path, content), error, message)
    if error is not FileNotFoundError:
        assert "scripts/train_footstep_planner.py" in str(pytest.raises(
            error, RLFootstepPlanner.load, bad_file(tmp_path, content)).value)


@pytest.mark.parametrize("case", COMMON + GAITOR_ONLY, ids=lambda c: c[0])
def test_gaitor_loader(tmp_path, case):
    _, content, error, message = case
    path = bad_file(tmp_path, content)
    # the policy's loader says what the checkpoint reader says
    assert check(GaitorPolicy.load, path, error, message) == check(load_checkpoint, path, error,
                                                                   message)


@pytest.mark.parametrize("load", [GaitorPolicy.load, RLFootstepPlanner.load],
                         ids=["gaitor", "planner"])
@pytest.mark.parametrize("path", ["", "   "])
def test_an_empty_path_is_an_error(load, path):
    with pytest.raises(ValueError, match="checkpoint path is empty"):
        load(path)


def test_hostile_file_runs_no_code(tmp_path):
    marker = tmp_path / "ran"
    path = write(tmp_path, {"format": "gaitor.model/1", "x": HostileMarker(marker)})
    for load in (load_checkpoint, RLFootstepPlanner.load):
        with pytest.raises(ValueError, match="loading it could run code"):
            load(path)
    assert not marker.exists()


class HostileMarker:
    def __init__(self, marker: Path):
        self.marker = marker

    def __reduce__(self):
        return (Path.touch, (self.marker,))


def test_good_checkpoints_still_load(tmp_path):
    assert GaitorPolicy.load(None) is not None
    assert RLFootstepPlanner.load(None).net.outputs == 2
    assert load_checkpoint(GAITOR_WEIGHTS).latent_dims == tuple(GAITOR["latent_dims"])
    torch.save(PLANNER, tmp_path / "copy.pt")
    assert RLFootstepPlanner.load(str(tmp_path / "copy.pt")).net.outputs == 2
