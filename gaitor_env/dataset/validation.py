"""Validating a dataset directory: the schema's shapes, every value in its range, the totals.

What passes here is what the env accepts: actions in the action space, observations in the
observation space (flags 0 or 1, unit quaternions), the info fields in the bounds that
:data:`~gaitor_env.dataset.schema.INFO_FIELDS` states, finite numbers throughout, at least one
episode, and metadata whose spaces and counts match the data. A dataset of the current format
stores every array in the schema's dtype; one of an older format that the reader reads
(:data:`~gaitor_env.dataset.schema.FORMATS`) is checked the same way except for dtypes.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
from gymnasium import spaces

from gaitor_env.action import ACTION_DIM, ACTION_TOLERANCE
from gaitor_env.constants import CONTROL_DT_S
from gaitor_env.dataset.schema import (
    FORMAT,
    INFO_FIELDS,
    STEP_KEYS,
    Field,
    gait_name,
    serialize_space,
    stored_dtype,
)
from gaitor_env.dataset.storage import DatasetReader
from gaitor_env.errors import DatasetError

BOUND_TOL = ACTION_TOLERANCE  # slack on every bound: the env's own action check's
QUAT_NORM_TOL = 1e-3  # |norm(base_quat) - 1| accepted; MuJoCo's quaternions stay within 1e-12
QUAT_KEY = "base_quat"
META_KEYS = ("dataset_id", "minari_version", "observation_space", "action_space",
             "total_episodes", "total_steps")


@dataclasses.dataclass(frozen=True)
class ValidationReport:
    episodes: int
    steps: int
    minutes_per_gait: dict

    @property
    def minutes(self) -> float:
        return float(sum(self.minutes_per_gait.values()))


def validate(path: str | Path, observation_space: spaces.Dict,
             action_space: spaces.Box | None = None) -> ValidationReport:
    """Check a dataset: schema, ranges, finite values, totals; minutes per gait.

    Args:
        path: the dataset folder, its ``data/`` folder or its main file.
        observation_space: the env's (``gym.make(gaitor_env.ENV_ID).observation_space``).
        action_space: the env's; default ``Box(-1, 1, (36,))``.

    Raises:
        FileNotFoundError: if there is no dataset there.
        DatasetError: naming the first problem found (a truncated or corrupt file included).
    """
    if action_space is None:
        action_space = spaces.Box(-1.0, 1.0, (ACTION_DIM,), dtype=np.float32)
    reader = DatasetReader(path)
    meta = reader.metadata
    _check_metadata(reader.data_dir, meta, observation_space, action_space)
    if len(reader) == 0:
        raise DatasetError(f"{reader.main_file} holds no episodes; a dataset needs at least one")
    steps, minutes = 0, {}
    for i in range(len(reader)):
        ep = reader.episode(i)
        t = _check_episode(i, ep, observation_space, action_space)
        if reader.format == FORMAT:
            _check_dtypes(i, ep)
        steps += t
        gait = gait_name(float(ep["infos"]["gait_label"][0]))
        minutes[gait] = minutes.get(gait, 0.0) + t * CONTROL_DT_S / 60
    if len(reader) != meta["total_episodes"] or steps != meta["total_steps"]:
        raise DatasetError(f"metadata.json says total_episodes={meta['total_episodes']}, "
                           f"total_steps={meta['total_steps']}; the file holds {len(reader)} "
                           f"episodes, {steps} steps")
    return ValidationReport(len(reader), steps, minutes)


def _check_metadata(data_dir: Path, meta: dict, observation_space, action_space) -> None:
    where = data_dir / "metadata.json"
    missing = [key for key in META_KEYS if key not in meta]
    if missing:
        raise DatasetError(f"{where} lacks {missing}")
    for key in ("total_episodes", "total_steps"):
        value = meta[key]
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise DatasetError(f"{where}: {key} must be a whole number >= 0, got {value!r}")
    for key, space in (("observation_space", observation_space), ("action_space", action_space)):
        expected = json.loads(json.dumps(serialize_space(space)))
        try:
            stored = json.loads(meta[key])
        except (TypeError, json.JSONDecodeError):
            stored = None
        if stored != expected:
            raise DatasetError(f"{where}: {key} is not the env's {key} (a dataset of another "
                               f"version of the env, or edited metadata)")


def _check_episode(i: int, ep: dict, observation_space, action_space) -> int:
    where = f"episode {i}"
    t = len(ep["actions"])
    if t == 0 or ep["attrs"].get("total_steps") != t:
        raise DatasetError(f"{where}: {t} actions but total_steps={ep['attrs'].get('total_steps')}")
    for key in STEP_KEYS[1:]:
        _check_array(f"{where} {key}", ep[key], (t,))
    _check_values(f"{where} rewards", ep["rewards"], -np.inf, np.inf)
    for key in ("terminations", "truncations"):
        _check_values(f"{where} {key}", ep[key], 0, 1, integral=True)
    _check_array(f"{where} actions", ep["actions"], (t, ACTION_DIM))
    _check_values(f"{where} actions", ep["actions"], action_space.low, action_space.high)
    for key, space in observation_space.items():
        _check_observation(f"{where} observations/{key}", ep["observations"].get(key), t, space)
    quat = ep["observations"][QUAT_KEY]
    error = np.abs(np.linalg.norm(quat, axis=-1) - 1.0)
    if (error > QUAT_NORM_TOL).any():
        row = int(np.argmax(error > QUAT_NORM_TOL))
        raise DatasetError(f"{where} observations/{QUAT_KEY} must be unit quaternions (norm 1 "
                           f"within {QUAT_NORM_TOL:g}), got norm "
                           f"{np.linalg.norm(quat[row]):.6g} (row {row})")
    for field in INFO_FIELDS:
        _check_info(f"{where} infos/{field.name}", ep["infos"].get(field.name), t, field)
    return t


def _check_dtypes(i: int, ep: dict) -> None:
    """Every array in the dtype the current format stores it in."""
    arrays = [(None, k, ep[k]) for k in STEP_KEYS] + [
        (group, k, v) for group in ("observations", "infos") for k, v in ep[group].items()]
    for group, key, value in arrays:
        dtype = stored_dtype(group, key)
        if dtype is not None and value.dtype != dtype:
            name = key if group is None else f"{group}/{key}"
            raise DatasetError(f"episode {i} {name} is stored as {value.dtype}; format {FORMAT} "
                               f"stores it as {dtype}")


def _check_observation(where: str, value, t: int, space: spaces.Space) -> None:
    _check_array(where, value, (t + 1,) + space.shape)
    if isinstance(space, spaces.MultiBinary):
        _check_values(where, value, 0, 1, integral=True)
    else:
        _check_values(where, value, space.low, space.high)


def _check_info(where: str, value, t: int, field: Field) -> None:
    _check_array(where, value, (t + 1,) + field.shape)
    integral = np.issubdtype(np.dtype(field.dtype), np.integer)
    low, high = field.bounds if field.bounds is not None else (-np.inf, np.inf)
    _check_values(where, value, low, high, integral=integral)


def _check_array(where: str, value, shape) -> None:
    if value is None:
        raise DatasetError(f"{where} is missing")
    if value.shape != tuple(shape):
        raise DatasetError(f"{where} has shape {value.shape}, expected {tuple(shape)}")


def _check_values(where: str, value: np.ndarray, low, high, integral: bool = False) -> None:
    """Every entry finite (a number) and in [low, high] (within BOUND_TOL); whole if integral."""
    kind = value.dtype.kind
    if kind not in "biuf" or (integral and kind == "f"):
        wanted = "whole numbers" if integral else "numbers"
        raise DatasetError(f"{where} must hold {wanted}, got dtype {value.dtype}")
    if kind == "f" and not np.isfinite(value).all():
        row = int(np.argmax(~np.isfinite(value).reshape(len(value), -1).all(axis=1)))
        raise DatasetError(f"{where} has a NaN or infinite value (row {row})")
    low = np.broadcast_to(np.asarray(low, dtype=float), value.shape[1:])
    high = np.broadcast_to(np.asarray(high, dtype=float), value.shape[1:])
    bad = (value < low - BOUND_TOL) | (value > high + BOUND_TOL)
    if bad.any():
        index = np.unravel_index(int(np.argmax(bad)), value.shape)
        entry = "".join(f"[{k}]" for k in index[1:])
        lo, hi = low[index[1:]], high[index[1:]]
        accepted = "0 or 1" if integral and (lo, hi) == (0, 1) else f"in [{lo:g}, {hi:g}]"
        raise DatasetError(f"{where}{entry} must be {accepted}, got {value[index]:g} "
                           f"(row {index[0]})")


__all__ = ["BOUND_TOL", "QUAT_NORM_TOL", "ValidationReport", "validate"]
