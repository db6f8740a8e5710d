"""The footstep-planner checkpoint: what export_policy writes is what load reads, layer by layer,
with the observation layout it was trained on."""

import dataclasses
import types

import numpy as np
import pytest
import torch

from expert.footstep import HeuristicFootstepPlanner
from expert.footstep_env import FootholdEnv, FootholdEnvConfig
from expert.rl_footstep import (
    CHECKPOINT_FORMAT,
    RLFootstepPlanner,
    default_planner,
    export_policy,
    mean_reward,
    planner_by_name,
)


def fake_ppo(inputs, hidden=(8, 6)):
    """An object shaped like an SB3 PPO model where export_policy looks (seeded weights)."""
    torch.manual_seed(0)
    sizes = (inputs, *hidden)
    layers = []
    for a, b in zip(sizes[:-1], sizes[1:], strict=True):
        layers += [torch.nn.Linear(a, b), torch.nn.Tanh()]
    policy = types.SimpleNamespace(mlp_extractor=types.SimpleNamespace(
        policy_net=torch.nn.Sequential(*layers)), action_net=torch.nn.Linear(sizes[-1], 2))
    return types.SimpleNamespace(policy=policy)


def test_an_exported_actor_loads_back_with_the_same_answers_and_layout(tmp_path):
    env_config = dataclasses.replace(FootholdEnvConfig(), max_dx_m=0.12)
    size = FootholdEnv(env_config).layout.size
    model = fake_ppo(size)
    path = export_policy(model, tmp_path / "planner.pt", env_config, {"steps": 7})
    assert path == tmp_path / "planner.pt"
    data = torch.load(path, weights_only=True)
    assert data["format"] == CHECKPOINT_FORMAT and data["training"] == {"steps": 7}
    assert data["config"]["num_layers"] == 3 and data["config"]["activation"] == "tanh"
    assert data["config"]["env"]["speeds"] == [list(s) for s in env_config.speeds]
    assert list(data["state_dict"]) == ["0.weight", "0.bias", "1.weight", "1.bias",
                                        "2.weight", "2.bias"]
    planner = RLFootstepPlanner.load(path)
    assert planner.env_config == env_config
    obs = np.random.default_rng(0).normal(size=(4, size))
    with torch.no_grad():
        net = model.policy
        expected = net.action_net(net.mlp_extractor.policy_net(torch.tensor(obs).float()))
    np.testing.assert_allclose(planner.act(obs), np.clip(expected.numpy(), -1, 1), atol=1e-5)
    assert not any(tmp_path.glob("*.tmp*"))  # written atomically, nothing left behind


def constant_planner(output):
    """A one-layer actor (no tanh) that answers ``output`` whatever it sees."""
    size = FootholdEnv().layout.size
    return RLFootstepPlanner([(np.zeros((2, size)), np.array(output, dtype=float))])


def test_actions_are_clipped_to_the_unit_box():
    planner = constant_planner([5.0, -3.0])
    np.testing.assert_array_equal(planner.act(np.zeros((3, FootholdEnv().layout.size))),
                                  np.tile([1.0, -1.0], (3, 1)))
    np.testing.assert_array_equal(constant_planner([0.25, -0.5]).act(
        np.zeros((1, FootholdEnv().layout.size))), [[0.25, -0.5]])


def test_a_missing_checkpoint_says_how_to_make_one(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"^no footstep-planner weights at .*nowhere\.pt; "
                       r"train them with scripts/train_footstep_planner\.py$"):
        RLFootstepPlanner.load(tmp_path / "nowhere.pt")


def test_planners_by_name(monkeypatch):
    assert type(planner_by_name("heuristic")) is HeuristicFootstepPlanner
    assert type(planner_by_name("rl")) is RLFootstepPlanner  # the shipped weights
    assert type(planner_by_name("auto")) is RLFootstepPlanner
    with pytest.raises(ValueError, match=r"^planner must be one of \('auto', 'rl', 'heuristic'\), "
                       r"got 'best'$"):
        planner_by_name("best")
    monkeypatch.setattr(RLFootstepPlanner, "available", staticmethod(lambda path=None: False))
    assert type(planner_by_name("auto")) is HeuristicFootstepPlanner
    assert type(default_planner()) is HeuristicFootstepPlanner


def test_mean_reward_averages_one_step_per_seeded_scenario():
    env = FootholdEnv()
    act = constant_planner([0.5, -0.5]).act
    rewards = []
    for seed in (42, 43, 44):
        obs, _ = env.reset(seed=seed)
        rewards.append(env.step(act(obs[None])[0])[1])
    assert len(set(rewards)) == 3  # three different scenarios
    assert mean_reward(act, episodes=3, seed=42) == pytest.approx(np.mean(rewards), rel=1e-12)


def test_a_checkpoint_with_pickled_code_is_refused(tmp_path):
    import pickle

    path = tmp_path / "planner.pt"
    torch.save({"format": CHECKPOINT_FORMAT, "config": types.SimpleNamespace()}, path)
    with pytest.raises(pickle.UnpicklingError):
        RLFootstepPlanner.load(path)
