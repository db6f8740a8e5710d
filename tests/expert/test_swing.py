import numpy as np
import pytest

from expert.swing import SwingConfig, min_jerk, swing_apex, swing_reference

START = np.array([[0.0, 0.3, 0.03]])
TARGET = np.array([[0.2, 0.3, 0.155]])  # a step up onto a 12.5 cm pallet


def test_min_jerk_is_a_smooth_blend():
    b, db, ddb = min_jerk(np.array([0.0, 0.5, 1.0]))
    np.testing.assert_allclose(b, [0, 0.5, 1])
    np.testing.assert_allclose(db[[0, 2]], 0, atol=1e-12)  # at rest at both ends
    np.testing.assert_allclose(ddb[[0, 2]], 0, atol=1e-12)
    assert db[1] == pytest.approx(1.875)  # 30 u^2 (1 - u)^2 at u = 1/2: the peak rate
    assert ddb[1] == pytest.approx(0.0, abs=1e-12)  # the inflection at mid-swing


def test_apex_clears_the_terrain_under_the_path():
    def step(xy):  # a pallet from x = 0.1 on
        return np.where(xy[..., 0] > 0.1, 0.125, 0.0)

    apex = swing_apex(START, TARGET, 0.085, step, 0.03)
    assert apex[0] == pytest.approx(0.155 + 0.085)
    flat = swing_apex(START, START + [0.2, 0, 0], 0.085, lambda xy: np.zeros(xy.shape[:-1]), 0.03)
    assert flat[0] == pytest.approx(0.03 + 0.085)


def test_trajectory_ends_and_continuity():
    cfg = SwingConfig()
    s = np.linspace(0, 1, 2001)
    k = len(s)
    pos, vel, acc = swing_reference(np.repeat(START, k, 0), np.repeat(TARGET, k, 0),
                                    np.full(k, 0.24), s, np.full(k, 0.36), cfg)
    np.testing.assert_allclose(pos[0], START[0], atol=1e-12)
    np.testing.assert_allclose(pos[-1, :2], TARGET[0, :2], atol=1e-12)
    assert pos[-1, 2] == pytest.approx(TARGET[0, 2] - cfg.touchdown_depth_m)
    assert vel[-1, 2] == pytest.approx(-cfg.touchdown_speed_mps)
    assert pos[:, 2].max() == pytest.approx(0.24)
    # Over the pallet edge (x = 0.1, half way) the foot is at the apex, and it is above the
    # pallet top before it gets within 2 cm of the edge: the toe never meets the riser.
    assert pos[np.argmax(pos[:, 0] >= 0.1), 2] == pytest.approx(0.24)
    assert pos[np.argmax(pos[:, 2] >= 0.155 + 0.01), 0] < 0.08
    # Velocity is the derivative of position (no jumps).
    dt = 0.36 / (k - 1)
    np.testing.assert_allclose(np.diff(pos, axis=0) / dt, 0.5 * (vel[1:] + vel[:-1]), atol=2e-3)


def test_late_foot_keeps_descending():
    cfg = SwingConfig()
    pos, vel, _ = swing_reference(START, TARGET, np.array([0.24]), np.array([1.2]),
                                  np.array([0.36]), cfg)
    depth = cfg.touchdown_depth_m + 0.2 * 0.36 * cfg.late_descent_mps
    assert pos[0, 2] == pytest.approx(TARGET[0, 2] - depth)
    assert vel[0, 2] == pytest.approx(-cfg.late_descent_mps)


def test_one_foot_on_floats_is_the_array_formula_to_the_bit():
    """swing_point (floats, one foot) gives what the formulas give on arrays of feet,
    numpy's powers included, rising, falling and late."""
    from expert.swing import quintic_to, swing_point

    cfg = SwingConfig()
    rng = np.random.default_rng(0)
    s = np.concatenate([rng.uniform(0, 1.3, 300), [0.0, cfg.fall_start, 1.0]])
    start, target = rng.normal(0, 0.3, (len(s), 3)), rng.normal(0, 0.3, (len(s), 3))
    apex, duration = rng.uniform(0.1, 0.3, len(s)), rng.uniform(0.2, 0.5, len(s))
    b, db, ddb = min_jerk((s - cfg.travel_start) / (cfg.travel_end - cfg.travel_start))
    rate = (cfg.travel_end - cfg.travel_start) * duration
    rising = s < cfg.fall_start
    z = quintic_to(np.where(rising, s / cfg.rise_end, (s - cfg.fall_start) / (1 - cfg.fall_start)),
                   np.where(rising, start[:, 2], apex),
                   np.where(rising, apex, target[:, 2] - cfg.touchdown_depth_m),
                   np.where(rising, 0.0, -cfg.touchdown_speed_mps),
                   np.where(rising, cfg.rise_end, 1 - cfg.fall_start) * duration)
    for k in np.flatnonzero(s <= 1.0):
        pos, vel, acc = swing_point(start[k].tolist(), target[k].tolist(), float(apex[k]),
                                    float(s[k]), float(duration[k]), cfg)
        delta = target[k, :2] - start[k, :2]
        assert pos == [*(start[k, :2] + delta * b[k]).tolist(), z[0][k]]
        assert vel == [*(delta * (db[k] / rate[k])).tolist(), z[1][k]]
        assert acc == [*(delta * (ddb[k] / rate[k] ** 2)).tolist(), z[2][k]]
    many = swing_reference(start, target, apex, s, duration, cfg)
    for k in range(len(s)):
        one = swing_point(start[k].tolist(), target[k].tolist(), float(apex[k]), float(s[k]),
                          float(duration[k]), cfg)
        for got, want in zip(one, many, strict=True):
            assert got == want[k].tolist()
