"""Replayable, compact datasets: a stored episode's actions, stepped again in the env rebuilt
from the dataset, give back its stored observations bit for bit; the arrays are stored in the
schema's dtypes; the assembled dataset is the only copy; old formats are read, unknown ones
refused."""

import json
import shutil
from pathlib import Path

import gymnasium as gym
import h5py
import numpy as np
import pytest

import gaitor_env  # registers the env
from expert.dataset import GenerationConfig, generate
from expert.dataset.episode import write_episode_file
from gaitor_env.config import EnvConfig, with_overrides
from gaitor_env.dataset import DatasetReader, validate
from gaitor_env.dataset.replay import (
    env_config_dict,
    env_config_from_dict,
    replay_dataset,
    replay_env,
    replay_episode,
)
from gaitor_env.dataset.schema import FORMAT, STORED_DTYPES
from gaitor_env.dataset.storage import (
    assemble,
    episode_file_name,
    finished_episode_files,
    kept_episodes,
    size_on_disk,
)
from gaitor_env.errors import DatasetError

ROOT = Path(__file__).resolve().parents[2]
ENV = gym.make(gaitor_env.ENV_ID)
# One trot over a short pallet course with pushes on the base: every part of an episode's
# provenance (seed, course, schedule, pushes, config) matters for its replay.
PUSHED_COURSE = {"gait_mix": ("trot",), "trot_course_length_m": 1.5,
                 "push_interval_s": (1.0, 2.0), "push_force_n": (20.0, 40.0)}


@pytest.fixture(scope="module")
def pushed_course(tmp_path_factory):
    out = tmp_path_factory.mktemp("pushed") / "gaitor" / "pallets-v0"
    generate(GenerationConfig(minutes=0.01, seed=0, **PUSHED_COURSE), out, workers=1,
             progress=False)
    return out


def copy_dataset(path: Path, to: Path) -> Path:
    shutil.copytree(path, to)
    return to


def test_a_pushed_course_replays_bit_for_bit_through_minari(pushed_course, monkeypatch):
    import minari  # part of the test extras

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(pushed_course.parents[1]))
    dataset = minari.load_dataset("gaitor/pallets-v0")
    env = dataset.recover_environment()
    episode = next(dataset.iterate_episodes())
    attrs = next(iter(dataset.storage.get_episode_metadata([0])))
    stored = {"observations": episode.observations, "actions": episode.actions,
              "rewards": episode.rewards, "attrs": attrs}
    assert len(json.loads(attrs["pushes"])) >= 2 and json.loads(attrs["terrain"])["pallets"]
    result = replay_episode(env, stored)
    assert result.bit_exact and result.max_abs_diff == 0.0 and result.first_diff_step is None
    assert result.replayed == result.steps == len(episode.actions) > 2000
    assert result.versions_changed == {}
    # Without the pushes the same actions give another trajectory: they are part of the episode.
    unpushed = replay_episode(env, {**stored, "attrs": {**attrs, "pushes": "[]"}})
    assert not unpushed.bit_exact and unpushed.max_abs_diff > 1e-6
    first_push = json.loads(attrs["pushes"])[0]["t"]
    assert unpushed.first_diff_step == int(np.ceil(first_push / 0.0025)) + 1


def test_replay_in_any_order_and_a_changed_action_is_found(tiny_dataset):
    path, _ = tiny_dataset
    reader = DatasetReader(path)
    env = replay_env(reader.metadata, reader.episode(0)["attrs"])
    for i in (1, 0):  # one env for both, in the order the generator did not use
        assert replay_episode(env, reader.episode(i), i).bit_exact
    episode = reader.episode(0)
    episode["actions"][700, 3] = np.nextafter(episode["actions"][700, 3], np.float32(2))
    result = replay_episode(env, episode)
    assert not result.bit_exact and result.first_diff_step == 701
    assert 0.0 < result.max_abs_diff < 1.0


def test_arrays_are_stored_in_the_schemas_dtypes(tiny_dataset):
    path, _ = tiny_dataset
    reader = DatasetReader(path)
    assert reader.format == FORMAT == reader.metadata["gaitor"]["format"]
    ep = reader.episode(1)
    for group in ("observations", "infos"):
        assert {k: str(v.dtype) for k, v in ep[group].items()} == STORED_DTYPES[group]
    assert ep["observations"]["height_map"].dtype == np.float32
    assert ep["observations"]["base_pos"].dtype == np.float64
    assert ep["actions"].dtype == np.float32 and ep["rewards"].dtype == np.float64
    attrs = ep["attrs"]
    assert attrs["env_config"] == env_config_dict(EnvConfig())
    assert attrs["versions"]["mujoco"] == reader.metadata["gaitor"]["versions"]["mujoco"]


def test_a_float64_array_in_a_new_dataset_is_refused(tiny_dataset, tmp_path):
    path = copy_dataset(tiny_dataset[0], tmp_path / "ds")
    with h5py.File(path / "data" / "main_data.hdf5", "r+") as f:
        values = f["episode_1/observations/joint_vel"][()]
        del f["episode_1/observations/joint_vel"]
        f["episode_1/observations/joint_vel"] = values.astype(np.float64)
    with pytest.raises(DatasetError, match="episode 1 observations/joint_vel is stored as "
                                           "float64; format gaitor.dataset/2 stores it as float32"):
        validate(path, ENV.observation_space)


def test_old_formats_are_read_and_unknown_ones_refused(tiny_dataset, tmp_path):
    path = copy_dataset(tiny_dataset[0], tmp_path / "ds")
    meta_file = path / "data" / "metadata.json"
    meta = json.loads(meta_file.read_text())
    with h5py.File(path / "data" / "main_data.hdf5", "r+") as f:  # a format-1 dataset: float64
        for name in ("observations/joint_pos", "infos/gait_phase"):
            values = f[f"episode_0/{name}"][()].astype(np.float64)
            del f[f"episode_0/{name}"]
            f[f"episode_0/{name}"] = values
    meta_file.write_text(json.dumps({**meta, "gaitor": {**meta["gaitor"],
                                                        "format": "gaitor.dataset/1"}}))
    assert validate(path, ENV.observation_space).episodes == 2
    assert DatasetReader(path).episode(0)["observations"]["joint_pos"].dtype == np.float64
    meta_file.write_text(json.dumps({**meta, "gaitor": {**meta["gaitor"],
                                                        "format": "gaitor.dataset/9"}}))
    with pytest.raises(DatasetError, match=r"dataset format 'gaitor.dataset/9' is not one this "
                                           r"version of gaitor reads \(\['gaitor.dataset/1', "
                                           r"'gaitor.dataset/2'\]\)"):
        DatasetReader(path)


def test_the_assembled_file_is_the_only_copy_and_resume_reads_it(tiny_dataset, tmp_path):
    path, summary = tiny_dataset
    assert finished_episode_files(path) == []
    assert summary["size_on_disk_mb"] == round(size_on_disk(path) / 1e6, 1) > 0
    copy = copy_dataset(path, tmp_path / "ds")
    reader = DatasetReader(copy)
    before = [reader.episode(i)["actions"] for i in range(2)]
    # A kill after the main file's rename, before the episode files' removal: both hold task 1.
    ep = reader.episode(1)
    attrs = {k: v for k, v in ep["attrs"].items() if k not in ("id", "format")}
    write_episode_file(copy / "episodes" / episode_file_name(1, 1),
                       {k: ep[k] for k in ("observations", "actions", "rewards", "terminations",
                                           "truncations", "infos")}, attrs)
    assert set(kept_episodes(copy)) == {0, 1}
    config = with_overrides(GenerationConfig(), json.loads((copy / "generation.json").read_text()))
    resumed = generate(config, copy, workers=1, resume=True, progress=False)
    assert resumed["episodes_kept"] == 2 and resumed["simulated_s_this_run"] == 0
    assert finished_episode_files(copy) == []
    after = DatasetReader(copy)
    assert len(after) == 2 and after.metadata["total_steps"] == 4000
    for i in range(2):
        np.testing.assert_array_equal(after.episode(i)["actions"], before[i])
    assert validate(copy, ENV.observation_space).episodes == 2


def test_an_episode_file_of_format_1_is_not_mixed_in(tmp_path, tiny_dataset):
    reader = DatasetReader(tiny_dataset[0])
    ep = reader.episode(0)
    root = tmp_path / "mixed"
    shard = write_episode_file(root / "episodes" / episode_file_name(0, 0),
                               {k: ep[k] for k in ("observations", "actions", "rewards",
                                                   "terminations", "truncations", "infos")},
                               {"seed": 0, "total_steps": len(ep["actions"]), "gait": "pace"})
    with h5py.File(shard, "r+") as f:
        del f["episode"].attrs["format"]  # as an episode file of the last version
    with pytest.raises(DatasetError, match="of format 'gaitor.dataset/1'; this version writes "
                                           "'gaitor.dataset/2'"):
        assemble(root, observation_space=ENV.observation_space, action_space=ENV.action_space,
                 env_spec_json=ENV.spec.to_json(), extra={})
    assert shard.is_file() and not (root / "data" / "main_data.hdf5").exists()


def test_a_run_of_format_1_is_not_continued(tiny_dataset, tmp_path):
    path = copy_dataset(tiny_dataset[0], tmp_path / "ds")
    with h5py.File(path / "data" / "main_data.hdf5", "r+") as f:  # a killed run of format 1
        del f["episode_1"]
        del f["episode_0"].attrs["format"]
    config = with_overrides(GenerationConfig(), json.loads((path / "generation.json").read_text()))
    with pytest.raises(DatasetError, match="main_data.hdf5:episode_0 is an episode of format "
                                           "'gaitor.dataset/1'"):
        generate(config, path, resume=True, progress=False)
    assert finished_episode_files(path) == []  # refused before it ran a task


def test_the_env_config_round_trips_and_a_different_one_is_refused(tiny_dataset):
    changed = EnvConfig(kp_nm_per_rad=250.0, torque_limit_nm=70.0)
    for config in (EnvConfig(), changed):
        assert env_config_from_dict(json.loads(json.dumps(env_config_dict(config)))) == config
    reader = DatasetReader(tiny_dataset[0])
    episode = reader.episode(0)
    other = {**episode, "attrs": {**episode["attrs"], "env_config": env_config_dict(changed)}}
    assert replay_env(reader.metadata, other["attrs"]).unwrapped.config == changed
    with pytest.raises(DatasetError, match="recorded with another env config"):
        replay_episode(gym.make(gaitor_env.ENV_ID), other)
    with pytest.raises(DatasetError, match="not an EnvConfig of this version"):
        env_config_from_dict({"kp": 1.0})


def test_the_validator_replays_and_names_a_mismatch(tiny_dataset, tmp_path, run_validator):
    path, _ = tiny_dataset
    code, out, _ = run_validator([path, "--replay", "5"])
    replays = json.loads(out)["replay"]
    assert code == 0 and [r["episode"] for r in replays] == [0, 1]
    assert all(r["bit_exact"] and r["max_abs_diff"] == 0.0 for r in replays)
    bad = copy_dataset(path, tmp_path / "bad")
    with h5py.File(bad / "data" / "main_data.hdf5", "r+") as f:
        f["episode_1/observations/joint_pos"][300, 2] += np.float32(1e-3)
    code, out, err = run_validator([bad, "--replay", "2"])
    replays = json.loads(out)["replay"]
    assert code == 1 and replays[0]["bit_exact"] and not replays[1]["bit_exact"]
    assert replays[1]["first_diff_step"] == 300 and replays[1]["first_diff_key"] == "joint_pos"
    assert replays[1]["max_abs_diff"] == pytest.approx(1e-3, rel=1e-3)
    assert "replay mismatch: episode 1 first differs at step 300 (joint_pos)" in err
    assert [r.bit_exact for r in replay_dataset(bad, 1)] == [True]
