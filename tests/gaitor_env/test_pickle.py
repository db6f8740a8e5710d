"""GaitorPallet-v0 survives pickle and deepcopy mid-episode, and the copy steps bit for bit as
the original does, inside gym.make's wrappers and independently of it."""

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest

import gaitor_env
from gaitor_env import constants as C
from gaitor_env.action import encode_action
from gaitor_env.height_map import HeightMapConfig

TICKS = 200
# A noisy, dropping height map draws from np_random at every scan: the copy needs its RNG state.
NOISY_MAP = HeightMapConfig(noise_std_m=0.01, dropout_prob=0.05)


def stand_actions(ticks: int, phase: float = 0.0) -> list[np.ndarray]:
    """Joint targets swaying around the stance: the robot stands, and every tick differs."""
    t = np.arange(ticks)[:, None] * C.CONTROL_DT_S
    sway = 0.1 * np.sin(2 * np.pi * 1.5 * t + phase + np.arange(C.NUM_JOINTS))  # (ticks, 12)
    return [encode_action(C.NOMINAL_JOINT_POS + s, np.zeros(C.NUM_JOINTS), np.zeros(C.NUM_JOINTS))
            for s in sway]


def mid_episode_env():
    """gym.make's env (TimeLimit, order and passive checks) 60 ticks into an episode of 260 on
    the random course of seed 3, with a push in progress."""
    env = gym.make(gaitor_env.ENV_ID, height_map=NOISY_MAP, max_episode_steps=60 + TICKS)
    env.reset(seed=3)
    for action in stand_actions(60, phase=1.0):
        env.step(action)
    env.unwrapped.push([40.0, -20.0], 0.2)  # 80 ticks: it ends inside the compared window
    return env


def assert_same(a, b, where="step"):
    """Exact equality of nested step outputs: same keys, types, dtypes and bits."""
    assert type(a) is type(b), where
    if isinstance(a, dict):
        assert a.keys() == b.keys(), where
        for key in a:
            assert_same(a[key], b[key], f"{where}/{key}")
    elif isinstance(a, tuple | list):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{where}[{i}]")
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape, where
        assert a.tobytes() == b.tobytes(), where
    else:
        assert a == b or (a != a and b != b), f"{where}: {a!r} != {b!r}"


@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_copy_steps_bit_identically_for_200_ticks(how):
    env = mid_episode_env()
    clone = pickle.loads(pickle.dumps(env)) if how == "pickle" else copy.deepcopy(env)
    assert clone.unwrapped is not env.unwrapped
    assert clone.unwrapped.scene.data is not env.unwrapped.scene.data
    # What the scene keeps between ticks reads the same before the first step, too.
    scene, cloned = env.unwrapped.scene, clone.unwrapped.scene
    assert_same(scene.foot_velocities_xy(), cloned.foot_velocities_xy())
    steps = 0
    for action in stand_actions(TICKS):  # interleaved: a shared buffer would show at once
        out, copied = env.step(action), clone.step(action)
        assert_same(out, copied, f"tick {steps}")
        steps += 1
        if out[2] or out[3]:
            break
    assert steps == TICKS  # the TimeLimit's count was copied: truncated at 60 + 200 ticks
    assert out[3] and not out[2]
    # The push, the height map's noise and the course all took part in the compared ticks.
    assert env.unwrapped.terrain.pallets and out[0]["time"][0] == (60 + TICKS) * C.CONTROL_DT_S
    assert_same(env.unwrapped.np_random.bit_generator.state,
                clone.unwrapped.np_random.bit_generator.state)


def test_the_copy_and_the_original_go_on_independently():
    env = mid_episode_env()
    clone, twin = copy.deepcopy(env), pickle.loads(pickle.dumps(env))
    moved = [clone.step(a)[0]["base_pos"] for a in stand_actions(40, phase=2.0)]
    outs = [env.step(a) for a in stand_actions(40)]
    assert not np.array_equal(moved[-1], outs[-1][0]["base_pos"])  # the copy went its own way
    for k, action in enumerate(stand_actions(40)):  # ... and the original did not notice
        assert_same(outs[k], twin.step(action), f"tick {k}")


def test_a_fresh_env_and_a_finished_reset_copy_alike():
    env = gym.make(gaitor_env.ENV_ID)
    clone = pickle.loads(pickle.dumps(env))  # before any reset
    for seed in (5, 6):  # a new course each: the copy recompiles its own model
        assert_same(env.reset(seed=seed), clone.reset(seed=seed), f"reset {seed}")
        for k, action in enumerate(stand_actions(20)):
            assert_same(env.step(action), clone.step(action), f"seed {seed} tick {k}")


class LiveRenderer:
    """Stands for a renderer with a GL context: it refuses to be pickled or copied."""

    def __reduce_ex__(self, protocol):
        raise TypeError("cannot pickle a GL context")


@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_copies_leave_the_renderer_behind(how):
    env = gym.make(gaitor_env.ENV_ID, render_mode="rgb_array")
    env.reset(seed=0)
    env.unwrapped._renderer = LiveRenderer()
    env.unwrapped.render_backend = "egl"
    clone = pickle.loads(pickle.dumps(env)) if how == "pickle" else copy.deepcopy(env)
    assert clone.unwrapped._renderer is None and clone.unwrapped.render_backend is None
    assert clone.unwrapped.render_mode == "rgb_array"
    env.unwrapped._renderer = None
