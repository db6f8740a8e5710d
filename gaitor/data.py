"""Training windows from the expert dataset.

A window ends at tick ``k`` of an episode:

- encoder input: ``N`` states ``x`` at 50 Hz (ticks ``k - 8(N-1) .. k``), the base pose of each
  relative to the earliest one;
- terrain input: the last ``N`` values of ``X_g`` at the control rate (ticks ``k-N+1 .. k``);
- command ``(vx, vy, yaw_rate)`` and gait label at ``k``;
- windows that reach back before the episode's first tick repeat that tick (the policy starts
  its history the same way: the first observation, tiled);
- decoder targets: the ``M`` states of ticks ``k+1 .. k+M`` (400 Hz), the base pose of each
  relative to the previous tick, and the contact states (feet the expert's WBC loaded) of
  those ticks.

An episode whose attribute :data:`TEACHER_ATTR` is ``t0`` > 0 (a DAgger episode,
:mod:`gaitor.dagger`: Gaitor drove it up to tick ``t0``, the expert from there) ends windows
only at ticks ``k >= t0``: their targets are the expert's, their histories may be Gaitor's.

Episodes are concatenated into one array per quantity; a window is an index into it, so a
batch is built by index arithmetic.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from gaitor.state import (
    INSTANT_DIM,
    OBS_KEYS,
    POSE_DIM,
    instant_features,
    poses,
    relative_pose,
    step_deltas,
)


@dataclasses.dataclass(frozen=True)
class WindowConfig:
    history: int = 80  # N, encoder states
    history_stride: int = 8  # 400 Hz / 50 Hz
    horizon: int = 20  # M, decoder states at 400 Hz
    terrain_history: int = 80  # X_g samples at 400 Hz
    window_stride: int = 2  # every other tick ends a training window
    validation_fraction: float = 0.1
    seed: int = 0

    @property
    def lookback(self) -> int:
        return self.history_stride * (self.history - 1)


@dataclasses.dataclass
class EpisodeArrays:
    """Per-tick quantities of the concatenated episodes (row t = observation t)."""

    instant: np.ndarray  # (T, 56) float32
    pos: np.ndarray  # (T, 3) [m]
    rot: np.ndarray  # (T, 3, 3)
    step_delta: np.ndarray  # (T, 6) pose relative to the previous tick
    contact: np.ndarray  # (T, 4) float32, the WBC's stance
    terrain: np.ndarray  # (T, 2) X_g [m]
    command: np.ndarray  # (T, 3)
    gait: np.ndarray  # (T,) gait label
    phase: np.ndarray  # (T,) the expert's gait phase
    episode: np.ndarray  # (T,) episode index
    starts: np.ndarray  # (E,) first row of each episode
    lengths: np.ndarray  # (E,) rows of each episode
    teacher_from: np.ndarray  # (E,) first tick of each episode that may end a window

    def __len__(self) -> int:
        return len(self.instant)


def episode_arrays(episodes) -> EpisodeArrays:
    """Concatenate dataset episodes (dicts of :class:`gaitor_env.dataset.DatasetReader`)."""
    parts: dict[str, list] = {k: [] for k in ("instant", "pos", "rot", "step_delta", "contact",
                                              "terrain", "command", "gait", "phase", "episode")}
    lengths, teacher_from = [], []
    for e, ep in enumerate(episodes):
        teacher_from.append(int(ep.get("attrs", {}).get(TEACHER_ATTR, 0)))
        obs, infos = ep["observations"], ep["infos"]
        pos, rot = poses(obs)
        parts["instant"].append(instant_features(obs).astype(np.float32))
        parts["pos"].append(pos)
        parts["rot"].append(rot)
        parts["step_delta"].append(step_deltas(pos, rot).astype(np.float32))
        parts["contact"].append(np.asarray(infos["stance"], dtype=np.float32))
        parts["terrain"].append(np.asarray(infos["terrain_signal"], dtype=np.float32))
        parts["command"].append(np.asarray(obs["command"][:, :3], dtype=np.float32))
        parts["gait"].append(np.asarray(infos["gait_label"], dtype=np.float32))
        parts["phase"].append(np.asarray(infos["gait_phase"], dtype=np.float32))
        parts["episode"].append(np.full(len(pos), e))
        lengths.append(len(pos))
    cat = {k: np.concatenate(v) for k, v in parts.items()}
    lengths = np.array(lengths)
    return EpisodeArrays(**cat, starts=np.concatenate([[0], np.cumsum(lengths)[:-1]]),
                         lengths=lengths, teacher_from=np.array(teacher_from, dtype=int))


INFO_KEYS = ("stance", "terrain_signal", "gait_label", "gait_phase")
TEACHER_ATTR = "teacher_from_tick"
"""The episode attribute of the first tick the expert controlled (absent or 0: all of it)."""


def load_dataset(path: str | Path | list[str | Path]) -> EpisodeArrays:
    """The training arrays of a dataset folder, or of several (their episodes in the order
    of the folders); reads only what x_k and the targets need.

    Raises:
        FileNotFoundError: if there is no dataset there.
        DatasetError: if a folder holds no episodes, or cannot be read (check it with
            scripts/validate_dataset.py).
    """
    from gaitor_env.dataset import DatasetReader
    from gaitor_env.errors import DatasetError

    readers = [DatasetReader(p) for p in ([path] if isinstance(path, (str, Path)) else path)]
    if not readers:
        raise DatasetError("no dataset folder given; training needs at least one")
    for reader in readers:
        if len(reader) == 0:
            raise DatasetError(f"{reader.main_file} holds no episodes; training needs at "
                               f"least one")
    return episode_arrays(episode for reader in readers
                          for episode in reader.iter_episodes(
                              observations=OBS_KEYS + ("command",), infos=INFO_KEYS))


def split_episodes(num_episodes: int, config: WindowConfig) -> tuple[np.ndarray, np.ndarray]:
    """(train, validation) episode indices, by episode, seeded."""
    order = np.random.default_rng(config.seed).permutation(num_episodes)
    n_val = max(1, int(round(config.validation_fraction * num_episodes))) if num_episodes > 1 else 0
    return np.sort(order[n_val:]), np.sort(order[:n_val])


def window_ends(data: EpisodeArrays, episodes: np.ndarray, config: WindowConfig,
                stride: int | None = None) -> np.ndarray:
    """Global rows that end a complete window, for the given episodes."""
    stride = config.window_stride if stride is None else stride
    ends = []
    for e in episodes:
        first = data.starts[e] + data.teacher_from[e]  # earlier history repeats the first
        # tick; a DAgger episode's windows end where the expert took over or later
        last = data.starts[e] + data.lengths[e] - 1 - config.horizon
        if last >= first:
            ends.append(np.arange(first, last + 1, stride))
    return np.concatenate(ends) if ends else np.zeros(0, dtype=int)


def build_windows(data: EpisodeArrays, ends: np.ndarray, config: WindowConfig) -> dict:
    """Raw (unnormalised) float32 arrays of the windows ending at rows ``ends`` (B,)."""
    ends = np.asarray(ends)
    first = data.starts[data.episode[ends]][:, None]  # (B, 1) the episode's first row
    hist = np.maximum(ends[:, None] - config.history_stride * np.arange(config.history - 1, -1, -1),
                      first)  # (B, N)
    enc_pose = relative_pose(data.pos[hist], data.rot[hist], data.pos[hist[:, :1]],
                             data.rot[hist[:, :1]])
    encoder = np.concatenate([data.instant[hist], enc_pose.astype(np.float32)], axis=-1)
    future = ends[:, None] + np.arange(1, config.horizon + 1)  # (B, M)
    decoder = np.concatenate([data.instant[future], data.step_delta[future]], axis=-1)
    terr = np.maximum(ends[:, None] - np.arange(config.terrain_history - 1, -1, -1), first)
    return {
        "encoder": encoder.astype(np.float32),  # (B, N, 62)
        "terrain": data.terrain[terr],  # (B, N_t, 2)
        "command": data.command[ends],  # (B, 3)
        "gait": data.gait[ends][:, None],  # (B, 1)
        "decoder": decoder.astype(np.float32),  # (B, M, 62)
        "contact": data.contact[future],  # (B, M, 4)
    }


@dataclasses.dataclass
class Normalizer:
    """Per-feature means and standard deviations of the model's inputs and targets."""

    stats: dict  # name -> (mean, std) arrays

    KEYS = ("encoder", "terrain", "command", "decoder")

    @classmethod
    def fit(cls, data: EpisodeArrays, ends: np.ndarray, config: WindowConfig,
            samples: int = 4096, seed: int = 0) -> Normalizer:
        pick = np.random.default_rng(seed).choice(ends, size=min(samples, len(ends)), replace=False)
        windows = build_windows(data, pick, config)
        stats = {}
        for key in cls.KEYS:
            flat = windows[key].reshape(-1, windows[key].shape[-1])
            stats[key] = (flat.mean(axis=0), np.maximum(flat.std(axis=0), 1e-3))
        return cls(stats)

    def apply(self, windows: dict) -> dict:
        out = dict(windows)
        for key in self.KEYS:
            mean, std = self.stats[key]
            out[key] = ((windows[key] - mean) / std).astype(np.float32)
        return out

    def denormalize(self, key: str, value: np.ndarray) -> np.ndarray:
        mean, std = self.stats[key]
        return value * std + mean

    def state_dict(self) -> dict:
        import torch

        return {f"{k}.{part}": torch.as_tensor(np.asarray(v[i], dtype=np.float32))
                for k, v in self.stats.items() for i, part in enumerate(("mean", "std"))}

    @classmethod
    def from_state_dict(cls, state: dict) -> Normalizer:
        return cls({k: (state[f"{k}.mean"].numpy(), state[f"{k}.std"].numpy()) for k in cls.KEYS})


__all__ = ["EpisodeArrays", "INSTANT_DIM", "Normalizer", "POSE_DIM", "TEACHER_ATTR",
           "WindowConfig",
           "build_windows", "episode_arrays", "load_dataset", "split_episodes", "window_ends"]
