"""``run_episode`` tick by tick: the seed it resets with, the episode-start flag the policy
sees, the policy time it measures, and the clipped-torque count it adds up."""

import time

import numpy as np
import pytest

from gaitor_env import evaluation as E
from gaitor_env.action import ACTION_DIM


class Recorder:
    """Not a project Policy: zero actions; records what ``run_episode`` hands it and spends
    ``spend_s`` on a fake clock each call."""

    def __init__(self, clock=None, spend_s=0.0):
        self.clock, self.spend_s = clock, spend_s
        self.starts, self.commands = [], []

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        self.starts.append(np.asarray(episode_start).tolist())
        self.commands.append(np.array(obs["command"]))
        if self.clock is not None:
            self.clock[0] += self.spend_s
        return np.zeros(ACTION_DIM), state


def test_the_policy_sees_an_episode_start_on_the_first_tick_only(make_env):
    policy = Recorder()
    result, log = E.run_episode(make_env(), policy, 0, max_seconds=8 * E.CONTROL_DT_S)
    assert policy.starts == [[True]] + [[False]] * 7
    assert len(log.rows["base_pos"]) == 8 and result.seconds == pytest.approx(0.02)


def test_the_episode_resets_the_env_with_its_seed(make_env):
    env = make_env()
    drawn = {seed: env.reset(seed=seed)[0]["command"].copy() for seed in (3, 4)}
    assert not np.array_equal(drawn[3], drawn[4])  # the seed draws the command
    for seed in (3, 4):
        policy = Recorder()
        result, _ = E.run_episode(env, policy, seed, max_seconds=2 * E.CONTROL_DT_S)
        np.testing.assert_array_equal(policy.commands[0], drawn[seed])
        assert result.seed == seed and result.commanded_speed_mps == pytest.approx(drawn[seed][0])


def test_policy_time_is_the_mean_over_the_ticks(make_env, monkeypatch):
    clock = [100.0]
    monkeypatch.setattr(time, "perf_counter", lambda: clock[0])
    policy = Recorder(clock, spend_s=0.003)
    for ticks in (10, 1):
        result, _ = E.run_episode(make_env(), policy, 0, max_seconds=ticks * E.CONTROL_DT_S)
        assert result.policy_ms_per_tick == pytest.approx(3.0, rel=1e-9)


def test_a_limp_robot_clips_no_torque(make_env):
    env = make_env(kp_nm_per_rad=0.0, kd_nms_per_rad=0.0)
    result, _ = E.run_episode(env, Recorder(), 0, max_seconds=20 * E.CONTROL_DT_S)
    assert result.torque_clipped == 0 and not result.fell
    assert result.edge_clearances_m == []  # standing: no touchdown, no edge distance


def test_evaluate_makes_its_env_with_the_given_kwargs():
    """Without drive gains the robot falls at once; with the env's defaults it would stand."""
    import gaitor_env

    kwargs = {"kp_nm_per_rad": 0.0, "kd_nms_per_rad": 0.0, "terrain": gaitor_env.TerrainSpec.flat()}
    (result,) = E.evaluate(Recorder, [0], env_kwargs=kwargs, max_seconds=1.0)
    assert result.fell and result.seconds < 0.5 and result.max_height_m == 0.0
