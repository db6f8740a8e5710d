import numpy as np
import pytest

from expert.gaits import (
    CRAWL,
    GAITS,
    PACE,
    TROT,
    Gait,
    GaitClock,
    blended,
    gait_by_name,
    nearest_gait,
)
from gaitor_env.constants import CONTROL_DT_S
from gaitor_env.gaits import GAIT_TABLE


def test_trot_moves_diagonal_pairs_together():
    for phi in np.linspace(0, 1, 37, endpoint=False):
        stance = TROT.in_stance(phi)  # LF, LH, RF, RH
        assert stance[0] == stance[3] and stance[1] == stance[2] and stance[0] != stance[1]


def test_pace_moves_lateral_pairs_together():
    for phi in np.linspace(0, 1, 37, endpoint=False):
        stance = PACE.in_stance(phi)
        assert stance[0] == stance[1] and stance[2] == stance[3] and stance[0] != stance[2]


def test_crawl_lifts_one_leg_at_a_time_in_lateral_sequence():
    phis = np.linspace(0, 1, 400, endpoint=False)
    swings = np.array([~CRAWL.in_stance(p) for p in phis])
    assert swings.sum(axis=1).max() == 1
    assert swings.mean(axis=0) == pytest.approx(np.full(4, 0.2), abs=0.005)
    order = [int(np.flatnonzero(row)[0]) for row, prev in zip(swings[1:], swings[:-1], strict=True)
             if row.any() and not (row == prev).all()]
    # Swing order LF, RH, RF, LH (legs 0, 3, 2, 1), repeating.
    assert order[:4] == [3, 2, 1, 0] or order[:4] == [0, 3, 2, 1] or order[:4] == [2, 1, 0, 3] \
        or order[:4] == [1, 0, 3, 2]


def test_phase_lags_to_lf_follow_the_paper():
    lag = lambda gait: (gait.offsets[1] - gait.offsets[0]) % 1.0  # noqa: E731  LF-LH
    assert lag(TROT) == 0.5 and lag(PACE) == 0.0 and 0.7 < lag(CRAWL) < 0.8


def test_timing_helpers():
    # Trot, LH (offset 0.5) at phi = 0.3: its leg phase is 0.8, in swing, touchdown in 0.2.
    assert TROT.swing_progress(0.3)[1] == pytest.approx(0.6)
    assert TROT.time_to_touchdown(0.3, 1.0)[1] == pytest.approx(0.2)
    assert TROT.time_to_liftoff(0.3, 1.0)[0] == pytest.approx(0.2)
    clock = GaitClock()
    for _ in range(100):
        clock.advance(1.25, CONTROL_DT_S)  # 100 ticks at 400 Hz
    assert clock.phi == pytest.approx(0.3125)


def test_lookup_and_validation():
    assert gait_by_name("crawl") is CRAWL
    assert nearest_gait(0.7) is TROT and nearest_gait(-0.6) is PACE
    with pytest.raises(ValueError, match="unknown gait"):
        gait_by_name("gallop")
    with pytest.raises(ValueError, match="duty_factor"):
        Gait("x", 0.0, 1.2, (0, 0, 0, 0), 0.5, 0.08)


def test_schedules_are_labelled_as_in_the_gait_table():
    assert tuple(GAITS) == tuple(GAIT_TABLE)
    assert [g.label for g in (TROT, CRAWL, PACE)] == [1.0, 0.0, -1.0]
    assert all(g.label == GAIT_TABLE[name].label for name, g in GAITS.items())
    assert blended(0.5, "duty_factor") == pytest.approx(0.65)  # halfway trot (0.5) - crawl (0.8)


@pytest.mark.parametrize("gait", [TROT, CRAWL, PACE])
def test_the_float_lists_are_the_arrays_to_the_bit(gait):
    """The per-tick planners' float lists give numpy's array formulas exactly."""
    for phi in np.random.default_rng(0).uniform(0, 1, 200):
        phases = np.mod(phi - np.asarray(gait.offsets), 1.0)
        assert gait.leg_phase_list(phi) == phases.tolist()
        np.testing.assert_array_equal(gait.leg_phases(phi), phases)
        np.testing.assert_array_equal(gait.in_stance(phi), phases < gait.duty_factor)
        np.testing.assert_array_equal(gait.time_to_touchdown(phi, 0.72), (1.0 - phases) * 0.72)
        liftoff = np.mod(gait.duty_factor - phases, 1.0) * 0.72
        np.testing.assert_array_equal(gait.time_to_liftoff(phi, 0.72), liftoff)
        assert gait.time_to_liftoff_list(phi, 0.72) == liftoff.tolist()
