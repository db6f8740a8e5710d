"""Seeded pushes on the base: a plan of when, how hard and which way, and its playback.

A plan is a list of dicts ``{"t": s, "force": [fx, fy] N (world frame), "seconds": s}`` in time
order, the form the dataset generator stores with each episode; :class:`PushPlayer` hands each
push to the env's :meth:`~gaitor_env.pallet_env.GaitorPalletEnv.push` at its tick.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable

import numpy as np

from gaitor_env.config import check_number
from gaitor_env.constants import CONTROL_DT_S
from gaitor_env.pallet_env import MAX_PUSH_FORCE_N, MAX_PUSH_SECONDS

_PUSH_STREAM = 0x9055  # the pushes' random stream, apart from the env's and the course's


@dataclasses.dataclass(frozen=True)
class LateralPushes:
    """Pushes of a fixed force across the robot's start heading, to its left or its right at
    random, at random times: the robustness sweep's disturbance.

    The first push comes ``first_s`` after the start (uniform), then one every ``interval_s``
    (uniform), until 1 s before the episode's end.
    """

    force_n: float  # [N] magnitude of each push
    seconds: float = 0.2  # [s] how long each push lasts
    first_s: tuple[float, float] = (1.0, 3.0)
    interval_s: tuple[float, float] = (2.0, 4.0)

    def __post_init__(self) -> None:
        check_number(self.force_n, "LateralPushes.force_n", 0.0, MAX_PUSH_FORCE_N)
        check_number(self.seconds, "LateralPushes.seconds", CONTROL_DT_S, MAX_PUSH_SECONDS)
        for name in ("first_s", "interval_s"):
            low, high = (check_number(v, f"LateralPushes.{name}", 0.0, 3600.0)
                         for v in getattr(self, name))
            if low > high or (name == "interval_s" and low <= 0):
                raise ValueError(f"LateralPushes.{name} must be (low, high) with "
                                 f"{'0 < ' if name == 'interval_s' else ''}low <= high, got "
                                 f"{getattr(self, name)!r}")

    def plan(self, seed: int, episode_seconds: float, heading_rad: float) -> list[dict]:
        """The pushes of the episode of ``seed`` lasting ``episode_seconds``, for a robot that
        starts facing ``heading_rad`` (world yaw); the same arguments give the same plan."""
        rng = np.random.default_rng([_PUSH_STREAM, seed])
        left = np.array([-math.sin(heading_rad), math.cos(heading_rad)])
        pushes, t = [], float(rng.uniform(*self.first_s))
        while t < episode_seconds - 1.0:
            side = 1.0 if rng.random() < 0.5 else -1.0
            force = side * self.force_n * left
            pushes.append({"t": round(t, 4), "force": [round(float(f), 3) for f in force],
                           "seconds": self.seconds})
            t += float(rng.uniform(*self.interval_s))
        return pushes


class PushPlayer:
    """Plays a push plan into an env, one call per control tick before its step: each push
    starts at the first tick at or after its time, one a tick at most (the dataset's rule,
    which its replay repeats)."""

    def __init__(self, plan: Iterable[dict], control_dt_s: float = CONTROL_DT_S):
        self._pending = sorted(plan, key=lambda p: p["t"])
        self._dt = control_dt_s
        self.count = 0  # pushes started so far

    def tick(self, env, tick: int) -> None:
        """Start the push due at control tick ``tick`` (if any) on ``env`` (or its wrapper)."""
        if self._pending and tick * self._dt >= self._pending[0]["t"]:
            push = self._pending.pop(0)
            env.unwrapped.push(push["force"], push["seconds"])
            self.count += 1


__all__ = ["LateralPushes", "PushPlayer"]
