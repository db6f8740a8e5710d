"""Property-based tests of gaitor_env/terrain.py: the overlap check and the exact geometry,
against references written here (rectangle corners from centre, size and yaw; Sutherland-Hodgman
clipping for the intersection area; point-in-rectangle in each pallet's own frame).

A course with two pallets must be refused exactly when their footprints share area. Pairs within
1e-6 m^2 of touching are left out: there the answer depends on the check's 1e-9 m tolerance,
not on the geometry.
"""

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from gaitor_env.terrain import START_FOOTPRINT_HALF_M, Pallet, TerrainSpec

CLEARLY_OVERLAPPING_M2 = 1e-6
CLEARLY_APART_M2 = 1e-12

COORD = st.floats(-2.0, 2.0)
SIZE = st.floats(0.1, 2.0)
YAW = st.floats(-math.pi, math.pi)
GAP = st.floats(1e-3, 0.3)
HEIGHT = st.floats(0.01, 0.125)


def rectangle(center, size, yaw):
    """(4, 2) corners, counter-clockwise, of a centred rectangle turned by yaw."""
    c, s = math.cos(yaw), math.sin(yaw)
    hx, hy = size[0] / 2, size[1] / 2
    return np.array([[center[0] + c * lx - s * ly, center[1] + s * lx + c * ly]
                     for lx, ly in ((hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy))])


def clip(subject, clipper):
    """Sutherland-Hodgman: the part of polygon ``subject`` inside convex ``clipper`` (ccw)."""
    out = list(map(tuple, subject))
    for k in range(len(clipper)):
        a, b = clipper[k], clipper[(k + 1) % len(clipper)]

        def side(p, a=a, b=b):
            return (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])

        src, out = out, []
        for i, p in enumerate(src):
            q = src[(i + 1) % len(src)]
            sp, sq = side(p), side(q)
            if sp >= 0:
                out.append(p)
            if (sp >= 0) != (sq >= 0):
                t = sp / (sp - sq)
                out.append((p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])))
        if not out:
            return np.zeros((0, 2))
    return np.array(out)


def area(poly):
    if len(poly) < 3:
        return 0.0
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def shared_area(a, b):
    return area(clip(rectangle(a.center, a.size, a.yaw), rectangle(b.center, b.size, b.yaw)))


@st.composite
def pallets(draw, center=None, yaw=None):
    return Pallet(center=center or (draw(COORD), draw(COORD)), size=(draw(SIZE), draw(SIZE)),
                  height=draw(HEIGHT), yaw=draw(YAW) if yaw is None else yaw)


def refused_as_overlapping(a, b):
    """Does a course with both pallets (robot far away) fail its overlap check?"""
    try:
        TerrainSpec(pallets=(a, b), goal_x=10.0, start=(-20.0, 0.0, 0.0))
    except ValueError as err:
        assert "overlap" in str(err), err
        return True
    return False


def assert_overlap_matches_the_reference(a, b):
    shared = shared_area(a, b)
    assume(shared < CLEARLY_APART_M2 or shared > CLEARLY_OVERLAPPING_M2)
    expected = shared > CLEARLY_OVERLAPPING_M2
    assert refused_as_overlapping(a, b) == expected, f"shared area {shared:.3g} m^2"
    assert refused_as_overlapping(b, a) == expected


@given(pallets(), pallets())
def test_overlap_is_refused_exactly_when_the_footprints_share_area(a, b):
    assert_overlap_matches_the_reference(a, b)


@given(pallets(), SIZE, SIZE, YAW, st.floats(-0.45, 0.45), GAP, st.sampled_from([-1, 1]))
def test_pallets_apart_only_across_their_width_do_not_overlap(a, length, width, yaw_b, slide,
                                                              gap, sign):
    # b beside a along a's own y axis: their x extents (and, at yaw 0, their x ranges) overlap.
    reach = a.size[1] / 2 + abs(math.sin(yaw_b - a.yaw)) * length / 2 \
        + abs(math.cos(yaw_b - a.yaw)) * width / 2 + gap
    along, across = slide * a.size[0], sign * reach
    c, s = math.cos(a.yaw), math.sin(a.yaw)
    b = Pallet((a.center[0] + c * along - s * across, a.center[1] + s * along + c * across),
               (length, width), 0.05, yaw_b)
    assert shared_area(a, b) < CLEARLY_APART_M2
    assert not refused_as_overlapping(a, b) and not refused_as_overlapping(b, a)
    level = Pallet((0.0, 0.0), a.size, 0.05)  # the same, unturned: apart only in y
    level_b = Pallet((along, across), (length, width), 0.05, yaw_b - a.yaw)
    lo_a, hi_a = level.x_extent()
    lo_b, hi_b = level_b.x_extent()
    assert min(hi_a, hi_b) > max(lo_a, lo_b)  # an x-only check would call these overlapping
    assert not refused_as_overlapping(level, level_b)


@given(st.floats(0.2, 1.0), st.floats(0.2, 1.0), st.floats(0.3, 1.2), st.floats(1e-3, 0.05),
       COORD, COORD, st.sampled_from([-1, 1]))
def test_pallets_that_overlap_only_because_of_their_yaw_are_refused(length, width, yaw, gap,
                                                                    x, y, sign):
    # a is tall in y; b, unturned, would stand clear of it by ``gap``; turned, a corner of b
    # reaches into a.
    half_a = (0.5, length + width + 0.5)
    a = Pallet((x, y), (2 * half_a[0], 2 * half_a[1]), 0.05)
    center_b = (x + half_a[0] + length / 2 + gap, y)
    assume(width / 2 * math.sin(yaw) - length / 2 * (1 - math.cos(yaw)) > gap + 0.01)
    straight = Pallet(center_b, (length, width), 0.05)
    turned = Pallet(center_b, (length, width), 0.05, sign * yaw)
    assert shared_area(a, straight) < CLEARLY_APART_M2 and not refused_as_overlapping(a, straight)
    assert shared_area(a, turned) > CLEARLY_OVERLAPPING_M2
    assert refused_as_overlapping(a, turned) and refused_as_overlapping(turned, a)


@given(pallets(), SIZE, SIZE, st.floats(-0.45, 0.45), st.sampled_from([-1, 1]),
       st.sampled_from([-1, 0, 1]), st.floats(1e-7, 1e-2))
def test_touching_pallets_are_accepted_and_the_slightest_overlap_is_not(a, length, width, slide,
                                                                        sign, kind, depth):
    # b in a's frame (same yaw), its edge on a's edge (kind 0), a gap apart (-1) or pushed in (1)
    offset = sign * (a.size[0] / 2 + length / 2 - kind * depth), slide * a.size[1]
    c, s = math.cos(a.yaw), math.sin(a.yaw)
    b = Pallet((a.center[0] + c * offset[0] - s * offset[1],
                a.center[1] + s * offset[0] + c * offset[1]), (length, width), 0.05, a.yaw)
    assert refused_as_overlapping(a, b) == (kind == 1)
    assert refused_as_overlapping(b, a) == (kind == 1)


@given(pallets(), COORD, COORD, YAW)
def test_a_start_on_a_pallet_is_refused_exactly_when_the_stance_overlaps_it(p, x, y, yaw):
    robot = Pallet((x, y), (2 * START_FOOTPRINT_HALF_M[0], 2 * START_FOOTPRINT_HALF_M[1]), 0.01,
                   yaw)
    shared = shared_area(robot, p)
    assume(shared < CLEARLY_APART_M2 or shared > CLEARLY_OVERLAPPING_M2)
    if shared > CLEARLY_OVERLAPPING_M2:
        with pytest.raises(ValueError, match="start"):
            TerrainSpec(pallets=(p,), goal_x=10.0, start=(x, y, yaw))
    else:
        assert TerrainSpec(pallets=(p,), goal_x=10.0, start=(x, y, yaw)).start == (x, y, yaw)


@given(pallets())
def test_corners_are_the_turned_rectangle(p):
    np.testing.assert_allclose(p.corners(), rectangle(p.center, p.size, p.yaw), atol=1e-12)
    xs = rectangle(p.center, p.size, p.yaw)[:, 0]
    np.testing.assert_allclose(p.x_extent(), (xs.min(), xs.max()), atol=1e-12)


@st.composite
def courses(draw):
    """A random course (1-4 pallets, turned by up to 1.2 rad) and points over and around it."""
    seed = draw(st.integers(0, 2**32 - 1))
    terrain = TerrainSpec.random(np.random.default_rng(seed), max_yaw_rad=draw(st.floats(0, 1.2)))
    points = np.random.default_rng(seed + 1).uniform([-0.5, -1.5], [9.5, 1.5], (64, 2))
    return terrain, points


def containing_heights(terrain, points):
    """(P, N) each pallet's height where a point lies in its footprint (edges included), else 0,
    from each pallet's own frame; and (P, N) each point's distance to that footprint's edge."""
    heights, edge = [], []
    for p in terrain.pallets:
        c, s = math.cos(p.yaw), math.sin(p.yaw)
        d = points - np.asarray(p.center)
        lx, ly = c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]
        ox, oy = np.abs(lx) - p.size[0] / 2, np.abs(ly) - p.size[1] / 2
        inside = (ox <= 0) & (oy <= 0)
        heights.append(np.where(inside, p.height, 0.0))
        edge.append(np.where(inside, -np.maximum(ox, oy),
                             np.hypot(np.maximum(ox, 0), np.maximum(oy, 0))))
    return np.array(heights), np.array(edge)


@given(courses(), YAW)
def test_exact_heights_are_the_pallet_under_each_point(course, yaw):
    terrain, points = course
    heights, edge = containing_heights(terrain, points)
    expected = heights.max(axis=0)
    np.testing.assert_array_equal(terrain.height_at(points), expected)
    assert [float(terrain.height_at(p)) for p in points] == expected.tolist()  # one-point path
    np.testing.assert_allclose(terrain.edge_distance(points), edge.min(axis=0), atol=1e-12)
    origin = points[0]  # the sensor's path, from a local frame turned by any yaw
    c, s = math.cos(yaw), math.sin(yaw)
    d = points - origin
    local = np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], -1)
    reach = float(np.linalg.norm(local, axis=-1).max())
    clear = edge.min(axis=0) > 1e-9
    np.testing.assert_array_equal(terrain.height_at_local(local, origin, yaw, reach)[clear],
                                  expected[clear])


GRID_XS = np.linspace(-0.8, 0.8, 41)  # the height map's default rows and columns [m]
GRID_YS = np.linspace(-0.5, 0.5, 26)


@given(courses(), YAW, st.integers(0, 63))
def test_the_grid_path_and_the_point_path_are_the_general_path_bit_for_bit(course, yaw, pick):
    terrain, points = course
    origin = points[pick]
    local = np.stack(np.meshgrid(GRID_XS, GRID_YS, indexing="ij"), axis=-1)
    reach = float(np.linalg.norm(local, axis=-1).max())
    general = terrain.height_at_local(local, origin, yaw, reach)
    np.testing.assert_array_equal(terrain.height_at_grid(GRID_XS, GRID_YS, origin, yaw, reach),
                                  general)
    one = [terrain.height_at_point(x, y) for x, y in points.tolist()]
    assert one == [float(terrain.height_at_local(np.zeros(2), p, 0.0, 0.0)) for p in points]


@given(courses(), YAW, st.integers(0, 63))
def test_a_pallet_skipped_by_the_grid_has_no_cell_on_it(course, yaw, pick):
    terrain, points = course
    origin = points[pick]
    c, s = math.cos(yaw), math.sin(yaw)
    cells = origin + np.stack(np.meshgrid(GRID_XS, GRID_YS, indexing="ij"), -1) @ [[c, s],
                                                                                      [-s, c]]
    for p in terrain.pallets:
        alone = TerrainSpec(pallets=(p,), goal_x=10.0, start=terrain.start)
        grid = alone.height_at_grid(GRID_XS, GRID_YS, origin, yaw, reach=100.0)
        if not grid.any():  # skipped or missed: every cell is off the pallet
            assert not alone.height_at(cells).any()
