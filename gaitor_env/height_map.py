"""Robot-centric 2.5-D height map: the robot's perception of the pallets.

The grid is centred on the base, gravity-aligned and turned with the base yaw. With the default
:class:`HeightMapConfig` it spans 1.6 m along the heading (x, -0.8 … +0.8 m) and 1.0 m across it
(y, -0.5 … +0.5 m) at 4 cm resolution: an array of shape (41, 26) whose entry ``[i, j]`` is the
terrain height [m, world z] at base-frame offset ``(x0 + i·res, y0 + j·res)``.

The sensor reads heights from the exact terrain geometry, optionally adds Gaussian noise and
drops cells, then in-paints dropped cells from their neighbours (as the paper's pipeline
in-paints the raw elevation map). Planners query :meth:`HeightMap.height_at` on the sensed
grid, so they use perception, never the true terrain.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np

from gaitor_env.terrain import TerrainSpec

FEW_POINTS = 8  # height queries of up to this many points run in plain floats

HeightFn = Callable[[np.ndarray], np.ndarray]
"""World points (..., 2) -> terrain heights (...) [m]; a :class:`HeightMap` is one."""


@dataclasses.dataclass(frozen=True)
class HeightMapConfig:
    """Layout and noise of the height map."""

    length_m: float = 1.6  # extent along the heading
    width_m: float = 1.0  # extent across the heading
    resolution_m: float = 0.04
    noise_std_m: float = 0.0  # Gaussian noise on every cell
    dropout_prob: float = 0.0  # chance that a cell is missing (then in-painted)

    def __post_init__(self) -> None:
        for name in ("length_m", "width_m", "resolution_m"):
            if not getattr(self, name) > 0:
                raise ValueError(f"HeightMapConfig.{name} must be > 0, got {getattr(self, name)}")
        if self.noise_std_m < 0:
            raise ValueError(f"HeightMapConfig.noise_std_m must be >= 0, got {self.noise_std_m}")
        if not 0 <= self.dropout_prob < 1:
            raise ValueError(f"HeightMapConfig.dropout_prob must be in [0, 1), got "
                             f"{self.dropout_prob}")

    @property
    def shape(self) -> tuple[int, int]:
        """(nx, ny) cells."""
        return (int(round(self.length_m / self.resolution_m)) + 1,
                int(round(self.width_m / self.resolution_m)) + 1)

    @property
    def origin(self) -> tuple[float, float]:
        """Base-frame offset [m] of cell ``[0, 0]``."""
        return -self.length_m / 2, -self.width_m / 2

    def local_points(self) -> np.ndarray:
        """(nx, ny, 2) [m] base-frame (yaw-aligned) offsets of the cells."""
        nx, ny = self.shape
        x0, y0 = self.origin
        xs = x0 + self.resolution_m * np.arange(nx)
        ys = y0 + self.resolution_m * np.arange(ny)
        return np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1)


class HeightMapSensor:
    """Measures the height map of a course around a base pose."""

    def __init__(self, config: HeightMapConfig = HeightMapConfig()):
        self.config = config
        self._local = config.local_points()  # (nx, ny, 2) [m]
        self._xs, self._ys = self._local[:, 0, 0], self._local[0, :, 1]  # (nx,), (ny,) [m]
        self._reach = float(np.linalg.norm(self._local, axis=-1).max())

    def world_points(self, base_xy: np.ndarray, yaw: float) -> np.ndarray:
        """(nx, ny, 2) [m] world positions of the cells for a base at ``base_xy`` with ``yaw``."""
        c, s = np.cos(yaw), np.sin(yaw)
        lx, ly = self._local[..., 0], self._local[..., 1]
        return np.stack([base_xy[0] + c * lx - s * ly, base_xy[1] + s * lx + c * ly], axis=-1)

    def measure(self, terrain: TerrainSpec, base_xy: np.ndarray, yaw: float,
                rng: np.random.Generator | None = None) -> np.ndarray:
        """(nx, ny) [m] sensed terrain heights; ``rng`` drives noise and dropout."""
        heights = terrain.height_at_grid(self._xs, self._ys, base_xy, yaw, self._reach)
        cfg = self.config
        if rng is None or (cfg.noise_std_m == 0 and cfg.dropout_prob == 0):
            return heights
        if cfg.noise_std_m > 0:
            heights = heights + rng.normal(0.0, cfg.noise_std_m, heights.shape)
        if cfg.dropout_prob > 0:
            heights = np.where(rng.random(heights.shape) < cfg.dropout_prob, np.nan, heights)
            heights = inpaint(heights)
        return np.clip(heights, -1.0, 1.0)  # noise never leaves the observation's bounds


def inpaint(grid: np.ndarray, max_iterations: int = 100) -> np.ndarray:
    """Fill NaN cells of a (nx, ny) grid with the mean of their valid 4-neighbours, repeatedly.

    A grid with no valid cell at all is returned as zeros (flat ground): there is nothing to
    in-paint from.
    """
    grid = np.array(grid, dtype=float)
    missing = np.isnan(grid)
    if not missing.any():
        return grid
    if missing.all():
        return np.zeros_like(grid)
    for _ in range(max_iterations):
        padded = np.pad(grid, 1, constant_values=np.nan)
        neighbours = np.stack([padded[:-2, 1:-1], padded[2:, 1:-1],
                               padded[1:-1, :-2], padded[1:-1, 2:]])
        valid = ~np.isnan(neighbours)
        count = valid.sum(axis=0)
        mean = np.where(count > 0, np.nansum(neighbours, axis=0) / np.maximum(count, 1), np.nan)
        fill = missing & (count > 0)
        grid[fill] = mean[fill]
        missing &= ~fill
        if not missing.any():
            break
    return grid


class HeightMap:
    """A sensed height map with its pose: answers height queries at world points."""

    def __init__(self, heights: np.ndarray, base_xy: np.ndarray, yaw: float,
                 config: HeightMapConfig = HeightMapConfig()):
        if heights.shape != config.shape:
            raise ValueError(f"height map of shape {heights.shape} does not match the config's "
                             f"{config.shape}")
        self.heights = np.asarray(heights, dtype=float)  # (nx, ny) [m]
        self.base_xy = np.asarray(base_xy, dtype=float)[:2]  # (2,) [m], world frame
        self.yaw = float(yaw)
        self.config = config
        self._ranges: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        self._turn_yaw, self._turn = None, (0.0, 0.0)  # yaw [rad] and its (cos, sin)

    @classmethod
    def from_observation(cls, obs: dict,
                         config: HeightMapConfig = HeightMapConfig()) -> HeightMap:
        """The latest scan of a ``GaitorPallet-v0`` observation, at the pose it was taken."""
        pose = np.asarray(obs["height_map_pose"], dtype=float)
        return cls(np.asarray(obs["height_map"]), pose[:2], float(pose[2]), config)

    def height_at(self, xy: np.ndarray) -> np.ndarray:
        """Bilinearly interpolated terrain heights [m] at world points ``xy`` (..., 2).

        Points outside the map take the value of the nearest border cell.
        """
        return self._sample(xy, (self.heights,))[0]

    __call__ = height_at  # a HeightMap is itself a height_at callable

    def local_span_at(self, xy: np.ndarray, radius_m: float) -> tuple[np.ndarray, np.ndarray]:
        """(lowest, highest) terrain height [m] over a disk of ``radius_m`` around world
        points ``xy`` (..., 2); equal on flat ground, a step apart near an edge. The min/max
        filtered grids are computed once per map and radius."""
        low, high = self._sample(xy, self._span(radius_m))
        return low, high

    def heights_and_span(self, xy: np.ndarray,
                         radius_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(height, lowest, highest) [m] at world points ``xy`` (..., 2): :meth:`height_at`
        and :meth:`local_span_at` in one pass (the interpolation weights computed once)."""
        height, low, high = self._sample(xy, (self.heights, *self._span(radius_m)))
        return height, low, high

    def _span(self, radius_m: float) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`_span_grids` of ``radius_m``, computed once per radius."""
        grids = self._ranges.get(radius_m)
        if grids is None:
            grids = self._ranges[radius_m] = self._span_grids(radius_m)
        return grids

    def _span_grids(self, radius_m: float) -> tuple[np.ndarray, np.ndarray]:
        """(lowest, highest) (nx, ny) [m] of the sensed grid over the cells within
        ``radius_m`` plus half a cell of each cell, the grid's edge cells repeated outward.

        The disk is a stack of rows, row ``di`` spanning ``|dj| <= half[di]`` cells: the
        extremes over each row width are taken along the rows first, then over the disk's
        rows; of equal values (0.0 and -0.0) the last one in (di, dj) order is kept.
        """
        r = radius_m / self.config.resolution_m
        reach = int(np.ceil(r))
        if reach < 0:
            raise ValueError("index can't contain negative values")  # np.pad's, as it was
        nx, ny = self.heights.shape
        rows = np.minimum(np.maximum(np.arange(-reach, nx + reach), 0), nx - 1)
        cols = np.minimum(np.maximum(np.arange(-reach, ny + reach), 0), ny - 1)
        padded = self.heights[rows[:, None], cols]  # the edge cells repeated reach cells outward
        half: dict[int, int] = {}  # row di of the disk -> its half width [cells]
        for di in range(-reach, reach + 1):
            for dj in range(0, reach + 1):
                if di * di + dj * dj <= (r + 0.5) ** 2:
                    half[di] = dj
        out = []
        for extreme in (np.minimum, np.maximum):
            along = [padded[:, reach:reach + ny]]  # half width w -> (nx + 2 reach, ny) extremes
            for w in range(1, max(half.values()) + 1):  # cells -w ... w in ascending order
                along.append(extreme(extreme(padded[:, reach - w:reach - w + ny], along[-1]),
                                     padded[:, reach + w:reach + w + ny]))
            result = None
            for di, w in half.items():
                band = along[w][reach + di:reach + di + nx]
                result = band if result is None else extreme(result, band)
            out.append(result)
        return out[0], out[1]

    def _cos_sin(self) -> tuple[float, float]:
        """(cos, sin) of the map's yaw, computed once per yaw."""
        if self._turn_yaw != self.yaw:
            c, s = np.cos(self.yaw), np.sin(self.yaw)
            self._turn_yaw, self._turn = self.yaw, (float(c), float(s))
        return self._turn

    def _sample(self, xy: np.ndarray, grids: tuple[np.ndarray, ...]) -> tuple[np.ndarray, ...]:
        """Bilinear values (...) of each (nx, ny) grid of ``grids`` at world points ``xy``
        (..., 2), the interpolation weights computed once for all of them."""
        xy = np.asarray(xy, dtype=float)
        c, s = self._cos_sin()
        if 0 < xy.size <= 2 * FEW_POINTS and xy.ndim and xy.shape[-1] == 2:
            few = self._sample_few(grids, xy, c, s)
            if few is not None:
                return few
        dx, dy = xy[..., 0] - self.base_xy[0], xy[..., 1] - self.base_xy[1]
        x0, y0 = self.config.origin
        res = self.config.resolution_m
        nx, ny = self.heights.shape
        # maximum then minimum: np.clip's values, as the offsets are never -0.0 (x0, y0 < 0)
        u = np.minimum(np.maximum((c * dx + s * dy - x0) / res, 0.0), nx - 1)
        v = np.minimum(np.maximum((-s * dx + c * dy - y0) / res, 0.0), ny - 1)
        i, j = np.minimum(u.astype(int), nx - 2), np.minimum(v.astype(int), ny - 2)
        fu, fv = u - i, v - j
        gu, gv = 1 - fu, 1 - fv
        weights = gu * gv, fu * gv, gu * fv, fu * fv
        if (i | j).min(initial=0) < 0:  # a NaN point: grid[i, j]'s IndexError
            grids[0][i, j]
        cell = (i * ny + j)[..., None] + (0, ny, 1, ny + 1)  # (..., 4) flat corner indices
        return tuple(_bilinear(weights, grid.ravel()[cell]) for grid in grids)

    def _sample_few(self, grids: tuple[np.ndarray, ...], xy: np.ndarray, c: float,
                    s: float) -> tuple[np.ndarray, ...] | None:
        """:meth:`_sample` of a few points in plain floats, operation by operation the
        same; None when an offset is not finite (the array path then decides)."""
        bx, by = self.base_xy.tolist()
        x0, y0 = self.config.origin
        res = self.config.resolution_m
        nx, ny = self.heights.shape
        corners = []  # (i, j, weights of [i, j], [i+1, j], [i, j+1], [i+1, j+1]) per point
        for px, py in xy.reshape(-1, 2).tolist():
            dx, dy = px - bx, py - by
            u, v = (c * dx + s * dy - x0) / res, (-s * dx + c * dy - y0) / res
            if not (math.isfinite(u) and math.isfinite(v)):
                return None
            u, v = min(max(u, 0.0), nx - 1.0), min(max(v, 0.0), ny - 1.0)
            i, j = min(int(u), nx - 2), min(int(v), ny - 2)
            fu, fv = u - i, v - j
            corners.append((i, j, (1 - fu) * (1 - fv), fu * (1 - fv), (1 - fu) * fv, fu * fv))
        return tuple(np.array([w00 * h(i, j) + w10 * h(i + 1, j) + w01 * h(i, j + 1)
                               + w11 * h(i + 1, j + 1) for i, j, w00, w10, w01, w11 in corners]
                              ).reshape(xy.shape[:-1]) for h in [grid.item for grid in grids])


def _bilinear(weights: tuple[np.ndarray, ...], values: np.ndarray) -> np.ndarray:
    """The sum of the corner ``values`` (..., 4) times their ``weights`` (4 of (...))."""
    w00, w10, w01, w11 = weights
    return (w00 * values[..., 0] + w10 * values[..., 1] + w01 * values[..., 2]
            + w11 * values[..., 3])


class HeightMapCache:
    """The latest scan of an observation stream as a :class:`HeightMap`, rebuilt only when a
    new scan arrives (so its filtered grids are computed once per scan)."""

    def __init__(self, config: HeightMapConfig = HeightMapConfig()):
        self.config = config
        self._map, self._pose = None, None  # the latest map and its scan pose (as a list)

    def get(self, obs: dict) -> HeightMap:
        pose = np.asarray(obs["height_map_pose"]).tolist()  # compared entry by entry, NaN unequal
        if self._map is None or pose != self._pose:
            self._map = HeightMap.from_observation(obs, self.config)
            self._pose = pose
        return self._map
