"""The swing-foot guards from the height map (gaitor.swing_guards)."""

import numpy as np
import pytest

from gaitor.swing_guards import land_on_sensed_ground, lift_before_travel
from gaitor_env.constants import CONTROL_DT_S as dt
from gaitor_env.height_map import HeightMap, HeightMapConfig
from gaitor_env.robot import urdf_facts

FOOT_RADIUS_M = urdf_facts().foot_radius_m


def test_riser_guard_lifts_a_swing_foot_before_it_travels_into_a_step():
    """A swing foot below the top of the riser ahead, with its next foothold on top, is held
    horizontally and lifted to the top plus the clearance; a foot already above the top, a
    foot stepping on flat ground and a stance foot keep their references."""
    grid = HeightMapConfig()
    step = np.where(grid.local_points()[..., 0] > 0.30, 0.12, 0.0)  # a 12 cm riser at x = 0.3
    height_map = HeightMap(step, np.zeros(2), 0.0, grid)
    r = FOOT_RADIUS_M
    feet = np.array([[0.27, 0.2, r + 0.05],  # below the top, 3 cm before the riser
                     [0.27, -0.2, 0.12 + r + 0.01],  # already above the top
                     [-0.3, 0.2, r + 0.05],  # stepping on flat ground
                     [0.27, -0.2, r + 0.05]])  # like the first, but in stance
    footholds = np.array([[0.40, 0.2, 0.12 + r], [0.40, -0.2, 0.12 + r],
                          [-0.1, 0.2, r], [0.40, -0.2, 0.12 + r]])
    stance = np.array([False, False, False, True])
    pos = feet + np.array([0.05, 0.0, -0.01])  # the decoded references: forward and down
    vel = np.tile([0.5, 0.0, -0.1], (4, 1))
    acc = np.ones((4, 3))
    new = [pos.copy(), vel.copy(), acc.copy()]
    lift_before_travel(height_map, feet, height_map.height_at(feet[:, :2]), ~stance, footholds,
                       *new, radius=r, clearance=0.03, lookahead=0.04)
    np.testing.assert_allclose(new[0][0], [0.27, 0.2, 0.12 + r + 0.03])
    np.testing.assert_allclose(new[1][0], 0.0)
    np.testing.assert_allclose(new[2][0], 0.0)
    for leg in (1, 2, 3):
        np.testing.assert_array_equal(new[0][leg], pos[leg])
        np.testing.assert_array_equal(new[1][leg], vel[leg])
        np.testing.assert_array_equal(new[2][leg], acc[leg])



def test_landing_brings_a_swing_foot_down_to_the_sensed_ground():
    """A swing foot the predictor lands in k ticks is kept under a ceiling landing_speed * k
    ticks above the sensed touchdown height (the highest terrain within its radius, less the
    landing depth), and comes down at that speed; a foot already below it, a foot not landing
    within the horizon and a stance foot keep their references."""
    grid = HeightMapConfig()
    pallet = np.where(grid.local_points()[..., 0] > 0.30, 0.12, 0.0)  # 12 cm from x = 0.3 on
    height_map = HeightMap(pallet, np.zeros(2), 0.0, grid)
    r = FOOT_RADIUS_M
    pos = np.array([[-0.2, 0.2, 0.15],  # 15 cm up over the ground, landing in 5 ticks
                    [0.5, -0.2, 0.12 + r - 0.01],  # over the pallet, already low enough
                    [-0.2, -0.2, 0.15],  # not landing within the horizon
                    [0.5, 0.2, 0.30]])  # in stance
    vel = np.tile([0.3, 0.0, -0.2], (4, 1))
    acc = np.ones((4, 3))
    loaded = np.zeros((20, 4), dtype=bool)
    loaded[5:, 0] = loaded[5:, 1] = True
    loaded[:, 3] = True
    new = [pos.copy(), vel.copy(), acc.copy()]
    land_on_sensed_ground(height_map, loaded, ~loaded[0], *new, radius=r, speed=1.0,
                          depth=0.02)
    assert new[0][0, 2] == pytest.approx(r - 0.02 + 1.0 * 5 * dt)
    assert new[1][0, 2] == -1.0 and new[2][0, 2] == 0.0
    np.testing.assert_array_equal(new[0][0, :2], pos[0, :2])  # only the height changes
    for leg in (1, 2, 3):
        np.testing.assert_array_equal(new[0][leg], pos[leg])
        np.testing.assert_array_equal(new[1][leg], vel[leg])
        np.testing.assert_array_equal(new[2][leg], acc[leg])


def test_riser_guard_leaves_a_foot_that_does_not_step_up():
    """A swing foot 3 cm before a 12 cm riser whose next foothold is on the ground before the
    riser is not stepping up: the guard leaves it, though the riser is within its look-ahead."""
    grid = HeightMapConfig()
    height_map = HeightMap(np.where(grid.local_points()[..., 0] > 0.30, 0.12, 0.0),
                           np.zeros(2), 0.0, grid)
    r = FOOT_RADIUS_M
    feet = np.tile([0.27, 0.2, r + 0.05], (4, 1))
    footholds = np.tile([0.29, 0.2, r], (4, 1))  # on the ground, 1 cm before the riser
    pos, vel, acc = feet.copy(), np.tile([0.5, 0.0, -0.1], (4, 1)), np.ones((4, 3))
    new = [pos.copy(), vel.copy(), acc.copy()]
    held = lift_before_travel(height_map, feet, height_map.height_at(feet[:, :2]),
                              np.ones(4, dtype=bool), footholds, *new, radius=r,
                              clearance=0.03, lookahead=0.04)
    assert not held.any()
    for got, want in zip(new, (pos, vel, acc), strict=True):
        np.testing.assert_array_equal(got, want)
    footholds[:, :] = [0.40, 0.2, 0.12 + r]  # the same foot stepping onto the riser is held
    held = lift_before_travel(height_map, feet, height_map.height_at(feet[:, :2]),
                              np.ones(4, dtype=bool), footholds, *new, radius=r,
                              clearance=0.03, lookahead=0.04)
    assert held.all()
