"""Load hand-over before a lift-off: normal-force caps that ramp a foot's load down."""

from __future__ import annotations

import numpy as np

from expert.wbc.controller import WBCConfig


def unloading_caps(stance: np.ndarray, to_liftoff_s: np.ndarray, unload_s: float,
                   wbc: WBCConfig) -> np.ndarray | None:
    """(4,) [N] normal-force caps of the WBC that ramp a stance foot's load down over the last
    ``unload_s`` before its lift-off, so the others take it over smoothly; None when no foot
    is unloading or fewer than two would keep their full load."""
    unloading = stance & (to_liftoff_s < unload_s)
    if not unloading.any() or (stance & ~unloading).sum() < 2:
        return None
    ramp = np.clip(to_liftoff_s / unload_s, 0.0, 1.0)
    caps = wbc.min_normal_force_n + (wbc.max_normal_force_n - wbc.min_normal_force_n) * ramp
    return np.where(unloading, caps, wbc.max_normal_force_n)
