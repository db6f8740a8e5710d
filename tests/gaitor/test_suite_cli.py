"""scripts/evaluate.py --suite: the suite's command line writes one table and one JSON, resumes
finished categories, and refuses bad options before any work."""

import dataclasses
import json

import pytest

from expert.dataset import GenerationConfig
from gaitor.cli import evaluate as evaluate_cli
from gaitor.cli import suite as suite_cli
from gaitor.transition import transition_schedule
from gaitor_env import suite as suite_lib


def test_the_turns_ranges_are_the_datasets_and_the_steps_are_the_ramps_keyframes():
    config = GenerationConfig()
    assert suite_lib.LATERAL_MPS == config.lateral_mps
    assert suite_lib.YAW_RATE_RPS == config.yaw_rate
    ramp = transition_schedule(suite_lib.STEPPED_KEYFRAMES)  # the same (t, vx, g) keyframes
    assert ramp.at(10.0)[[0, 3]] == pytest.approx([0.175, 0.0])
    assert ramp.at(7.5)[3] == pytest.approx(0.25)  # ramped there; held in the suite


def short(part, keys=None, max_episodes=None):
    """The suite's pace 0.1 m/s and straight-line categories, one episode of 1.5 s each."""
    return [dataclasses.replace(c, episodes=1, seconds=1.5)
            for c in suite_lib.suite(part, ["pace-0.1", "straight-10m"])]


@pytest.mark.slow
def test_a_tiny_suite_writes_rows_ratios_and_one_table_then_resumes(tmp_path, monkeypatch):
    monkeypatch.setattr(suite_cli, "suite", short)
    out, md = tmp_path / "suite.json", tmp_path / "suite.md"
    argv = ["--suite", "validation", "--workers", "1", "--json", str(out), "--markdown", str(md)]
    report = suite_cli.main(argv)
    written = json.loads(out.read_text())
    assert written["suite"] == "validation" and written["first_seed"] == 1000
    assert written["categories"] == ["pace-0.1", "straight-10m"]
    expert, gaitor = "expert (rl footsteps)", "gaitor"
    assert list(written["controllers"]) == [expert, gaitor]
    for label in (expert, gaitor):
        for key in written["categories"]:
            row = written["controllers"][label][key]
            assert row["seeds"] == [1000] and row["episodes"] == 1
            assert row["by_seed"][0]["seconds"] == 1.5
            assert row["success_rate"] == (row["failed_seeds"] == [])
    assert written["ratio_label"] == f"gaitor / {expert}"
    ratio = written["ratios"]["pace-0.1"]
    pace = {label: written["controllers"][label]["pace-0.1"] for label in (expert, gaitor)}
    assert ratio["tracking_rmse_rad"] == pytest.approx(
        pace[gaitor]["tracking_rmse_rad"] / pace[expert]["tracking_rmse_rad"])
    lines = md.read_text().splitlines()
    assert len(lines) == 2 + 2 * 3  # header, rule; per category expert, gaitor, the ratio
    assert lines[2].startswith(f"| pace 0.1 m/s, flat | {expert} | ")
    assert lines[4].startswith(f"|  | gaitor / {expert} | ")
    assert report["controllers"][gaitor]["straight-10m"]["key"] == "straight-10m"

    def no_runs(*args, **kwargs):
        raise AssertionError("a finished category ran again")

    monkeypatch.setattr(suite_cli, "run_sweep", no_runs)
    again = suite_cli.main([*argv, "--resume"])
    assert again["controllers"] == written["controllers"] and again["ratios"] == written["ratios"]


def test_evaluate_hands_suite_runs_to_the_suites_command_line(monkeypatch):
    seen = []
    monkeypatch.setattr(suite_cli, "main", seen.append)
    evaluate_cli.main(["--suite", "test", "--episodes", "2"])
    evaluate_cli.main(["--suite=validation"])
    assert seen == [["--suite", "test", "--episodes", "2"], ["--suite=validation"]]


@pytest.mark.parametrize("argv, message", [
    ([], "--suite"), (["--suite", "train"], "--suite"),
    (["--suite", "test", "--categories", "trot-0.5"], "--categories"),
    (["--suite", "test", "--episodes", "0"], "--episodes"),
    (["--suite", "test", "--controllers", "expert", "expert"], "each controller once"),
    (["--suite", "test", "--controllers", "oracle"], "--controllers"),
    (["--suite", "test", "--workers", "0"], "--workers"),
    (["--suite", "test", "--controllers", "expert", "--policy-config", '{"a": 1}'],
     "add gaitor"),
    (["--suite", "test", "--resume"], "give --json")])
def test_bad_options_stop_before_any_work(argv, message, capsys):
    with pytest.raises(SystemExit) as stop:
        suite_cli.parse_args(argv)
    assert stop.value.code == 2 and message in capsys.readouterr().err


@pytest.mark.parametrize("content, message", [
    ("not json", "is not JSON"), ('{"suite": "test"}', "not a suite report"),
    ('{"suite": "validation", "controllers": {}}', "holds the suite part 'validation'")])
def test_resume_refuses_a_file_that_is_not_this_parts_report(tmp_path, capsys, content,
                                                             message):
    path = tmp_path / "old.json"
    path.write_text(content)
    with pytest.raises(SystemExit) as stop:
        suite_cli.parse_args(["--suite", "test", "--json", str(path), "--resume"])
    assert stop.value.code == 2 and message in capsys.readouterr().err


def test_resume_without_a_file_yet_starts_afresh(tmp_path):
    args = suite_cli.parse_args(["--suite", "test", "--json", str(tmp_path / "new.json"),
                                 "--resume"])
    assert args.previous == {}


def test_the_expert_runs_the_stepped_labels_at_their_speeds_in_its_trot(tmp_path, monkeypatch):
    """run_category hands each controller its own form of a category; the table's title is
    the category's."""
    from gaitor_env.evaluation import EpisodeResult

    result = EpisodeResult(seed=0, success=True, fell=False, termination_reason="timeout",
                           seconds=25.0, distance_m=4.0, max_height_m=0.0, mean_speed_mps=0.16,
                           commanded_speed_mps=0.175, tracking_rmse_rad=0.02,
                           swing_heights_m=[0.1], swing_lengths_m=[0.2], torque_clipped=0,
                           qp_failures=0, edge_clearances_m=[], duty_factors=[0.5] * 4,
                           phase_lags=[0.0, 0.5, 0.5, 0.0], policy_ms_per_tick=1.0,
                           lateral_m=0.0)
    ran = []

    def fake_sweep(make_policy, conditions, seeds, workers, executor):
        ran.append(conditions[0])
        return [conditions[0].row([result])]

    stepped = [dataclasses.replace(suite_lib.suite("test", ["stepped-labels"])[0], episodes=1)]
    monkeypatch.setattr(suite_cli, "suite", lambda *args: stepped)
    monkeypatch.setattr(suite_cli, "run_sweep", fake_sweep)
    md = tmp_path / "suite.md"
    report = suite_cli.main(["--suite", "test", "--workers", "1", "--markdown", str(md)])
    assert [c.commands for c in ran] == ["stepped_speeds", "stepped_labels"]  # expert, gaitor
    rows = report["controllers"]
    assert rows["expert (rl footsteps)"]["stepped-labels"]["condition"].startswith("trot at")
    assert md.read_text().splitlines()[2].startswith(f"| {stepped[0].name} | expert")
