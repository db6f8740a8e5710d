import numpy as np
import pytest

from expert.terrain_signal import TerrainFilter, TerrainFilterConfig, control_pitch


def test_control_pitch_is_the_diagonal_differences():
    # LEGS order LF, LH, RF, RH: front feet up on a 10 cm pallet.
    np.testing.assert_allclose(control_pitch(np.array([0.1, 0.0, 0.1, 0.0])), [0.1, 0.1])
    np.testing.assert_allclose(control_pitch(np.array([[0.1, 0.02, 0.05, 0.0]])), [[0.1, 0.03]])


def test_filter_step_response_rises_at_the_swing_apex_with_damping_half():
    config = TerrainFilterConfig()
    step = np.ones((400, 1))
    step[0] = 0.0
    out = TerrainFilter(config, channels=1).run(step)[:, 0]
    t = np.arange(400) * config.dt_s
    assert t[np.argmax(out >= 1.0)] == pytest.approx(config.rise_time_s, abs=config.dt_s)
    # Damping 0.5: overshoot exp(-pi z / sqrt(1 - z^2)) = 16.3 %.
    assert out.max() == pytest.approx(1.163, abs=0.005)
    assert out[-1] == pytest.approx(1.0, abs=0.01)
