"""scripts/evaluate.py's reports repeat: the same command gives the same JSON, byte for byte
once the wall-clock timings are set aside, run after run and whatever the number of workers."""

import json
import sys

import pytest

from gaitor.cli import evaluate as evaluate_cli


def report(monkeypatch, path, workers: int) -> tuple[str, dict]:
    """The report (JSON text without its timings) and the timings of one short evaluation."""
    monkeypatch.setattr(sys, "argv", [
        "evaluate.py", "--controller", "expert", "gaitor", "--episodes", "2",
        "--max-seconds", "1.5", "--workers", str(workers), "--json", str(path)])
    evaluate_cli.main()
    data = json.loads(path.read_text())
    timings = {name: summary.pop("timings") for name, summary in data.items()}
    return json.dumps(data, indent=2), timings


@pytest.mark.slow
def test_reports_repeat_byte_for_byte_with_one_or_two_workers(monkeypatch, tmp_path):
    first, timings = report(monkeypatch, tmp_path / "a.json", workers=1)
    again, _ = report(monkeypatch, tmp_path / "b.json", workers=1)
    two_workers, _ = report(monkeypatch, tmp_path / "c.json", workers=2)
    assert first == again == two_workers
    assert set(timings) == {"gaitor", "expert (rl footsteps)"}
    assert all(t["policy_ms_per_tick"] > 0 for t in timings.values())
    assert json.loads(first)["gaitor"]["tracking_rmse_rad"] > 0  # (measured after its 1 s skip)
    assert json.loads(first)["gaitor"]["episodes_run"] == 2
