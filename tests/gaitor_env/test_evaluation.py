"""The evaluation harness (gaitor_env.evaluation): episodes that fall, time out or succeed, and
the summary over several height bins."""

import numpy as np
import pytest

from gaitor_env import constants as C
from gaitor_env.action import encode_action
from gaitor_env.evaluation import EpisodeResult, summarize
from gaitor_env.terrain import Pallet, TerrainSpec

STAND = encode_action(C.NOMINAL_JOINT_POS, np.zeros(12), np.zeros(12))
COURSE = TerrainSpec(pallets=(Pallet((1.6, 0.0), (1.0, 1.5), 0.1),), goal_x=3.0)
STILL = {"vx": 0.0, "gait": 1.0}


class Fixed:
    """A policy that sends one action forever."""

    def __init__(self, action):
        self.action = action

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return self.action, None


@pytest.mark.slow
def test_a_falling_episode_is_a_fall_and_no_success(run_controller):
    """Every drive at the end of its range throws the robot over within 0.2 s."""
    result, log = run_controller(Fixed(-np.ones(36)), STILL, seconds=3.0)
    assert result.fell and not result.success
    assert result.termination_reason == "tilt"
    assert result.seconds < 0.2
    assert len(log.array("base_pos")) == round(result.seconds / C.CONTROL_DT_S)
    summary = summarize([result])
    assert summary["fall_rate"] == 1.0 and summary["success_rate"] == 0.0


@pytest.mark.slow
def test_standing_on_a_course_times_out_and_standing_on_flat_ground_succeeds(run_controller):
    """Standing still does not reach a course's goal: a timeout, neither a fall nor a
    success; on flat ground, where success means staying up, the same policy succeeds."""
    timed_out, _ = run_controller(Fixed(STAND), STILL, seconds=1.0, terrain=COURSE)
    assert timed_out.termination_reason == "timeout"
    assert not timed_out.fell and not timed_out.success
    assert timed_out.seconds == pytest.approx(1.0) and abs(timed_out.distance_m) < 0.05
    stood, _ = run_controller(Fixed(STAND), STILL, seconds=1.0)
    assert stood.termination_reason == "timeout" and stood.success and not stood.fell
    summary = summarize([timed_out, stood])
    assert summary["success_rate"] == 0.5 and summary["fall_rate"] == 0.0
    assert summary["success_by_height"] == {"flat": {"success_rate": 1.0, "episodes": 1},
                                            "5-10 cm": {"success_rate": 0.0, "episodes": 1}}


def result(seed, success, height_m, fell=False):
    return EpisodeResult(
        seed=seed, success=success, fell=fell, termination_reason="tilt" if fell else "",
        seconds=2.0, distance_m=1.0, max_height_m=height_m, mean_speed_mps=0.5,
        commanded_speed_mps=0.5, tracking_rmse_rad=0.01, swing_heights_m=[0.08],
        swing_lengths_m=[0.2], torque_clipped=0, qp_failures=0, edge_clearances_m=[],
        duty_factors=[0.5] * 4, phase_lags=[0.0, 0.5, 0.5, 0.0], policy_ms_per_tick=1.0)


def test_success_is_counted_per_height_bin():
    """Ten episodes over four bins, each bin with its own rate, sorted flat first."""
    results = [result(0, True, 0.0), result(1, False, 0.0, fell=True),
               result(2, True, 0.03), result(3, True, 0.05), result(4, True, 0.04),
               result(5, True, 0.08), result(6, False, 0.1), result(7, False, 0.06, fell=True),
               result(8, False, 0.09), result(9, False, 0.12)]
    summary = summarize(results)
    assert summary["episodes_run"] == 10
    assert summary["success_rate"] == 0.5 and summary["fall_rate"] == 0.2
    assert list(summary["success_by_height"].items()) == [
        ("flat", {"success_rate": 0.5, "episodes": 2}),
        ("0-5 cm", {"success_rate": 1.0, "episodes": 3}),
        ("5-10 cm", {"success_rate": 0.25, "episodes": 4}),
        ("10-12.5 cm", {"success_rate": 0.0, "episodes": 1})]
    assert [e["max_height_cm"] for e in summary["episodes"]][:4] == [0.0, 0.0, 3.0, 5.0]
