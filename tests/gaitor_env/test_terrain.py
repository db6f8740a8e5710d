import json

import numpy as np
import pytest

from gaitor_env.terrain import MAX_PALLET_HEIGHT_M, Pallet, RandomCourseConfig, TerrainSpec

COURSE = {"pallets": [{"center": [1.5, 0.0], "size": [1.0, 1.5], "height": 0.1, "yaw": 0.0},
                      {"center": [2.5, 0.0], "size": [1.0, 1.5], "height": 0.05}],
          "goal_x": 4.0}


def test_json_round_trip_has_exactly_the_documented_form(tmp_path):
    spec = TerrainSpec.from_dict(COURSE)
    assert spec.friction == 1.0 and spec.start == (0.0, 0.0, 0.0)
    assert spec.pallets[1].yaw == 0.0
    data = json.loads(spec.to_json())
    assert set(data) == {"pallets", "friction", "goal_x", "start"}
    assert set(data["pallets"][0]) == {"center", "size", "height", "yaw"}
    path = tmp_path / "course.json"
    spec.to_json(path)
    assert TerrainSpec.from_json(path) == spec


@pytest.mark.parametrize("change, field", [
    (lambda d: d["pallets"][0].update(height=0.2), "pallets[0].height"),
    (lambda d: d["pallets"][0].update(height=0.0), "pallets[0].height"),
    (lambda d: d["pallets"][1].update(center=[2.0, 0.0]), "overlap"),
    (lambda d: d["pallets"][0].update(size=[1.0]), "pallets[0].size"),
    (lambda d: d.update(friction=-1.0), "friction"),
    (lambda d: d.update(colour="red"), "unknown key"),
    (lambda d: d["pallets"][0].update(center=[0.3, 0.0]), "start"),
    (lambda d: d.update(goal_x=-1.0), "goal_x"),
    (lambda d: d["pallets"][0].update(height="high"), "pallets[0].height"),
])
def test_invalid_courses_name_the_field(change, field):
    data = json.loads(json.dumps(COURSE))
    change(data)
    with pytest.raises(ValueError, match=field.replace("[", r"\[").replace("]", r"\]")):
        TerrainSpec.from_dict(data)


def test_touching_pallets_are_allowed():
    spec = TerrainSpec.from_dict(COURSE)  # the two pallets share the edge x = 2.0
    assert len(spec.pallets) == 2


def test_missing_file_is_a_file_not_found_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        TerrainSpec.from_json(tmp_path / "nope.json")
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(ValueError, match="not valid JSON"):
        TerrainSpec.from_json(tmp_path / "bad.json")


def test_height_at_and_edge_distance_are_exact():
    spec = TerrainSpec(pallets=(Pallet((2.0, 0.0), (1.0, 0.6), 0.1, yaw=np.pi / 2),), goal_x=3)
    # Turned by 90 degrees, the pallet spans x 1.7..2.3 and y -0.5..0.5.
    pts = np.array([[2.0, 0.0], [2.29, 0.49], [2.31, 0.0], [2.0, 0.51], [1.0, 0.0]])
    np.testing.assert_allclose(spec.height_at(pts), [0.1, 0.1, 0, 0, 0])
    np.testing.assert_allclose(spec.edge_distance(pts), [0.3, 0.01, 0.01, 0.01, 0.7], atol=1e-9)
    assert spec.height_at(np.array([2.0, 0.0])) == pytest.approx(0.1)  # one-point fast path


def test_local_grid_query_matches_world_query(rng):
    spec = TerrainSpec.random(rng)
    local = rng.uniform(-1.0, 1.0, (30, 20, 2))
    origin, yaw = np.array([2.0, 0.1]), 0.4
    c, s = np.cos(yaw), np.sin(yaw)
    world = origin + local @ np.array([[c, s], [-s, c]])
    np.testing.assert_allclose(spec.height_at_local(local, origin, yaw, reach=1.5),
                               spec.height_at(world))


def test_random_courses_follow_the_distribution():
    cfg = RandomCourseConfig()
    counts, up, down, yawed = set(), 0, 0, 0
    for seed in range(200):
        spec = TerrainSpec.random(np.random.default_rng(seed))
        n = len(spec.pallets)
        counts.add(n)
        assert 1 <= n <= 4
        for p in spec.pallets:
            assert 0 < p.height <= MAX_PALLET_HEIGHT_M
            assert cfg.length_m[0] <= p.size[0] <= cfg.length_m[1]
            yawed += abs(p.yaw) > 0.05
        assert spec.goal_x > max(p.x_extent()[1] for p in spec.pallets)
        xs = np.linspace(0, spec.goal_x, 2000)
        steps = np.diff(spec.height_at(np.stack([xs, np.zeros_like(xs)], 1)))
        up += (steps > 0.01).sum()
        down += (steps < -0.01).sum()
    assert counts == {1, 2, 3, 4}
    assert up > 200 and down > 200 and yawed > 100


def test_random_course_is_reproducible():
    a = TerrainSpec.random(np.random.default_rng(7))
    b = TerrainSpec.random(np.random.default_rng(7))
    assert a == b and a != TerrainSpec.random(np.random.default_rng(8))


def test_turned_pallets_that_overlap_only_through_their_yaw_are_refused():
    """Two 1.0 x 0.4 m pallets 0.6 m apart along x: side by side unturned, but turned by
    90 degrees each spans x +-0.2 m around its centre and y +-0.5 m, so turning one of them
    by 45 degrees makes its corner reach into the other."""
    a = Pallet((1.5, 0.0), (1.0, 0.4), 0.1)
    b = Pallet((2.3, 0.0), (1.0, 0.4), 0.1)  # a ends at x = 2.0, b starts at x = 1.8 unturned
    with pytest.raises(ValueError, match="overlap"):
        TerrainSpec(pallets=(a, b), goal_x=4.0)
    turned = Pallet((2.3, 0.0), (1.0, 0.4), 0.1, yaw=np.pi / 2)  # b now starts at x = 2.1
    assert len(TerrainSpec(pallets=(a, turned), goal_x=4.0).pallets) == 2
    corner = Pallet((2.3, 0.0), (1.0, 0.4), 0.1, yaw=np.pi / 4)  # reaches back to x = 1.88
    with pytest.raises(ValueError, match="overlap"):
        TerrainSpec(pallets=(a, corner), goal_x=4.0)


def test_pallets_side_by_side_across_the_course_do_not_overlap():
    """Pallets whose x-extents coincide but which lie apart in y, or turned ones whose
    bounding boxes overlap while the pallets themselves do not, are a valid course."""
    left = Pallet((1.5, 0.5), (1.0, 0.6), 0.1)
    right = Pallet((1.5, -0.5), (1.0, 0.6), 0.08)
    assert len(TerrainSpec(pallets=(left, right), goal_x=4.0).pallets) == 2
    # Two 45-degree-turned squares of side 0.5, centres 0.75 apart along the diagonal
    # direction they face: bounding boxes overlap, the squares stay 0.25 m apart.
    d = 0.75 / np.sqrt(2)
    one = Pallet((1.5, 0.0), (0.5, 0.5), 0.1, yaw=np.pi / 4)
    two = Pallet((1.5 + d, d), (0.5, 0.5), 0.1, yaw=np.pi / 4)
    assert len(TerrainSpec(pallets=(one, two), goal_x=4.0).pallets) == 2
    with pytest.raises(ValueError, match="overlap"):
        TerrainSpec(pallets=(one, Pallet((1.8, 0.3), (0.5, 0.5), 0.1, yaw=np.pi / 4)),
                    goal_x=4.0)


def test_a_pallet_touching_the_scan_rectangle_is_on_its_edge_cells():
    # The pallet starts at x = 0.8, the scan's last row: that row reads it, the next misses.
    xs, ys = np.linspace(-0.8, 0.8, 41), np.linspace(-0.5, 0.5, 26)
    touching = TerrainSpec(pallets=(Pallet((1.3, 0.0), (1.0, 1.0), 0.1),), goal_x=3.0)
    grid = touching.height_at_grid(xs, ys, np.zeros(2), 0.0, reach=2.0)
    assert (grid[-1] == 0.1).all() and not grid[:-1].any()
    apart = TerrainSpec(pallets=(Pallet((1.31, 0.0), (1.0, 1.0), 0.1),), goal_x=3.0)
    assert not apart.height_at_grid(xs, ys, np.zeros(2), 0.0, reach=2.0).any()
    assert touching.height_at_point(0.8, 0.0) == 0.1 and touching.height_at_point(0.79, 0) == 0
