"""scripts/sweep.py: the sweep's command line writes one table, as JSON and Markdown."""

import json

import pytest

from gaitor.cli.sweep import main, parse_args


@pytest.mark.slow
def test_a_small_sweep_writes_its_rows_and_table(tmp_path):
    out, md = tmp_path / "sweep.json", tmp_path / "sweep.md"
    report = main(["--gaits", "trot", "--groups", "push", "--episodes", "1", "--seed", "3",
                   "--workers", "1", "--json", str(out), "--markdown", str(md)])
    written = json.loads(out.read_text())
    assert written["seeds"] == [3] == report["seeds"]
    (label, rows), = written["controllers"].items()
    assert label.startswith("expert")
    assert [r["condition"] for r in rows] == ["trot 0.5 m/s, pushes 50 N",
                                              "trot 0.5 m/s, pushes 100 N"]
    for row in rows:
        assert row["episodes"] == 1
        assert row["success_rate"] in (0.0, 1.0)
        assert row["success_rate"] == (row["failed_seeds"] == [])
        assert sum(row["falls"].values()) + row["timeouts"] == len(row["failed_seeds"])
    lines = md.read_text().splitlines()
    assert len(lines) == 2 + 2 and lines[2].startswith("| trot 0.5 m/s, pushes 50 N | expert")
    assert written["timings"][label]["wall_s"] > 0


@pytest.mark.parametrize("argv, message", [
    (["--episodes", "0"], "--episodes"), (["--gaits", "pace"], "--gaits"),
    (["--groups", "wind"], "--groups"), (["--workers", "0"], "--workers"),
    (["--planner", "oracle"], "--planner"),
    (["--policy-config", '{"stance_threshold": 0.6}'], "add gaitor to --controller"),
    (["--controller", "gaitor", "--policy-config", '{"no_such_field": 1}'], "no_such_field")])
def test_bad_options_stop_before_any_work(argv, message, capsys):
    with pytest.raises(SystemExit) as stop:
        parse_args(argv)
    assert stop.value.code == 2 and message in capsys.readouterr().err
