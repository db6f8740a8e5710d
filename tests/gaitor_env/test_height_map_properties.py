"""Property-based tests of gaitor_env/height_map.py: the map at any robot pose on random pallet
courses, against the exact terrain (``TerrainSpec.height_at``).

The cell layout and the pose transform are written out here from the documented layout (cell
``[i, j]`` at base-frame offset ``(x0 + i res, y0 + j res)``, the grid turned with the base
yaw), not taken from the module.

Tolerance: the sensor reads exact heights, so every cell is exact. ``height_at`` interpolates
bilinearly between the four cells around the query point, all within one cell diagonal
(``res * sqrt(2)``, 5.7 cm at 4 cm) of it: where no pallet edge is that close the four cells
and the point stand on the same surface and the answer is exact (1e-12 m); nearer an edge it
is the bilinear blend of the four exact cell heights, so it lies between them.
"""

import math

import numpy as np
from hypothesis import assume, example, given
from hypothesis import strategies as st

from gaitor_env.height_map import FEW_POINTS, HeightMap, HeightMapConfig, HeightMapSensor
from gaitor_env.terrain import TerrainSpec

CONFIG = HeightMapConfig()
SENSOR = HeightMapSensor(CONFIG)
NX, NY = CONFIG.shape
X0, Y0 = -CONFIG.length_m / 2, -CONFIG.width_m / 2
RES = CONFIG.resolution_m
DIAGONAL = RES * math.sqrt(2)

SEED = st.integers(0, 2**32 - 1)
YAW = st.floats(-math.pi, math.pi)
COURSE_YAW = st.floats(0.0, 1.2)  # pallets turned by up to 1.2 rad, not only the default 0.2
BASE_X = st.floats(-0.5, 6.0)  # along the courses (first pallet from about 0.9 m)
BASE_Y = st.floats(-1.2, 1.2)
FRACTION = st.floats(0.0, 1.0)


def course(seed, max_yaw):
    return TerrainSpec.random(np.random.default_rng(seed), max_yaw_rad=max_yaw)


def to_world(local, base_xy, yaw):
    """World points of base-frame (yaw-aligned) offsets (..., 2)."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.stack([base_xy[0] + c * local[..., 0] - s * local[..., 1],
                     base_xy[1] + s * local[..., 0] + c * local[..., 1]], -1)


def cell_offsets():
    i, j = np.meshgrid(np.arange(NX), np.arange(NY), indexing="ij")
    return np.stack([X0 + i * RES, Y0 + j * RES], -1)  # (nx, ny, 2) [m]


def local_query(u, v):
    """A base-frame point inside the grid from two fractions in [0, 1]."""
    return np.array([X0 + u * CONFIG.length_m, Y0 + v * CONFIG.width_m])


def four_cells(u, v):
    """The cells ``(i, j)`` and ``(i + 1, j + 1)`` around the point of :func:`local_query` and
    its bilinear weights ``(a, b)`` along them."""
    fu, fv = u * (NX - 1), v * (NY - 1)
    i, j = min(int(fu), NX - 2), min(int(fv), NY - 2)
    return i, j, fu - i, fv - j


@st.composite
def scenes(draw):
    """(terrain, base_xy, yaw, u, v): a random course, a base pose at any heading and a query
    point at grid fractions (u, v). The point is drawn near one of the pallets (on it, beside
    it, or within a cell and a half of an edge) and the base put where the point falls in its
    map, so that the pallets show in the map whatever the heading."""
    terrain = course(draw(SEED), draw(COURSE_YAW))
    pallet = terrain.pallets[draw(st.integers(0, len(terrain.pallets) - 1))]
    hx, hy = pallet.size[0] / 2, pallet.size[1] / 2
    if draw(st.booleans()):  # anywhere on or around the pallet
        lx, ly = draw(st.floats(-hx - 0.4, hx + 0.4)), draw(st.floats(-hy - 0.4, hy + 0.4))
    else:  # close to one of its edges, on either side
        along, off = draw(st.floats(-1.0, 1.0)), draw(st.floats(-1.5, 1.5)) * DIAGONAL
        lx, ly = draw(st.sampled_from([(hx + off, along * hy), (-hx - off, along * hy),
                                       (along * hx, hy + off), (along * hx, -hy - off)]))
    point = to_world(np.array([lx, ly]), pallet.center, pallet.yaw)
    yaw, u, v = draw(YAW), draw(FRACTION), draw(FRACTION)
    base = point - (to_world(local_query(u, v), np.zeros(2), yaw))
    return terrain, base, yaw, u, v


ISSUE_CASE = (course(0, 0.2), np.array([0.6, 0.0]), 0.5, 0.95, 0.5)  # heading 0.5, on a step


@given(scenes())
@example(ISSUE_CASE)
def test_every_cell_holds_the_exact_height_below_it_at_any_heading(scene):
    terrain, base, yaw, _, _ = scene
    heights = SENSOR.measure(terrain, base, yaw)
    assert heights.shape == (NX, NY)
    cells = to_world(cell_offsets(), base, yaw)
    clear = terrain.edge_distance(cells) > 1e-9  # a cell right on an edge may read either side
    np.testing.assert_array_equal(heights[clear], terrain.height_at(cells)[clear])


@given(scenes())
@example(ISSUE_CASE)
def test_height_at_any_heading_is_the_terrain_away_from_edges(scene):
    terrain, base, yaw, u, v = scene
    hmap = HeightMap(SENSOR.measure(terrain, base, yaw), base, yaw, CONFIG)
    point = to_world(local_query(u, v), base, yaw)
    got = float(hmap.height_at(point))
    if terrain.edge_distance(point) > DIAGONAL + 1e-9:
        assert abs(got - float(terrain.height_at(point))) < 1e-12
    else:  # within a cell of an edge: between the exact heights of the four cells around it
        i, j, _, _ = four_cells(u, v)
        corners = to_world(cell_offsets()[i:i + 2, j:j + 2].reshape(4, 1, 2), base, yaw)
        # a cell right on an edge (two touching pallets, say) may read either side of it
        nearby = terrain.height_at(corners + 1e-7 * np.array([[0, 0], [1, 0], [-1, 0], [0, 1],
                                                              [0, -1]]))
        assert nearby.min() - 1e-12 <= got <= nearby.max() + 1e-12


@given(SEED, BASE_X, BASE_Y, YAW, FRACTION, FRACTION)
def test_height_at_is_the_bilinear_blend_of_the_four_cells(seed, x, y, yaw, u, v):
    # Any grid, not only a terrain's (mostly flat) one: every cell differs from its neighbours.
    heights = np.random.default_rng(seed).uniform(-0.2, 0.2, (NX, NY))
    base = np.array([x, y])
    hmap = HeightMap(heights, base, yaw, CONFIG)
    i, j, a, b = four_cells(u, v)
    expected = ((1 - a) * (1 - b) * heights[i, j] + a * (1 - b) * heights[i + 1, j]
                + (1 - a) * b * heights[i, j + 1] + a * b * heights[i + 1, j + 1])
    got = float(hmap.height_at(to_world(local_query(u, v), base, yaw)))
    assert abs(got - expected) < 1e-9


@given(SEED, BASE_X, BASE_Y, YAW, st.floats(1.05, 3.0), st.floats(-math.pi, math.pi))
def test_a_point_beyond_the_map_reads_the_nearest_border_cell(seed, x, y, yaw, scale, angle):
    terrain = course(seed, 0.2)
    base = np.array([x, y])
    heights = SENSOR.measure(terrain, base, yaw)
    hmap = HeightMap(heights, base, yaw, CONFIG)
    local = np.array([math.cos(angle), math.sin(angle)])
    local *= scale / np.abs(local / [CONFIG.length_m / 2, CONFIG.width_m / 2]).max()
    inside = np.clip(local, [X0, Y0], [-X0, -Y0])  # the border point nearest in grid axes
    assume(np.abs(local - inside).max() > 1e-6)
    np.testing.assert_allclose(hmap.height_at(to_world(local, base, yaw)),
                               hmap.height_at(to_world(inside, base, yaw)), atol=1e-12)


@given(SEED, BASE_X, BASE_Y, YAW, st.floats(0.1, 3.0))
def test_a_few_points_read_what_a_large_query_reads_bit_for_bit(seed, x, y, yaw, spread):
    rng = np.random.default_rng(seed)
    base = np.array([x, y])
    hmap = HeightMap(rng.uniform(-0.2, 0.2, (NX, NY)), base, yaw, CONFIG)
    many = base + rng.normal(0, spread, (3 * FEW_POINTS, 2))  # inside, on and past the border
    large = hmap.height_at(many)
    for part in (many[:4], many[4:5].reshape(1, 1, 2), many[5], many[6:6 + FEW_POINTS]):
        few = hmap.height_at(part)
        assert few.shape == part.shape[:-1] and few.dtype == np.float64
        i = int(np.flatnonzero((many == part.reshape(-1, 2)[0]).all(axis=1))[0])
        np.testing.assert_array_equal(few.reshape(-1), large[i:i + few.size])
    low, high = hmap.local_span_at(many, 0.08)
    np.testing.assert_array_equal(hmap.local_span_at(many[:4], 0.08)[0], low[:4])
    np.testing.assert_array_equal(hmap.local_span_at(many[:4], 0.08)[1], high[:4])
