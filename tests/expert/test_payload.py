import math

import numpy as np
import pytest

from expert.payload import PayloadConfig, PayloadEstimator
from gaitor_env.constants import CONTROL_DT_S, GRAVITY_MPS2

MODEL_KG = 50.0


def forces(total_z_n):
    """(4, 3) [N] feet forces whose vertical parts sum to ``total_z_n`` (two feet down)."""
    f = np.zeros((4, 3))
    f[[0, 3], 2] = total_z_n / 2
    f[[0, 3], 0] = 15.0  # tangential forces do not count
    return f


def run(estimator, payload_kg, seconds, ripple_n=150.0, stride_hz=2.8):
    for k in range(int(round(seconds / CONTROL_DT_S))):
        t = k * CONTROL_DT_S
        weight = (MODEL_KG + payload_kg) * GRAVITY_MPS2
        estimator.update(forces(weight + ripple_n * math.sin(2 * math.pi * stride_hz * t)))


@pytest.mark.parametrize("payload_kg", [5.0, 10.0, -5.0])
def test_estimate_converges_on_a_simulated_payload_through_the_trot_ripple(payload_kg):
    est = PayloadEstimator(PayloadConfig(), MODEL_KG)
    assert est.payload_kg == pytest.approx(0.0)
    run(est, payload_kg, 1.0)  # one time constant: about 63 % of the way
    assert 0.5 * abs(payload_kg) < abs(est.payload_kg) < 0.75 * abs(payload_kg)
    run(est, payload_kg, 4.0)
    assert est.payload_kg == pytest.approx(payload_kg, abs=0.3)
    est.reset()
    assert est.payload_kg == pytest.approx(0.0)


def test_feedforward_counts_from_the_deadband_edge():
    est = PayloadEstimator(PayloadConfig(enabled=True, deadband_kg=2.0), MODEL_KG)
    run(est, 1.5, 8.0, ripple_n=0.0)
    assert est.payload_kg == pytest.approx(1.5, abs=1e-3) and est.vertical_feedforward() == 0.0
    run(est, 5.0, 12.0, ripple_n=0.0)
    assert est.vertical_feedforward() == pytest.approx(GRAVITY_MPS2 * 3.0 / MODEL_KG, rel=1e-3)
    run(est, -5.0, 16.0, ripple_n=0.0)
    assert est.vertical_feedforward() == pytest.approx(-GRAVITY_MPS2 * 3.0 / MODEL_KG, rel=1e-3)
    off = PayloadEstimator(PayloadConfig(enabled=False), MODEL_KG)
    run(off, 10.0, 8.0, ripple_n=0.0)
    assert off.payload_kg == pytest.approx(10.0, abs=0.01) and off.vertical_feedforward() == 0.0


def test_estimate_is_clipped():
    est = PayloadEstimator(PayloadConfig(max_payload_kg=8.0), MODEL_KG)
    run(est, 30.0, 10.0, ripple_n=0.0)
    assert est.payload_kg == 8.0


def test_bad_input_says_what_was_expected():
    with pytest.raises(ValueError, match="time_constant_s"):
        PayloadConfig(time_constant_s=0.0)
    with pytest.raises(ValueError, match="deadband_kg"):
        PayloadConfig(deadband_kg=30.0)
    with pytest.raises(ValueError, match="model_mass_kg"):
        PayloadEstimator(PayloadConfig(), 0.0)
    with pytest.raises(ValueError, match=r"\(4, 3\)"):
        PayloadEstimator(PayloadConfig(), MODEL_KG).update(np.zeros(4))
