"""The gait clock that follows the predicted contacts (gaitor.gait_clock)."""

import numpy as np
import pytest

from gaitor.gait_clock import ContactSyncedClock
from gaitor_env.constants import CONTROL_DT_S as DT

CADENCE_HZ = 1.25


def loaded_after(ticks_to_touchdown, horizon=20):
    """(horizon, 4) predicted stance: a leg with a number lands after that many ticks (in
    swing until then), a leg with None stays in stance."""
    loaded = np.ones((horizon, 4), dtype=bool)
    for leg, n in enumerate(ticks_to_touchdown):
        if n is not None:
            loaded[:n, leg] = False
    return loaded


def test_a_landing_leg_puts_the_clock_at_its_touchdown_phase_less_the_ticks_to_it():
    clock = ContactSyncedClock()
    # Trot: LF touches down at phase 0. Loaded from row 9 on, it lands in 10 ticks.
    clock.sync(loaded_after([9, None, None, None]), 1.0, CADENCE_HZ)
    assert clock.phi == pytest.approx(1.0 - 10 * CADENCE_HZ * DT)  # 0.96875
    # LH (touchdown at 0.5 in trot) landing in 2 ticks
    clock.sync(loaded_after([None, 1, None, None]), 1.0, CADENCE_HZ)
    assert clock.phi == pytest.approx(0.5 - 2 * CADENCE_HZ * DT)


def test_the_landing_legs_are_averaged_on_the_circle():
    clock = ContactSyncedClock()
    # LF and RH (both at phase 0 in trot) landing in 4 and 16 ticks: the mean of the implied
    # phases -0.0125 and -0.05, across the wrap at 0.
    clock.sync(loaded_after([3, None, None, 15]), 1.0, CADENCE_HZ)
    assert clock.phi == pytest.approx(1.0 - 10 * CADENCE_HZ * DT, abs=1e-4)
    # Crawl (label 0): LH touches down at 0.78.
    clock.sync(loaded_after([None, 1, None, None]), 0.0, CADENCE_HZ)
    assert clock.phi == pytest.approx(0.78 - 2 * CADENCE_HZ * DT)


def test_without_a_landing_leg_the_clock_runs_on_and_reset_restarts_it():
    clock = ContactSyncedClock()
    clock.phi = 0.3
    swinging_on = loaded_after([None, None, None, None])
    swinging_on[:, 0] = False  # LF in swing beyond the horizon: no touchdown predicted
    clock.sync(swinging_on, 1.0, CADENCE_HZ)
    assert clock.phi == 0.3
    clock.advance(CADENCE_HZ, DT)
    assert clock.phi == pytest.approx(0.3 + CADENCE_HZ * DT)
    clock.phi = 0.999
    clock.advance(CADENCE_HZ, DT)
    assert clock.phi == pytest.approx(0.999 + CADENCE_HZ * DT - 1.0)
    clock.reset()
    assert clock.phi == 0.0
