"""Footprint geometry of the course checks: overlap of two boxes and the pairs that can overlap."""

from __future__ import annotations

import math

import numpy as np

_OVERLAP_TOL_M = 1e-9
_BOUNDS_MARGIN_M = 1e-6  # bounding boxes farther apart than this cannot overlap, even rounded


def footprints_overlap(a: np.ndarray, b: np.ndarray) -> bool:
    """Separating-axis test of two convex quadrilaterals (4, 2); touching does not count."""
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=0) - poly
        for nx, ny in np.stack([-edges[:, 1], edges[:, 0]], 1):
            pa, pb = a @ (nx, ny), b @ (nx, ny)
            scale = math.hypot(nx, ny)
            if pa.max() <= pb.min() + _OVERLAP_TOL_M * scale or \
                    pb.max() <= pa.min() + _OVERLAP_TOL_M * scale:
                return False
    return True


def close_pairs(footprints: list[np.ndarray]) -> list[tuple[int, int]]:
    """Pairs ``(i, j)``, ``i < j``, in lexicographic order, of footprints (4, 2) [m] whose
    bounding boxes come within ``_BOUNDS_MARGIN_M`` of each other: all pairs that can overlap.

    A sweep along x finds the pairs whose x ranges meet (sorting plus one window per box), so
    the work grows with the number of such pairs, not with the square of the pallet count.
    """
    if len(footprints) < 2:
        return []
    corners = np.stack(footprints)  # (P, 4, 2) [m]
    low, high = corners.min(axis=1) - _BOUNDS_MARGIN_M, corners.max(axis=1)  # (P, 2) [m]
    order = np.argsort(low[:, 0], kind="stable")
    ends = np.searchsorted(low[order, 0], high[order, 0], side="left")
    pairs = []
    for k, end in enumerate(ends.tolist()):
        a, others = int(order[k]), order[k + 1:max(end, k + 1)]
        meet = others[(low[others, 1] < high[a, 1]) & (low[a, 1] < high[others, 1])]
        pairs += [(min(a, b), max(a, b)) for b in meet.tolist()]
    return sorted(pairs)
