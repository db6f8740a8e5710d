"""The state-history ring and the terrain history (gaitor.history)."""

import numpy as np

from expert.terrain_signal import TerrainFilter, TerrainFilterConfig, control_pitch
from gaitor.data import WindowConfig
from gaitor.history import StateHistory, TerrainHistory, standardize
from gaitor.state import INSTANT_DIM, STATE_DIM, relative_pose
from gaitor_env.rotations import so3_exp

WINDOW = WindowConfig(history=5, history_stride=3, terrain_history=4)  # 13 ticks held


def stats(dim, rng):
    return rng.standard_normal(dim).astype(np.float32), rng.uniform(0.5, 2.0, dim).astype(
        np.float32)


def random_tick(rng):
    return (rng.standard_normal(INSTANT_DIM).astype(np.float32), rng.standard_normal(3),
            so3_exp(0.3 * rng.standard_normal(3)))


def test_standardize_is_float32_and_uses_both_statistics():
    out = standardize(np.array([3.0, -1.0]), (np.array([1.0, 1.0]), np.array([2.0, 4.0])))
    assert out.dtype == np.float32 and out.tolist() == [1.0, -0.5]


def test_ring_gives_the_last_ticks_oldest_first():
    """After more ticks than the ring holds, the encoder's input is every stride-th of the last
    lookback + 1 ticks, oldest first, with the pose relative to the oldest."""
    rng = np.random.default_rng(1)
    encoder_stats = stats(STATE_DIM, rng)
    history = StateHistory(WINDOW, encoder_stats)
    history.reset(*random_tick(rng))
    assert history.length == 13 and history.pos.shape == (13, 3)
    pushed = [random_tick(rng) for _ in range(13 + 5)]
    for tick in pushed:
        history.push(*tick)
    kept = pushed[-13:][::3]
    assert len(kept) == 5
    instant, pos, rot = (np.array([t[i] for t in kept]) for i in range(3))
    pose = relative_pose(pos, rot, pos[0], rot[0]).astype(np.float32)
    expected = standardize(np.concatenate([instant, pose], axis=-1), encoder_stats).reshape(-1)
    out = history.encoder_input()
    assert out.shape == (5 * STATE_DIM,) and out.dtype == np.float32
    np.testing.assert_allclose(out, expected, rtol=1e-6, atol=1e-6)


def test_reset_repeats_the_first_tick():
    rng = np.random.default_rng(2)
    history = StateHistory(WINDOW, (np.zeros(STATE_DIM, np.float32),
                                    np.ones(STATE_DIM, np.float32)))
    instant, pos, rot = random_tick(rng)
    history.reset(instant, pos, rot)
    rows = history.encoder_input().reshape(5, STATE_DIM)
    np.testing.assert_array_equal(rows[:, :INSTANT_DIM], np.tile(instant, (5, 1)))
    np.testing.assert_allclose(rows[:, INSTANT_DIM:], 0.0, atol=1e-7)  # no motion yet
    history.push(*random_tick(rng))
    assert history.oldest == 1


def test_terrain_history_filters_the_control_pitch_and_keeps_the_last_samples():
    config = TerrainFilterConfig()
    terrain = TerrainHistory(4, config, (np.zeros(2, np.float32), np.full(2, 0.5, np.float32)))
    reference = TerrainFilter(config)
    grounds = [np.array([0.1, 0.0, 0.1, 0.0]) * k for k in range(6)]  # front rising
    out = [terrain.step(g) for g in grounds]
    expected = [reference.step(control_pitch(g)) for g in grounds]
    np.testing.assert_array_equal(out, expected)
    assert np.abs(expected[-1]).max() > 0  # the pitch got through the filter
    np.testing.assert_allclose(terrain.samples, np.array(expected[-4:], dtype=np.float32))
    np.testing.assert_allclose(terrain.encoder_input(),
                               2 * np.array(expected[-4:], dtype=np.float32).reshape(1, -1))
    terrain.reset()
    first = terrain.step(grounds[3])
    np.testing.assert_array_equal(first, TerrainFilter(config).step(control_pitch(grounds[3])))
    np.testing.assert_array_equal(terrain.samples, np.tile(first.astype(np.float32), (4, 1)))
