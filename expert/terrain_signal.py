"""The terrain input of Gaitor (paper, Sec. "Terrain Encoder"), shared by dataset and policy.

The heights of the terrain at the next footholds give the *control pitch*: the differences
between the diagonal footholds, ``theta_c = (h_LF - h_RH, h_RF - h_LH)`` [m]. It jumps whenever
a foothold is re-planned; a second-order LTI filter with damping 0.5, whose rise time ends at
the swing apex, turns it into the continuous signal ``X_g`` that the terrain encoder reads.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from gaitor_env.constants import CONTROL_DT_S, LEGS

_LF, _LH, _RF, _RH = (LEGS.index(leg) for leg in ("LF", "LH", "RF", "RH"))


def control_pitch(foothold_heights: np.ndarray) -> np.ndarray:
    """(..., 2) [m] the paper's control pitch from terrain heights (..., 4) at the footholds."""
    h = np.asarray(foothold_heights, dtype=float)
    return np.stack([h[..., _LF] - h[..., _RH], h[..., _RF] - h[..., _LH]], axis=-1)


@dataclasses.dataclass(frozen=True)
class TerrainFilterConfig:
    damping: float = 0.5  # the paper's damping factor
    rise_time_s: float = 0.15  # step to first peak: lift-off to swing apex (0.4 of a 0.36 s
    # trot swing)
    dt_s: float = CONTROL_DT_S

    @property
    def natural_frequency(self) -> float:
        """[rad/s] for which an underdamped step response first reaches 1 at the rise time."""
        z = self.damping
        return (math.pi - math.acos(z)) / (self.rise_time_s * math.sqrt(1 - z * z))


class TerrainFilter:
    """Discrete second-order low-pass ``x'' + 2 z w x' + w^2 x = w^2 u`` (exact step response
    of the continuous filter sampled at ``dt``), on any number of channels."""

    def __init__(self, config: TerrainFilterConfig = TerrainFilterConfig(), channels: int = 2):
        self.config = config
        w, z, dt = config.natural_frequency, config.damping, config.dt_s
        a = np.array([[0.0, 1.0], [-w * w, -2 * z * w]])
        # Zero-order-hold discretisation by the matrix exponential (2x2: eigendecomposition).
        vals, vecs = np.linalg.eig(a * dt)
        self._phi = np.real(vecs @ np.diag(np.exp(vals)) @ np.linalg.inv(vecs))
        self._gamma = np.linalg.solve(a, (self._phi - np.eye(2)) @ np.array([0.0, w * w]))
        self.state = np.zeros((channels, 2))  # (value, rate) per channel

    def reset(self, value: np.ndarray) -> None:
        """Start at rest at ``value`` (channels,)."""
        self.state[:, 0] = value
        self.state[:, 1] = 0.0

    def step(self, u: np.ndarray) -> np.ndarray:
        """Advance one tick with input ``u`` (channels,); returns the filtered value."""
        self.state = self.state @ self._phi.T + np.outer(u, self._gamma)
        return self.state[:, 0].copy()

    def run(self, inputs: np.ndarray) -> np.ndarray:
        """(T, channels) filtered values of an input sequence, starting at rest at inputs[0]."""
        inputs = np.asarray(inputs, dtype=float)
        self.reset(inputs[0])
        return np.stack([self.step(u) for u in inputs])
