import numpy as np
import pytest

from expert.gait_timing import CadenceSchedule, GaitTimer, GaitTiming
from expert.gaits import CRAWL, PACE, TROT
from gaitor_env.constants import CONTROL_DT_S

CADENCE_HZ = 2.0  # period 0.5 s


def never(schedule):
    return False


def always(schedule):
    return True


def test_stands_through_the_start_delay_then_advances_by_the_cadence():
    timer = GaitTimer(start_delay_s=0.1, max_wait_s=0.2)
    timer.reset(TROT)
    first = timer.advance(CADENCE_HZ, never)
    assert first.standing and first.phase == 0.0 and first.schedule.all()
    assert first.start_progress == pytest.approx(0.025)
    assert first.period_s == 0.5 and first.swing_duration_s == 0.25
    assert not timer.stepping
    timings = [timer.advance(CADENCE_HZ, never) for _ in range(60)]
    standing = [first.standing] + [t.standing for t in timings]
    count = sum(standing)  # 0.1 s of 2.5 ms ticks (the sum of the ticks decides the last)
    assert count in (39, 40) and all(standing[:count]) and not any(standing[count:])
    assert timer.stepping
    stepping = [t for t in timings if not t.standing]
    assert stepping[0].phase == pytest.approx(CADENCE_HZ * CONTROL_DT_S)
    assert stepping[-1].phase == pytest.approx(len(stepping) * CADENCE_HZ * CONTROL_DT_S)
    assert stepping[0].start_progress is None
    np.testing.assert_array_equal(stepping[-1].schedule, TROT.in_stance(stepping[-1].phase))


def test_clock_waits_for_a_late_foot_at_most_max_wait():
    timer = GaitTimer(start_delay_s=0.0, max_wait_s=0.05)
    timer.reset(CRAWL)
    phases = [timer.advance(CADENCE_HZ, always).phase for _ in range(45)]
    held = np.diff([0.0] + phases) == 0
    # it holds 20 ticks (0.05 s), advances once, holds again
    assert held[:20].all() and not held[20] and held[21:41].all() and not held[41]
    assert phases[-1] == pytest.approx(2 * CADENCE_HZ * CONTROL_DT_S)
    timer.reset(TROT)
    assert timer.advance(CADENCE_HZ, never).phase == pytest.approx(0.005)


def test_the_clock_asks_about_next_ticks_schedule():
    timer = GaitTimer(start_delay_s=0.0, max_wait_s=0.2)
    timer.reset(TROT)
    timer.clock.phi = 0.499
    asked = []
    timer.advance(CADENCE_HZ, lambda schedule: asked.append(schedule) or False)
    np.testing.assert_array_equal(asked[0], TROT.in_stance(0.504))


def test_time_to_liftoff_while_standing_starts_the_first_swings_at_the_delay_end():
    timing = GaitTiming(gait=TROT, phase=0.0, period_s=0.5, elapsed_s=0.3, start_delay_s=0.4,
                        schedule=np.ones(4, dtype=bool))
    # TROT at phase 0: LH and RF swing first; LF and RH half a period plus a second later
    np.testing.assert_allclose(timing.time_to_liftoff(), [1.25, 0.1, 0.1, 1.25])
    stepping = GaitTiming(gait=TROT, phase=0.1, period_s=0.5, elapsed_s=0.5,
                          start_delay_s=0.4, schedule=TROT.in_stance(0.1))
    np.testing.assert_allclose(stepping.time_to_liftoff(), [0.2, 0.45, 0.45, 0.2])


def _command(vx, vy=0.0, cadence=1 / 0.72):
    return np.array([vx, vy, 0.0, 1.0, cadence])


@pytest.mark.parametrize(("speed", "period_s"), [(0.1, 0.6), (0.3, 0.6), (0.45, 0.69),
                                                 (0.5, 0.72), (0.6, 0.72)])
def test_cadence_schedule_shortens_the_trot_cycle_below_half_a_metre_per_second(speed, period_s):
    assert 1.0 / CadenceSchedule().cadence_hz(TROT, _command(speed)) == pytest.approx(period_s)


def test_cadence_schedule_keeps_the_commanded_cadence_bit_for_bit_where_it_is_one():
    schedule = CadenceSchedule()
    for cadence in (1 / 0.72, 2.0):
        assert schedule.cadence_hz(TROT, _command(0.5, cadence=cadence)) == cadence
        assert schedule.cadence_hz(TROT, _command(0.6, cadence=cadence)) == cadence
        assert schedule.cadence_hz(CRAWL, _command(0.1, cadence=cadence)) == cadence
        assert schedule.cadence_hz(PACE, _command(0.1, cadence=cadence)) == cadence
    # the commanded cadence scales the schedule; the planar speed counts (0.3 forward, 0.4 side)
    assert schedule.cadence_hz(TROT, _command(0.3, cadence=2.0)) == pytest.approx(2.4)
    assert schedule.cadence_hz(TROT, _command(0.3, 0.4)) == 1 / 0.72


def test_cadence_schedule_refuses_bad_points():
    with pytest.raises(ValueError, match="one period factor per speed"):
        CadenceSchedule(speeds_mps=(0.3, 0.5), period_factors=(1.0,))
    with pytest.raises(ValueError, match="increasing"):
        CadenceSchedule(speeds_mps=(0.5, 0.3))
    with pytest.raises(ValueError, match="period_factors"):
        CadenceSchedule(period_factors=(0.1, 1.0))
