"""``GaitorPallet-v0`` as a ``dm_env.Environment``, for dm_control's tools (its viewer among them).

Install the extra first: ``pip install -e ".[dm]"`` (dm-env; dm-control for :attr:`physics`)::

    from gaitor_env.dm_env_adapter import GaitorDmEnv

    env = GaitorDmEnv(seed=0, command={"vx": 0.5, "gait": 1})
    step = env.reset()  # StepType.FIRST, reward and discount None
    step = env.step(env.action_spec().generate_value())

The specs come from the Gymnasium spaces (:func:`spec_from_space`): a ``Box`` is a
``BoundedArray`` with the box's dtype and bounds, a ``MultiBinary`` an int8 ``BoundedArray`` in
[0, 1], a ``Discrete`` a ``DiscreteArray``, a ``Dict`` a dict of specs; each is named after its
observation key (``"action"`` for the action). The observation dict is the env's own.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from gaitor_env.constants import ENV_ID

try:
    import dm_env
    from dm_env import specs
except ImportError as err:  # the optional extra
    raise ImportError("gaitor_env.dm_env_adapter needs dm-env: pip install -e \".[dm]\" "
                      "(or pip install dm-env)") from err

REWARD_SPEC = specs.Array((), np.float64, name="reward")
DISCOUNT_SPEC = specs.BoundedArray((), np.float64, 0.0, 1.0, name="discount")


def spec_from_space(space: spaces.Space, name: str) -> Any:
    """The ``dm_env`` spec of a Gymnasium space (see the module docstring), named ``name``.

    Raises:
        TypeError: for a space kind without a spec here (e.g. ``Text``, ``Graph``).
    """
    if isinstance(space, spaces.Dict):
        return {key: spec_from_space(sub, key) for key, sub in space.spaces.items()}
    if isinstance(space, spaces.Box):
        return specs.BoundedArray(space.shape, space.dtype, space.low, space.high, name=name)
    if isinstance(space, spaces.MultiBinary):
        return specs.BoundedArray(space.shape, space.dtype, 0, 1, name=name)
    if isinstance(space, spaces.Discrete) and space.start == 0:
        return specs.DiscreteArray(int(space.n), dtype=space.dtype, name=name)
    raise TypeError(f"{name}: expected a Box, MultiBinary, Discrete (from 0) or Dict space, "
                    f"got {space!r}")


class GaitorDmEnv(dm_env.Environment):
    """A Gymnasium env of the project behind the ``dm_env`` interface.

    ``reset()`` gives a FIRST step; ``step(action)`` a MID step, or a LAST one when the episode
    ends: discount 0 on termination (fall, divergence, success), 1 on truncation (the
    ``TimeLimit``), after which the next ``step`` starts a new episode (FIRST), as it does on a
    fresh env. The Gymnasium ``info`` of the latest reset or step is :attr:`last_info`.

    Args:
        env: the Gymnasium env to adapt; default ``gym.make(ENV_ID, **make_kwargs)``.
        seed: the first reset's seed (later resets go on from the env's RNG); None: unseeded.
        **make_kwargs: ``gym.make`` arguments when ``env`` is not given (``terrain``,
            ``command``, ``max_episode_steps``, EnvConfig fields, ...).
    """

    def __init__(self, env: gym.Env | None = None, *, seed: int | None = None, **make_kwargs):
        if env is not None and make_kwargs:
            raise TypeError(f"give either env or gym.make arguments, got both (env and "
                            f"{sorted(make_kwargs)})")
        self.gym_env = env if env is not None else gym.make(ENV_ID, **make_kwargs)
        self._seed = seed
        self._observation_spec = spec_from_space(self.gym_env.observation_space, "observation")
        self._action_spec = spec_from_space(self.gym_env.action_space, "action")
        self._needs_reset = True
        self.last_info: dict = {}
        self._physics = None

    def reset(self) -> dm_env.TimeStep:
        obs, self.last_info = self.gym_env.reset(seed=self._seed)
        self._seed, self._needs_reset = None, False
        return dm_env.restart(obs)

    def step(self, action) -> dm_env.TimeStep:
        if self._needs_reset:
            return self.reset()
        obs, reward, terminated, truncated, self.last_info = self.gym_env.step(action)
        if terminated:
            self._needs_reset = True
            return dm_env.termination(reward, obs)
        if truncated:
            self._needs_reset = True
            return dm_env.truncation(reward, obs)
        return dm_env.transition(reward, obs)

    def observation_spec(self) -> dict:
        return self._observation_spec

    def action_spec(self) -> specs.BoundedArray:
        return self._action_spec

    def reward_spec(self) -> specs.Array:
        return REWARD_SPEC

    def discount_spec(self) -> specs.BoundedArray:
        return DISCOUNT_SPEC

    def close(self) -> None:
        self.gym_env.close()

    @property
    def physics(self) -> Any:
        """A ``dm_control.mujoco.Physics`` on the env's own MjModel/MjData (what
        ``dm_control.viewer`` draws); rebuilt when a reset recompiles the model for a new
        course. Building one runs ``mj_forward`` on the data, as dm_control does: the state
        stays, the quantities derived from it are recomputed."""
        try:
            from dm_control import mujoco as dm_mujoco
        except ImportError as err:
            raise ImportError("GaitorDmEnv.physics needs dm-control: pip install -e \".[dm]\" "
                              "(or pip install dm-control)") from err
        data = self.gym_env.unwrapped.scene.data
        if self._physics is None or self._physics.data.ptr is not data:
            self._physics = dm_mujoco.Physics(dm_mujoco.wrapper.MjData(data))
        return self._physics


__all__ = ["DISCOUNT_SPEC", "GaitorDmEnv", "REWARD_SPEC", "spec_from_space"]
