import math

import numpy as np
import pytest

from expert.base_motion import BaseMotionPlanner, SupportTerrain, foothold_pitch, pace_sway
from expert.gaits import TROT
from gaitor_env.constants import GRAVITY_MPS2
from gaitor_env.rotations import rotation_yaw_pitch


def test_pace_sway_is_a_periodic_orbit():
    swing, d, h = 0.2, 0.2, 0.44
    y0, v0, _ = pace_sway(0.0, swing, d, h, left_support=True)
    y1, v1, _ = pace_sway(swing, swing, d, h, left_support=True)
    assert y0 == pytest.approx(0) and y1 == pytest.approx(0, abs=1e-12)
    assert v1 == pytest.approx(-v0) and v0 > 0  # toward the left support, then back
    ym, _, am = pace_sway(swing / 2, swing, d, h, left_support=True)
    assert 0 < ym < d and am == pytest.approx((ym - d) / (h / GRAVITY_MPS2))  # LIPM dynamics
    yr, vr, _ = pace_sway(0.05, swing, d, h, left_support=False)
    assert yr == pytest.approx(-pace_sway(0.05, swing, d, h, True)[0])


def test_foothold_pitch_and_rotation_signs():
    feet = np.array([[0.45, 0.3, 0.155], [-0.45, 0.3, 0.03], [0.45, -0.3, 0.155],
                     [-0.45, -0.3, 0.03]])
    pitch_c = foothold_pitch(feet, 0.03)
    assert pitch_c == pytest.approx(math.atan2(0.125, 0.9))  # front higher: nose up
    rot = rotation_yaw_pitch(0.0, -pitch_c)
    assert (rot @ [1, 0, 0])[2] > 0  # the nose points up
    np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=1e-12)


def test_base_height_keeps_every_hip_within_reach():
    planner = BaseMotionPlanner()
    planner.reset(np.array([0, 0, 0.5]), 0.0, 0.125)
    # Front feet down on the ground 12.5 cm below the hind ones on a pallet.
    feet = np.array([[0.45, 0.3, 0.03], [-0.45, 0.3, 0.155], [0.45, -0.3, 0.03],
                     [-0.45, -0.3, 0.155]])
    for _ in range(400):
        ref = planner.update(base_pos=np.array([0, 0, 0.55]), yaw=0.0,
                             command=np.array([0, 0, 0, 1, 1.4]), gait=TROT, phase=0.0,
                             period_s=0.72, feet=feet, footholds=feet, stance=np.ones(4, bool),
                             com_offset=np.zeros(3), foot_radius_m=0.03)
    cfg = planner.config
    drop = cfg.hip_x_m * math.sin(planner.support.pitch)
    hips_z = ref.base_pos[2] - np.array([1, -1, 1, -1]) * drop
    assert (hips_z - feet[:, 2] <= cfg.max_hip_height_m + 1e-6).all()
    assert (hips_z - feet[:, 2] >= cfg.min_hip_height_m - 1e-6).all()


def test_support_pitch_follows_the_stance_feet_not_the_next_footholds():
    """Front feet up on a 12.5 cm pallet, hind feet still below it with their next footholds
    on it: the pitch is the one of where the feet stand, reached with the filter's lag."""
    support = SupportTerrain()
    support.reset(0.0)
    feet = np.array([[0.45, 0.3, 0.155], [-0.45, 0.3, 0.03], [0.45, -0.3, 0.155],
                     [-0.45, -0.3, 0.03]])  # LF, LH, RF, RH
    footholds = feet + [0.2, 0.0, 0.0]
    footholds[[1, 3], 2] = 0.155
    stance = np.array([True, True, True, True])
    pitch = []
    for _ in range(800):  # 2 s
        support.update(feet, footholds, stance, 0.03)
        pitch.append(support.pitch)
    assert pitch[-1] == pytest.approx(-math.atan2(0.125, 0.9), rel=1e-3)  # nose up
    # First order with the 0.15 s time constant: 63 % of the way after 0.15 s (60 ticks).
    assert pitch[59] / pitch[-1] == pytest.approx(1 - math.exp(-1), abs=0.01)
    # The hind legs in swing: their footholds on the pallet count, and the base levels.
    stance[[1, 3]] = False
    for _ in range(400):
        support.update(feet, footholds, stance, 0.03)
    assert abs(support.pitch) < 1e-3


def test_foothold_pitch_is_the_numpy_formula_to_the_bit():
    rng = np.random.default_rng(0)
    for _ in range(200):
        footholds = rng.normal(0, 0.4, (4, 3))
        front, hind = footholds[[0, 2]], footholds[[1, 3]]  # LF, RF; LH, RH
        run = np.linalg.norm(front[:, :2].mean(0) - hind[:, :2].mean(0))
        want = math.atan2(front[:, 2].mean() - hind[:, 2].mean(), max(run, 0.3))
        assert foothold_pitch(footholds, 0.03) == want
        assert foothold_pitch(footholds.tolist(), 0.03) == want


def test_a_reference_keeps_its_values_when_the_planner_moves_on():
    planner = BaseMotionPlanner()
    planner.reset(np.array([0.0, 0.0, 0.5]), 0.0, 0.0)
    feet = np.array([[0.45, 0.3, 0.03], [-0.45, 0.3, 0.03], [0.45, -0.3, 0.03],
                     [-0.45, -0.3, 0.03]])

    def tick(x):
        return planner.update(base_pos=np.array([x, 0.0, 0.5]), yaw=0.0,
                              command=np.array([0.5, 0, 0, 1, 1.4]), gait=TROT, phase=0.0,
                              period_s=0.72, feet=feet, footholds=feet,
                              stance=np.ones(4, bool), com_offset=np.zeros(3),
                              foot_radius_m=0.03)

    first = tick(0.0)
    kept = first.base_pos.copy()
    second = tick(0.1)
    np.testing.assert_array_equal(first.base_pos, kept)
    assert second.base_pos[0] == 0.1 and kept[0] == 0.0  # the trot's reference is where it is
