"""Property-based tests of gaitor_env/commands.py: commands and schedules of any length, times
and entries within the documented limits."""

import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gaitor_env.commands import (
    COMMAND_HIGH,
    COMMAND_KEYS,
    COMMAND_LOW,
    Command,
    CommandSchedule,
    default_cadence,
)

INTERPOLATION = st.sampled_from(["hold", "linear"])
FRACTION = st.floats(0.0, 1.0, exclude_max=True)


@st.composite
def commands(draw):
    entries = {key: draw(st.floats(float(lo), float(hi)))
               for key, lo, hi in zip(COMMAND_KEYS, COMMAND_LOW, COMMAND_HIGH, strict=True)}
    if draw(st.booleans()):
        entries["cadence"] = None  # the gait's default
    return Command(**entries)


@st.composite
def schedules(draw, interpolation=INTERPOLATION):
    cmds = draw(st.lists(commands(), min_size=1, max_size=5))
    gaps = draw(st.lists(st.floats(1e-3, 20.0), min_size=len(cmds) - 1,
                         max_size=len(cmds) - 1))
    times = np.concatenate([[0.0], np.cumsum(gaps)]).tolist()
    return CommandSchedule(times=tuple(times), commands=tuple(cmds),
                           interpolation=draw(interpolation))


def table(schedule):
    return np.stack([c.as_array() for c in schedule.commands])


@given(commands())
def test_a_command_round_trips_through_its_dict_and_json(cmd):
    assert Command.from_dict(cmd.to_dict()) == cmd
    assert Command.from_dict(json.loads(json.dumps(cmd.to_dict()))) == cmd
    np.testing.assert_array_equal(cmd.as_array(), [cmd.to_dict()[k] for k in COMMAND_KEYS])
    assert np.all(COMMAND_LOW <= cmd.as_array()) and np.all(cmd.as_array() <= COMMAND_HIGH)


@given(st.floats(-1.0, 1.0))
def test_the_default_cadence_is_piecewise_linear_between_the_gaits(gait):
    pace, crawl, trot = default_cadence(-1.0), default_cadence(0.0), default_cadence(1.0)
    expected = crawl + gait * (trot - crawl) if gait >= 0 else crawl - gait * (pace - crawl)
    assert Command(gait=gait).cadence == pytest.approx(expected, abs=1e-12)


@given(schedules())
def test_the_schedule_is_each_keyframe_at_its_start_time(schedule):
    np.testing.assert_array_equal(np.stack([schedule.at(t) for t in schedule.times]),
                                  table(schedule))
    np.testing.assert_array_equal(schedule.at(schedule.times[-1] + 1e3), table(schedule)[-1])


@given(schedules(st.just("hold")), FRACTION)
def test_a_held_keyframe_lasts_until_the_next(schedule, fraction):
    for k, (start, end) in enumerate(zip(schedule.times, schedule.times[1:], strict=False)):
        t = start + fraction * (end - start)
        if t < end:  # fraction * gap may round up to the next start
            np.testing.assert_array_equal(schedule.at(t), table(schedule)[k])


@given(schedules(st.just("linear")), FRACTION, FRACTION)
def test_a_linear_schedule_ramps_between_neighbours_monotonically(schedule, f1, f2):
    rows = table(schedule)
    f1, f2 = sorted((f1, f2))
    for k, (start, end) in enumerate(zip(schedule.times, schedule.times[1:], strict=False)):
        a, b = rows[k], rows[k + 1]
        t1, t2 = start + f1 * (end - start), start + f2 * (end - start)
        v1, v2 = schedule.at(t1), schedule.at(t2)
        w = (t1 - start) / (end - start)
        np.testing.assert_allclose(v1, a + w * (b - a), atol=1e-9)  # the straight line
        low, high = np.minimum(a, b), np.maximum(a, b)
        assert np.all(low - 1e-12 <= v1) and np.all(v1 <= high + 1e-12)  # between neighbours
        assert np.all((v2 - v1) * (b - a) >= -1e-12)  # moving from a towards b, never back
    np.testing.assert_allclose(schedule.at(schedule.times[-1] - 1e-9), rows[-1], atol=1e-5)


@given(schedules(), st.floats(0.0, 200.0))
def test_every_entry_stays_within_the_command_limits_at_any_time(schedule, t):
    value = schedule.at(t)
    assert value.shape == (5,)
    assert -1.0 <= value[COMMAND_KEYS.index("gait")] <= 1.0  # the gait label
    assert np.all(COMMAND_LOW <= value) and np.all(value <= COMMAND_HIGH)  # the observation Box


@given(schedules(st.just("hold")))
def test_a_schedule_from_its_dicts_or_json_equals_the_one_from_objects(schedule):
    entries = schedule.to_list()
    assert [e["t"] for e in entries] == list(schedule.times)
    assert CommandSchedule.coerce(entries) == schedule
    assert CommandSchedule.coerce(json.loads(json.dumps(entries))) == schedule
    if len(schedule.commands) == 1:
        assert CommandSchedule.coerce(schedule.commands[0]) == schedule
        assert CommandSchedule.coerce(schedule.commands[0].to_dict()) == schedule


@given(schedules(), st.integers(0, 4), st.floats(0.0, 1.0))
def test_start_times_that_do_not_increase_are_refused(schedule, k, back):
    times = list(schedule.times)
    if len(times) < 2:
        times.append(0.0)  # a second command at t=0, no later than the first
        cmds = schedule.commands * 2
    else:
        k = 1 + k % (len(times) - 1)
        times[k] = times[k - 1] - back * times[k - 1]  # at or before the previous start
        cmds = schedule.commands
    with pytest.raises(ValueError, match="increase"):
        CommandSchedule(times=tuple(times), commands=cmds)



def test_before_the_first_start_a_linear_schedule_gives_its_first_keyframe():
    schedule = CommandSchedule(times=(0.0, 1.0), commands=(Command(gait=1.0), Command(gait=-1.0)),
                               interpolation="linear")
    np.testing.assert_array_equal(schedule.at(-0.5), Command(gait=1.0).as_array())
