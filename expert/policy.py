"""The one policy protocol of the project: stable-baselines3's ``predict``."""

from __future__ import annotations

import numpy as np


class Policy:
    """Base of the controllers: ``predict`` for one env (or a VecEnv batch of one) on top of
    ``act(obs) -> action``; a True ``episode_start`` starts a new episode."""

    _started = False

    def act(self, obs: dict) -> np.ndarray:
        raise NotImplementedError

    def reset(self) -> None:
        """Forget the episode: the next observation starts a new one."""
        self._started = False

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        """Action for ``observation`` (a single env's, or a batch of one from a VecEnv)."""
        batch = np.asarray(observation["base_pos"]).ndim == 2
        if batch:
            size = np.asarray(observation["base_pos"]).shape[0]
            if size != 1:
                raise ValueError(f"one {type(self).__name__} drives one env; got a batch of {size}")
            observation = {k: np.asarray(v)[0] for k, v in observation.items()}
        if episode_start is not None and np.asarray(episode_start).any():
            self._started = False
        action = self.act(observation)
        return (action[None] if batch else action), state
