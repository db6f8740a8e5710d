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


@pytest.mark.parametrize(("vx", "bound"), [(0.6, 0.1), (-0.6, -0.1), (0.5, 0.2), (0.3, 0.2),
                                           (0.8, 0.0)])
def test_the_speed_bound_stops_the_forward_correction(vx, bound):
    part = VelocityCorrection(gain=1.0, leak_s=10.0, limit_mps=0.2, max_speed_mps=0.7)
    command = np.array([vx, 0.0, 0.0, 1.0, 2.0])
    for _ in range(2_000):  # a robot stalled on a climb: the integral winds up
        out = part.corrected(command, np.array([0.0, -1.0, 0.0]), active=True)
    assert part.integral[0] == pytest.approx(bound, abs=1e-12)
    assert out[0] == pytest.approx(vx + bound, abs=1e-12)
    assert part.integral[1] == 0.2  # the lateral limit alone bounds v_y


def test_the_speed_bound_leaves_the_nominal_trot_bit_for_bit():
    free, bounded = correction(), VelocityCorrection(1.0, 10.0, 0.2, max_speed_mps=0.7)
    rng = np.random.default_rng(0)
    for _ in range(4_000):  # wound up to the 0.2 limit and back, at the 0.5 m/s command
        measured = np.array([rng.uniform(-0.5, 1.0), rng.uniform(-0.3, 0.3), 0.0])
        np.testing.assert_array_equal(free.corrected(COMMAND, measured, True),
                                      bounded.corrected(COMMAND, measured, True))


def test_bad_speed_bound_is_refused():
    with pytest.raises(ValueError, match="max_speed_mps"):
        VelocityCorrection(1.0, 10.0, 0.2, max_speed_mps=0.0)
