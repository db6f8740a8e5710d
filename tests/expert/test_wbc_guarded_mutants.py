"""The WBC's fallbacks tick by tick (a scripted WBC stands in for the QP), and the normal-force
caps that unload a foot before its lift-off."""

from types import SimpleNamespace

import numpy as np
import pytest

from expert.errors import WBCInfeasible
from expert.wbc import WBCConfig
from expert.wbc.guarded import GuardedWBC
from expert.wbc.unloading import unloading_caps


def command(value):
    return SimpleNamespace(joint_pos=np.full(12, value), joint_vel=np.full(12, 10 * value),
                           torques=np.full(12, 100 * value))


class ScriptedWBC:
    """Answers each tick as scripted: "ok" (strict QP solves), "relaxed" (only the relaxed QP
    does), "fail" (neither); the command's values are the tick's number."""

    def __init__(self, script):
        self.script = list(script)
        self.calls = []
        self.tick = 0
        self.solver = SimpleNamespace(resets=0)
        self.solver.reset = self._reset

    def _reset(self):
        self.solver.resets += 1

    def solve(self, dyn, ref, relaxed=False):
        self.calls.append(relaxed)
        answer = self.script[self.tick]
        if not relaxed:
            if answer != "ok":
                raise WBCInfeasible("scripted")
        self.tick += 1
        if answer == "fail":
            raise WBCInfeasible("scripted")
        return command(self.tick)


def run(guard, ticks):
    return [guard.command(None, None, np.zeros(12)) for _ in range(ticks)]


def test_a_solved_tick_returns_the_command_and_not_failed():
    guard = GuardedWBC(ScriptedWBC(["ok"]), max_failures=3)
    q, qd, tau, failed = guard.command(None, None, np.zeros(12))
    np.testing.assert_array_equal(q, np.full(12, 1.0))
    np.testing.assert_array_equal(qd, np.full(12, 10.0))
    np.testing.assert_array_equal(tau, np.full(12, 100.0))
    assert failed is False and guard.failures == 0 and guard.gave_up is False


def test_an_infeasible_tick_is_commanded_by_the_relaxed_qp():
    wbc = ScriptedWBC(["relaxed"])
    q, qd, tau, failed = GuardedWBC(wbc, max_failures=3).command(None, None, np.zeros(12))
    assert wbc.calls == [False, True]
    np.testing.assert_array_equal(q, np.full(12, 1.0))
    np.testing.assert_array_equal(qd, np.full(12, 10.0))
    np.testing.assert_array_equal(tau, np.full(12, 100.0))
    assert failed is True


def test_when_both_qps_fail_the_last_command_is_held_without_velocity():
    guard = GuardedWBC(ScriptedWBC(["ok", "fail", "fail"]), max_failures=5)
    results = run(guard, 3)
    for q, qd, tau, failed in results[1:]:
        np.testing.assert_array_equal(q, np.full(12, 1.0))
        np.testing.assert_array_equal(qd, np.zeros(12))
        np.testing.assert_array_equal(tau, np.full(12, 100.0))
        assert failed is True
    assert guard.failures == 2 and not guard.gave_up


def test_before_any_command_a_double_failure_holds_the_reset_joints():
    guard = GuardedWBC(ScriptedWBC(["fail", "fail"]), max_failures=5)
    q, qd, tau, failed = guard.command(None, None, np.ones(12))
    np.testing.assert_array_equal(q, np.zeros(12))  # the constructor resets to zeros
    assert q.dtype == np.float64 and not qd.any() and not tau.any() and failed
    guard.reset(list(range(12)))  # integers: held as floats
    q, _, tau, _ = guard.command(None, None, np.ones(12))
    np.testing.assert_array_equal(q, np.arange(12.0))
    assert q.dtype == np.float64 and not tau.any()


def test_only_failures_in_a_row_make_it_give_up():
    guard = GuardedWBC(ScriptedWBC(["relaxed", "ok", "relaxed", "ok", "relaxed", "relaxed"]),
                       max_failures=2)
    run(guard, 4)
    assert guard.failures == 2 and guard.gave_up is False
    run(guard, 1)
    assert guard.gave_up is False
    run(guard, 1)
    assert guard.gave_up is True and guard.failures == 4


def test_after_giving_up_it_holds_the_measured_joints_until_reset():
    wbc = ScriptedWBC(["fail", "ok"])
    guard = GuardedWBC(wbc, max_failures=1)
    run(guard, 1)
    assert guard.gave_up
    q, qd, tau, failed = guard.command(None, None, [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12])
    np.testing.assert_array_equal(q, np.arange(1.0, 13.0))
    assert q.dtype == np.float64 and not qd.any() and not tau.any() and failed is True
    assert len(wbc.calls) == 2  # no QP while given up
    guard.reset(np.zeros(12))
    assert guard.gave_up is False and guard.failures == 0 and wbc.solver.resets == 2
    q, _, _, failed = guard.command(None, None, np.zeros(12))
    np.testing.assert_array_equal(q, np.full(12, 2.0))
    assert failed is False


WBC = WBCConfig(min_normal_force_n=10.0, max_normal_force_n=810.0)


def test_unloading_caps_ramp_from_the_full_cap_to_the_minimum():
    stance = np.array([True, True, True, True])
    caps = unloading_caps(stance, np.array([0.025, 0.5, 0.6, -0.01]), 0.1, WBC)
    # 10 + 800 * ramp: ramp 0.25, not unloading (twice), past the lift-off (clipped to 0)
    np.testing.assert_allclose(caps, [210.0, 810.0, 810.0, 10.0])


def test_unloading_starts_strictly_inside_the_window():
    stance = np.array([True, True, True, True])
    assert unloading_caps(stance, np.array([0.1, 0.5, 0.5, 0.5]), 0.1, WBC) is None


@pytest.mark.parametrize("stance, to_liftoff", [
    ([True, True, False, False], [0.05, 1.0, 1.0, 1.0]),  # one foot would keep its load
    ([True, True, True, True], [0.05, 0.02, 0.06, 1.0]),
    ([False, False, False, False], [0.05, 0.02, 0.06, 0.01]),  # swing feet do not unload
])
def test_no_caps_unless_two_feet_keep_their_full_load(stance, to_liftoff):
    assert unloading_caps(np.array(stance), np.array(to_liftoff), 0.1, WBC) is None


def test_one_unloading_foot_of_three_in_stance_gets_its_cap():
    stance = np.array([True, True, True, False])
    caps = unloading_caps(stance, np.array([0.075, 1.0, 1.0, 0.01]), 0.1, WBC)
    np.testing.assert_allclose(caps, [610.0, 810.0, 810.0, 810.0])
