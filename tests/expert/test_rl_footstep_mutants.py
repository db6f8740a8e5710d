"""The footstep-planner checkpoint: what export_policy writes is what load reads, layer by layer,
with the observation layout it was trained on."""

import dataclasses
import types

import numpy as np
import torch

from expert.footstep_env import FootholdEnv, FootholdEnvConfig
from expert.rl_footstep import CHECKPOINT_FORMAT, RLFootstepPlanner, export_policy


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
