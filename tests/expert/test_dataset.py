"""The dataset: round trip through both readers, crash safety, validation."""

import dataclasses
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import h5py
import numpy as np
import pytest

import gaitor_env  # registers the env
from expert.dataset import GenerationConfig, make_task
from gaitor_env.dataset import DatasetReader, validate
from gaitor_env.dataset.storage import (
    episode_file_name,
    finished_episode_files,
    kept_episodes,
    parse_episode_file_name,
)
from gaitor_env.errors import DatasetError
from gaitor_env.gaits import GAIT_LABELS

ROOT = Path(__file__).resolve().parents[2]
SPACE = gym.make(gaitor_env.ENV_ID).observation_space


def test_round_trip_through_our_reader(tiny_dataset):
    path, summary = tiny_dataset
    assert summary["episodes_kept"] == 2 and summary["minutes"] >= 10 / 60
    reader = DatasetReader(path)
    ep = reader.episode(0)
    t = len(ep["actions"])
    assert t == ep["attrs"]["total_steps"] and t == 2000  # 5 s at 400 Hz
    assert ep["observations"]["height_map"].shape == (t + 1, 41, 26)
    assert ep["infos"]["planned_joint_pos"].shape == (t + 1, 12)
    assert ep["attrs"]["gait"] == "pace" and ep["attrs"]["seed"] == 0
    assert np.all(ep["infos"]["gait_label"] == -1.0)
    # Row k of the infos is the decision on observation k: its time matches.
    np.testing.assert_allclose(ep["infos"]["time"], ep["observations"]["time"][:, 0])
    # The action the expert took is the commanded joints it reported, encoded.
    from gaitor_env.action import decode_action
    q_des, _, tau = decode_action(ep["actions"][100])
    np.testing.assert_allclose(q_des, ep["infos"]["commanded_joint_pos"][100], atol=1e-4)
    report = validate(path, SPACE)
    assert report.episodes == 2
    assert report.minutes_per_gait["pace"] == pytest.approx(1 / 6, abs=1e-3)
    meta = reader.metadata
    assert meta["gaitor"]["episode_seeds"] == [0, 1]
    assert meta["gaitor"]["versions"]["mujoco"] is not None


def test_round_trip_through_minari(tiny_dataset, monkeypatch):
    import minari  # part of the test extras

    path, _ = tiny_dataset
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(path.parents[1]))
    dataset = minari.load_dataset("gaitor/pallets-v0")
    assert dataset.total_episodes == 2 and dataset.total_steps == 4000
    episode = next(dataset.iterate_episodes())
    ours = DatasetReader(path).episode(0)
    np.testing.assert_array_equal(episode.observations["joint_pos"],
                                  ours["observations"]["joint_pos"])
    np.testing.assert_array_equal(episode.actions, ours["actions"])
    assert episode.infos["terrain_signal"].shape == (2001, 2)
    assert dataset.observation_space == SPACE


def test_task_speeds_come_from_the_gait_table():
    config = GenerationConfig()
    assert config.speeds == (("trot", 0.3, 0.6), ("crawl", 0.1, 0.2), ("pace", 0.1, 0.3))
    for i in range(10):
        task = make_task(config, i)
        low, high = {name: (lo, hi) for name, lo, hi in config.speeds}[task.gait]
        assert all(low <= c["vx"] <= high for c in task.commands)
        assert {c["gait"] for c in task.commands} == {GAIT_LABELS[task.gait]}
        assert bool(task.terrain["pallets"]) == (task.gait != "pace")


def test_tasks_are_deterministic_and_mixed():
    config = GenerationConfig()
    assert make_task(config, 7) == make_task(config, 7)
    gaits = [make_task(config, i).gait for i in range(10)]
    assert gaits.count("trot") == 4 and gaits.count("crawl") == 4 and gaits.count("pace") == 2
    course = make_task(config, 0)
    assert course.terrain["pallets"] and course.commands[0]["t"] == 0
    assert course.pushes == []  # no pushes by default
    pushed = make_task(dataclasses.replace(config, push_interval_s=(2.0, 5.0)), 0)
    times = [p["t"] for p in pushed.pushes]
    assert times and times == sorted(times) and times[-1] < pushed.seconds
    assert all(20.0 <= np.hypot(*p["force"]) <= 50.0 for p in pushed.pushes)
    assert pushed.commands == course.commands and pushed.terrain == course.terrain


def run_generator(out, minutes, resume=False):
    cmd = [sys.executable, str(ROOT / "scripts" / "generate_dataset.py"), "--minutes", str(minutes),
           "--out", str(out), "--workers", "1", "--no-progress", "--episode-lines",
           "--config", json.dumps({"gait_mix": ["pace"], "pace_seconds": 3.0})]
    if resume:
        cmd.append("--resume")
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT)


@pytest.mark.slow
def test_killed_generator_resumes_without_loss_or_duplicates(tmp_path):
    out = tmp_path / "killed"
    proc = run_generator(out, 0.15)
    # The generator's own progress signal: one line per finished episode, printed once the
    # episode is on disk. No clock here: pytest-timeout stops a generator that never reports.
    kept = None
    while kept is None:
        line = proc.stdout.readline()
        assert line, f"the generator ended before finishing an episode: {proc.stderr.read()}"
        episode = json.loads(line)["episode"]
        kept = episode if episode["kept"] else None
    os.kill(proc.pid, signal.SIGKILL)  # mid-run: the next episode is in flight
    proc.wait()
    assert episode_file_name(kept["index"], kept["seed"]) in {
        p.name for p in finished_episode_files(out)}
    before = {p.name for p in finished_episode_files(out)}
    assert before and not (out / "data" / "main_data.hdf5").exists()
    for name in before:  # every file under a final name is complete
        with h5py.File(out / "episodes" / name, "r") as f:
            assert f["episode"].attrs["total_steps"] == 1200
    done = run_generator(out, 0.15, resume=True)
    stdout, stderr = done.communicate(timeout=300)
    assert done.returncode == 0, stderr.decode()
    # Assembled: the main file holds every kept episode, the episode files are gone.
    assert not finished_episode_files(out)
    after = {episode_file_name(i, e["seed"]) for i, e in kept_episodes(out).items()}
    assert before <= after
    seeds = [parse_episode_file_name(n)[1] for n in after]
    assert len(seeds) == len(set(seeds)) == 3
    report = validate(out, SPACE)
    assert report.episodes == 3 and report.minutes >= 0.15


def test_refuses_to_overwrite_a_run(tiny_dataset):
    from expert.dataset import generate

    path, _ = tiny_dataset
    with pytest.raises(DatasetError, match="--resume"):
        generate(GenerationConfig(minutes=0.01), path, progress=False)


def test_validator_rejects_truncated_and_nan_files(tiny_dataset, tmp_path):
    import shutil

    path, _ = tiny_dataset
    truncated = tmp_path / "truncated"
    shutil.copytree(path / "data", truncated / "data")
    main = truncated / "data" / "main_data.hdf5"
    with open(main, "r+b") as f:
        f.truncate(os.path.getsize(main) // 2)
    with pytest.raises(DatasetError, match="truncated or corrupt"):
        validate(truncated, SPACE)

    nan = tmp_path / "nan"
    shutil.copytree(path / "data", nan / "data")
    with h5py.File(nan / "data" / "main_data.hdf5", "r+") as f:
        f["episode_1/observations/joint_vel"][500, 3] = np.nan
    with pytest.raises(DatasetError, match="NaN"):
        validate(nan, SPACE)
    with pytest.raises(FileNotFoundError, match="no dataset"):
        validate(tmp_path / "nothing", SPACE)


def test_the_expert_of_the_data_takes_config_overrides_and_the_episode_records_them(tmp_path):
    from expert.dataset.generation import run_task, worker_env_and_expert

    overrides = {"slip": {"speed_mps": 0.3}, "wbc": {"com_acc_friction_fraction": None}}
    config = GenerationConfig(gait_mix=("pace",), pace_seconds=1.0, expert=overrides)
    task = make_task(config, 0)
    assert task.expert == overrides and make_task(GenerationConfig(), 0).expert == {}
    (tmp_path / "episodes").mkdir()
    summary = run_task(task, str(tmp_path / "episodes"))
    assert summary["kept"], summary
    _, expert = worker_env_and_expert("pace", task.planner, overrides)
    assert expert.config.slip.speed_mps == 0.3
    assert expert.config.wbc.com_acc_friction_fraction is None
    assert worker_env_and_expert("pace", task.planner)[1].config.slip.speed_mps == 0.2
    (path,) = finished_episode_files(tmp_path)
    with h5py.File(path, "r") as f:
        assert json.loads(f["episode"].attrs["expert"]) == overrides
