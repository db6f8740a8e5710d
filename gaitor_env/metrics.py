"""The project's locomotion metrics, computed from per-tick episode logs.

Every function takes plain arrays (ticks first, at the 400 Hz control rate), so the expert's and
Gaitor's evaluations, the benchmarks and the tests all compute the same numbers.
"""

from __future__ import annotations

import math

import numpy as np

from gaitor_env.constants import CONTROL_DT_S, NUM_LEGS

RMSE_WINDOW_S = 5.0
HEIGHT_BINS_CM = ((0.0, 5.0), (5.0, 10.0), (10.0, 12.5))
MIN_SWING_S = 0.05  # shorter flights are bounces, not swings
MIN_DRIFT_DISTANCE_M = 0.5
"""[m] the least forward distance over which :func:`lateral_drift_per_m` is measured."""


def tracking_rmse(planned: np.ndarray, commanded: np.ndarray, skip_s: float = 1.0,
                  window_s: float = RMSE_WINDOW_S, dt_s: float = CONTROL_DT_S) -> float:
    """[rad] joint-space RMSE between the planner's joints and the WBC's commanded joints.

    Args:
        planned, commanded: (T, 12) [rad] per tick.
        skip_s: the start (standing, first steps) left out.
        window_s: RMSE over consecutive windows of this length (the paper's 5 s), averaged;
            a log shorter than one window counts as one window.
    """
    err = np.asarray(planned) - np.asarray(commanded)
    err = err[int(round(skip_s / dt_s)):]
    if len(err) == 0:
        return float("nan")
    n = max(1, len(err) // int(round(window_s / dt_s)))
    windows = np.array_split(err, n)
    return float(np.mean([math.sqrt(np.mean(w ** 2)) for w in windows]))


def contact_events(contact: np.ndarray, min_swing_ticks: int) -> list[list[tuple[int, int]]]:
    """Per leg, the (lift-off tick, touchdown tick) of each complete swing."""
    contact = np.asarray(contact, dtype=bool)
    events = []
    for leg in range(contact.shape[1]):
        c = contact[:, leg]
        change = np.flatnonzero(np.diff(c.astype(int)))
        lifts = [i + 1 for i in change if c[i] and not c[i + 1]]
        lands = [i + 1 for i in change if not c[i] and c[i + 1]]
        swings = []
        for lift in lifts:
            land = next((t for t in lands if t > lift), None)
            if land is not None and land - lift >= min_swing_ticks:
                swings.append((lift, land))
        events.append(swings)
    return events


def swing_statistics(foot_world: np.ndarray, foot_base: np.ndarray, contact: np.ndarray,
                     dt_s: float = CONTROL_DT_S) -> tuple[np.ndarray, np.ndarray]:
    """Height and length [m] of every swing.

    Height is the apex of the foot above its lift-off point (world z); length is the
    horizontal travel of the foot in the base frame from lift-off to touchdown.

    Args:
        foot_world: (T, 4, 3) [m] foot centres, world frame.
        foot_base: (T, 4, 3) [m] foot centres, base frame.
        contact: (T, 4) contact flags.
    """
    heights, lengths = [], []
    for leg, swings in enumerate(contact_events(contact, int(round(MIN_SWING_S / dt_s)))):
        for lift, land in swings:
            z = foot_world[lift:land + 1, leg, 2]
            heights.append(z.max() - z[0])
            lengths.append(np.linalg.norm(foot_base[land, leg, :2] - foot_base[lift, leg, :2]))
    return np.array(heights), np.array(lengths)


def duty_factors(contact: np.ndarray) -> np.ndarray:
    """(4,) fraction of ticks each foot is in contact."""
    return np.asarray(contact, dtype=float).mean(axis=0)


def phase_lag_samples(contact: np.ndarray, dt_s: float = CONTROL_DT_S) -> list[np.ndarray]:
    """Per leg, (n, 3) rows (first tick, end tick of an LF cycle between two LF touchdowns,
    lag [cycles] of the leg's first touchdown in that cycle); LF itself has none."""
    events = contact_events(contact, int(round(MIN_SWING_S / dt_s)))
    lf = [land for _, land in events[0]]
    out = [np.zeros((0, 3))]
    for leg in range(1, NUM_LEGS):
        lands = np.array([land for _, land in events[leg]])
        rows = []
        for a, b in zip(lf[:-1], lf[1:], strict=True):
            inside = lands[(lands >= a) & (lands < b)]
            if len(inside):
                rows.append((a, b, (inside[0] - a) / (b - a)))
        out.append(np.array(rows).reshape(-1, 3))
    return out


def mean_lags(samples: list[np.ndarray]) -> np.ndarray:
    """(4,) circular means in [0, 1) of the lags of :func:`phase_lag_samples` rows (LF 0;
    NaN without any)."""
    lags = np.full(NUM_LEGS, np.nan)
    if any(len(s) for s in samples[1:]):
        lags[0] = 0.0
    for leg in range(1, NUM_LEGS):
        if len(samples[leg]):
            angle = np.angle(np.mean(np.exp(2j * np.pi * samples[leg][:, 2])))
            lags[leg] = (angle / (2 * np.pi)) % 1.0
    return lags


def phase_lags(contact: np.ndarray, dt_s: float = CONTROL_DT_S) -> np.ndarray:
    """(4,) phase lag of each leg's touchdowns behind LF's, in cycles [0, 1) (LF itself 0),
    averaged on the circle over LF's cycles. NaN where there is no cycle."""
    return mean_lags(phase_lag_samples(contact, dt_s))


def touchdown_points(foot_world: np.ndarray, contact: np.ndarray,
                     dt_s: float = CONTROL_DT_S) -> np.ndarray:
    """(K, 2) [m] world positions where feet touched down after a swing."""
    points = [foot_world[land, leg, :2]
              for leg, swings in enumerate(contact_events(contact, int(round(MIN_SWING_S / dt_s))))
              for _, land in swings]
    return np.array(points).reshape(-1, 2)


def start_frame_displacement(base_xy: np.ndarray, start_yaw: float) -> tuple[float, float]:
    """(forward, lateral) [m]: the base's displacement from its first to its last position in
    the start heading frame (x along the heading ``start_yaw`` [rad], y to its left).

    Args:
        base_xy: (T, 2) [m] base positions, world frame, T >= 1.
    """
    base_xy = np.asarray(base_xy, dtype=float)
    moved = base_xy[-1, :2] - base_xy[0, :2]
    cos, sin = math.cos(start_yaw), math.sin(start_yaw)
    return float(moved @ np.array([cos, sin])), float(moved @ np.array([-sin, cos]))


def lateral_drift_per_m(lateral_m: float, forward_m: float,
                        min_forward_m: float = MIN_DRIFT_DISTANCE_M) -> float:
    """Lateral drift per metre travelled: ``|lateral_m| / forward_m``, the sideways
    displacement from the start line (in the start heading frame, see
    :func:`start_frame_displacement`) over the forward distance [m], e.g. 0.1 for 10 cm
    sideways after 1 m. Meant for straight commands (vy = 0, yaw rate 0); NaN when the
    forward distance is under ``min_forward_m`` [m] (a fall at the start says nothing).
    """
    if not forward_m >= min_forward_m:
        return float("nan")
    return abs(lateral_m) / forward_m


def mean_and_std(values) -> dict:
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        return {"mean": float("nan"), "std": float("nan"), "n": 0}
    return {"mean": float(values.mean()), "std": float(values.std()), "n": int(values.size)}


def height_bin_order(label: str) -> float:
    """Sort key of :func:`height_bin` labels: by height, "flat" first."""
    if label == "flat":
        return -1.0
    return float(label.lstrip(">").split("-")[0].split()[0])


def height_bin(height_m: float) -> str:
    """Label of the height bin of a course's highest pallet ("flat" for none)."""
    cm = 100 * height_m
    if cm <= 0:
        return "flat"
    for low, high in HEIGHT_BINS_CM:
        if low < cm <= high + 1e-9:
            return f"{low:g}-{high:g} cm"
    return f">{HEIGHT_BINS_CM[-1][1]:g} cm"
