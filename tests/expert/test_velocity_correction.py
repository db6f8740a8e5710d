import numpy as np
import pytest

from expert.velocity_correction import VelocityCorrection
from gaitor_env.constants import CONTROL_DT_S

COMMAND = np.array([0.5, 0.0, 0.1, 1.0, 2.0])  # v_x, v_y, yaw rate, gait label, cadence


def correction():
    return VelocityCorrection(gain=1.0, leak_s=10.0, limit_mps=0.2)


def test_inactive_leaves_the_command_and_the_integral_alone():
    part = correction()
    out = part.corrected(COMMAND, np.array([0.0, 0.3, 0.0]), active=False)
    assert out is COMMAND
    np.testing.assert_array_equal(part.integral, [0.0, 0.0])


def test_one_tick_integrates_the_error_into_vx_vy_only():
    part = correction()
    out = part.corrected(COMMAND, np.array([0.3, 0.1, 9.0]), active=True)
    # error (0.2, -0.1) times the gain over one tick
    np.testing.assert_allclose(part.integral, [0.2 * CONTROL_DT_S, -0.1 * CONTROL_DT_S])
    np.testing.assert_allclose(out, [0.5 + 0.0005, -0.00025, 0.1, 1.0, 2.0])
    np.testing.assert_array_equal(COMMAND, [0.5, 0.0, 0.1, 1.0, 2.0])  # input untouched


def test_leak_sets_the_steady_state_and_the_limit_bounds_it():
    part = correction()
    for _ in range(40_000):  # 100 s, ten leak time constants
        part.corrected(COMMAND, np.array([0.49, 0.0, 0.0]), active=True)
    # fixed point: gain * error * leak = 1 * 0.01 * 10
    assert part.integral[0] == pytest.approx(0.1, abs=1e-5)
    for _ in range(2_000):
        part.corrected(COMMAND, np.array([-1.0, 2.0, 0.0]), active=True)
    np.testing.assert_array_equal(part.integral, [0.2, -0.2])
    part.reset()
    np.testing.assert_array_equal(part.integral, [0.0, 0.0])
