"""Guards on Gaitor's swing feet from the height map, as the expert's swing planner has them.

The decoded swing knows how high the next step is (z_g), but not where the riser is or how
far down the ground lies. Both guards change the WBC's swing references in place:

- :func:`lift_before_travel`: a swing foot stepping up that would run into the riser ahead of
  it is held where it is horizontally and lifted above the riser's top first;
- :func:`land_on_sensed_ground`: in the last ticks before the performance predictor lands a
  swing foot, its reference is brought down to the terrain it will land on.

Why each exists: docs/experiments.md#riser-guard and docs/experiments.md#landing-guard.
"""

from __future__ import annotations

import numpy as np

from gaitor_env.constants import CONTROL_DT_S, NUM_LEGS

RISER_M = 0.02  # a rise of the terrain above this is a step


def lift_before_travel(height_map, feet, ground, swinging, footholds, pos, vel, acc, *,
                       radius: float, clearance: float, lookahead: float) -> np.ndarray:
    """A swing foot whose next foothold is higher than the ground under it, and whose sphere,
    moved ``lookahead`` on towards that foothold, would be below the terrain there, is held
    where it is horizontally and its reference raised to that terrain's top plus
    ``clearance``.

    ``feet`` (4, 3) are the measured foot centres, ``ground`` (4,) the sensed heights under
    them, ``footholds`` (4, 3) the next footholds (sensed height + radius); ``pos``, ``vel``,
    ``acc`` (4, 3) the swing references, changed in place. Returns (4,) the feet held.
    """
    held = np.zeros(NUM_LEGS, dtype=bool)
    swing = np.flatnonzero(swinging)
    if not len(swing):
        return held
    under, goal = ground[swing], footholds[swing]
    up = goal[:, 2] - radius > under + RISER_M  # stepping up: only these can be blocked
    if not up.any():
        return held
    swing, under, goal = swing[up], under[up], goal[up]
    now = feet[swing]
    toward = goal[:, :2] - now[:, :2]
    dist = np.linalg.norm(toward, axis=1, keepdims=True)
    step = np.minimum(dist, lookahead) / np.maximum(dist, 1e-6)
    top = height_map.local_span_at(now[:, :2] + step * toward, radius)[1]  # highest there
    blocked = (top > under + RISER_M) & (now[:, 2] - radius < top)
    for leg, keep, h in zip(swing[blocked], now[blocked], top[blocked], strict=True):
        pos[leg, :2] = keep[:2]
        pos[leg, 2] = max(pos[leg, 2], h + radius + clearance)
        vel[leg, :2] = 0.0
        vel[leg, 2] = max(vel[leg, 2], 0.0)
        acc[leg] = 0.0
    held[swing[blocked]] = True
    return held


def land_on_sensed_ground(height_map, loaded, swinging, pos, vel, acc, *, radius: float,
                          speed: float, depth: float) -> None:
    """A swing foot the predictor lands in k ticks (``loaded`` (M, 4), within its horizon)
    stays under a ceiling ``speed * k * dt`` above its touchdown height, ``depth`` below the
    highest sensed terrain within ``radius`` of its reference; where it was above, it comes
    down at ``speed``. Only the height changes (``pos``, ``vel``, ``acc`` in place)."""
    legs = np.flatnonzero(swinging & loaded.any(axis=0))
    if not len(legs):
        return
    ticks = np.argmax(loaded[:, legs], axis=0)
    touchdown = height_map.local_span_at(pos[legs, :2], radius)[1] + radius - depth
    ceiling = touchdown + speed * ticks * CONTROL_DT_S
    above = pos[legs, 2] > ceiling
    legs, ceiling = legs[above], ceiling[above]
    pos[legs, 2] = ceiling
    vel[legs, 2] = np.minimum(vel[legs, 2], -speed)
    acc[legs, 2] = 0.0


__all__ = ["RISER_M", "land_on_sensed_ground", "lift_before_travel"]
