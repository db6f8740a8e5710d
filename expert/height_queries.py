"""The footstep planners' terrain queries of one sensed height map, answered in few numpy passes.

A :class:`HeightQueries` wraps a :class:`gaitor_env.height_map.HeightMap` and gives the same
numbers as its ``height_at`` and ``local_span_at`` (bilinear interpolation of the sensed grid and
of its min/max filtered grids), to the last bit: the interpolation weights of a set of points
are computed once for all the grids a query needs, and the filtered grids once per map and
radius, separably (along the rows, then over the disk's rows).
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
        self._cos, self._sin = np.cos(m.yaw), np.sin(m.yaw)  # as HeightMap computes them
        self._x0, self._y0 = m.config.origin
        self._resolution = m.config.resolution_m
        self._shape = m.heights.shape
        self._span: dict[float, tuple[np.ndarray, np.ndarray]] = {}  # radius -> flat low, high
        self._heights = m.heights.ravel()  # (cells,) [m] row-major (nx, ny)
        self._corner_steps = np.array([0, self._shape[1], 1, self._shape[1] + 1])

    @staticmethod
    def of(height_at: HeightFn) -> HeightFn:
        """``height_at`` answered by a HeightQueries where it is a HeightMap; as it is
        otherwise (a HeightQueries already, or any other callable)."""
        return HeightQueries(height_at) if type(height_at) is HeightMap else height_at

    def __call__(self, xy: np.ndarray) -> np.ndarray:
        """Heights [m] at world points ``xy`` (..., 2): ``HeightMap.height_at``."""
        return self._sample(xy, self._heights)

    height_at = __call__

    def local_span_at(self, xy: np.ndarray, radius_m: float) -> tuple[np.ndarray, np.ndarray]:
        """(lowest, highest) heights [m] over disks of ``radius_m`` around world points ``xy``
        (..., 2): ``HeightMap.local_span_at``."""
        _, low, high = self.heights_and_span(xy, radius_m)
        return low, high

    def heights_and_span(self, xy: np.ndarray,
                         radius_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(height, lowest, highest) [m] at world points ``xy`` (..., 2): :meth:`height_at`
        and :meth:`local_span_at` in one pass (the filtered grids computed once per
        radius)."""
        weights, i, j = self._corners(xy)
        cell = (i * self._shape[1] + j)[..., None] + self._corner_steps  # (..., 4)
        low, high = self._span_grids(radius_m)
        return tuple(_bilinear(weights, grid[cell]) for grid in (self._heights, low, high))

    def _span_grids(self, radius_m: float) -> tuple[np.ndarray, np.ndarray]:
        """The sensed grid's min and max over disks of ``radius_m``, flat (cells,)."""
        grids = self._span.get(radius_m)
        if grids is None:
            low, high = span_grids(self.height_map.heights, radius_m / self._resolution)
            grids = self._span[radius_m] = (low.ravel(), high.ravel())
        return grids

    def _sample(self, xy: np.ndarray, grid: np.ndarray) -> np.ndarray:
        """Bilinear values (...) of the flat grid (cells,) at world points ``xy`` (..., 2)."""
        weights, i, j = self._corners(xy)
        return _bilinear(weights, grid[(i * self._shape[1] + j)[..., None] + self._corner_steps])

    def _corners(self, xy: np.ndarray) -> tuple[tuple[np.ndarray, ...], np.ndarray, np.ndarray]:
        """HeightMap's bilinear interpolation at world points ``xy`` (..., 2): the weights
        (4 of (...)) of the corner cells [i, j], [i+1, j], [i, j+1], [i+1, j+1], and i, j
        (each (...)); points outside take the nearest border cell."""
        xy = np.asarray(xy, dtype=float)
        c, s = self._cos, self._sin
        dx, dy = xy[..., 0] - self.height_map.base_xy[0], xy[..., 1] - self.height_map.base_xy[1]
        nx, ny = self._shape
        # np.clip's values (NaN included) in two cheaper steps
        u = np.minimum(np.maximum((c * dx + s * dy - self._x0) / self._resolution, 0), nx - 1)
        v = np.minimum(np.maximum((-s * dx + c * dy - self._y0) / self._resolution, 0), ny - 1)
        i, j = np.minimum(u.astype(int), nx - 2), np.minimum(v.astype(int), ny - 2)
        fu, fv = u - i, v - j
        gu, gv = 1 - fu, 1 - fv
        return (gu * gv, fu * gv, gu * fv, fu * fv), i, j


def _bilinear(weights: tuple[np.ndarray, ...], values: np.ndarray) -> np.ndarray:
    """HeightMap's sum of the corner ``values`` (..., 4) times their ``weights``."""
    w00, w10, w01, w11 = weights
    return (w00 * values[..., 0] + w10 * values[..., 1] + w01 * values[..., 2]
            + w11 * values[..., 3])


def disk_cells(radius_cells: float) -> list[tuple[int, int]]:
    """The (di, dj) cell offsets within ``radius_cells`` plus half a cell: the disk of
    HeightMap's min/max filter."""
    reach = int(math.ceil(radius_cells))
    return [(di, dj) for di in range(-reach, reach + 1) for dj in range(-reach, reach + 1)
            if di * di + dj * dj <= (radius_cells + 0.5) ** 2]


def span_grids(heights: np.ndarray, radius_cells: float) -> tuple[np.ndarray, np.ndarray]:
    """(lowest, highest) of the (nx, ny) grid ``heights`` over the cells within a disk of
    ``radius_cells`` (plus half a cell) around each cell, the grid's edge extended outward.

    The disk is a stack of rows, row ``di`` spanning ``|dj| <= half[di]``: the min (max) over
    each row width is taken along the rows first, then over the rows of the disk.
    """
    reach = int(math.ceil(radius_cells))
    nx, ny = heights.shape
    half: dict[int, int] = {}  # row di of the disk -> its half width
    for di, dj in disk_cells(radius_cells):
        half[di] = max(half.get(di, 0), dj)
    # the grid with its edge extended by reach cells (np.pad's "edge" mode)
    rows = np.minimum(np.maximum(np.arange(-reach, nx + reach), 0), nx - 1)
    cols = np.minimum(np.maximum(np.arange(-reach, ny + reach), 0), ny - 1)
    padded = heights[rows[:, None], cols]  # (nx + 2 reach, ny + 2 reach)
    out = []
    for extreme in (np.minimum, np.maximum):
        along = {0: padded[:, reach:reach + ny]}  # half width -> (nx + 2 reach, ny) extremes
        for w in range(1, max(half.values()) + 1):
            along[w] = extreme(extreme(along[w - 1], padded[:, reach - w:reach - w + ny]),
                               padded[:, reach + w:reach + w + ny])
        result = None
        for di, w in half.items():
            band = along[w][reach + di:reach + di + nx]
            result = band if result is None else extreme(result, band)
        out.append(result)
    return out[0], out[1]
