"""The RL footstep planner: its env, a short PPO run, and the shipped weights."""

import warnings

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from expert.footstep_env import FootholdEnv
from expert.rl_footstep import RLFootstepPlanner, TrainingConfig, export_policy, mean_reward, train


def test_foothold_env_passes_both_checkers():
    env = FootholdEnv()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    others = {str(w.message) for w in caught
              if "infinity" not in str(w.message) and "render modes" not in str(w.message)}
    assert not others, others
    sb3_check_env(FootholdEnv())


def test_scenarios_draw_the_pallet_gaits_at_their_speeds_and_cadences():
    env = FootholdEnv()
    assert env.config.speeds == (("trot", 0.3, 0.6), ("crawl", 0.1, 0.2))
    seen = set()
    for seed in range(40):
        _, info = env.reset(seed=seed)
        vx, _, _, label, cadence = env.command
        expected = {"trot": (1.0, 1 / 0.72, 0.3, 0.6), "crawl": (0.0, 0.5, 0.1, 0.2)}
        want_label, want_cadence, low, high = expected[info["gait"]]
        assert label == want_label and cadence == want_cadence and low <= vx <= high
        seen.add(info["gait"])
    assert seen == {"trot", "crawl"}


def test_rewards_prefer_clear_footholds():
    """Each reward term at footholds placed by the course's geometry, not by the reward: the
    middle of a pallet earns the full clearance, its edge none and the straddle penalty; the
    heuristic foothold is within reach, one a metre beyond it is not; a correction costs its
    squared size."""
    env = FootholdEnv()
    c = env.config
    env.reset(seed=0)
    pallet = env.terrain.pallets[0]
    assert min(pallet.size) / 2 >= c.clearance_full_m
    centre = np.array(pallet.center)
    edge = centre + pallet.size[0] / 2 * np.array([np.cos(pallet.yaw), np.sin(pallet.yaw)])
    zero = np.zeros(2)
    middle, rim = env.reward_terms(centre, zero), env.reward_terms(edge, zero)
    assert middle["clearance"] == 1.0 and middle["flat"] == 0.0
    assert rim["clearance"] == pytest.approx(0.0, abs=1e-9) and rim["flat"] == -c.flat_penalty
    assert middle["reach"] == rim["reach"]
    ahead = env.base[env.leg]
    assert env.reward_terms(ahead, zero)["reach"] == 0.0
    assert env.reward_terms(ahead + [1.0, 0.0], zero)["reach"] == -c.reach_penalty
    costly = env.reward_terms(ahead, np.array([1.0, -0.5]))["correction"]
    assert costly == pytest.approx(-1.25 * c.correction_cost)
    _, reward, terminated, _, info = env.step(zero)
    assert terminated and reward == pytest.approx(sum(v for k, v in info.items()
                                                      if k.startswith("reward_")))


def test_a_few_hundred_ppo_steps_run_and_export(tmp_path):
    config = TrainingConfig(total_steps=512, num_envs=2, n_steps=128, batch_size=128, n_epochs=2)
    model, curve = train(config, progress=False)
    assert curve and curve[-1][0] >= 256
    path = export_policy(model, tmp_path / "fp.pt", FootholdEnv().config, {"test": True})
    planner = RLFootstepPlanner.load(path)
    obs = np.random.default_rng(0).normal(size=(3, FootholdEnv().layout.size)).astype(np.float32)
    np.testing.assert_allclose(planner.act(obs), model.predict(obs, deterministic=True)[0],
                               atol=1e-5)


def test_bad_checkpoint_is_refused(tmp_path):
    import torch

    torch.save({"format": "something else"}, tmp_path / "x.pt")
    with pytest.raises(ValueError, match="not a footstep-planner checkpoint"):
        RLFootstepPlanner.load(tmp_path / "x.pt")
    with pytest.raises(FileNotFoundError):
        RLFootstepPlanner.load(tmp_path / "missing.pt")


def test_weights_of_another_observation_layout_are_refused():
    size = FootholdEnv().layout.size
    with pytest.raises(ValueError, match=f"needs {size} inputs"):
        RLFootstepPlanner([(np.zeros((8, size - 2)), np.zeros(8)), (np.zeros((2, 8)), np.zeros(2))])
    RLFootstepPlanner([(np.zeros((8, size)), np.zeros(8)), (np.zeros((2, 8)), np.zeros(2))])


@pytest.mark.slow
def test_shipped_weights_drive_a_short_course():
    import gymnasium as gym
    import torch

    import gaitor_env  # registers the env
    from expert import ExpertController
    from expert.rl_footstep import DEFAULT_WEIGHTS
    from gaitor_env.evaluation import run_episode
    from gaitor_env.terrain import Pallet, TerrainSpec

    assert torch.load(DEFAULT_WEIGHTS, weights_only=True)["format"] == "gaitor.footstep_planner/1"
    planner = RLFootstepPlanner.load()
    course = TerrainSpec(pallets=(Pallet((1.6, 0.0), (1.2, 1.6), 0.08),), goal_x=3.0)
    env = gym.make(gaitor_env.ENV_ID, terrain=course).unwrapped
    result, _ = run_episode(env, ExpertController(gait="trot", planner=planner), 0,
                            command={"vx": 0.5, "gait": 1.0})
    assert result.success


def test_shipped_weights_beat_the_heuristic_footholds_they_correct():
    planner = RLFootstepPlanner.load()
    trained = mean_reward(planner.act, episodes=300)
    heuristic = mean_reward(lambda obs: np.zeros((len(obs), 2)), episodes=300)
    assert trained > heuristic + 0.02


def test_the_planner_runs_its_layers_on_the_shared_runner_bit_for_bit():
    """The shipped actor on expert.numpy_mlp gives what its float64 layers (out, in) give
    with tanh between them, x @ W.T + b, to the last bit."""
    import torch

    from expert.numpy_mlp import NumpyMLP
    from expert.rl_footstep import DEFAULT_WEIGHTS

    planner = RLFootstepPlanner.load()
    assert isinstance(planner.net, NumpyMLP) and planner.net.activation == "tanh"
    data = torch.load(DEFAULT_WEIGHTS, weights_only=True)
    layers = [(data["state_dict"][f"{i}.weight"].numpy().astype(float),
               data["state_dict"][f"{i}.bias"].numpy().astype(float))
              for i in range(data["config"]["num_layers"])]
    x = obs = np.random.default_rng(0).normal(size=(4, layers[0][0].shape[1]))
    for i, (w, b) in enumerate(layers):
        x = x @ w.T + b
        if i < len(layers) - 1:
            x = np.tanh(x)
    np.testing.assert_array_equal(planner.act(obs), np.clip(x, -1.0, 1.0))
    assert np.abs(x).max() > 0.01  # the actor does correct the footholds


def test_a_correction_is_taken_only_where_it_is_flat_and_within_reach():
    """An actor that always moves the footholds 7.5 cm ahead: on flat ground every foot
    takes the correction; with a pallet edge at x = 0.525 the front feet (heuristic footholds
    at x = 0.42, corrected onto the edge) keep the heuristic ones, the hind feet (on flat
    ground) still take it."""
    from expert.footstep import HeuristicFootstepPlanner
    from gaitor_env.terrain import Pallet, TerrainSpec

    from .test_footstep import sensed, state

    size = FootholdEnv().layout.size
    ahead = RLFootstepPlanner([(np.zeros((8, size)), np.zeros(8)),
                               (np.zeros((2, 8)), np.array([0.5, 0.0]))])
    command = np.array([0, 0, 0, 1, 1 / 0.72])
    shift = np.array([0.5 * ahead.env_config.max_dx_m, 0.0, 0.0])
    flat = sensed(TerrainSpec.flat())
    heuristic = HeuristicFootstepPlanner().plan(state(), command, flat)
    np.testing.assert_allclose(ahead.plan(state(), command, flat), heuristic + shift, atol=1e-9)
    edge = sensed(TerrainSpec(pallets=(Pallet((1.125, 0.0), (1.2, 2.0), 0.1),), goal_x=3.0,
                              start=(-1.0, 0.0, 0.0)))
    heuristic = HeuristicFootstepPlanner().plan(state(), command, edge)
    np.testing.assert_allclose(heuristic[:, 0], [0.42, -0.45, 0.42, -0.45], atol=1e-9)
    planned = ahead.plan(state(), command, edge)
    np.testing.assert_allclose(planned[[0, 2]], heuristic[[0, 2]], atol=1e-9)
    np.testing.assert_allclose(planned[[1, 3]], heuristic[[1, 3]] + shift, atol=1e-9)


def _expected_observations(env, legs: list[int]) -> np.ndarray:
    """The rows of ``legs`` of the observation layout, each from that leg's own inputs: the
    rows of a product over some legs may differ in the last bit from the same rows of a
    product over all four (SIMD kernels by array size)."""
    import math

    from expert.footstep import nominal_footholds
    from expert.footstep_env import HEIGHT_SCALE_M, FootholdEnvConfig, patch_points
    from gaitor_env.rotations import rot2d

    state, command, hmap, config = env.state, env.command, env.height_map, FootholdEnvConfig()
    rot = rot2d(np.array(state.yaw))
    phase = state.gait.leg_phases(state.phase)[legs] * 2 * math.pi
    common = np.concatenate([state.robot.base_lin_vel[:2], command[:3]])
    centres = env.base[legs]
    heights = hmap.height_at(centres[:, None, :] + patch_points(config) @ rot.T)
    patch = (heights - hmap.height_at(centres)[:, None]) / HEIGHT_SCALE_M
    shift = (centres - nominal_footholds(state, command)[legs]) @ rot / config.max_dx_m
    return np.column_stack([patch, shift, np.tile(common, (len(legs), 1)), np.sin(phase),
                            np.cos(phase), np.eye(4)[legs], np.full(len(legs), state.gait.label)])


def test_observations_keep_their_layout_to_the_bit():
    """Patch, shift, velocity, command, leg phase (sin, cos), one-hot leg, gait label, in the
    order and with the numbers of the layout the weights were trained on."""
    from expert.footstep_env import FootholdEnvConfig, foothold_observations

    env = FootholdEnv()
    for seed in range(5):
        env.reset(seed=seed)
        state, command, base, hmap = env.state, env.command, env.base, env.height_map
        config = FootholdEnvConfig()
        np.testing.assert_array_equal(foothold_observations(state, command, base, hmap, config),
                                      _expected_observations(env, [0, 1, 2, 3]))
        one = foothold_observations(state, command, base, hmap, config, [env.leg])
        np.testing.assert_array_equal(one, _expected_observations(env, [env.leg]))
