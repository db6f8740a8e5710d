"""Bad datasets: the validator (library and scripts/validate_dataset.py) names each problem.

Corrupted datasets are small synthetic episodes in the schema, written with the project's own
episode writer and assembled as the generator does; the generator's own output must pass.
"""

import json
from pathlib import Path

import gymnasium as gym
import h5py
import numpy as np
import pytest

import gaitor_env  # registers the env
from expert.dataset.episode import write_episode_file
from gaitor_env.dataset import DatasetReader, validate
from gaitor_env.dataset.schema import INFO_FIELDS
from gaitor_env.dataset.storage import assemble, episode_file_name
from gaitor_env.errors import DatasetError

ROOT = Path(__file__).resolve().parents[2]
ENV = gym.make(gaitor_env.ENV_ID)
SPACE = ENV.observation_space
T = 4  # steps of a synthetic episode


def valid_arrays() -> dict:
    """A short episode that lies inside every space and bound of the schema."""
    obs = {k: np.zeros((T + 1,) + s.shape, dtype=s.dtype) for k, s in SPACE.items()}
    obs["base_quat"][:, 0] = 1.0
    obs["command"][:] = [0.2, 0.0, 0.0, 1.0, 2.0]
    obs["time"][:, 0] = np.arange(T + 1) * 0.0025
    infos = {f.name: np.zeros((T + 1,) + f.shape, dtype=f.dtype) for f in INFO_FIELDS}
    infos["gait_label"][:] = 1.0
    infos["stance"][:] = 1
    return {"observations": obs, "actions": np.zeros((T, 36), dtype=np.float32),
            "rewards": np.zeros(T), "terminations": np.zeros(T, dtype=bool),
            "truncations": np.zeros(T, dtype=bool), "infos": infos}


def build(root: Path, corrupt=None, episodes: int = 1) -> Path:
    """A dataset of ``episodes`` synthetic episodes; ``corrupt(arrays)`` edits the first."""
    (root / "episodes").mkdir(parents=True, exist_ok=True)
    for i in range(episodes):
        arrays = valid_arrays()
        if corrupt is not None and i == 0:
            corrupt(arrays)
        write_episode_file(root / "episodes" / episode_file_name(i, i), arrays,
                           {"seed": i, "total_steps": T, "gait": "trot"})
    assemble(root, observation_space=SPACE, action_space=ENV.action_space,
             env_spec_json=ENV.spec.to_json(), extra={})
    return root


def setter(group: str, key: str, index, value):
    def corrupt(arrays):
        target = arrays[group][key] if group else arrays[key]
        target[index] = value
    return corrupt


def edit_meta(change):
    def edit(root: Path):
        path = root / "data" / "metadata.json"
        meta = json.loads(path.read_text())
        path.write_text(change(meta) if callable(change) else change)
    return edit


def edit_h5(change):
    def edit(root: Path):
        with h5py.File(root / "data" / "main_data.hdf5", "r+") as f:
            change(f)
    return edit


def set_meta(key, value):
    return edit_meta(lambda m: json.dumps({**m, key: value}))


def drop_meta(key):
    return edit_meta(lambda m: json.dumps({k: v for k, v in m.items() if k != key}))


def wrong_shape(arrays):
    arrays["observations"]["foot_force"] = np.zeros((T + 1, 4, 2))


def float_stance(arrays):
    arrays["infos"]["stance"] = np.full((T + 1, 4), 0.5)


# (id, corrupt episode arrays, edit the assembled files, substring naming the field)
BAD = [
    ("action-7", setter("", "actions", (1, 5), 7.0), None, "actions[5] must be in [-1, 1]"),
    ("action-nan", setter("", "actions", (2, 0), np.nan), None, "actions has a NaN"),
    ("action-minus-1.1", setter("", "actions", (0, 35), -1.1), None, "actions[35]"),
    ("gait-label-5", setter("infos", "gait_label", 1, 5.0), None, "infos/gait_label must be in"),
    ("contact-9", setter("infos", "contact_schedule", (1, 2), 9), None,
     "infos/contact_schedule[2] must be 0 or 1"),
    ("stance-minus-1", setter("infos", "stance", (0, 0), -1), None, "infos/stance[0]"),
    ("stance-float", float_stance, None, "infos/stance must hold whole numbers"),
    ("foot-contact-9", setter("observations", "foot_contact", (2, 1), 9), None,
     "observations/foot_contact[1] must be 0 or 1"),
    ("quat-norm-1.4", setter("observations", "base_quat", (1, 1), 0.99), None,
     "observations/base_quat must be unit quaternions"),
    ("quat-zero", setter("observations", "base_quat", (3, 0), 0.0), None, "base_quat"),
    ("gait-phase-1.5", setter("infos", "gait_phase", 2, 1.5), None, "infos/gait_phase"),
    ("torque-clipped-13", setter("infos", "torque_clipped", 2, 13), None,
     "infos/torque_clipped must be in [0, 12]"),
    ("qp-failed-2", setter("infos", "qp_failed", 0, 2), None, "infos/qp_failed"),
    ("command-gait-5", setter("observations", "command", (1, 3), 5.0), None,
     "observations/command[3] must be in [-1, 1]"),
    ("height-map-3", setter("observations", "height_map", (0, 3, 4), 3.0), None,
     "observations/height_map[3][4]"),
    ("joint-vel-inf", setter("observations", "joint_vel", (4, 2), np.inf), None,
     "observations/joint_vel has a NaN or infinite"),
    ("reward-nan", setter("", "rewards", 1, np.nan), None, "rewards has a NaN"),
    ("time-negative", setter("infos", "time", 0, -1.0), None, "infos/time"),
    ("foot-force-shape", wrong_shape, None, "observations/foot_force has shape"),
    ("total-episodes", None, set_meta("total_episodes", 3), "total_episodes=3"),
    ("total-steps", None, set_meta("total_steps", 99), "total_steps=99"),
    ("total-steps-text", None, set_meta("total_steps", "many"), "total_steps must be a whole"),
    ("no-action-space", None, drop_meta("action_space"), "lacks ['action_space']"),
    ("observation-space", None, set_meta("observation_space", "{}"),
     "observation_space is not the env's"),
    ("metadata-list", None, edit_meta("[1, 2]"), "must hold a JSON object"),
    ("metadata-not-json", None, edit_meta("{oops"), "metadata.json is not valid JSON"),
    ("no-infos", None, edit_h5(lambda f: f.__delitem__("episode_0/infos")),
     "episode 0 of"),
    ("foreign-group", None, edit_h5(lambda f: f.create_group("weights")),
     "expected only groups 'episode_<i>'"),
]


@pytest.fixture(params=BAD, ids=[row[0] for row in BAD])
def bad_dataset(request, tmp_path):
    _, corrupt, edit, message = request.param
    root = build(tmp_path / "bad", corrupt)
    if edit is not None:
        edit(root)
    return root, message


def test_the_library_names_the_problem(bad_dataset):
    root, message = bad_dataset
    with pytest.raises(DatasetError) as info:
        validate(root, SPACE, ENV.action_space)
    assert message in str(info.value)


def test_the_script_rejects_it(bad_dataset, run_validator):
    root, message = bad_dataset
    code, out, err = run_validator([root])
    assert code == 1 and '"valid": true' not in out
    assert "invalid dataset" in err and message in err


def test_no_episodes_is_invalid(tmp_path, run_validator):
    (tmp_path / "empty" / "episodes").mkdir(parents=True)
    assemble(tmp_path / "empty", observation_space=SPACE, action_space=ENV.action_space,
             env_spec_json=ENV.spec.to_json(), extra={})
    with pytest.raises(DatasetError, match="holds no episodes"):
        validate(tmp_path / "empty", SPACE)
    code, _, err = run_validator([tmp_path / "empty"])
    assert code == 1 and "main_data.hdf5 holds no episodes" in err


@pytest.mark.parametrize("where", ["nothing", "file.txt"])
def test_no_dataset_there(tmp_path, run_validator, where):
    (tmp_path / "file.txt").write_text("not a dataset")
    with pytest.raises(FileNotFoundError, match="no dataset at"):
        validate(tmp_path / where, SPACE)
    code, _, err = run_validator([tmp_path / where])
    assert code == 1 and "no dataset at" in err


def test_training_loader_refuses_an_empty_dataset(tmp_path):
    from gaitor.data import load_dataset

    (tmp_path / "episodes").mkdir()
    assemble(tmp_path, observation_space=SPACE, action_space=ENV.action_space,
             env_spec_json=ENV.spec.to_json(), extra={})
    with pytest.raises(DatasetError, match="holds no episodes"):
        load_dataset(tmp_path)


def test_reader_names_a_missing_info_key(tmp_path):
    root = build(tmp_path / "d")
    edit_h5(lambda f: f.__delitem__("episode_0/infos/stance"))(root)
    with pytest.raises(DatasetError, match=r"episode_0/infos lacks \['stance'\]"):
        DatasetReader(root).episode(0, infos=("stance",))


@pytest.mark.parametrize("episodes", [1, 3])
def test_valid_synthetic_datasets_pass(tmp_path, run_validator, episodes):
    root = build(tmp_path / "good", episodes=episodes)
    assert validate(root, SPACE, ENV.action_space).episodes == episodes
    code, out, _ = run_validator([root])
    assert code == 0 and json.loads(out)["valid"] is True
    assert json.loads(out)["steps"] == T * episodes


def test_bounds_accept_their_edges(tmp_path):
    def edges(arrays):
        arrays["actions"][0] = 1.0
        arrays["actions"][1] = -1.0
        arrays["infos"]["gait_label"][:] = -1.0
        arrays["infos"]["torque_clipped"][1] = 12
    assert validate(build(tmp_path / "edges", edges), SPACE).steps == T


def test_the_generators_own_output_passes(tiny_dataset, run_validator):
    path, _ = tiny_dataset
    code, out, _ = run_validator([path])
    assert code == 0 and json.loads(out) == {
        "valid": True, "episodes": 2, "steps": 4000, "minutes": 0.167,
        "minutes_per_gait": {"pace": 0.167}}
