"""The dataset's schema: what every episode holds, and Minari's metadata.

Layout (Minari's HDF5 standard, so ``minari.load_dataset`` reads it)::

    <dataset dir>/data/metadata.json      dataset id, spaces, env spec, totals, our config
    <dataset dir>/data/main_data.hdf5     one group per episode:
        episode_<i>/observations/<key>    (T+1, ...) the env observation (Dict space)
        episode_<i>/actions               (T, 36)    the env action
        episode_<i>/rewards, terminations, truncations   (T,)
        episode_<i>/infos/<field>         (T+1, ...) the fields of INFO_FIELDS
        episode_<i>.attrs                 id, seed, total_steps, gait, course, commands ...

Observations and infos have one row per observation: row k describes the state of
observation k; the expert fields of row k are the decision it took on observation k (which
produced action k); the last row repeats the decision of row T-1 (no action follows it).
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
from gymnasium import spaces

from gaitor_env.constants import NUM_JOINTS
from gaitor_env.gaits import GAIT_TABLE, GaitName

DATASET_ID = "gaitor/pallets-v0"
MINARI_FORMAT_VERSION = "0.5.4"  # the Minari dataset format this layout follows
FORMAT = "gaitor.dataset/1"


@dataclasses.dataclass(frozen=True)
class Field:
    name: str
    shape: tuple[int, ...]
    dtype: str
    doc: str
    bounds: tuple[float, float] | None = None  # the accepted [low, high] of every entry


INFO_FIELDS: tuple[Field, ...] = (
    Field("time", (), "float64", "[s] time since reset", (0.0, np.inf)),
    Field("gait_label", (), "float64", "gait label of the expert: trot 1, crawl 0, pace -1",
          (-1.0, 1.0)),
    Field("gait_phase", (), "float64", "gait phase phi in [0, 1)", (0.0, 1.0)),
    Field("contact_schedule", (4,), "int8", "scheduled stance per leg", (0, 1)),
    Field("stance", (4,), "int8", "legs the whole-body controller loaded", (0, 1)),
    Field("footholds", (4, 3), "float64", "[m] next touchdown of each foot centre, world"),
    Field("foothold_terrain", (4,), "float64", "[m] sensed terrain height at the footholds"),
    Field("control_pitch", (2,), "float64",
          "[m] paper's control pitch: (h_LF - h_RH, h_RF - h_LH) at the footholds"),
    Field("terrain_signal", (2,), "float64",
          "[m] X_g: the control pitch through the second-order filter"),
    Field("planned_joint_pos", (12,), "float64", "[rad] joints of the expert's motion plan"),
    Field("commanded_joint_pos", (12,), "float64", "[rad] the WBC's joint command"),
    Field("commanded_joint_vel", (12,), "float64", "[rad/s] the WBC's joint velocity command"),
    Field("torque_feedforward", (12,), "float64", "[N·m] the WBC's feed-forward torques"),
    Field("torque_clipped", (), "int16", "joints at the drive limit in the step",
          (0, NUM_JOINTS)),
    Field("qp_failed", (), "int8", "the full whole-body QP was infeasible this tick", (0, 1)),
)
INFO_BY_NAME = {f.name: f for f in INFO_FIELDS}
STEP_KEYS = ("actions", "rewards", "terminations", "truncations")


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
