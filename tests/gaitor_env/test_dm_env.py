"""The dm_env adapter of GaitorPallet-v0 passes dm_env's own conformance tests and maps the
Gymnasium spaces and episode ends onto dm_env's specs and step types."""

import unittest

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("dm_env")
pytest.importorskip("tree")  # dm_env.test_utils needs dm-tree

import dm_env  # noqa: E402
from dm_env import specs, test_utils  # noqa: E402
from gymnasium import spaces  # noqa: E402

import gaitor_env  # noqa: E402
from gaitor_env import constants as C  # noqa: E402
from gaitor_env.action import encode_action  # noqa: E402
from gaitor_env.dm_env_adapter import GaitorDmEnv, spec_from_space  # noqa: E402
from gaitor_env.terrain import TerrainSpec  # noqa: E402

STAND = encode_action(C.NOMINAL_JOINT_POS, np.zeros(12), np.zeros(12)).astype(np.float32)
QUICK = {"terrain": TerrainSpec.flat(), "settle_seconds": 0.05, "start_settle_seconds": 0.0,
         "max_episode_steps": 8}  # short settling, 8-tick episodes: the mixin sees LAST steps


class GaitorDmEnvConformanceTest(test_utils.EnvironmentTestMixin, unittest.TestCase):
    """dm_env.test_utils' contract checks: specs hold for every step, FIRST after LAST."""

    def make_object_under_test(self):
        return GaitorDmEnv(seed=0, **QUICK)

    def make_action_sequence(self):
        for _ in range(20):  # two and a half 8-tick episodes
            yield STAND


def test_specs_follow_the_gymnasium_spaces():
    env = GaitorDmEnv(seed=0, **QUICK)
    action = env.action_spec()
    assert isinstance(action, specs.BoundedArray) and action.name == "action"
    assert action.shape == (36,) and action.dtype == np.float32
    assert action.minimum.tolist() == [-1.0] * 36 and action.maximum.tolist() == [1.0] * 36
    obs = env.observation_spec()
    assert list(obs) == list(env.gym_env.observation_space.spaces)
    assert all(s.name == key for key, s in obs.items())
    assert obs["height_map"].shape == (41, 26) and obs["height_map"].maximum.max() == 1.0
    torque = obs["joint_torque"]
    assert torque.maximum.tolist() == env.gym_env.unwrapped.scene.torque_limits.tolist()
    contact = obs["foot_contact"]
    assert (contact.dtype, contact.minimum, contact.maximum) == (np.int8, 0, 1)
    assert env.reward_spec() == specs.Array((), np.float64, name="reward")
    assert (env.discount_spec().minimum, env.discount_spec().maximum) == (0.0, 1.0)
    assert spec_from_space(spaces.Discrete(3), "d") == specs.DiscreteArray(3, np.int64, name="d")
    with pytest.raises(TypeError, match="expected a Box, MultiBinary, Discrete"):
        spec_from_space(spaces.Text(5), "note")


def test_truncation_ends_with_discount_one_then_a_new_episode_starts():
    env = GaitorDmEnv(seed=0, **QUICK)
    types = [env.reset().step_type] + [env.step(STAND).step_type for _ in range(9)]
    F, M, L = dm_env.StepType.FIRST, dm_env.StepType.MID, dm_env.StepType.LAST
    assert types == [F] + [M] * 7 + [L, F]
    env.reset()
    for _ in range(8):
        step = env.step(STAND)
    assert step.last() and step.discount == 1.0 and env.last_info["success"] is False


def test_termination_ends_with_discount_zero():
    # A base this high is a fall at once: the episode terminates on its first step.
    env = GaitorDmEnv(seed=0, **QUICK, min_base_height_m=0.9)
    env.reset()
    step = env.step(STAND)
    assert step.last() and step.discount == 0.0 and isinstance(step.reward, float)
    assert env.last_info["termination_reason"] == "base_low"


def test_the_adapter_steps_exactly_as_the_gymnasium_env():
    dm = GaitorDmEnv(seed=4, **QUICK)
    gym_env = gym.make(gaitor_env.ENV_ID, **QUICK)
    first, (obs, _) = dm.reset(), gym_env.reset(seed=4)
    assert all(np.array_equal(first.observation[k], obs[k]) for k in obs)
    for _ in range(5):
        step, (obs, reward, *_) = dm.step(STAND), gym_env.step(STAND)
        assert step.reward == reward
        assert all(np.array_equal(step.observation[k], obs[k]) for k in obs)


def test_env_and_make_arguments_together_are_refused():
    with pytest.raises(TypeError, match="either env or gym.make arguments"):
        GaitorDmEnv(gym.make(gaitor_env.ENV_ID), terrain=TerrainSpec.flat())


def test_physics_is_dm_controls_view_of_the_envs_own_data():
    pytest.importorskip("dm_control")
    env = GaitorDmEnv(seed=0, **QUICK)
    env.reset()
    physics = env.physics
    assert physics.data.ptr is env.gym_env.unwrapped.scene.data
    assert physics is env.physics  # kept while the model stays
    env.gym_env.reset(options={"terrain": TerrainSpec.from_dict(
        {"pallets": [{"center": [1.0, 0.0], "size": [0.5, 0.5], "height": 0.1}],
         "goal_x": 2.0})})
    assert env.physics is not physics  # a new course recompiles the model: a new physics
    assert env.physics.data.ptr is env.gym_env.unwrapped.scene.data
