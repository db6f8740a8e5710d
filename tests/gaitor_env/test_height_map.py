import numpy as np
import pytest

from gaitor_env.height_map import HeightMap, HeightMapConfig, HeightMapSensor, inpaint
from gaitor_env.terrain import Pallet, TerrainSpec

STEP = TerrainSpec(pallets=(Pallet((1.2, 0.0), (1.0, 2.0), 0.12),), goal_x=3.0)


def test_layout_is_the_documented_one():
    cfg = HeightMapConfig()
    assert cfg.shape == (41, 26)
    pts = cfg.local_points()
    np.testing.assert_allclose(pts[0, 0], [-0.8, -0.5])
    np.testing.assert_allclose(pts[-1, -1], [0.8, 0.5])


def test_map_holds_exact_heights_around_the_base():
    sensor = HeightMapSensor()
    heights = sensor.measure(STEP, np.array([0.0, 0.0]), 0.0)
    xs = HeightMapConfig().local_points()[:, 0, 0]
    # The pallet starts at x = 0.7: cells from there on hold 0.12 m, cells before it 0.
    np.testing.assert_allclose(heights[xs > 0.7 + 1e-9], 0.12)
    np.testing.assert_allclose(heights[xs < 0.7 - 1e-9], 0.0)


def test_map_turns_with_the_base():
    sensor = HeightMapSensor()
    turned = sensor.measure(STEP, np.array([1.2, -0.8]), np.pi / 2)  # facing +y, pallet ahead
    # Looking along +y from y = -0.8, the pallet (y in -1..1) covers the cells ahead of -0.2 m.
    xs = HeightMapConfig().local_points()[:, 0, 0]
    np.testing.assert_allclose(turned[xs > -0.2 + 1e-9], 0.12)
    np.testing.assert_allclose(turned[xs < -0.2 - 1e-9], 0.0)


def test_height_at_interpolates_the_sensed_grid():
    sensor = HeightMapSensor()
    hmap = HeightMap(sensor.measure(STEP, np.array([0.0, 0.0]), 0.0), np.zeros(2), 0.0)
    assert hmap.height_at(np.array([0.8, 0.0])) == pytest.approx(0.12)
    assert hmap.height_at(np.array([0.2, 0.1])) == pytest.approx(0.0)
    # Between the last ground cell (0.68) and the first pallet cell (0.72): halfway up.
    assert hmap.height_at(np.array([0.70, 0.0])) == pytest.approx(0.06)
    assert hmap.height_at(np.array([5.0, 0.0])) == pytest.approx(0.12)  # border cell beyond


def test_noise_and_dropout(rng):
    cfg = HeightMapConfig(noise_std_m=0.01, dropout_prob=0.2)
    heights = HeightMapSensor(cfg).measure(TerrainSpec.flat(), np.zeros(2), 0.0, rng)
    assert not np.isnan(heights).any()
    assert heights.std() == pytest.approx(0.01, rel=0.25)


def test_inpaint_fills_from_neighbours():
    grid = np.full((5, 5), 0.1)
    grid[2, 2] = np.nan
    grid[0, :] = np.nan
    filled = inpaint(grid)
    np.testing.assert_allclose(filled, 0.1)
    assert inpaint(np.full((3, 3), np.nan)).sum() == 0


@pytest.mark.parametrize("field, value", [("resolution_m", 0.0), ("dropout_prob", 1.0),
                                          ("noise_std_m", -0.1)])
def test_bad_config_is_rejected(field, value):
    with pytest.raises(ValueError, match=field):
        HeightMapConfig(**{field: value})


@pytest.mark.parametrize("yaw", [0.5, -0.5, 1.2, 2.6, -2.0])
def test_map_and_its_queries_match_the_exact_terrain_at_a_heading(yaw):
    """Scanned at a heading from a base beside the step, the grid holds the exact terrain at
    its world cells, and height_at at world points on, beside and off the pallet answers the
    exact terrain height (away from the edges, where interpolation blends)."""
    base = np.array([0.9, 0.3])
    sensor = HeightMapSensor()
    heights = sensor.measure(STEP, base, yaw)
    np.testing.assert_array_equal(heights, STEP.height_at(sensor.world_points(base, yaw)))
    hmap = HeightMap(heights, base, yaw)
    rng = np.random.default_rng(3)
    local = rng.uniform([-0.75, -0.45], [0.75, 0.45], (400, 2))
    c, s = np.cos(yaw), np.sin(yaw)
    world = base + local @ np.array([[c, s], [-s, c]])
    clear = STEP.edge_distance(world) > 0.06  # a cell and a half from any edge
    exact = STEP.height_at(world[clear])
    assert 0.2 < exact.mean() / 0.12 < 0.8  # both the ground and the pallet are queried
    np.testing.assert_allclose(hmap.height_at(world[clear]), exact, atol=1e-9)


def test_a_query_with_a_missing_coordinate_fails_as_before_at_any_size():
    hmap = HeightMap(np.zeros(HeightMapConfig().shape), np.zeros(2), 0.3)
    for n in (1, 4, 100):  # the plain-float path and the array path
        xy = np.zeros((n, 2))
        xy[0, 1] = np.nan
        with pytest.raises(IndexError), pytest.warns(RuntimeWarning, match="invalid value"):
            hmap.height_at(xy)


def test_the_map_answers_for_its_yaw_when_the_yaw_changes():
    heights = np.zeros(HeightMapConfig().shape)
    heights[-1] = 0.1  # the front row
    hmap = HeightMap(heights, np.zeros(2), 0.0)
    assert float(hmap.height_at(np.array([0.8, 0.0]))) == 0.1
    hmap.yaw = np.pi / 2  # now the front row lies at +y
    assert float(hmap.height_at(np.array([0.8, 0.0]))) == 0.0
    assert float(hmap.height_at(np.array([0.0, 0.8]))) == 0.1


def test_the_cache_compares_scan_poses_entry_by_entry():
    from gaitor_env.height_map import HeightMapCache
    cache = HeightMapCache()
    heights = np.zeros(HeightMapConfig().shape)
    first = cache.get({"height_map": heights, "height_map_pose": np.array([1.0, -0.0, 0.2])})
    assert cache.get({"height_map": heights, "height_map_pose": [1.0, 0.0, 0.2]}) is first
    assert cache.get({"height_map": heights, "height_map_pose": [1.0, 0.0, 0.2 + 1e-15]}) \
        is not first
    pose = np.array([np.nan, 0.0, 0.0])  # a pose that equals nothing: always a new map
    nan_map = cache.get({"height_map": heights, "height_map_pose": pose})
    assert cache.get({"height_map": heights, "height_map_pose": pose}) is not nan_map
