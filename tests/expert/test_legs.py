import numpy as np
import pytest

from expert.gait_timing import GaitTiming
from expert.gaits import TROT
from expert.legs import LegStates
from expert.swing import SwingConfig, min_jerk
from gaitor_env.constants import CONTROL_DT_S

FEET = np.array([[0.45, 0.3, 0.03], [-0.45, 0.3, 0.03], [0.45, -0.3, 0.03], [-0.45, -0.3, 0.03]])
NO_CONTACT, ALL_CONTACT = np.zeros(4, dtype=bool), np.ones(4, dtype=bool)


def flat(xy):
    return np.zeros(xy.shape[:-1])


def timing(schedule, period_s=0.5):
    return GaitTiming(gait=TROT, phase=0.0, period_s=period_s, elapsed_s=1.0, start_delay_s=0.4,
                      schedule=np.array(schedule, dtype=bool))


def legs():
    part = LegStates(early_touchdown_progress=0.55, foot_radius_m=0.03, swing=SwingConfig())
    part.reset(FEET)
    return part


def test_reset_puts_every_foot_in_stance_where_it_is():
    part = legs()
    np.testing.assert_array_equal(part.stance, [True] * 4)
    np.testing.assert_array_equal(part.footholds, FEET)
    np.testing.assert_array_equal(part.swing_progress, np.zeros(4))


def test_lift_off_only_where_the_schedule_turns_to_swing():
    part = legs()
    lifted = part.update(timing([False, True, True, False]), NO_CONTACT, FEET + 0.01)
    np.testing.assert_array_equal(lifted, [True, False, False, True])
    np.testing.assert_array_equal(part.swing_start[[0, 3]], FEET[[0, 3]] + 0.01)
    # swing of (1 - duty 0.5) * 0.5 s: one tick is 1 % of it
    np.testing.assert_allclose(part.swing_progress, [0.01, 0, 0, 0.01])
    again = part.update(timing([False, True, True, False]), NO_CONTACT, FEET)
    assert not again.any()  # still scheduled swing: no new lift-off
    np.testing.assert_allclose(part.progress[[0, 3]], [0.02, 0.02])


def test_touchdown_needs_contact_late_enough_in_the_swing():
    part = legs()
    swing = timing([False, True, True, True])
    part.update(swing, NO_CONTACT, FEET)
    for _ in range(53):  # to progress 0.54
        part.update(swing, ALL_CONTACT, FEET)
    assert part.swinging[0]  # a contact before 0.55 does not end the swing
    landed_at = FEET + [0.1, 0.0, 0.0]
    part.update(swing, ALL_CONTACT, landed_at)
    assert not part.swinging[0]
    np.testing.assert_array_equal(part.stance_pos[0], landed_at[0])
    # An early-landed foot stays down while the schedule still says swing.
    assert not part.update(swing, ALL_CONTACT, FEET).any()


def test_waits_for_a_late_foot_before_lifting_another():
    part = legs()
    part.update(timing([False, True, True, True]), NO_CONTACT, FEET)
    part.progress[0] = 0.6  # LF swinging late
    assert part.waits_for_late_foot(np.array([True, False, True, True]))  # LH would lift
    assert not part.waits_for_late_foot(np.array([True, True, True, True]))  # nobody lifts
    part.progress[0] = 0.5  # not late yet
    assert not part.waits_for_late_foot(np.array([True, False, True, True]))


def test_retarget_moves_the_chosen_footholds_and_replans_swing_apexes():
    part = legs()
    part.update(timing([False, True, True, True]), NO_CONTACT, FEET)
    plan = FEET + [0.2, 0.0, 0.0]
    part.retarget(plan, np.array([True, True, False, False]), flat, nominal_height_m=0.085)
    np.testing.assert_array_equal(part.footholds[:2], plan[:2])
    np.testing.assert_array_equal(part.footholds[2:], FEET[2:])
    # swing LF: nominal 8.5 cm above its ends (3 cm) beats clearance 6 cm above ground + radius
    assert part.apex[0] == pytest.approx(0.115)
    assert part.apex[1] == FEET[1, 2]  # stance leg: apex untouched


def test_reference_holds_stance_feet_and_follows_the_swing():
    part = legs()
    part.update(timing([False, True, True, True], period_s=0.5), NO_CONTACT, FEET)
    part.retarget(FEET + [0.2, 0, 0], np.array([True, False, False, False]), flat, 0.085)
    for _ in range(49):  # to progress 0.5: on the apex, half way along
        part.update(timing([False, True, True, True]), NO_CONTACT, FEET)
    moved = FEET + 0.05  # measured feet; stance ones are held where they landed
    pos, vel, acc = part.reference(moved)
    np.testing.assert_array_equal(pos[1:], FEET[1:])
    np.testing.assert_array_equal(vel[1:], 0.0)
    np.testing.assert_array_equal(acc[1:], 0.0)
    assert pos[0, 2] == pytest.approx(0.115)
    span = SwingConfig().travel_end - SwingConfig().travel_start  # 0.75 of the swing
    b, db, _ = min_jerk(np.array([(0.5 - SwingConfig().travel_start) / span]))
    assert pos[0, 0] == pytest.approx(0.45 + 0.2 * b[0]) and 0.55 < pos[0, 0] < 0.57
    assert vel[0, 0] == pytest.approx(0.2 * db[0] / (span * 0.25))  # 0.25 s swing
    assert part.progress[0] == pytest.approx(50 * CONTROL_DT_S / 0.25)
