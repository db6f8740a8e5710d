import numpy as np
import pytest

from gaitor_env.commands import GAIT_CADENCE_HZ, Command, CommandSchedule, default_cadence


def test_command_dict_and_default_cadence():
    cmd = Command.from_dict({"vx": 0.5, "gait": 1})
    assert cmd.cadence == pytest.approx(1 / 0.72)
    np.testing.assert_allclose(cmd.as_array(), [0.5, 0, 0, 1, 1 / 0.72])
    assert default_cadence(0.0) == pytest.approx(GAIT_CADENCE_HZ["crawl"])
    assert default_cadence(0.5) == pytest.approx((GAIT_CADENCE_HZ["crawl"] + 1 / 0.72) / 2)


@pytest.mark.parametrize("bad, match", [({"speed": 1.0}, "unknown command key"),
                                        ({"gait": 2.0}, "gait"),
                                        ({"vx": float("nan")}, "vx"),
                                        ({"cadence": 0.0}, "cadence")])
def test_bad_commands_are_rejected(bad, match):
    with pytest.raises(ValueError, match=match):
        Command.from_dict(bad)


def test_schedule_holds_each_command_until_the_next():
    sched = CommandSchedule.coerce([{"t": 0, "vx": 0.5, "gait": 1}, {"t": 2.0, "vx": 0.1, "gait": 0}])
    assert sched.at(1.99)[0] == 0.5 and sched.at(2.0)[3] == 0.0 and sched.at(100)[0] == 0.1
    with pytest.raises(ValueError, match="t=0"):
        CommandSchedule.coerce([{"t": 1.0}])
    with pytest.raises(ValueError, match="increase"):
        CommandSchedule.coerce([{"t": 0}, {"t": 3.0}, {"t": 2.0}])
    with pytest.raises(ValueError, match="start time"):
        CommandSchedule.coerce([{"vx": 0.1}])


def test_linear_schedule_ramps_the_gait_label():
    sched = CommandSchedule(times=(0, 10), commands=(Command(gait=1.0), Command(gait=-1.0)),
                            interpolation="linear")
    assert sched.at(5.0)[3] == pytest.approx(0.0)
    assert sched.at(2.5)[3] == pytest.approx(0.5)
    assert sched.at(20.0)[3] == pytest.approx(-1.0)
