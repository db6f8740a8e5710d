"""Bad command-line input to scripts/evaluate.py and scripts/generate_dataset.py: each is
refused with exit code 2 and a message naming the option or field, before any work (no
episode runs here, and a refused generation writes nothing)."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
from pathlib import Path

import pytest

from expert.dataset import GenerationConfig
from expert.dataset.startup import (
    CONFIG_FILE,
    REJECTED_LOG,
    check_generation_config,
    check_output_folder,
)
from gaitor.cli import evaluate as evaluate_script
from gaitor_env.errors import DatasetError

ROOT = Path(__file__).resolve().parents[2]
A_FILE = str(ROOT / "pyproject.toml")
A_FOLDER = str(ROOT / "tests")
GAITOR = ["--controller", "gaitor", "--policy-config"]

EVALUATE_BAD = [  # (argv, a substring the error must contain)
    (["--episodes", "0"], "--episodes"),
    (["--episodes", "-3"], "--episodes"),
    (["--episodes", "two"], "--episodes"),
    (["--seed", "-1"], "--seed"),
    (["--max-seconds", "0"], "--max-seconds"),
    (["--max-seconds", "-5"], "--max-seconds"),
    (["--max-seconds", "nan"], "--max-seconds"),
    (["--max-seconds", "inf"], "--max-seconds"),
    (["--added-mass", "nan"], "--added-mass"),
    (["--added-mass", "-10.5"], "--added-mass"),
    (["--added-mass", "inf"], "--added-mass"),
    (["--friction", "0"], "--friction"),
    (["--friction", "nan"], "--friction"),
    (["--friction", "-0.5"], "--friction"),
    (["--workers", "0"], "--workers"),
    (["--workers", "100000"], "--force-workers"),
    (["--json", A_FOLDER], "--json"),
    (["--markdown", A_FOLDER], "--markdown"),
    (["--json", A_FILE + "/report.json"], "is a file"),
    (["--figures", A_FILE], "--figures"),
    (["--seeds", "1,x"], "--seeds"),
    (["--seeds", "3,-1"], "--seeds"),
    (["--seeds", ""], "--seeds"),
    (["--command", '{"vx": NaN}'], "'vx'"),
    (["--command", '{"vz": 0.2}'], "vz"),
    (["--command", "{vx: 0.2}"], "--command"),
    (["--command", '[{"vx": 0.2}]'], "'t'"),
    (["--command", '"fast"'], "--command"),
    (["--terrain", "no/such/course.json"], "--terrain"),
    (["--terrain", A_FOLDER], "folder"),
    (["--terrain", A_FILE], "--terrain"),
    (GAITOR + ['{"stance_threshold": NaN}'], "stance_threshold"),
    (GAITOR + ['{"stance_threshold": 1.5}'], "stance_threshold"),
    (GAITOR + ['{"wbc": {"swing_weight": Infinity}}'], "wbc.swing_weight"),
    (GAITOR + ['{"no_such_field": 1}'], "no_such_field"),
    (GAITOR + ['{"encoder_stages": 0}'], "encoder_stages"),
    (GAITOR + ['{"unload_s": -1}'], "unload_s"),
    (GAITOR + ['{"stance_threshold": "high"}'], "stance_threshold"),
    (["--policy-config", '{"stance_threshold": 0.6}'], "add gaitor"),
]


@pytest.mark.parametrize(("argv", "names"), EVALUATE_BAD)
def test_evaluate_refuses_bad_input_before_any_work(argv, names, capsys):
    with pytest.raises(SystemExit) as exit_:
        evaluate_script.main(argv)  # the experiment would start after parse_args
    assert exit_.value.code == 2
    assert names in capsys.readouterr().err


@pytest.mark.parametrize("argv", [
    [],
    ["--max-seconds", "5", "--added-mass", "2.5", "--friction", "0.8", "--terrain", "flat",
     "--command", '{"vx": 0.3, "gait": 1}', "--seeds", "1,2"],
    ["--workers", "100000", "--force-workers", "--json", "outputs/new/report.json"],
    ["--controller", "gaitor", "--policy-config", '{"stance_threshold": 0.6, "wbc": '
                                                   '{"swing_weight": 10}}'],
    ["--command", '[{"t": 0, "vx": 0.2}, {"t": 2, "vx": 0.4}]', "--episodes", "1"],
])
def test_evaluate_takes_good_input(argv):
    args = evaluate_script.parse_args(argv)
    assert args.episodes >= 1 and args.workers >= 1


def _generate_script():
    spec = importlib.util.spec_from_file_location("generate_dataset",
                                                  ROOT / "scripts" / "generate_dataset.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


GENERATE_BAD = [
    (["--minutes", "nan"], "--minutes"),
    (["--minutes", "inf"], "--minutes"),
    (["--minutes", "0"], "--minutes"),
    (["--minutes", "-1"], "--minutes"),
    (["--seed", "-1"], "--seed"),
    (["--workers", "0"], "--workers"),
    (["--workers", "100000"], "--force-workers"),
    (["--config", '{"gait_mix": ["gallop"]}'], "gait_mix"),
    (["--config", '{"gait_mix": []}'], "gait_mix"),
    (["--config", '{"minutes": NaN}'], "minutes"),
    (["--config", '{"seed": -1}'], "seed"),
    (["--config", '{"segment_s": [0, 0]}'], "segment_s"),
    (["--config", '{"segment_s": [1, 2, 3]}'], "segment_s"),
    (["--config", '{"speeds": [["trot", 0.3, 0.5]]}'], "speeds"),
    (["--config", '{"speeds": [["trot", 0.5, NaN]]}'], "speeds"),
    (["--config", '{"lateral_probability": 2}'], "lateral_probability"),
    (["--config", '{"push_interval_s": [0, 5]}'], "push_interval_s"),
    (["--config", '{"pace_seconds": Infinity}'], "pace_seconds"),
    (["--config", '{"planner": "magic"}'], "planner"),
    (["--config", '{"bogus": 1}'], "bogus"),
    (["--config", '{"expert": {"slip": {"speed_mps": -1}}}'], "speed_mps"),
    (["--config", '{"expert": {"nonsense": 1}}'], "nonsense"),
    (["--config", "{pace_seconds: 3}"], "--config"),
]


@pytest.mark.parametrize(("argv", "names"), GENERATE_BAD)
def test_generate_refuses_bad_input_and_writes_nothing(argv, names, tmp_path, capsys):
    out = tmp_path / "dataset"
    with pytest.raises(SystemExit) as exit_:
        _generate_script().main(["--out", str(out), "--no-progress", *argv])
    assert exit_.value.code == 2
    assert names in capsys.readouterr().err
    assert not out.exists()


def test_generate_refuses_an_out_that_is_a_file(capsys):
    with pytest.raises(SystemExit) as exit_:
        _generate_script().main(["--out", A_FILE])
    assert exit_.value.code == 2 and "--out" in capsys.readouterr().err


def test_generate_refuses_a_bad_config_before_writing(tmp_path):
    from expert.dataset import generate

    with pytest.raises(ValueError, match="GenerationConfig.seed"):
        generate(GenerationConfig(seed=-1), tmp_path / "run", progress=False)
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("config", [GenerationConfig(), GenerationConfig(
    minutes=0.5, gait_mix=("pace",), pace_seconds=3.0, push_interval_s=(2.0, 4.0))])
def test_good_generation_configs_pass(config):
    check_generation_config(config)  # raises on a bad one
    assert GenerationConfig(**dataclasses.asdict(config)) == config  # and changes nothing


def _failed_start(out: Path, seed: int, rejected: str = "") -> None:
    """The files a start that failed before its first episode used to leave behind."""
    (out / "episodes").mkdir(parents=True)
    (out / CONFIG_FILE).write_text(json.dumps(GenerationConfig(seed=seed).to_dict()))
    (out / "episodes" / REJECTED_LOG).write_text(rejected)


@pytest.mark.parametrize("resume", [False, True])
def test_a_failed_start_does_not_block_the_corrected_rerun(tmp_path, resume):
    _failed_start(tmp_path, seed=5)
    left = sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*"))
    config = GenerationConfig(seed=0).to_dict()
    check_output_folder(tmp_path, config, GenerationConfig().to_dict(), resume)  # no refusal
    assert sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*")) == left


def test_a_started_run_is_still_protected(tmp_path):
    line = json.dumps({"index": 0, "seed": 5, "gait": "trot", "reason": "fall", "seconds": 1})
    _failed_start(tmp_path, seed=5, rejected=line + "\n")
    defaults = GenerationConfig().to_dict()
    with pytest.raises(DatasetError, match="--resume"):
        check_output_folder(tmp_path, GenerationConfig(seed=5).to_dict(), defaults, False)
    with pytest.raises(DatasetError, match="different configuration"):
        check_output_folder(tmp_path, GenerationConfig(seed=0).to_dict(), defaults, True)
    check_output_folder(tmp_path, GenerationConfig(seed=5).to_dict(), defaults, True)
    with pytest.raises(DatasetError, match="is a file"):
        check_output_folder(tmp_path / CONFIG_FILE, defaults, defaults, False)
