import numpy as np
import pytest

from gaitor_env import metrics
from gaitor_env.constants import CONTROL_DT_S


def gait_contacts(offsets, duty, cycles=6, ticks_per_cycle=288):
    phase = (np.arange(cycles * ticks_per_cycle) / ticks_per_cycle)[:, None]
    return (np.mod(phase - np.asarray(offsets), 1.0) < duty).astype(int)


def test_phase_lags_and_duty_factors_of_synthetic_gaits():
    trot = gait_contacts([0.0, 0.5, 0.5, 0.0], 0.5)
    np.testing.assert_allclose(metrics.phase_lags(trot), [0, 0.5, 0.5, 0], atol=0.01)
    np.testing.assert_allclose(metrics.duty_factors(trot), 0.5, atol=0.01)
    pace = gait_contacts([0.0, 0.0, 0.5, 0.5], 0.5)
    lags = metrics.phase_lags(pace)
    assert min(lags[1], 1 - lags[1]) < 0.01 and lags[2] == pytest.approx(0.5, abs=0.01)
    crawl = gait_contacts([0.0, 0.75, 0.5, 0.25], 0.8)
    assert metrics.phase_lags(crawl)[1] == pytest.approx(0.75, abs=0.01)


def test_swing_statistics_measure_apex_and_travel():
    t = np.linspace(0, 1, 401)
    contact = np.ones((401, 4), dtype=int)
    contact[100:244, 0] = 0  # one 0.36 s swing of LF
    foot_world = np.zeros((401, 4, 3))
    foot_world[100:244, 0, 2] = 0.085 * np.sin(np.linspace(0, np.pi, 144))
    foot_base = np.zeros((401, 4, 3))
    foot_base[:, 0, 0] = np.clip((t - 0.25) / 0.36, 0, 1) * 0.12
    heights, lengths = metrics.swing_statistics(foot_world, foot_base, contact)
    assert heights == pytest.approx([0.085], abs=1e-3)
    assert lengths == pytest.approx([0.12], abs=2e-3)


def test_tracking_rmse_over_windows():
    planned = np.zeros((4000, 12))
    commanded = np.full((4000, 12), 0.02)
    assert metrics.tracking_rmse(planned, commanded) == pytest.approx(0.02)
    commanded[400:] = 0.0
    assert metrics.tracking_rmse(planned, commanded) == pytest.approx(0.0)


def test_height_bins():
    assert metrics.height_bin(0.0) == "flat"
    assert metrics.height_bin(0.04) == "0-5 cm"
    assert metrics.height_bin(0.10) == "5-10 cm"
    assert metrics.height_bin(0.125) == "10-12.5 cm"


def test_transition_lags_are_taken_within_each_pass_of_a_label():
    from gaitor.transition import TransitionRun, by_gait_label

    # One steady crawl; the label leaves 0 for 1750 ticks (not a whole number of cycles) and
    # comes back. Splicing the two passes at 0 together would put a phase jump in the crawl.
    contact = gait_contacts([0.0, 0.75, 0.5, 0.25], 0.8, cycles=12, ticks_per_cycle=400)
    label = np.zeros(len(contact))
    label[1600:3350] = 1.0
    t = np.arange(len(label)) * CONTROL_DT_S
    table = by_gait_label(TransitionRun(0, False, t[-1], t, label, contact, np.zeros((len(t), 2))))
    lags = dict(zip(table["gait_label"], table["lf_lh_lag"], strict=True))
    assert lags[0.0] == pytest.approx(0.75, abs=0.01) and lags[1.0] == pytest.approx(0.75, abs=0.01)
