"""Top-view figures of pallet courses (matplotlib, no global pyplot state)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gaitor_env.io import atomic_path
from gaitor_env.terrain import MAX_PALLET_HEIGHT_M, TerrainSpec


def plot_course(terrain: TerrainSpec, path: str | Path, trajectory: np.ndarray | None = None,
                footholds: np.ndarray | None = None, title: str | None = None) -> Path:
    """Draw the course from above and write it as a PNG.

    Args:
        terrain: the course.
        path: where the PNG goes (written atomically).
        trajectory: optional (T, 2) [m] base positions, world frame.
        footholds: optional (K, 2) [m] touchdown positions, world frame.
        title: optional figure title.
    """
    from matplotlib import colormaps
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.cm import ScalarMappable
    from matplotlib.figure import Figure
    from matplotlib.patches import Polygon

    fig = Figure(figsize=(11, 4), dpi=120)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    cmap = colormaps["viridis"]
    for p in terrain.pallets:
        colour = cmap(p.height / MAX_PALLET_HEIGHT_M)
        ax.add_patch(Polygon(p.corners(), closed=True, facecolor=colour, edgecolor="k", alpha=0.8))
        ax.annotate(f"{100 * p.height:.1f} cm", p.center, ha="center", va="center", fontsize=8,
                    color="w" if p.height < 0.08 else "k")
    x, y, yaw = terrain.start
    ax.plot([x], [y], "k^", ms=9, label="start")
    ax.arrow(x, y, 0.3 * np.cos(yaw), 0.3 * np.sin(yaw), width=0.02, color="k")
    ax.axvline(terrain.goal_x, color="tab:red", ls="--", label="goal line")
    if trajectory is not None and len(trajectory):
        ax.plot(trajectory[:, 0], trajectory[:, 1], color="tab:orange", lw=1.5, label="base")
    if footholds is not None and len(footholds):
        ax.plot(footholds[:, 0], footholds[:, 1], ".", color="tab:blue", ms=3, label="footholds")
    xmax = max(terrain.goal_x, max((p.x_extent()[1] for p in terrain.pallets), default=0)) + 0.5
    ax.set_xlim(min(x, 0.0) - 0.8, xmax)
    half = 1.5  # at least +-1.5 m, and wide enough for the whole path
    if trajectory is not None and len(trajectory):
        half = max(half, float(np.abs(trajectory[:, 1] - y).max()) + 0.3)
    ax.set_ylim(y - half, y + half)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(title or f"pallet course, friction {terrain.friction:.2f}")
    sm = ScalarMappable(cmap=cmap)
    sm.set_clim(0, 100 * MAX_PALLET_HEIGHT_M)
    fig.colorbar(sm, ax=ax, label="pallet height [cm]", shrink=0.8)
    return save_figure(fig, path)


def save_figure(fig, path: str | Path) -> Path:
    """Write a matplotlib figure as PNG atomically (a partial file never appears at ``path``)."""
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", bbox_inches="tight")
    return path
