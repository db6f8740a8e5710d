"""HeightMap's height queries (few-point and array paths, one-pass heights and spans) against
straightforward reference formulas, to the last bit."""

import math

import numpy as np
import pytest

from gaitor_env.height_map import FEW_POINTS, HeightMap, HeightMapConfig, HeightMapSensor
from gaitor_env.terrain import Pallet, TerrainSpec

COURSE = TerrainSpec(pallets=(Pallet((0.4, 0.1), (0.6, 0.5), 0.1, yaw=0.3),
                              Pallet((-0.3, -0.2), (0.4, 0.4), 0.05)), goal_x=3.0,
                     start=(-2.0, 0.0, 0.0))


def sensed(base_xy=(0.05, -0.02), yaw=0.4):
    heights = HeightMapSensor().measure(COURSE, np.array(base_xy), yaw)
    return HeightMap(heights, np.array(base_xy), yaw)


def points(shape, seed=0):
    """World points over the map and beyond its border (where the border cells count)."""
    return np.random.default_rng(seed).uniform(-1.2, 1.2, (*shape, 2))


def reference_bilinear(hmap, grid, xy):
    """Bilinear interpolation of ``grid`` at each world point, one point at a time, the
    point clipped onto the map."""
    c, s = math.cos(hmap.yaw), math.sin(hmap.yaw)
    x0, y0 = hmap.config.origin
    res = hmap.config.resolution_m
    nx, ny = grid.shape
    out = []
    for px, py in xy.reshape(-1, 2).tolist():
        dx, dy = px - hmap.base_xy[0], py - hmap.base_xy[1]
        u = float(np.clip((c * dx + s * dy - x0) / res, 0, nx - 1))
        v = float(np.clip((-s * dx + c * dy - y0) / res, 0, ny - 1))
        i, j = min(math.floor(u), nx - 2), min(math.floor(v), ny - 2)
        fu, fv = u - i, v - j
        out.append((1 - fu) * (1 - fv) * grid[i, j] + fu * (1 - fv) * grid[i + 1, j]
                   + (1 - fu) * fv * grid[i, j + 1] + fu * fv * grid[i + 1, j + 1])
    return np.array(out).reshape(xy.shape[:-1])


def reference_span(heights, radius_cells):
    """(lowest, highest) over the cells within ``radius_cells`` plus half a cell, cell by cell,
    the grid's edge cells repeated outward."""
    nx, ny = heights.shape
    reach = math.ceil(radius_cells)
    low, high = np.empty_like(heights), np.empty_like(heights)
    for i in range(nx):
        for j in range(ny):
            disk = [heights[min(max(i + di, 0), nx - 1), min(max(j + dj, 0), ny - 1)]
                    for di in range(-reach, reach + 1) for dj in range(-reach, reach + 1)
                    if di * di + dj * dj <= (radius_cells + 0.5) ** 2]
            low[i, j], high[i, j] = min(disk), max(disk)
    return low, high


@pytest.mark.parametrize("shape", [(1,), (4,), (FEW_POINTS,), (FEW_POINTS + 1,), (4, 8),
                                   (4, 75), (3, 12)])
def test_heights_and_spans_are_the_reference_formulas(shape):
    """Up to FEW_POINTS points the queries run in plain floats, past it in arrays."""
    hmap = sensed()
    xy = points(shape)
    low_ref, high_ref = reference_span(hmap.heights, 0.07 / hmap.config.resolution_m)
    centre = reference_bilinear(hmap, hmap.heights, xy)
    low, high = reference_bilinear(hmap, low_ref, xy), reference_bilinear(hmap, high_ref, xy)
    np.testing.assert_array_equal(hmap.height_at(xy), centre)
    np.testing.assert_array_equal(hmap(xy), centre)
    np.testing.assert_array_equal(hmap.local_span_at(xy, 0.07), (low, high))
    np.testing.assert_array_equal(hmap.heights_and_span(xy, 0.07), (centre, low, high))
    if xy.size > 100:  # the points see the pallets, and some disks straddle an edge
        assert np.ptp(centre) > 0.05 and (high - low).max() > 0.05


@pytest.mark.parametrize("radius_m", [0.02, 0.04, 0.07, 0.104])
def test_span_grids_are_the_min_and_max_over_each_disk(radius_m):
    config = HeightMapConfig(length_m=0.32, width_m=0.24)  # 9 x 7 cells
    heights = np.random.default_rng(1).normal(size=config.shape)
    hmap = HeightMap(heights, np.zeros(2), 0.0, config)
    low, high = hmap._span_grids(radius_m)
    np.testing.assert_array_equal((low, high), reference_span(heights, radius_m / 0.04))
    assert (high > heights).any() and (low < heights).any()


def test_span_grids_keep_the_sign_of_zero_of_the_last_equal_cell():
    """Of 0.0 and -0.0 the filter keeps the last in row-major disk order, as a cell-by-cell
    running min/max of the disk does."""
    config = HeightMapConfig(length_m=0.32, width_m=0.24)
    zeros = np.where(np.random.default_rng(2).random(config.shape) < 0.5, -0.0, 0.0)
    hmap = HeightMap(zeros, np.zeros(2), 0.0, config)
    nx, ny = zeros.shape
    for got, extreme in zip(hmap._span_grids(0.07), (np.minimum, np.maximum), strict=True):
        for i in range(nx):
            for j in range(ny):
                last = None
                for di in range(-2, 3):
                    for dj in range(-2, 3):
                        if di * di + dj * dj <= (0.07 / 0.04 + 0.5) ** 2:
                            cell = zeros[min(max(i + di, 0), nx - 1), min(max(j + dj, 0), ny - 1)]
                            last = cell if last is None else extreme(last, cell)
                assert math.copysign(1, got[i, j]) == math.copysign(1, last)
    assert np.signbit(hmap._span_grids(0.07)[1]).any()


@pytest.mark.parametrize("n", [4, 40])
def test_a_nan_point_is_out_of_the_maps_bounds(n):
    xy = points((n,))
    xy[1, 0] = np.nan
    with pytest.raises(IndexError, match="out of bounds for axis 0 with size 41"), \
            np.errstate(invalid="ignore"):
        sensed().heights_and_span(xy, 0.07)


def test_heights_and_span_compute_the_span_grids_once_per_radius(monkeypatch):
    hmap = sensed()
    calls = []
    original = hmap._span_grids
    monkeypatch.setattr(hmap, "_span_grids", lambda r: calls.append(r) or original(r))
    for xy in (points((4,)), points((4, 75)), points((2,))):
        hmap.heights_and_span(xy, 0.07)
        hmap.local_span_at(xy, 0.07)
    assert calls == [0.07]
