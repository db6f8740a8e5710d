"""Recording one expert episode and writing it to its own HDF5 file, atomically."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np

from expert.terrain_signal import TerrainFilter, control_pitch
from gaitor_env.action import ACTION_DIM
from gaitor_env.dataset.schema import FORMAT, INFO_FIELDS, stored_dtype
from gaitor_env.io import atomic_path

# Chunks: an array whose rows are small (at most WIDE_ROW entries) is chunked per entry (one
# column's time series, COLUMN_CHUNK_ROWS rows); a wide one (the height map) in whole rows,
# WIDE_CHUNK_ROWS at a time. Time series compress best column by column, the height map's
# repeats (it changes at 50 Hz) within a chunk of rows.
WIDE_ROW = 64
COLUMN_CHUNK_ROWS = 8000  # 20 s at 400 Hz
WIDE_CHUNK_ROWS = 400  # 1 s
_COMPRESSION = {"compression": "gzip", "compression_opts": 9, "shuffle": True, "fletcher32": True}


class EpisodeRecorder:
    """Collects the rows of one episode in preallocated arrays.

    Row k of the observations and infos describes observation k: the expert's decision on it
    (which produced action k) and the outcome of executing that action (drive clipping).
    """

    def __init__(self, observation_space, max_steps: int):
        self._obs = {k: np.empty((max_steps + 1,) + s.shape,
                                 dtype=stored_dtype("observations", k) or s.dtype)
                     for k, s in observation_space.items()}  # the stored dtypes
        self._actions = np.empty((max_steps, ACTION_DIM), dtype=np.float32)
        self._rewards = np.empty(max_steps, dtype=np.float64)
        self._terms = np.empty(max_steps, dtype=bool)
        self._truncs = np.empty(max_steps, dtype=bool)
        self._infos = {f.name: np.zeros((max_steps + 1,) + f.shape, dtype=f.dtype)
                       for f in INFO_FIELDS}
        self._filter = TerrainFilter()
        self.steps = 0

    def start(self, obs: dict) -> None:
        self._put_obs(0, obs)
        self.steps = 0
        self._filter_started = False

    def _put_obs(self, row: int, obs: dict) -> None:
        for key, value in obs.items():
            self._obs[key][row] = value

    def record(self, obs: dict, tick, action, next_obs: dict, reward: float, terminated: bool,
               truncated: bool, info: dict) -> None:
        """One step: the expert's ``tick`` on ``obs``, its ``action``, and what followed."""
        k = self.steps
        pitch = control_pitch(tick.foothold_terrain)
        if not self._filter_started:
            self._filter.reset(pitch)
            self._filter_started = True
        row = {
            "time": obs["time"][0], "gait_label": tick.gait_label, "gait_phase": tick.phase,
            "contact_schedule": tick.contact_schedule, "stance": tick.stance,
            "footholds": tick.footholds, "foothold_terrain": tick.foothold_terrain,
            "control_pitch": pitch, "terrain_signal": self._filter.step(pitch),
            "planned_joint_pos": tick.planned_joint_pos,
            "commanded_joint_pos": tick.commanded_joint_pos,
            "commanded_joint_vel": tick.commanded_joint_vel,
            "torque_feedforward": tick.torques, "torque_clipped": info["torque_clipped"],
            "qp_failed": tick.qp_failed,
        }
        for name, value in row.items():
            self._infos[name][k] = value
        self._actions[k] = action
        self._rewards[k], self._terms[k], self._truncs[k] = reward, terminated, truncated
        self._put_obs(k + 1, next_obs)
        self.steps = k + 1

    def arrays(self) -> dict:
        """The episode as nested arrays in Minari's layout (trimmed to its length)."""
        t = self.steps
        infos = {k: v[:t + 1].copy() for k, v in self._infos.items()}
        last = {f.name for f in INFO_FIELDS} - {"torque_clipped", "qp_failed", "time"}
        for name in last:  # the final observation has no decision of its own
            infos[name][t] = infos[name][t - 1]
        infos["time"][t] = self._obs["time"][t][0]
        infos["torque_clipped"][t] = 0
        infos["qp_failed"][t] = 0
        return {
            "observations": {k: v[:t + 1].copy() for k, v in self._obs.items()},
            "actions": self._actions[:t].copy(), "rewards": self._rewards[:t].copy(),
            "terminations": self._terms[:t].copy(), "truncations": self._truncs[:t].copy(),
            "infos": infos,
        }


def _chunks(shape: tuple[int, ...]) -> tuple[int, ...]:
    rows, row = max(shape[0], 1), shape[1:]
    if int(np.prod(row)) > WIDE_ROW:
        return (min(WIDE_CHUNK_ROWS, rows),) + row
    return (min(COLUMN_CHUNK_ROWS, rows),) + (1,) * len(row)


def _write_group(group: h5py.Group, data: dict, name: str | None = None) -> None:
    for key, value in data.items():
        if isinstance(value, dict):
            _write_group(group.create_group(key), value, key)
            continue
        value = np.asarray(value)
        dtype = stored_dtype(name, key)
        if dtype is not None and value.dtype.kind == "f" and dtype.kind == "f":
            value = value.astype(dtype, copy=False)  # a float in the schema's float dtype
        group.create_dataset(key, data=value, chunks=_chunks(value.shape), **_COMPRESSION)


def write_episode_file(path: str | Path, arrays: dict, attrs: dict) -> Path:
    """Write one episode to ``path`` atomically (temporary file, fsync, rename).

    Floats are stored in the schema's dtypes (:func:`~gaitor_env.dataset.schema.stored_dtype`:
    float64 values of a float32 field are rounded to nearest); other arrays as they come.
    Attribute values that are dicts or lists are stored as JSON strings; ``format`` is set to
    the schema's :data:`~gaitor_env.dataset.schema.FORMAT`.
    """
    path = Path(path)
    with atomic_path(path, fsync=True) as tmp, h5py.File(tmp, "w") as f:
        group = f.create_group("episode")
        _write_group(group, arrays)
        for key, value in {**attrs, "format": FORMAT}.items():
            group.attrs[key] = json.dumps(value) if isinstance(value, (dict, list)) else value
    return path
