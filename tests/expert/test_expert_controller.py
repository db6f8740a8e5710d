"""The expert walks in the closed loop of GaitorPallet-v0 (short, seeded episodes)."""

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.evaluation import evaluate_policy

import gaitor_env
from expert import ExpertController
from expert.gaits import gait_by_name
from gaitor_env.evaluation import summarize
from gaitor_env.terrain import Pallet, TerrainSpec

FLAT = TerrainSpec.flat()
CLIMB = TerrainSpec(pallets=(Pallet((1.6, 0.0), (1.2, 1.6), 0.10),), goal_x=3.0)


def flat_run(run_controller, gait, vx, seconds):
    command = {"vx": vx, "gait": gait_by_name(gait).label}
    return run_controller(ExpertController(gait=gait), command, seconds)


@pytest.mark.slow
def test_trots_three_seconds_on_flat_ground(run_controller):
    result, log = flat_run(run_controller, "trot", 0.5, 3.0)
    assert not result.fell and result.seconds == pytest.approx(3.0)
    assert result.distance_m > 0.8  # about 0.45 m/s after the start
    assert 0.06 < np.mean(result.swing_heights_m) < 0.12
    assert result.qp_failures == 0 and result.tracking_rmse_rad < 0.05
    lags = result.phase_lags
    assert lags[3] == pytest.approx(0.0, abs=0.08) or lags[3] == pytest.approx(1.0, abs=0.08)
    assert lags[1] == pytest.approx(0.5, abs=0.08)


@pytest.mark.slow
@pytest.mark.parametrize("gait, vx", [("crawl", 0.15), ("pace", 0.3)])
def test_crawls_and_paces_on_flat_ground(run_controller, gait, vx):
    result, _ = flat_run(run_controller, gait, vx, 3.0)
    assert not result.fell and result.distance_m > 0.25 * vx * 3.0


@pytest.mark.slow
def test_climbs_a_ten_centimetre_pallet(run_controller):
    result, log = run_controller(ExpertController(gait="trot"), {"vx": 0.5, "gait": 1.0},
                                 terrain=CLIMB)
    assert result.success and not result.fell
    feet_z = log.array("foot_world")[:, :, 2]
    assert feet_z.max() > 0.10 + 0.03  # the feet really went up onto the pallet
    summary = summarize([result])
    assert summary["success_by_height"]["5-10 cm"]["success_rate"] == 1.0


class _Stand:
    """Holds the nominal stance: the score a robot gets for staying up without walking."""

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        from gaitor_env import constants as C
        from gaitor_env.action import encode_action

        return encode_action(C.NOMINAL_JOINT_POS, np.zeros(12), np.zeros(12))[None], None


@pytest.mark.slow
def test_stable_baselines3_evaluate_policy_runs_the_expert():
    """Over 2 s at 0.3 m/s, standing scores about 1.16 per step (alive, yaw tracking, part
    of the velocity term); the trotting expert about 1.41: it must beat standing by 0.15 per
    step, measured in the same run."""
    steps = 800
    scores = {}
    for name, policy in (("stand", _Stand()), ("expert", ExpertController(gait="trot"))):
        env = gym.make(gaitor_env.ENV_ID, terrain=FLAT, command={"vx": 0.3, "gait": 1.0},
                       max_episode_steps=steps)
        scores[name], _ = evaluate_policy(policy, env, n_eval_episodes=1, warn=False)
    assert scores["stand"] > 1.0 * steps  # it stays up the whole episode
    assert scores["expert"] > scores["stand"] + 0.15 * steps
    assert scores["expert"] > 1.3 * steps


@pytest.mark.slow
def test_gait_none_takes_the_nearest_gait_at_each_episode_start(make_env):
    env = make_env(command={"vx": 0.1, "gait": 0.2})
    ctrl = ExpertController(gait=None, planner="heuristic")
    obs, _ = env.reset(seed=0)
    ctrl.predict(obs, episode_start=np.array([True]))
    assert ctrl.gait.name == "crawl" and ctrl.last_tick.gait_label == 0.0
    obs, _ = env.reset(seed=0, options={"command": {"vx": 0.1, "gait": -0.7}})
    ctrl.predict(obs, episode_start=np.array([True]))
    assert ctrl.gait.name == "pace"


@pytest.mark.slow
def test_an_episode_starts_standing_and_reset_starts_it_again(make_env):
    from expert.footstep import HeuristicFootstepPlanner

    env = make_env(command={"vx": 0.5, "gait": 1.0})
    ctrl = ExpertController(gait="trot", planner="heuristic")
    assert isinstance(ctrl.planner, HeuristicFootstepPlanner)
    obs, _ = env.reset(seed=0)
    for tick in range(200):  # 0.5 s: the 0.4 s start delay, then stepping
        action, _ = ctrl.predict(obs)
        if tick == 0:
            first = ctrl.last_tick
        obs, *_ = env.step(action)
    assert first.phase == 0.0 and first.contact_schedule.all() and first.stance.all()
    assert not first.swing_progress.any()
    assert ctrl.last_tick.phase > 0.05 and not ctrl.last_tick.stance.all()
    ctrl.reset()
    obs, _ = env.reset(seed=0)
    ctrl.predict(obs)
    assert ctrl.last_tick.phase == 0.0 and ctrl.last_tick.stance.all()
    np.testing.assert_array_equal(ctrl.last_tick.footholds, first.footholds)


@pytest.mark.slow
@pytest.mark.parametrize("added_kg", [0.0, 5.0])
def test_the_payload_estimate_converges_on_the_mass_added_to_the_base(make_env, added_kg):
    env = make_env(command={"vx": 0.5, "gait": 1.0}, added_base_mass_kg=added_kg)
    ctrl = ExpertController(gait="trot", planner="heuristic")
    obs, _ = env.reset(seed=0)
    estimates = []
    for _ in range(1200):  # 3 s: standing, then trotting on flat ground
        action, _ = ctrl.predict(obs)
        obs, _, terminated, _, _ = env.step(action)
        assert not terminated
        estimates.append(ctrl.payload.payload_kg)
    late = np.array(estimates[800:])  # from 2 s on (two time constants), over the trot's steps
    assert abs(late.mean() - added_kg) < 0.5 and np.abs(late - added_kg).max() < 1.5
    if added_kg == 0.0:  # within the deadband: the nominal trot gets no feed-forward
        assert np.abs(late).max() < ctrl.config.payload.deadband_kg
