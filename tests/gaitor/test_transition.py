"""The gait-transition experiment (gaitor.transition): its schedule, one run, and the
monotonicity of the lag."""

import numpy as np
import pytest

from gaitor.transition import (
    TRANSITION_KEYFRAMES,
    lag_monotone,
    run_transition,
    transition_schedule,
)
from gaitor_env.constants import CONTROL_DT_S


def test_transition_schedule_ramps_linearly_between_the_keyframes():
    schedule = transition_schedule()
    assert schedule.times == tuple(k[0] for k in TRANSITION_KEYFRAMES)
    assert schedule.interpolation == "linear"
    # Halfway from (3 s, 0.35 m/s, trot) to (9 s, 0.15 m/s, crawl); then held at the pace.
    for t, vx, gait in ((3.0, 0.35, 1.0), (6.0, 0.25, 0.5), (18.5, 0.1, -1.0),
                        (35.0, 0.35, 1.0)):
        command = schedule.at(t)
        assert command[0] == pytest.approx(vx) and command[3] == pytest.approx(gait)


def test_lag_monotone_accepts_a_steady_move_and_refuses_a_reversal():
    labels = [1.0, 0.5, 0.0, -0.5, -1.0]
    assert lag_monotone({"gait_label": labels, "lf_lh_lag": [0.5, 0.4, 0.25, 0.1, 0.0]})
    # Unwrapped from 0.5, a lag of 0.98 is -0.02 from pace: still monotone.
    assert lag_monotone({"gait_label": labels, "lf_lh_lag": [0.5, 0.35, 0.2, 0.05, 0.98]})
    assert not lag_monotone({"gait_label": labels, "lf_lh_lag": [0.5, 0.25, 0.4, 0.1, 0.0]})
    assert not lag_monotone({"gait_label": labels[:2], "lf_lh_lag": [0.5, 0.4]})  # too few


@pytest.mark.slow
def test_run_transition_records_the_commanded_label_and_the_contacts():
    """Half a second of the expert under a two-keyframe ramp from trot to crawl: one row per
    tick, the label as commanded, no fall."""
    from expert import ExpertController

    keyframes = ((0.0, 0.2, 1.0), (0.5, 0.2, 0.0))
    run = run_transition(ExpertController(gait="trot"), seed=0, keyframes=keyframes)
    ticks = int(round(0.5 / CONTROL_DT_S))
    assert not run.fell and run.seconds == pytest.approx(0.5)
    assert run.contact.shape == (ticks, 4) and run.latent.shape == (ticks, 2)
    np.testing.assert_allclose(run.time, CONTROL_DT_S * np.arange(1, ticks + 1), atol=1e-9)
    np.testing.assert_allclose(run.gait_label, 1.0 - 2.0 * run.time, atol=0.01)
    assert run.contact.all(axis=1).mean() < 0.9  # the feet do step
