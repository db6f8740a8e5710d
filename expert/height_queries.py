"""The footstep planners' terrain queries of one sensed height map, answered in few numpy passes.

A :class:`HeightQueries` wraps a :class:`gaitor_env.height_map.HeightMap` and gives the same
numbers as its ``height_at`` and ``local_span_at`` (bilinear interpolation of the sensed grid and
of its min/max filtered grids), to the last bit: the interpolation weights of a set of points
are computed once for all the grids a query needs, and the filtered grids once per map and
radius, with one gather instead of one pass per disk offset.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from gaitor_env.height_map import HeightMap

HeightFn = Callable[[np.ndarray], np.ndarray]
"""World points (..., 2) -> terrain heights (...); a gaitor_env HeightMap is one."""


class HeightQueries:
    """Height queries of ``height_map`` (see the module docstring); itself a height_at
    callable (world points (..., 2) -> heights (...) [m])."""

    def __init__(self, height_map: HeightMap) -> None:
        self.height_map = m = height_map
        self._cos, self._sin = np.cos(m.yaw), np.sin(m.yaw)
        self._x0, self._y0 = m.config.origin
        self._resolution = m.config.resolution_m
        self._shape = m.heights.shape
        self._grids: dict[float | None, np.ndarray] = {None: m.heights.reshape(1, -1)}

    @staticmethod
    def of(height_at: HeightFn) -> HeightFn:
        """``height_at`` answered by a HeightQueries where it is a HeightMap; as it is
        otherwise (a HeightQueries already, or any other callable)."""
        return HeightQueries(height_at) if type(height_at) is HeightMap else height_at

    def __call__(self, xy: np.ndarray) -> np.ndarray:
        """Heights [m] at world points ``xy`` (..., 2): ``HeightMap.height_at``."""
        return self._sample(self._grids[None], xy)[0]

    height_at = __call__

    def local_span_at(self, xy: np.ndarray, radius_m: float) -> tuple[np.ndarray, np.ndarray]:
        """(lowest, highest) heights [m] over disks of ``radius_m`` around world points ``xy``
        (..., 2): ``HeightMap.local_span_at``."""
        low, high = self._sample(self._span_grids(radius_m)[1:], xy)
        return low, high

    def heights_and_span(self, xy: np.ndarray,
                         radius_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(height, lowest, highest) [m] at world points ``xy`` (..., 2): :meth:`height_at`
        and :meth:`local_span_at` in one pass."""
        centre, low, high = self._sample(self._span_grids(radius_m), xy)
        return centre, low, high

    def _span_grids(self, radius_m: float) -> np.ndarray:
        """(3, cells): the sensed grid and its min and max over disks of ``radius_m``."""
        grids = self._grids.get(radius_m)
        if grids is None:
            low, high = span_grids(self.height_map.heights, radius_m / self._resolution)
            grids = self._grids[radius_m] = np.stack(
                [self.height_map.heights.ravel(), low.ravel(), high.ravel()])
        return grids

    def _sample(self, grids: np.ndarray, xy: np.ndarray) -> np.ndarray:
        """(g, ...) bilinear values of ``grids`` (g, cells) at world points ``xy`` (..., 2), with
        HeightMap's formula (points outside take the nearest border cell)."""
        xy = np.asarray(xy, dtype=float)
        c, s = self._cos, self._sin
        dx, dy = xy[..., 0] - self.height_map.base_xy[0], xy[..., 1] - self.height_map.base_xy[1]
        nx, ny = self._shape
        u = np.clip((c * dx + s * dy - self._x0) / self._resolution, 0, nx - 1)
        v = np.clip((-s * dx + c * dy - self._y0) / self._resolution, 0, ny - 1)
        i, j = np.minimum(u.astype(int), nx - 2), np.minimum(v.astype(int), ny - 2)
        fu, fv = u - i, v - j
        cell = i * ny + j
        h00, h10 = grids[:, cell], grids[:, cell + ny]
        h01, h11 = grids[:, cell + 1], grids[:, cell + ny + 1]
        return ((1 - fu) * (1 - fv) * h00 + fu * (1 - fv) * h10
                + (1 - fu) * fv * h01 + fu * fv * h11)


def span_grids(heights: np.ndarray, radius_cells: float) -> tuple[np.ndarray, np.ndarray]:
    """(lowest, highest) of the (nx, ny) grid ``heights`` over the cells within a disk of
    ``radius_cells`` (plus half a cell) around each cell, the grid's edge extended outward."""
    reach = int(math.ceil(radius_cells))
    padded = np.pad(heights, reach, mode="edge")
    nx, ny = heights.shape
    offsets = [(di, dj) for di in range(-reach, reach + 1) for dj in range(-reach, reach + 1)
               if di * di + dj * dj <= (radius_cells + 0.5) ** 2]
    windows = np.lib.stride_tricks.sliding_window_view(padded, (nx, ny))  # (2r+1, 2r+1, nx, ny)
    disk = windows[[reach + di for di, _ in offsets], [reach + dj for _, dj in offsets]]
    return disk.min(axis=0), disk.max(axis=0)
