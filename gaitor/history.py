"""The histories Gaitor's encoders read: the state x_k and the terrain signal X_g.

Both start an episode by repeating its first tick, as the training windows do
(:mod:`gaitor.data`), and give their encoder's input normalised with the checkpoint's
statistics.
"""

from __future__ import annotations

import numpy as np

from expert.terrain_signal import TerrainFilter, TerrainFilterConfig, control_pitch
from gaitor.data import WindowConfig
from gaitor.state import relative_pose

Stats = tuple[np.ndarray, np.ndarray]  # (mean, std), each of a feature vector's shape


def standardize(value: np.ndarray, stats: Stats) -> np.ndarray:
    """``value`` less the mean, over the standard deviation, as float32 (same shape)."""
    mean, std = stats
    return ((value - mean) / std).astype(np.float32)


class StateHistory:
    """A ring of the last ``lookback + 1`` ticks of x_k's parts, the oldest first in its reading.

    Each tick stores the instantaneous features (56,) float32, the base position (3,) [m] and
    the base rotation (3, 3) (base to world). The encoder's input is every
    ``history_stride``-th of them (the window's ``history`` samples at 50 Hz), the pose of each
    relative to the oldest (:func:`gaitor.state.relative_pose`).

    Args:
        window: the training windows' layout (``history``, ``history_stride``).
        encoder_stats: the (mean, std) of one encoder state (62,).
    """

    def __init__(self, window: WindowConfig, encoder_stats: Stats):
        self.window = window
        self.length = window.lookback + 1  # ticks held
        self._stats = encoder_stats
        self.instant = np.zeros((0, 0), dtype=np.float32)  # (length, 56)
        self.pos = np.zeros((0, 3))  # (length, 3) [m] world frame
        self.rot = np.zeros((0, 3, 3))  # (length, 3, 3) base to world
        self.oldest = 0  # the ring's row of the oldest tick

    def reset(self, instant: np.ndarray, pos: np.ndarray, rot: np.ndarray) -> None:
        """Fill the ring with one tick (an episode's first): ``instant`` (56,), ``pos`` (3,)
        [m], ``rot`` (3, 3)."""
        self.instant = np.tile(instant, (self.length, 1))
        self.pos = np.tile(pos, (self.length, 1))
        self.rot = np.tile(rot, (self.length, 1, 1))
        self.oldest = 0

    def push(self, instant: np.ndarray, pos: np.ndarray, rot: np.ndarray) -> None:
        """The newest tick in place of the oldest."""
        i = self.oldest
        self.instant[i], self.pos[i], self.rot[i] = instant, pos, rot
        self.oldest = (i + 1) % self.length

    def encoder_input(self) -> np.ndarray:
        """(history * 62,) float32: the 50 Hz samples of x_k, oldest first, normalised and
        flattened."""
        w = self.window
        rows = (self.oldest + np.arange(0, w.lookback + 1, w.history_stride)) % self.length
        old = rows[0]
        pose = relative_pose(self.pos[rows], self.rot[rows], self.pos[old], self.rot[old])
        history = np.concatenate([self.instant[rows], pose.astype(np.float32)], axis=-1)
        return standardize(history, self._stats).reshape(-1)


class TerrainHistory:
    """The terrain input X_g: the control pitch of the next footholds through the dataset's
    second-order filter (:class:`expert.terrain_signal.TerrainFilter`), its last ``samples``
    values at the control rate.

    Args:
        samples: the values held (the window's ``terrain_history``).
        filter_config: the filter's (as the dataset's).
        terrain_stats: the (mean, std) of one X_g sample (2,).
    """

    def __init__(self, samples: int, filter_config: TerrainFilterConfig, terrain_stats: Stats):
        self.length = samples
        self._filter_config = filter_config
        self._stats = terrain_stats
        self.filter = TerrainFilter(filter_config)
        self._ring = np.zeros((samples, 2), dtype=np.float32)  # X_g [m], a ring
        self._newest = -1  # the ring's row of the newest value; -1 before the first

    @property
    def samples(self) -> np.ndarray | None:
        """(samples, 2) float32 [m] the history, the newest last (None before the first
        value)."""
        if self._newest < 0:
            return None
        return np.roll(self._ring, -(self._newest + 1), axis=0)

    def reset(self) -> None:
        """A new filter; the next value fills the whole history."""
        self.filter = TerrainFilter(self._filter_config)
        self._newest = -1

    def step(self, ground: np.ndarray) -> np.ndarray:
        """Filter the control pitch of ``ground`` (4,) [m], the terrain heights at the next
        footholds, into the history; returns the new X_g (2,) [m]."""
        xg = self.filter.step(control_pitch(ground))
        if self._newest < 0:  # the history before the first tick repeats it
            self._ring[:] = xg
        self._newest = (self._newest + 1) % self.length
        self._ring[self._newest] = xg
        return xg

    def encoder_input(self) -> np.ndarray:
        """(1, samples * 2) float32: the history, oldest first, normalised and flattened."""
        return standardize(self.samples, self._stats).reshape(1, -1)


__all__ = ["StateHistory", "Stats", "TerrainHistory", "standardize"]
