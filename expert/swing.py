"""Swing-foot trajectories: lift, travel high, descend onto the planned foothold.

The vertical profile rises to the apex over the first part of the swing, holds it, and
descends over the last part; the horizontal travel happens in between. So the foot is high
before it moves over a pallet edge and comes down almost vertically onto the foothold, and a
step-up never drags the toe into the riser. Every segment is a minimum-jerk polynomial, so
position, velocity and acceleration are continuous.

The apex is terrain-aware: at least the gait's nominal height above the higher end of the
swing, and a clearance above the highest terrain under the straight path between the ends.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable

import numpy as np


@dataclasses.dataclass(frozen=True)
class SwingConfig:
    """Shape of the swing (fractions of the swing duration)."""

    rise_end: float = 0.4  # the apex height is reached here
    fall_start: float = 0.6  # the descent starts here
    travel_start: float = 0.1  # horizontal travel starts here
    travel_end: float = 0.85  # ... and ends here
    obstacle_clearance_m: float = 0.06  # foot centre above the highest terrain under the path
    path_samples: int = 12
    # The swing ends below the planned surface, still descending: the foot meets the ground
    # slightly early with some speed, so the contact is certain (a foot that arrives at the
    # surface at rest can hover on it with no force).
    touchdown_depth_m: float = 0.02
    touchdown_speed_mps: float = 0.3
    late_descent_mps: float = 0.3  # keep lowering at this speed when touchdown is late
    max_late_descent_m: float = 0.08


def min_jerk(u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimum-jerk blend b(u) on [0, 1] with its first and second derivatives (floats for a
    float ``u``, arrays for an array)."""
    u = min(max(u, 0.0), 1.0) if isinstance(u, float) else np.clip(u, 0.0, 1.0)
    u2 = u * u
    return (u2 * u * (10 - 15 * u + 6 * u2), 30 * u2 * (1 - 2 * u + u2),
            60 * u * (1 - 3 * u + 2 * u2))


def swing_apex(start: np.ndarray, target: np.ndarray, nominal_height_m: float,
               height_at: Callable[[np.ndarray], np.ndarray], foot_radius_m: float,
               config: SwingConfig = SwingConfig()) -> np.ndarray:
    """(k,) apex height [m, world z of the foot centre] of swings from ``start`` to ``target``
    (each (k, 3), foot centres)."""
    u = _path_fractions(config.path_samples)
    path = start[:, None, :2] + (target - start)[:, None, :2] * u[None, :, None]  # (k, S, 2)
    ground = height_at(path).max(axis=1)  # (k,)
    return np.maximum(np.maximum(start[:, 2], target[:, 2]) + nominal_height_m,
                      ground + foot_radius_m + config.obstacle_clearance_m)


@functools.lru_cache(maxsize=4)
def _path_fractions(samples: int) -> np.ndarray:
    """(samples,) evenly spaced fractions of a swing path from 0 to 1 (read-only)."""
    u = np.linspace(0.0, 1.0, samples)
    u.setflags(write=False)
    return u


def swing_reference(start: np.ndarray, target: np.ndarray, apex: np.ndarray,
                    progress: np.ndarray, duration_s: np.ndarray,
                    config: SwingConfig = SwingConfig(),
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity and acceleration (each (k, 3), world) of ``k`` swinging feet
    (:func:`swing_point` of each).

    Args:
        start: (k, 3) [m] foot centres at lift-off.
        target: (k, 3) [m] planned foot centres at touchdown.
        apex: (k,) [m] apex heights.
        progress: (k,) swing progress; beyond 1 the touchdown is late and the foot keeps
            descending at ``late_descent_mps`` (at most ``max_late_descent_m``).
        duration_s: (k,) swing durations [s] (or one for all).
    """
    s = np.asarray(progress, dtype=float)
    duration_s = np.broadcast_to(np.asarray(duration_s, dtype=float), s.shape)
    feet = [swing_point(*leg, config) for leg in zip(
        np.asarray(start, dtype=float).tolist(), np.asarray(target, dtype=float).tolist(),
        np.asarray(apex, dtype=float).tolist(), s.tolist(), duration_s.tolist(), strict=True)]
    return tuple(np.array([foot[k] for foot in feet]).reshape(-1, 3) for k in range(3))


def swing_point(start: list[float], target: list[float], apex: float, progress: float,
                duration_s: float, config: SwingConfig = SwingConfig(),
                ) -> tuple[list[float], list[float], list[float]]:
    """Position, velocity and acceleration (each 3 floats, world) of one swinging foot from
    ``start`` to ``target`` (3 floats each, [m]) over ``apex`` [m] at ``progress`` of its
    ``duration_s`` [s] swing (see :func:`swing_reference`)."""
    c, s = config, progress
    span = c.travel_end - c.travel_start
    b, db, ddb = min_jerk((s - c.travel_start) / span)
    rate = span * duration_s
    (x0, y0, z0), (x1, y1, z1) = start, target
    dx, dy, vel_b, acc_b = x1 - x0, y1 - y0, db / rate, ddb / (rate * rate)
    bottom = z1 - c.touchdown_depth_m
    if s < c.fall_start:
        z = _quintic_point(s / c.rise_end, z0, apex, 0.0, c.rise_end * duration_s)
    else:
        z = _quintic_point((s - c.fall_start) / (1.0 - c.fall_start), apex, bottom,
                           -c.touchdown_speed_mps, (1.0 - c.fall_start) * duration_s)
    if s > 1.0:
        depth = min((s - 1.0) * duration_s * c.late_descent_mps, c.max_late_descent_m)
        still = depth < c.max_late_descent_m
        z = (bottom - depth, -c.late_descent_mps if still else 0.0, 0.0)
    return ([x0 + dx * b, y0 + dy * b, z[0]], [dx * vel_b, dy * vel_b, z[1]],
            [dx * acc_b, dy * acc_b, z[2]])


def quintic_to(u, p0, p1, v1, duration) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Quintic from rest at ``p0`` to ``p1`` with velocity ``v1`` and no acceleration, at
    fraction ``u`` (clipped to [0, 1]) of ``duration``; arrays broadcast."""
    u = np.clip(u, 0.0, 1.0)
    return _quintic(u, u ** 3, u ** 2, p0, p1, v1, duration, duration ** 2)


def _quintic(u, u3, u2, p0, p1, v1, duration, duration2):
    """:func:`quintic_to` at the clipped ``u`` with its powers ``u3``, ``u2`` and
    ``duration2`` given (numpy's array powers and Python's float powers differ in the last
    bit: a caller on floats passes the powers an array would have)."""
    d, w = p1 - p0, v1 * duration
    a3, a4, a5 = 10 * d - 4 * w, -15 * d + 7 * w, 6 * d - 3 * w
    pos = p0 + u3 * (a3 + u * (a4 + u * a5))
    vel = u2 * (3 * a3 + u * (4 * a4 + 5 * u * a5)) / duration
    acc = u * (6 * a3 + u * (12 * a4 + 20 * u * a5)) / duration2
    return pos, vel, acc


def _quintic_point(u: float, p0: float, p1: float, v1: float,
                   duration: float) -> tuple[float, float, float]:
    """:func:`quintic_to` of one float ``u``, to the bit what it gives for an array of them."""
    u = min(max(u, 0.0), 1.0)
    pos, vel, acc = _quintic(u, float(np.power(u, 3)), u * u, p0, p1, v1, duration,
                             duration * duration)
    return pos, vel, acc
