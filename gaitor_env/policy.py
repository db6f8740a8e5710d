"""The one policy protocol of the project (stable-baselines3's ``predict``), and the record of
what a controller decided at a tick, which the evaluation and the dataset read."""

from __future__ import annotations

import dataclasses

import numpy as np


@dataclasses.dataclass(frozen=True)
class TickRecord:
    """What a controller decided at one tick: the fields every controller of the project
    reports (its own record adds more)."""

    planned_joint_pos: np.ndarray  # (12,) [rad] joints of the motion it planned
    commanded_joint_pos: np.ndarray  # (12,) [rad] the whole-body controller's joint command
    qp_failed: bool  # the whole-body QP failed this tick
    qp_failures: int  # QP failures since the episode started
    gave_up: bool  # too many failures in a row: the controller stopped commanding


class Policy:
    """Base of the controllers: ``predict`` for one env (or a VecEnv batch of one) on top of
    ``act(obs) -> action``; a True ``episode_start`` starts a new episode. After each tick,
    :attr:`last_tick` holds the controller's :class:`TickRecord` of it."""

    _started = False
    last_tick: TickRecord | None = None

    def act(self, obs: dict) -> np.ndarray:
        raise NotImplementedError

    def reset(self) -> None:
        """Forget the episode: the next observation starts a new one."""
        self._started = False

    def predict(self, observation: dict, state: object = None, episode_start=None,
                deterministic: bool = True) -> tuple[np.ndarray, object]:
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


def last_tick(policy: object) -> TickRecord | None:
    """The record of ``policy``'s last tick: its ``last_tick`` where that is a
    :class:`TickRecord` (a :class:`Policy`, or any predictor that keeps one); None for one
    that reports none (e.g. a stable-baselines3 model)."""
    tick = getattr(policy, "last_tick", None)
    return tick if isinstance(tick, TickRecord) else None
