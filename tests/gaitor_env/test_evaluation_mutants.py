"""The evaluation measures what it reports: episodes that stand, fall, time out and succeed
through ``run_episode``, the per-episode numbers of hand-made logs, and the summary tables."""

import math
import os

import numpy as np
import pytest

import gaitor_env
from gaitor_env import constants as C
from gaitor_env import evaluation as E
from gaitor_env.action import ACTION_DIM, encode_action
from gaitor_env.policy import Policy, TickRecord
from gaitor_env.rotations import quat_from_yaw
from gaitor_env.terrain import Pallet, TerrainSpec

STAND = encode_action(C.NOMINAL_JOINT_POS, np.zeros(12), np.zeros(12))
KICK = encode_action(C.NOMINAL_JOINT_POS + 0.5, np.zeros(12), np.full(12, 80.0))
DT = C.CONTROL_DT_S
# a pallet behind the start: a course (not flat ground) that the robot never steps on
BEHIND = Pallet((-3.0, 0.0), (1.0, 1.0), 0.05)


class Stand(Policy):
    """PD stand; reports planned joints 0.01 rad off the commanded ones and 3 QP failures.
    ``kick``: the first tick saturates all 12 drives; ``teleport``: the first tick moves the
    base 5 cm ahead of where it is."""

    def __init__(self, env=None, kick=False, teleport=False):
        self.env, self.kick, self.teleport = env, kick, teleport

    def act(self, obs):
        first = not self._started
        self._started = True
        self.last_tick = TickRecord(C.NOMINAL_JOINT_POS + 0.01, C.NOMINAL_JOINT_POS.copy(),
                                    False, 3, False)
        if first and self.teleport:
            s = gaitor_env.RobotState.from_observation(obs)
            self.env.unwrapped.scene.place(gaitor_env.RobotState(
                s.base_pos + [0.05, 0, 0], s.base_quat, s.base_lin_vel, s.base_ang_vel,
                s.joint_pos, s.joint_vel))
        return KICK if first and self.kick else STAND


class Limp:
    """Not a project Policy: reports no tick record."""

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.zeros(ACTION_DIM), state


def test_a_robot_standing_out_its_time_on_flat_ground_succeeds(make_env):
    env = make_env()
    result, log = E.run_episode(env, Stand(kick=True), 0, command={"vx": 0.3},
                                max_seconds=1.25)
    assert len(log.rows["base_pos"]) == len(log.rows["planned"]) == 500
    assert result.seconds == pytest.approx(1.25)
    assert result.success and not result.fell and result.termination_reason == "timeout"
    assert result.commanded_speed_mps == pytest.approx(0.3)
    assert result.tracking_rmse_rad == pytest.approx(0.01)  # the last 0.25 s (1 s skipped)
    assert result.qp_failures == 3
    assert result.torque_clipped >= 12  # the kick saturates all 12 drives at least once
    base = log.array("base_pos")
    assert result.distance_m == pytest.approx(base[-1, 0] - base[0, 0])
    assert result.mean_speed_mps == pytest.approx(result.distance_m / 1.25)
    assert len(result.duty_factors) == len(result.phase_lags) == 4
    assert 0.9 < min(result.duty_factors) and max(result.duty_factors) == 1.0  # the kick bounces
    assert 0 <= result.policy_ms_per_tick < 100
    assert result.to_dict()["seed"] == 0 and result.to_dict()["qp_failures"] == 3


def test_a_limp_robot_falls_before_its_time_and_fails(make_env):
    env = make_env(kp_nm_per_rad=0.0, kd_nms_per_rad=0.0)
    result, log = E.run_episode(env, Limp(), 0, max_seconds=5.0)
    assert result.fell and not result.success
    assert result.termination_reason in {"base_low", "body_contact"}
    assert result.seconds < 5.0
    assert len(log.rows["base_pos"]) == round(result.seconds / DT)
    assert log.rows["planned"] == [] and math.isnan(result.tracking_rmse_rad)
    assert result.qp_failures == 0


def test_a_course_timed_out_is_no_success(make_env):
    course = TerrainSpec(pallets=(BEHIND,), goal_x=10.0)
    result, _ = E.run_episode(make_env(), Stand(), 0, terrain=course, max_seconds=0.1)
    assert not result.success and not result.fell and result.termination_reason == "timeout"
    assert result.max_height_m == pytest.approx(0.05)
    assert result.seconds == pytest.approx(0.1)


def test_crossing_the_goal_line_of_a_course_succeeds_at_once(make_env):
    env = make_env()
    course = TerrainSpec(pallets=(BEHIND,), goal_x=0.002)
    result, _ = E.run_episode(env, Stand(env, teleport=True), 0, terrain=course)
    assert result.success and not result.fell and result.termination_reason == ""
    assert result.seconds == pytest.approx(DT)
    assert result.distance_m == 0.0  # one tick logged: no displacement between logged ticks


@pytest.mark.parametrize(("vx", "goal", "budget"), [
    (0.5, 3.0, 1.5 * 3.0 / 0.5 + 5.0), (-0.5, 3.0, 14.0), (0.01, 3.0, 1.5 * 3.0 / 0.05 + 5.0)])
def test_the_time_budget_of_a_course_scales_with_its_length_over_the_speed(vx, goal, budget):
    course = TerrainSpec(pallets=(BEHIND,), goal_x=goal, start=(-1.0, 0.0, 0.0))
    expected = budget + 1.5 * 1.0 / max(abs(vx), 0.05)  # the start lies 1 m behind x = 0
    assert E.episode_budget_s(course, np.array([vx, 0, 0, 0, 0])) == pytest.approx(expected)
    assert E.episode_budget_s(TerrainSpec.flat(), np.array([vx, 0, 0, 0, 0])) == 20.0


def synthetic_obs(base, yaw, feet_base, contact):
    return {"base_pos": np.asarray(base, float), "base_quat": quat_from_yaw(yaw),
            "foot_pos_base": np.asarray(feet_base, float), "foot_contact": np.asarray(contact)}


def test_the_log_turns_feet_into_the_world_with_the_base():
    log = E.EpisodeLog()
    feet = np.array([[0.4, 0.2, -0.5], [-0.4, 0.2, -0.5], [0.4, -0.2, -0.5], [-0.4, -0.2, -0.5]])
    log.add(synthetic_obs([1.0, 2.0, 0.5], math.pi / 2, feet, [True] * 4), None)
    world = log.array("foot_world")[0]
    np.testing.assert_allclose(world[0], [1.0 - 0.2, 2.0 + 0.4, 0.0], atol=1e-12)
    np.testing.assert_allclose(log.array("foot_base")[0], feet)
    assert log.rows["planned"] == [] and log.rows["commanded"] == []
    tick = TickRecord(np.ones(12), np.zeros(12), False, 0, False)
    log.add(synthetic_obs([1.0, 2.0, 0.5], 0.0, feet, [False] * 4), tick)
    np.testing.assert_array_equal(log.array("planned"), [np.ones(12)])
    np.testing.assert_array_equal(log.array("commanded"), [np.zeros(12)])
    np.testing.assert_array_equal(log.array("contact")[1], [False] * 4)


def swing_log(base_path):
    """100 ticks, base along ``base_path(t)``; LF swings over ticks 20-59 (8 cm high, 10 cm
    ahead in the base frame), the others stand."""
    log = E.EpisodeLog()
    feet = np.array([[0.45, 0.2, -0.5], [-0.45, 0.2, -0.5], [0.45, -0.2, -0.5],
                     [-0.45, -0.2, -0.5]])
    for t in range(100):
        f = feet.copy()
        if 20 <= t < 60:
            f[0, 2] += 0.08 * math.sin(math.pi * (t - 19) / 41)
        if t >= 60:
            f[0, 0] += 0.1
        log.add(synthetic_obs(base_path(t), 0.0, f, [not 20 <= t < 60, True, True, True]), None)
    return log


def test_an_episode_reports_its_swings_touchdowns_and_contact_numbers():
    course = TerrainSpec(pallets=(Pallet((1.0, 0.0), (0.7, 1.0), 0.05),), goal_x=3.0)
    log = swing_log(lambda t: [0.0, 0.0, 0.5])
    result = E._result(7, course, np.array([0.4, 0, 0, 0, 0]), log, {}, False, 5, Limp(), 1.5)
    assert (result.seed, result.success, result.fell) == (7, False, False)
    assert result.termination_reason == "timeout" and result.torque_clipped == 5
    # apex above the lift-off tick's height (tick 20)
    apex = 0.08 * (math.sin(math.pi * 21 / 41) - math.sin(math.pi / 41))
    np.testing.assert_allclose(result.swing_heights_m, [apex])
    np.testing.assert_allclose(result.swing_lengths_m, [0.1])
    np.testing.assert_allclose(result.edge_clearances_m, [0.1])  # LF lands at x 0.55
    np.testing.assert_allclose(result.duty_factors, [0.6, 1.0, 1.0, 1.0])
    assert np.isnan(result.phase_lags).all() and len(result.phase_lags) == 4
    assert result.policy_ms_per_tick == 1.5 and result.commanded_speed_mps == 0.4
    assert result.seconds == pytest.approx(100 * DT) and result.distance_m == 0.0
    far = TerrainSpec(pallets=(Pallet((1.5, 0.0), (0.7, 1.0), 0.05),), goal_x=3.0)
    assert E._result(7, far, np.zeros(5), log, {}, False, 0, Limp(), 0.0).edge_clearances_m == []


def test_distance_is_taken_along_the_start_heading():
    course = TerrainSpec(pallets=(BEHIND,), goal_x=3.0, start=(0.0, 0.0, 0.3))
    log = swing_log(lambda t: [0.002 * t, 0.001 * t, 0.5])
    info = {"termination_reason": "tilt", "success": False}
    result = E._result(1, course, np.zeros(5), log, info, True, 0, Stand(), 0.0)
    expected = 0.198 * math.cos(0.3) + 0.099 * math.sin(0.3)
    assert result.distance_m == pytest.approx(expected)
    assert result.mean_speed_mps == pytest.approx(expected / (100 * DT))
    assert result.fell and not result.success and result.termination_reason == "tilt"


def episode(seed, **fields):
    base = dict(seed=seed, success=True, fell=False, termination_reason="timeout", seconds=10.0,
                distance_m=4.0, max_height_m=0.0, mean_speed_mps=0.4, commanded_speed_mps=0.5,
                tracking_rmse_rad=0.02, swing_heights_m=[0.1], swing_lengths_m=[0.2],
                torque_clipped=1, qp_failures=0, edge_clearances_m=[], duty_factors=[0.5] * 4,
                phase_lags=[0.0, 0.5, 0.5, 0.0], policy_ms_per_tick=1.0)
    return E.EpisodeResult(**{**base, **fields})


RESULTS = [
    episode(0),
    episode(1, success=False, fell=True, termination_reason="tilt", max_height_m=0.08,
            distance_m=1.23456, seconds=2.5, mean_speed_mps=0.2, tracking_rmse_rad=float("nan"),
            swing_heights_m=[0.06, 0.08], swing_lengths_m=[], torque_clipped=4, qp_failures=2,
            edge_clearances_m=[0.03, 0.2], duty_factors=[0.7] * 4, policy_ms_per_tick=3.0),
    episode(2, max_height_m=0.03, tracking_rmse_rad=0.04, edge_clearances_m=[0.05],
            commanded_speed_mps=0.2, mean_speed_mps=0.3),
]


def test_the_summary_counts_rates_bins_and_means():
    s = E.summarize(RESULTS)
    assert s["episodes_run"] == 3
    assert s["success_rate"] == pytest.approx(2 / 3) and s["fall_rate"] == pytest.approx(1 / 3)
    assert list(s["success_by_height"]) == ["flat", "0-5 cm", "5-10 cm"]
    assert s["success_by_height"]["5-10 cm"] == {"success_rate": 0.0, "episodes": 1}
    assert s["success_by_height"]["0-5 cm"] == {"success_rate": 1.0, "episodes": 1}
    assert s["mean_speed_mps"] == pytest.approx(0.3)
    assert s["commanded_speed_mps"] == pytest.approx(0.4)
    assert s["tracking_rmse_rad"] == pytest.approx(0.03)  # the NaN one left out
    assert s["swing_height_cm"] == pytest.approx({"mean": 8.5, "std": math.sqrt(2.75), "n": 4})
    assert s["swing_length_cm"] == pytest.approx({"mean": 20.0, "std": 0.0, "n": 2})
    assert s["torque_limit_hits"] == 6 and s["qp_failures"] == 2
    assert s["edge_clearance_cm"]["n"] == 3
    assert s["edge_clearance_cm"]["mean"] == pytest.approx(28 / 3)
    assert s["touchdowns_within_4cm_of_edge"] == 1
    assert s["duty_factors"] == pytest.approx([0.5 + 0.2 / 3] * 4)
    assert s["timings"]["policy_ms_per_tick"] == pytest.approx(5 / 3)
    assert s["episodes"][1] == {"seed": 1, "success": False, "fell": True,
                                "termination_reason": "tilt", "distance_m": 1.235,
                                "seconds": 2.5, "max_height_cm": 8.0, "mean_speed_mps": 0.2,
                                "qp_failures": 2}


def test_an_empty_summary_says_so_without_failing():
    s = E.summarize([])
    assert s["episodes_run"] == 0 and s["episodes"] == [] and s["duty_factors"] == []
    assert math.isnan(s["success_rate"]) and math.isnan(s["fall_rate"])
    assert math.isnan(s["tracking_rmse_rad"]) and math.isnan(s["timings"]["policy_ms_per_tick"])
    assert s["mean_speed_mps"] == 0.0 and s["commanded_speed_mps"] == 0.0
    assert s["swing_height_cm"]["n"] == 0 and s["touchdowns_within_4cm_of_edge"] == 0


TABLE = """expert
episodes           3
success rate       66.7 %
fall rate          33.3 %
  success flat     100.0 % (1 episodes)
  success 0-5 cm   100.0 % (1 episodes)
  success 5-10 cm  0.0 % (1 episodes)
mean speed         0.300 m/s (commanded 0.400)
tracking RMSE      0.0300 rad
swing height       8.50 ± 1.66 cm (4)
swing length       20.00 ± 0.00 cm (2)
edge clearance     9.33 ± 7.59 cm (3)
torque-limit hits  6 joint-ticks
QP failures        2
policy time        1.667 ms per tick"""


def test_the_table_prints_every_line_of_the_summary():
    assert E.format_table(E.summarize(RESULTS), "expert") == TABLE
    assert E.format_table(E.summarize(RESULTS)) == TABLE.split("\n", 1)[1]


SIDE_BY_SIDE = """| metric | expert | gaitor |
|---|---|---|
| success rate | 66.7 % | 100.0 % |
| fall rate | 33.3 % | 0.0 % |
| success flat | 100.0 % | 100.0 % |
| success 0-5 cm | 100.0 % | - |
| success 5-10 cm | 0.0 % | - |
| mean speed [m/s] | 0.300 | 0.400 |
| tracking RMSE [rad] | 0.0300 | 0.0200 |
| swing height [cm] | 8.50 ± 1.66  (4) | 10.00 ± 0.00  (1) |
| swing length [cm] | 20.00 ± 0.00  (2) | 20.00 ± 0.00  (1) |
| torque-limit hits [joint-ticks] | 6 | 1 |
| QP failures | 2 | 0 |
| policy time [ms/tick] | 1.667 | 1.000 |"""


def test_side_by_side_compares_controllers_bin_by_bin():
    summaries = {"expert": E.summarize(RESULTS), "gaitor": E.summarize(RESULTS[:1])}
    assert E.side_by_side(summaries) == SIDE_BY_SIDE
    no_swings = E.summarize([episode(0, swing_heights_m=[])])
    assert E.side_by_side({"a": no_swings}).split("\n")[7] == "| swing height [cm] | - |"


def test_seeds_are_dealt_round_robin_to_the_workers():
    seeds = [4, 3, 2, 1, 0]
    assert E.map_seeds(list, sorted, seeds, workers=1) == [0, 1, 2, 3, 4]
    assert E.map_seeds(list, sorted, seeds, workers=0) == [0, 1, 2, 3, 4]
    # two spawned workers: [4, 2, 0] and [3, 1], each sorted by its worker
    assert E.map_seeds(list, sorted, iter(seeds), workers=2) == [0, 2, 4, 1, 3]


def test_worker_processes_get_one_blas_thread_and_the_environment_comes_back(monkeypatch):
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "3")
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    with E.single_threaded_children():
        assert [os.environ[n] for n in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS",
                                        "MKL_NUM_THREADS")] == ["1", "1", "1"]
    assert os.environ["OPENBLAS_NUM_THREADS"] == "3" and "OMP_NUM_THREADS" not in os.environ


def test_evaluate_runs_each_seed_on_the_given_course_in_seed_order():
    course = TerrainSpec(pallets=(BEHIND,), goal_x=10.0)
    results = E.evaluate(Stand, [2, 1], env_kwargs={"terrain": TerrainSpec.flat()},
                         terrain=course, command={"vx": 0.3}, max_seconds=0.05)
    assert [r.seed for r in results] == [1, 2]
    for r in results:
        assert r.seconds == pytest.approx(0.05) and r.max_height_m == pytest.approx(0.05)
        assert r.commanded_speed_mps == pytest.approx(0.3) and r.qp_failures == 3


def test_the_episode_records_round_to_millimetres_milliseconds_and_tenths_of_cm():
    record = E.summarize([episode(5, seconds=2.5025, mean_speed_mps=0.12345,
                                  max_height_m=0.08125, distance_m=0.30949)])["episodes"][0]
    assert (record["seconds"], record["mean_speed_mps"]) == (2.502, 0.123)
    assert (record["max_height_cm"], record["distance_m"]) == (8.1, 0.309)
