"""Latent-space analysis of a trained Gaitor (paper, Sec. 4.1 and appendix).

- :func:`encode_episodes`: the posterior means along expert episodes, with contacts and gait.
- :func:`phase_monotonicity`: how steadily atan2(z0, z1) advances;
  :func:`revolutions_per_cycle`: how far it turns per gait cycle.
- :func:`decode_orbit`: decode an elliptical latent trajectory (what the planner commands)
  into a gait; :func:`swing_grid` measures decoded swing height and length over a grid of
  ellipse amplitudes along z0 and z1, :func:`axis_correlations` their correlations.
- ``plot_*``: the figures of ``scripts/plot_latent.py``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import torch

from gaitor.checkpoint import GaitorBundle
from gaitor.data import EpisodeArrays, build_windows, window_ends
from gaitor.state import STATE_SLICES
from gaitor_env import metrics
from gaitor_env.commands import default_cadence
from gaitor_env.constants import CONTROL_DT_S
from gaitor_env.gaits import GAIT_LABELS, GAIT_TABLE, GaitName, between_gaits

if TYPE_CHECKING:
    from matplotlib.figure import Figure

ANALYSIS_SPEED: dict[GaitName, float] = {
    name: spec.analysis_speed_mps for name, spec in GAIT_TABLE.items()}
"""Forward speed [m/s] at which each gait is decoded (the gait table's analysis speed)."""


@torch.no_grad()
def encode_episodes(bundle: GaitorBundle, data: EpisodeArrays, episodes, stride: int = 2) -> dict:
    """Posterior means (K, latent), z_g (K, terrain latent), contacts (K, 4), gait labels and
    episode ids of the windows of ``episodes`` (every ``stride`` ticks)."""
    ends = window_ends(data, np.asarray(episodes), bundle.window, stride=stride)
    means, zgs = [], []
    for i in range(0, len(ends), 2048):
        w = bundle.normalizer.apply(build_windows(data, ends[i:i + 2048], bundle.window))
        mean, _ = bundle.vae.encode(torch.as_tensor(w["encoder"]))
        means.append(mean.numpy())
        zgs.append(bundle.vae.encode_terrain(torch.as_tensor(w["terrain"])).numpy())
    return {"z": np.concatenate(means), "z_g": np.concatenate(zgs), "ends": ends,
            "contact": data.contact[ends], "gait": data.gait[ends],
            "episode": data.episode[ends]}


def phase_monotonicity(z: np.ndarray, dims: tuple[int, int], episode: np.ndarray) -> float:
    """Fraction of consecutive samples at which phi = atan2(z0, z1) moves in its episode's
    dominant direction (the planner assumes it advances steadily)."""
    good, total = 0, 0
    for e in np.unique(episode):
        zz = z[episode == e]
        if len(zz) < 3:
            continue
        phi = np.arctan2(zz[:, dims[0]], zz[:, dims[1]])
        step = np.angle(np.exp(1j * np.diff(phi)))
        direction = np.sign(np.median(step)) or 1.0
        good += int(np.sum(step * direction > 0))
        total += len(step)
    return good / total if total else float("nan")


def revolutions_per_cycle(z: np.ndarray, dims: tuple[int, int], episode: np.ndarray,
                          contact: np.ndarray) -> float:
    """Net turns of phi = atan2(z0, z1) per gait cycle (LF touchdown to LF touchdown), summed
    over the episodes: 1 when the phase goes once round per cycle, however unevenly."""
    turns, cycles = 0.0, 0
    for e in np.unique(episode):
        m = episode == e
        touchdowns = np.flatnonzero(np.diff(contact[m, 0].astype(int)) == 1) + 1
        if len(touchdowns) < 2:
            continue
        first, last = touchdowns[0], touchdowns[-1]
        phi = np.unwrap(np.arctan2(z[m, dims[0]], z[m, dims[1]])[first:last + 1])
        turns += float(abs(phi[-1] - phi[0])) / (2 * np.pi)
        cycles += len(touchdowns) - 1
    return turns / cycles if cycles else float("nan")


def gait_context(bundle: GaitorBundle, gait: GaitName | float,
                 encoded: dict | None = None) -> dict:
    """Decoding context of a gait (a name, or any label in [-1, 1]): command, label,
    flat-ground z_g and the mean of the other latent dimensions over that gait's windows
    (zeros without data). Between the named gaits the speed is interpolated."""
    label = GAIT_LABELS[gait] if isinstance(gait, str) else float(gait)
    speed = between_gaits(label, ANALYSIS_SPEED)
    norm = bundle.normalizer
    command = np.array([speed, 0.0, 0.0], dtype=np.float32)
    flat = np.zeros((1, bundle.window.terrain_history, 2), dtype=np.float32)
    terrain = (flat - norm.stats["terrain"][0]) / norm.stats["terrain"][1]
    with torch.no_grad():
        z_g = bundle.vae.encode_terrain(torch.as_tensor(terrain, dtype=torch.float32))[0]
    z_mean = np.zeros(bundle.vae.config.latent_dim, dtype=np.float32)
    if encoded is not None and np.any(encoded["gait"] == label):
        z_mean = encoded["z"][encoded["gait"] == label].mean(axis=0).astype(np.float32)
    cmd = (command - norm.stats["command"][0]) / norm.stats["command"][1]
    return {"label": label, "command": torch.as_tensor(cmd, dtype=torch.float32),
            "z_g": z_g, "z_mean": z_mean, "cadence": default_cadence(label)}


def orbit_phase(context: dict, cycles: float) -> np.ndarray:
    """(T,) [rad] the phase of ``cycles`` gait cycles at the context's cadence, per tick."""
    ticks = int(round(cycles / (context["cadence"] * CONTROL_DT_S)))
    return 2 * math.pi * context["cadence"] * CONTROL_DT_S * np.arange(ticks)


@torch.no_grad()
def decode_orbit(bundle: GaitorBundle, context: dict, amplitude,
                 cycles: float = 3.0, dims: tuple[int, int] | None = None) -> dict:
    """Decode z0 = a sin(phi), z1 = b cos(phi), phi advancing at the gait's cadence; the
    first decoded state of every tick strings together into a gait. ``amplitude`` is (a, b),
    each a number or one per tick; ``dims`` replaces the bundle's (z0, z1) dimensions.
    Returns the decoded states (T, 62) (physical units) and contact probabilities (T, 4)."""
    phi = orbit_phase(context, cycles)
    ticks = len(phi)
    z = np.tile(context["z_mean"], (ticks, 1))
    d0, d1 = dims or bundle.latent_dims
    z[:, d0] = amplitude[0] * np.sin(phi)
    z[:, d1] = amplitude[1] * np.cos(phi)
    z = torch.as_tensor(z, dtype=torch.float32)
    z_g = context["z_g"].expand(ticks, -1)
    cmd = context["command"].expand(ticks, -1)
    gait = torch.full((ticks, 1), float(context["label"]))
    states = bundle.vae.decode(z, z_g, cmd, gait)[:, 0].numpy()
    contact = torch.sigmoid(bundle.vae.contact_logits(z, cmd, gait)[:, 0]).numpy()
    return {"states": bundle.normalizer.denormalize("decoder", states), "contact": contact}


@torch.no_grad()
def planned_radius(bundle: GaitorBundle, context: dict, cycles: float) -> np.ndarray:
    """(T,) the planner's radius along :func:`orbit_phase` on the context's terrain."""
    phi = torch.as_tensor(orbit_phase(context, cycles), dtype=torch.float32)
    radius, _ = bundle.planner(phi, context["z_g"].expand(len(phi), -1))
    return radius.numpy()


INTERMEDIATE_LABELS = np.linspace(1, -1, 9)
"""Gait labels at which :func:`intermediate_gaits` decodes by default: trot to pace by 0.25."""
INTERMEDIATE_LABELS.setflags(write=False)


def intermediate_gaits(bundle: GaitorBundle, labels: np.ndarray = INTERMEDIATE_LABELS,
                       cycles: float = 6.0) -> dict:
    """The decoder's gait at each label, open loop: the planner's orbit decoded on flat
    ground, its predicted contacts measured (duty factors, LF-LH lag)."""
    out = {"gait_label": [], "lf_lh_lag": [], "duty_factors": []}
    for g in labels:
        context = gait_context(bundle, float(g))
        radius = planned_radius(bundle, context, cycles)
        contact = decode_orbit(bundle, context, (radius, radius), cycles)["contact"] > 0.5
        out["gait_label"].append(float(g))
        out["lf_lh_lag"].append(float(metrics.phase_lags(contact)[1]))
        out["duty_factors"].append(metrics.duty_factors(contact).round(3).tolist())
    return out


def decoded_swings(orbit: dict) -> tuple[float, float]:
    """Mean swing height and length [m] of a decoded gait (feet in the base frame)."""
    feet = orbit["states"][:, STATE_SLICES["ee"]].reshape(-1, 4, 3)
    heights, lengths = metrics.swing_statistics(feet, feet, orbit["contact"] > 0.5)
    if heights.size == 0:
        return float("nan"), float("nan")
    return float(heights.mean()), float(lengths.mean())


def swing_grid(bundle: GaitorBundle, context: dict, amplitudes: np.ndarray) -> dict:
    """Decoded swing height and length [m] over the grid ``amplitudes`` x ``amplitudes``
    of ellipse half-axes along z0 (rows) and z1 (columns)."""
    n = len(amplitudes)
    height, length = np.full((n, n), np.nan), np.full((n, n), np.nan)
    for i, a in enumerate(amplitudes):
        for j, b in enumerate(amplitudes):
            height[i, j], length[i, j] = decoded_swings(decode_orbit(bundle, context, (a, b)))
    return {"amplitudes": amplitudes, "height": height, "length": length}


def axis_correlations(grid: dict) -> dict:
    """Pearson correlations of decoded swing height/length with the z0 and z1 amplitudes."""
    a, b = np.meshgrid(grid["amplitudes"], grid["amplitudes"], indexing="ij")
    out = {}
    for name in ("height", "length"):
        value = grid[name]
        ok = np.isfinite(value)
        for axis, amp in (("z0", a), ("z1", b)):
            if ok.sum() > 2 and np.std(value[ok]) > 0:
                out[f"{name}_vs_{axis}"] = float(np.corrcoef(value[ok], amp[ok])[0, 1])
            else:
                out[f"{name}_vs_{axis}"] = float("nan")
    return out


# --- figures ----------------------------------------------------------------------------------

CONTACT_COLOURS = {"LF+RH": "tab:green", "RF+LH": "tab:red", "LF+LH": "tab:olive",
                   "RF+RH": "tab:purple", "three": "tab:orange", "all four": "tab:blue",
                   "other": "0.75"}


def contact_classes(contact: np.ndarray) -> np.ndarray:
    """The paper's colour classes of contact states (LEGS order LF, LH, RF, RH): the trot's
    diagonal pairs and all four feet, plus the pace's lateral pairs and the crawl's three."""
    c = np.asarray(contact) > 0.5
    out = np.full(len(c), "other", dtype=object)
    pairs = {"LF+RH": (0, 3), "RF+LH": (2, 1), "LF+LH": (0, 1), "RF+RH": (2, 3)}
    for name, legs in pairs.items():
        out[c[:, list(legs)].all(axis=1) & (c.sum(axis=1) == 2)] = name
    out[c.sum(axis=1) == 3] = "three"
    out[c.all(axis=1)] = "all four"
    return out


def _figure(w: float, h: float) -> Figure:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), dpi=110)
    FigureCanvasAgg(fig)
    return fig


def plot_variance(bundle: GaitorBundle) -> Figure:
    fig = _figure(6, 3)
    ax = fig.add_subplot()
    var = bundle.posterior_variance
    colours = ["tab:orange" if i in bundle.latent_dims else "tab:gray" for i in range(len(var))]
    ax.bar(range(len(var)), var, color=colours)
    ax.set_xlabel("latent dimension")
    ax.set_ylabel("mean posterior variance")
    ax.set_title(f"z0, z1 = dims {bundle.latent_dims[0]}, {bundle.latent_dims[1]} (orange)")
    return fig


def plot_plane(encoded: dict, dims: tuple[int, int], gait: GaitName) -> Figure:
    fig = _figure(4.5, 4.5)
    ax = fig.add_subplot()
    sel = encoded["gait"] == GAIT_LABELS[gait]
    classes = contact_classes(encoded["contact"][sel])
    z = encoded["z"][sel]
    for name, colour in CONTACT_COLOURS.items():
        m = classes == name
        if m.any():
            ax.scatter(z[m, dims[0]], z[m, dims[1]], s=2, color=colour, label=name)
    ax.set_xlabel("z0")
    ax.set_ylabel("z1")
    ax.set_aspect("equal")
    ax.legend(markerscale=5, fontsize=7, loc="upper right")
    ax.set_title(f"{gait}: latent plane by contact state")
    return fig


def plot_oscillations(bundle: GaitorBundle, context: dict, amplitude: float = 2.0) -> Figure:
    """Each latent dimension oscillated alone, decoded: LF foot height and swing contact."""
    n = bundle.vae.config.latent_dim
    fig = _figure(12, 1.6 * ((n + 1) // 2))
    for d in range(n):
        ax = fig.add_subplot((n + 1) // 2, 2, d + 1)
        dims = bundle.latent_dims
        other = dims[1] if d != dims[1] else dims[0]  # held at 0 (amplitude 0)
        orbit = decode_orbit(bundle, context, (amplitude, 0.0), cycles=2, dims=(d, other))
        feet = orbit["states"][:, STATE_SLICES["ee"]].reshape(-1, 4, 3)
        t = np.arange(len(feet)) * CONTROL_DT_S
        ax.plot(t, feet[:, 0, 2], lw=1, label="LF foot z (base)")
        ax.plot(t, feet[:, 3, 2], lw=1, label="RH foot z (base)")
        ax.set_title(f"dim {d}" + (" (z0/z1)" if d in dims else ""), fontsize=8)
        ax.tick_params(labelsize=6)
        if d == 0:
            ax.legend(fontsize=6, loc="upper right")
        if d >= n - 2:
            ax.set_xlabel("time [s]", fontsize=7)
    fig.suptitle(f"each latent dimension oscillated alone (amplitude {amplitude}), decoded: "
                 "foot height in the base frame [m]", fontsize=9)
    fig.tight_layout()
    return fig


def plot_isocontours(grid: dict, gait: GaitName) -> Figure:
    fig = _figure(9, 4)
    a = grid["amplitudes"]
    for k, name in enumerate(("height", "length")):
        ax = fig.add_subplot(1, 2, k + 1)
        cs = ax.contour(a, a, 100 * grid[name].T, levels=8)
        ax.clabel(cs, fontsize=7, fmt="%.1f")
        ax.set_xlabel("ellipse half-axis along z0")
        ax.set_ylabel("ellipse half-axis along z1")
        ax.set_title(f"{gait}: decoded swing {name} [cm]")
    fig.tight_layout()
    return fig
