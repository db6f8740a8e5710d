"""The dataset's schema: what every episode holds, and Minari's metadata.

Layout (Minari's HDF5 standard, so ``minari.load_dataset`` reads it)::

    <dataset dir>/data/metadata.json      dataset id, spaces, env spec, totals, our config
    <dataset dir>/data/main_data.hdf5     one group per episode:
        episode_<i>/observations/<key>    (T+1, ...) the env observation (Dict space)
        episode_<i>/actions               (T, 36)    the env action
        episode_<i>/rewards, terminations, truncations   (T,)
        episode_<i>/infos/<field>         (T+1, ...) the fields of INFO_FIELDS
        episode_<i>.attrs                 id, seed, total_steps, gait, course, commands,
                                          pushes, env_config, versions, format ...

Observations and infos have one row per observation: row k describes the state of
observation k; the expert fields of row k are the decision it took on observation k (which
produced action k); the last row repeats the decision of row T-1 (no action follows it).
Every array is stored in the dtype of :data:`STORED_DTYPES`.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
from gymnasium import spaces

from gaitor_env.constants import NUM_JOINTS
from gaitor_env.errors import DatasetError
from gaitor_env.gaits import GAIT_TABLE, GaitName

DATASET_ID = "gaitor/pallets-v0"
MINARI_FORMAT_VERSION = "0.5.4"  # the Minari dataset format this layout follows
FORMAT = "gaitor.dataset/2"
# What each format is; the reader reads them all, the generator writes FORMAT.
FORMATS = {
    "gaitor.dataset/1": "every float stored as float64; episodes keep no env config",
    "gaitor.dataset/2": "floats in STORED_DTYPES' dtypes; episodes hold what rebuilds their env",
}

# The stored dtype of each observation key (the env computes in float64). Poses in the world
# (their differences are Gaitor's step targets), the clock and the command keep float64;
# the rest, measured quantities whose float64 digits are noise, are stored as float32.
OBSERVATION_DTYPES = {
    "base_pos": "float64", "base_quat": "float64", "base_lin_vel": "float32",
    "base_ang_vel": "float32", "joint_pos": "float32", "joint_vel": "float32",
    "joint_torque": "float32", "foot_pos_base": "float32", "foot_force": "float32",
    "foot_contact": "int8", "height_map": "float32", "height_map_pose": "float64",
    "command": "float64", "time": "float64",
}
STEP_DTYPES = {"actions": "float32", "rewards": "float64", "terminations": "bool",
               "truncations": "bool"}


@dataclasses.dataclass(frozen=True)
class Field:
    name: str
    shape: tuple[int, ...]
    dtype: str
    doc: str
    bounds: tuple[float, float] | None = None  # the accepted [low, high] of every entry


INFO_FIELDS: tuple[Field, ...] = (
    Field("time", (), "float64", "[s] time since reset", (0.0, np.inf)),
    Field("gait_label", (), "float32", "gait label of the expert: trot 1, crawl 0, pace -1",
          (-1.0, 1.0)),
    Field("gait_phase", (), "float32", "gait phase phi in [0, 1)", (0.0, 1.0)),
    Field("contact_schedule", (4,), "int8", "scheduled stance per leg", (0, 1)),
    Field("stance", (4,), "int8", "legs the whole-body controller loaded", (0, 1)),
    Field("footholds", (4, 3), "float32", "[m] next touchdown of each foot centre, world"),
    Field("foothold_terrain", (4,), "float32", "[m] sensed terrain height at the footholds"),
    Field("control_pitch", (2,), "float32",
          "[m] paper's control pitch: (h_LF - h_RH, h_RF - h_LH) at the footholds"),
    Field("terrain_signal", (2,), "float32",
          "[m] X_g: the control pitch through the second-order filter"),
    Field("planned_joint_pos", (12,), "float32", "[rad] joints of the expert's motion plan"),
    Field("commanded_joint_pos", (12,), "float32", "[rad] the WBC's joint command"),
    Field("commanded_joint_vel", (12,), "float32", "[rad/s] the WBC's joint velocity command"),
    Field("torque_feedforward", (12,), "float32", "[N·m] the WBC's feed-forward torques"),
    Field("torque_clipped", (), "int16", "joints at the drive limit in the step",
          (0, NUM_JOINTS)),
    Field("qp_failed", (), "int8", "the full whole-body QP was infeasible this tick", (0, 1)),
)
INFO_BY_NAME = {f.name: f for f in INFO_FIELDS}
STEP_KEYS = ("actions", "rewards", "terminations", "truncations")
STORED_DTYPES = {"observations": OBSERVATION_DTYPES,
                 "infos": {f.name: f.dtype for f in INFO_FIELDS}, **STEP_DTYPES}
"""The dtype of every array of a FORMAT episode: ``STORED_DTYPES[key]``, or
``STORED_DTYPES[group][key]`` for the observations and infos."""


def stored_dtype(group: str | None, key: str) -> np.dtype | None:
    """The dtype ``key`` (of ``group``: "observations", "infos" or None) is stored in, or None
    for an array the schema does not name."""
    table = STORED_DTYPES if group is None else STORED_DTYPES.get(group, {})
    dtype = table.get(key)
    return None if dtype is None or isinstance(dtype, dict) else np.dtype(dtype)


def dataset_format(meta: dict, where) -> str:
    """The format a dataset's metadata names, if this version reads it.

    Raises:
        DatasetError: naming the format found and the ones read, otherwise.
    """
    found = meta.get("gaitor", {}).get("format") if isinstance(meta.get("gaitor"), dict) else None
    if found not in FORMATS:
        raise DatasetError(f"{where}: dataset format {found!r} is not one this version of gaitor "
                           f"reads ({sorted(FORMATS)}); a dataset of a newer version needs that "
                           "version, one of another tool is not a Gaitor dataset")
    return found


def serialize_space(space: spaces.Space) -> dict:
    """A space in Minari's JSON form (minari.serialization), for the spaces the env uses."""
    if isinstance(space, spaces.Dict):
        return {"type": "Dict", "subspaces": {k: serialize_space(s) for k, s in space.items()}}
    if isinstance(space, spaces.Box):
        return {"type": "Box", "dtype": str(space.dtype), "shape": list(space.shape),
                "low": space.low.tolist(), "high": space.high.tolist()}
    if isinstance(space, spaces.MultiBinary):
        return {"type": "MultiBinary", "n": space.n}
    raise TypeError(f"no Minari serialisation for {type(space).__name__}")


def minari_metadata(*, observation_space, action_space, env_spec_json: str,
                    total_episodes: int, total_steps: int, extra: dict) -> dict:
    """metadata.json of a Minari dataset, with our own keys under ``gaitor``."""
    return {
        "dataset_id": DATASET_ID,
        "minari_version": MINARI_FORMAT_VERSION,
        "data_format": "hdf5",
        "jpeg_encoding": False,
        "total_episodes": int(total_episodes),
        "total_steps": int(total_steps),
        "observation_space": json.dumps(serialize_space(observation_space)),
        "action_space": json.dumps(serialize_space(action_space)),
        "env_spec": env_spec_json,
        "algorithm_name": "Dynamic-Gaits-style expert with the RL footstep planner",
        "author": ["The Gaitor developers"],
        "code_permalink": "https://github.com/ (this repository)",
        "requirements": ["gaitor"],
        "gaitor": extra,
    }


def gait_name(label: float) -> GaitName:
    """The demonstrated gait of an episode's gait label (rounded to the nearest of 1, 0, -1)."""
    return _GAIT_BY_LABEL[float(np.round(label))]


_GAIT_BY_LABEL: dict[float, GaitName] = {spec.label: name for name, spec in GAIT_TABLE.items()}
