"""The planners' height queries give the sensed height map's own numbers, to the last bit."""

import numpy as np
import pytest

from expert.height_queries import HeightQueries, span_grids
from gaitor_env.height_map import HeightMap, HeightMapSensor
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


@pytest.mark.parametrize("shape", [(4,), (4, 75), (4, 221), (3, 12)])
def test_heights_and_spans_are_the_height_maps_to_the_bit(shape):
    hmap = sensed()
    queries = HeightQueries(hmap)
    xy = points(shape)
    np.testing.assert_array_equal(queries(xy), hmap.height_at(xy))
    np.testing.assert_array_equal(queries.height_at(xy), hmap.height_at(xy))
    low, high = hmap.local_span_at(xy, 0.07)
    np.testing.assert_array_equal(queries.local_span_at(xy, 0.07), (low, high))
    centre, low_q, high_q = queries.heights_and_span(xy, 0.07)
    np.testing.assert_array_equal(centre, hmap.height_at(xy))
    np.testing.assert_array_equal(low_q, low)
    np.testing.assert_array_equal(high_q, high)
    if xy.size > 100:  # the points see the pallets, and some disks straddle an edge
        assert np.ptp(centre) > 0.05 and (high - low).max() > 0.05


@pytest.mark.parametrize("radius_cells", [0.5, 1.0, 1.75, 2.6])
def test_span_grids_are_the_min_and_max_over_each_disk(radius_cells):
    grid = np.random.default_rng(1).normal(size=(9, 7))
    low, high = span_grids(grid, radius_cells)
    reach = int(np.ceil(radius_cells))
    padded = np.pad(grid, reach, mode="edge")
    for i in range(9):
        for j in range(7):
            disk = [padded[reach + i + di, reach + j + dj]
                    for di in range(-reach, reach + 1) for dj in range(-reach, reach + 1)
                    if di * di + dj * dj <= (radius_cells + 0.5) ** 2]
            assert low[i, j] == min(disk) and high[i, j] == max(disk)
    assert (high > grid).any() and (low < grid).any()


def test_only_height_maps_are_wrapped():
    hmap = sensed()
    queries = HeightQueries.of(hmap)
    assert isinstance(queries, HeightQueries) and queries.height_map is hmap
    assert HeightQueries.of(queries) is queries

    def flat(xy):
        return np.zeros(xy.shape[:-1])

    assert HeightQueries.of(flat) is flat
