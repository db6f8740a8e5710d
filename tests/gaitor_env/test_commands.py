import numpy as np
import pytest

from gaitor_env.commands import Command, CommandSchedule, default_cadence, random_command


def test_command_dict_and_default_cadence():
    cmd = Command.from_dict({"vx": 0.5, "gait": 1})
    assert cmd.cadence == pytest.approx(1 / 0.72)
    np.testing.assert_allclose(cmd.as_array(), [0.5, 0, 0, 1, 1 / 0.72])
    assert default_cadence(0.0) == pytest.approx(0.5)  # the crawl's 2 s cycle
    assert default_cadence(-1.0) == pytest.approx(2.5)  # the pace's 0.4 s cycle
    assert default_cadence(0.5) == pytest.approx((0.5 + 1 / 0.72) / 2)


def test_random_commands_trot_or_crawl_within_the_gait_ranges():
    rng = np.random.default_rng(3)
    commands = [random_command(rng) for _ in range(400)]
    trot = np.array([c.vx for c in commands if c.gait == 1.0])
    crawl = np.array([c.vx for c in commands if c.gait == 0.0])
    assert len(trot) + len(crawl) == 400 and 150 < len(trot) < 250
    assert 0.3 <= trot.min() and trot.max() <= 0.6 and 0.1 <= crawl.min() and crawl.max() <= 0.2
    assert all(c.vy == 0.0 and c.yaw_rate == 0.0 for c in commands)


@pytest.mark.parametrize("bad, match", [({"speed": 1.0}, "unknown command key"),
                                        ({"gait": 2.0}, "gait"),
                                        ({"vx": float("nan")}, "vx"),
                                        ({"cadence": 0.0}, "cadence")])
def test_bad_commands_are_rejected(bad, match):
    with pytest.raises(ValueError, match=match):
        Command.from_dict(bad)


def test_schedule_holds_each_command_until_the_next():
    sched = CommandSchedule.coerce([{"t": 0, "vx": 0.5, "gait": 1},
                                    {"t": 2.0, "vx": 0.1, "gait": 0}])
    assert sched.at(1.99)[0] == 0.5 and sched.at(2.0)[3] == 0.0 and sched.at(100)[0] == 0.1
    with pytest.raises(ValueError, match="t=0"):
        CommandSchedule.coerce([{"t": 1.0}])
    with pytest.raises(ValueError, match="increase"):
        CommandSchedule.coerce([{"t": 0}, {"t": 3.0}, {"t": 2.0}])
    with pytest.raises(ValueError, match="start time"):
        CommandSchedule.coerce([{"vx": 0.1}])
    with pytest.raises(ValueError, match="interpolation must be one of"):
        CommandSchedule(times=(0.0,), commands=(Command(),), interpolation="cubic")


def test_linear_schedule_ramps_the_gait_label():
    sched = CommandSchedule(times=(0, 10), commands=(Command(gait=1.0), Command(gait=-1.0)),
                            interpolation="linear")
    assert sched.at(5.0)[3] == pytest.approx(0.0)
    assert sched.at(2.5)[3] == pytest.approx(0.5)
    assert sched.at(20.0)[3] == pytest.approx(-1.0)
