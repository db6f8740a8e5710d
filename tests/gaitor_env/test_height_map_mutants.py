"""Height-map details the property tests do not reach: the sensor's cell positions at a heading,
in-painting step by step, and the scan cache."""

import math

import numpy as np
import pytest

from gaitor_env.height_map import (
    HeightMap,
    HeightMapCache,
    HeightMapConfig,
    HeightMapSensor,
    inpaint,
)


def test_the_sensor_turns_its_cells_with_the_base_yaw():
    sensor = HeightMapSensor()
    points = sensor.world_points(np.array([1.0, -2.0]), 0.5)
    assert points.shape == (41, 26, 2)
    c, s = math.cos(0.5), math.sin(0.5)
    # cell [0, 0] is the base-frame offset (-0.8, -0.5); cell [40, 25] is (0.8, 0.5)
    np.testing.assert_allclose(points[0, 0], [1.0 - 0.8 * c + 0.5 * s, -2.0 - 0.8 * s - 0.5 * c])
    np.testing.assert_allclose(points[40, 25], [1.0 + 0.8 * c - 0.5 * s, -2.0 + 0.8 * s + 0.5 * c])


def test_inpainting_spreads_from_the_valid_cells_one_ring_per_pass():
    nan = np.nan
    np.testing.assert_array_equal(inpaint([[1.0, nan, nan, nan]]), [[1.0, 1.0, 1.0, 1.0]])
    np.testing.assert_array_equal(inpaint([[2.0, nan, 4.0]]), [[2.0, 3.0, 4.0]])
    grid = inpaint([[nan, nan], [nan, 6.0]])
    np.testing.assert_array_equal(grid, np.full((2, 2), 6.0))


def test_inpainting_keeps_complete_grids_as_floats_and_empty_ones_flat():
    whole = inpaint(np.array([[1, 2], [3, 4]]))
    assert whole.dtype == float
    np.testing.assert_array_equal(whole, [[1.0, 2.0], [3.0, 4.0]])
    filled = inpaint(np.full((2, 3), np.nan))
    assert filled.shape == (2, 3) and not filled.any()


def test_inpainting_stops_after_its_iteration_cap():
    row = np.full((1, 102), np.nan)
    row[0, 0] = 1.0
    filled = inpaint(row)
    assert np.isnan(filled[0, 101]) and filled[0, 100] == 1.0  # 100 passes reach 100 cells
    assert inpaint(row, max_iterations=101)[0, 101] == 1.0


def observation(heights, pose):
    return {"height_map": heights, "height_map_pose": np.asarray(pose, dtype=float)}


def test_a_map_from_an_observation_keeps_its_config():
    config = HeightMapConfig(resolution_m=0.08)
    heights = np.zeros(config.shape)
    heights[5, 3] = 0.1
    hmap = HeightMap.from_observation(observation(heights, [1.0, 2.0, 0.0]), config)
    assert hmap.config is config
    x0, y0 = config.origin
    assert hmap.height_at(np.array([1.0 + x0 + 5 * 0.08, 2.0 + y0 + 3 * 0.08])) == \
        pytest.approx(0.1)


def test_the_cache_rebuilds_only_for_a_new_scan():
    config = HeightMapConfig(resolution_m=0.08)
    cache = HeightMapCache(config)
    flat = observation(np.zeros(config.shape), [0.0, 0.0, 0.0])
    first = cache.get(flat)
    assert first.config is config
    assert cache.get(observation(np.zeros(config.shape), [0.0, 0.0, 0.0])) is first
    moved = cache.get(observation(np.full(config.shape, 0.05), [0.5, 0.0, 0.0]))
    assert moved is not first and moved.height_at(np.array([0.5, 0.0])) == pytest.approx(0.05)
    assert cache.get(observation(np.zeros(config.shape), [0.5, 0.0, 0.0])) is moved


@pytest.mark.parametrize("radius", [0.06, 0.1])
def test_span_grids_take_the_cells_within_the_radius_plus_half_a_cell(radius):
    """Min/max filters of a random map against a brute-force disk of cells (the map's edge
    cells repeat outward); r = 1.5 and 2.5 cells put cells exactly on the disk's rim."""
    config = HeightMapConfig(length_m=0.4, width_m=0.32, resolution_m=0.04)
    heights = 0.5 + np.random.default_rng(3).uniform(-0.1, 0.1, config.shape)
    hm = HeightMap(heights, np.zeros(2), 0.0, config)
    low, high = hm._span_grids(radius)
    r = radius / 0.04
    nx, ny = heights.shape
    for i in range(nx):
        for j in range(ny):
            window = [heights[min(max(i + di, 0), nx - 1), min(max(j + dj, 0), ny - 1)]
                      for di in range(-4, 5) for dj in range(-4, 5)
                      if di * di + dj * dj <= (r + 0.5) ** 2]
            assert (low[i, j], high[i, j]) == (min(window), max(window))


def test_span_grids_are_computed_once_per_radius(monkeypatch):
    config = HeightMapConfig(length_m=0.4, width_m=0.32, resolution_m=0.04)
    hm = HeightMap(np.zeros(config.shape), np.zeros(2), 0.0, config)
    calls = []
    original = hm._span_grids
    monkeypatch.setattr(hm, "_span_grids", lambda radius: calls.append(radius) or original(radius))
    for _ in range(3):
        hm.local_span_at(np.zeros((1, 2)), 0.07)
    hm.local_span_at(np.zeros((1, 2)), 0.1)
    assert calls == [0.07, 0.1]


def test_a_grid_with_no_valid_cell_is_flat_ground_of_its_shape():
    filled = inpaint(np.full((2, 3), np.nan))
    assert filled.shape == (2, 3) and not filled.any()


def test_heights_past_the_map_are_those_of_its_edge_cells():
    config = HeightMapConfig(length_m=0.4, width_m=0.32, resolution_m=0.04)  # 11 x 9 cells
    heights = np.arange(99.0).reshape(11, 9) / 100
    hm = HeightMap(heights, np.zeros(2), 0.0, config)
    x0, y0 = config.origin
    far = np.array([[x0 - 1.0, y0 - 1.0], [x0 + 2.0, y0 + 2.0], [x0 + 2.0, y0 - 1.0],
                    [x0 - 1.0, y0 + 2.0], [x0 + 0.08, y0 - 3.0]])
    np.testing.assert_allclose(hm.height_at(far), [0.0, 0.98, 0.9, 0.08, 0.18], atol=1e-12)


def test_a_map_of_the_wrong_shape_says_both_shapes():
    with pytest.raises(ValueError, match=r"^height map of shape \(3, 3\) does not match the "
                       r"config's \(41, 26\)$"):
        HeightMap(np.zeros((3, 3)), np.zeros(2), 0.0)


def test_the_sensor_adds_noise_without_dropout():
    config = HeightMapConfig(noise_std_m=0.01)
    sensor = HeightMapSensor(config)
    from gaitor_env.terrain import TerrainSpec

    course = TerrainSpec.flat()
    exact = sensor.measure(course, np.zeros(2), 0.0)
    noisy = sensor.measure(course, np.zeros(2), 0.0, np.random.default_rng(0))
    assert not exact.any() and 0.008 < noisy.std() < 0.012
