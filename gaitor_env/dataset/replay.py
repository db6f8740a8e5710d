"""Replaying a stored episode: the env rebuilt from what the episode holds, its stored actions
stepped again, the observations compared with the stored ones in their stored dtype.

An episode of format ``gaitor.dataset/2`` holds in its attributes everything its env's
trajectory depends on besides the actions: the reset ``seed``, the course (``terrain``), the
command schedule (``commands``), the pushes on the base (``pushes``), the env's
:class:`~gaitor_env.config.EnvConfig` (``env_config``) and the package versions it was recorded
with (``versions``). The env itself is ``gym.make`` of the dataset's ``env_spec`` (what Minari's
``recover_environment()`` returns), with the episode's config; the replay steps its unwrapped
env, as the generator did (the registration's 20 s time limit does not apply to a dataset).
"""

from __future__ import annotations

import dataclasses
import importlib.metadata
import json
from collections.abc import Iterator

import gymnasium as gym
import numpy as np

from gaitor_env.config import EnvConfig
from gaitor_env.errors import DatasetError
from gaitor_env.pushes import PushPlayer

PACKAGES = ("gaitor", "mujoco", "pin", "numpy", "gymnasium", "h5py", "torch",
            "stable_baselines3", "example-robot-data", "proxsuite")
"""The packages whose versions a dataset records (None where one is not installed)."""


def package_versions() -> dict[str, str | None]:
    """The installed version of each of :data:`PACKAGES`."""
    out = {}
    for name in PACKAGES:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = None
    return out


def env_config_dict(config: EnvConfig) -> dict:
    """``config`` as plain JSON data (tuples as lists), as an episode stores it."""
    return json.loads(json.dumps(dataclasses.asdict(config)))


def env_config_from_dict(data: dict) -> EnvConfig:
    """The :class:`EnvConfig` an episode stored with :func:`env_config_dict`.

    Raises:
        DatasetError: if ``data`` is not an EnvConfig of this version (unknown or bad fields).
    """
    try:
        return _dataclass_from_dict(EnvConfig, data)
    except (TypeError, ValueError) as err:
        raise DatasetError(f"the episode's env_config is not an EnvConfig of this version of "
                           f"gaitor_env: {err}") from err


def _dataclass_from_dict(kind, data: dict):
    if not isinstance(data, dict):
        raise TypeError(f"{kind.__name__}: expected a dict of its fields, got {data!r}")
    defaults = kind()
    values = {}
    for name, value in data.items():
        current = getattr(defaults, name, None)
        if dataclasses.is_dataclass(current):
            value = _dataclass_from_dict(type(current), value)
        elif isinstance(value, list):
            value = _as_tuple(value)
        values[name] = value
    return kind(**values)


def _as_tuple(value: list) -> tuple:
    return tuple(_as_tuple(v) if isinstance(v, list) else v for v in value)


def _decoded(value):
    """An attribute as stored (a JSON string, in Minari's episode metadata) or decoded."""
    if isinstance(value, bytes):
        value = value.decode()
    if isinstance(value, str) and value[:1] in "[{":
        return json.loads(value)
    return value.item() if isinstance(value, np.generic) else value


def episode_provenance(attrs: dict) -> dict:
    """What rebuilds an episode's env, decoded from its attributes: ``seed``, ``terrain``,
    ``commands``, ``pushes``, ``env_config`` (None for a format-1 episode: the default
    config) and ``versions`` (None where not recorded).

    Raises:
        DatasetError: if the seed, course or command schedule is missing.
    """
    missing = [k for k in ("seed", "terrain", "commands") if k not in attrs]
    if missing:
        raise DatasetError(f"the episode's attributes lack {missing}: it cannot be replayed")
    return {"seed": int(_decoded(attrs["seed"])), "terrain": _decoded(attrs["terrain"]),
            "commands": _decoded(attrs["commands"]),
            "pushes": _decoded(attrs.get("pushes", "[]")),
            "env_config": _decoded(attrs["env_config"]) if "env_config" in attrs else None,
            "versions": _decoded(attrs["versions"]) if "versions" in attrs else None}


def replay_env(metadata: dict, attrs: dict | None = None) -> gym.Env:
    """The env that recorded a dataset: ``gym.make`` of its ``env_spec`` (Minari's
    ``recover_environment()``), with the config of the episode ``attrs`` where it holds one."""
    from gymnasium.envs.registration import EnvSpec

    try:
        spec = EnvSpec.from_json(metadata["env_spec"])
    except (KeyError, TypeError, ValueError) as err:
        raise DatasetError(f"the dataset's metadata holds no usable env_spec: {err}") from err
    config = None if attrs is None else episode_provenance(attrs)["env_config"]
    return gym.make(spec) if config is None else gym.make(spec,
                                                           config=env_config_from_dict(config))


@dataclasses.dataclass(frozen=True)
class ReplayResult:
    """One episode's replay. ``max_abs_diff``: the largest difference between a replayed and a
    stored value (observations in their stored dtype, rewards), 0.0 where all are equal;
    ``first_diff_step``: the first observation row that differs (0 is the reset's), None if
    none; ``versions_changed``: package -> [recorded, installed] where they differ."""

    episode: int
    steps: int  # stored
    replayed: int  # steps the env took (fewer if it terminated early)
    max_abs_diff: float
    first_diff_step: int | None
    first_diff_key: str | None
    versions_changed: dict

    @property
    def bit_exact(self) -> bool:
        return self.first_diff_step is None and self.replayed == self.steps

    def to_dict(self) -> dict:
        return {**dataclasses.asdict(self), "bit_exact": self.bit_exact}


class _Diff:
    """The running comparison of replayed against stored values."""

    def __init__(self):
        self.max_abs, self.first_step, self.first_key = 0.0, None, None

    def add(self, step: int, key: str, got, want: np.ndarray) -> None:
        got = np.asarray(got).astype(want.dtype)  # the stored dtype, rounded as when stored
        if np.array_equal(got, want):
            return
        diff = np.abs(got.astype(np.float64) - want.astype(np.float64))
        self.max_abs = max(self.max_abs, float(np.max(diff)) if diff.size else np.inf)
        if self.first_step is None:
            self.first_step, self.first_key = step, key

    def observation(self, step: int, obs: dict, stored: dict) -> None:
        for key, column in stored.items():
            self.add(step, key, obs[key], column[step])


def replay_episode(env: gym.Env, episode: dict, index: int = 0) -> ReplayResult:
    """Reset ``env`` as the episode was reset, step its stored actions, compare.

    Args:
        env: the recording env (:func:`replay_env`, or Minari's ``recover_environment()``);
            its unwrapped env is stepped.
        episode: ``{"observations": {key: (T+1, ...)}, "actions": (T, 36), "attrs": {...}}``
            and optionally ``"rewards"`` (T,): a :class:`~gaitor_env.dataset.DatasetReader`
            episode, or Minari's arrays with its episode metadata as ``attrs``.
        index: the episode's index, for the result.

    Raises:
        DatasetError: if the episode cannot be replayed (no seed, course or schedule), or
            ``env``'s config is not the one the episode stored.
    """
    base = env.unwrapped
    prov = episode_provenance(episode["attrs"])
    if prov["env_config"] is not None and prov["env_config"] != env_config_dict(base.config):
        raise DatasetError(f"episode {index} was recorded with another env config than this "
                           "env's: build the env with replay_env(metadata, attrs)")
    stored, actions = episode["observations"], np.asarray(episode["actions"])
    rewards = episode.get("rewards")
    diff, pushes = _Diff(), PushPlayer(prov["pushes"])
    obs, _ = base.reset(seed=prov["seed"], options={"terrain": prov["terrain"],
                                                    "command": prov["commands"]})
    diff.observation(0, obs, stored)
    replayed = 0
    for k, action in enumerate(actions):
        pushes.tick(base, k)
        obs, reward, terminated, _, _ = base.step(action)
        replayed = k + 1
        diff.observation(k + 1, obs, stored)
        if rewards is not None:
            diff.add(k + 1, "rewards", reward, np.asarray(rewards[k]))
        if terminated and replayed < len(actions):
            if diff.first_step is None:  # the env ended the episode before the stored one ends
                diff.first_step, diff.first_key = replayed, "terminations"
            break
    versions = prov["versions"] or {}
    now = package_versions()
    changed = {k: [v, now.get(k)] for k, v in versions.items() if now.get(k, v) != v}
    return ReplayResult(index, len(actions), replayed, diff.max_abs, diff.first_step,
                        diff.first_key, changed)


def replay_dataset(path, count: int) -> Iterator[ReplayResult]:
    """Replay the first ``count`` episodes of the dataset at ``path`` (all if it holds fewer),
    each in the env its metadata and attributes rebuild (:func:`replay_env`).

    Raises:
        FileNotFoundError: if there is no dataset there.
        DatasetError: if it cannot be read, or an episode cannot be replayed.
    """
    from gaitor_env.dataset.storage import DatasetReader

    reader = DatasetReader(path)
    envs: dict[str, gym.Env] = {}  # one env per env config
    try:
        for i in range(min(count, len(reader))):
            episode = reader.episode(i)
            key = json.dumps(episode_provenance(episode["attrs"])["env_config"], sort_keys=True)
            if key not in envs:
                envs[key] = replay_env(reader.metadata, episode["attrs"])
            yield replay_episode(envs[key], episode, i)
    finally:
        for env in envs.values():
            env.close()


__all__ = ["PACKAGES", "ReplayResult", "env_config_dict", "env_config_from_dict",
           "episode_provenance", "package_versions", "replay_dataset", "replay_env",
           "replay_episode"]
