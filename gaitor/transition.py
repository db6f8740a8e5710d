"""The gait-transition experiment (paper, Sec. 4.1, Fig. 1 and Fig. 6).

While walking on flat ground the gait label is ramped trot (1) -> crawl (0) -> pace (-1) and
back, slowing down before the pace as in the paper. Measured: falls, and, as functions of the
gait label, the per-leg duty factors and the phase lag of LH behind LF (trot about half a
cycle, pace about none, the crawl in between): the intermediate gaits the paper reports.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import gymnasium as gym
import numpy as np

from gaitor_env import metrics
from gaitor_env.commands import Command, CommandSchedule
from gaitor_env.constants import CONTROL_DT_S, ENV_ID, LEGS, NUM_LEGS
from gaitor_env.gaits import GAIT_LABELS
from gaitor_env.policy import last_tick
from gaitor_env.terrain import TerrainSpec

if TYPE_CHECKING:
    from matplotlib.figure import Figure

# (time [s], vx [m/s], gait label): keyframes of the linear schedule.
TRANSITION_KEYFRAMES = ((0.0, 0.35, 1.0), (3.0, 0.35, 1.0), (9.0, 0.15, 0.0), (12.0, 0.15, 0.0),
                        (17.0, 0.1, -1.0), (20.0, 0.1, -1.0), (25.0, 0.15, 0.0),
                        (28.0, 0.15, 0.0), (34.0, 0.35, 1.0), (36.0, 0.35, 1.0))


def transition_schedule(keyframes=TRANSITION_KEYFRAMES) -> CommandSchedule:
    return CommandSchedule(times=tuple(k[0] for k in keyframes),
                           commands=tuple(Command(vx=k[1], gait=k[2]) for k in keyframes),
                           interpolation="linear")


@dataclasses.dataclass(frozen=True)
class TransitionRun:
    seed: int
    fell: bool
    seconds: float
    time: np.ndarray  # (T,) [s]
    gait_label: np.ndarray  # (T,) commanded
    contact: np.ndarray  # (T, 4)
    latent: np.ndarray  # (T, 2) (z0, z1) after the planner's overwrite, if the policy has one


def run_transition(policy, seed: int, keyframes=TRANSITION_KEYFRAMES) -> TransitionRun:
    """One transition episode of ``policy`` on flat ground."""
    from gaitor.policy import GaitorPolicy, GaitorTick  # (here: it pulls in the WBC and torch)

    dims = list(policy.bundle.latent_dims) if isinstance(policy, GaitorPolicy) else [0, 1]
    schedule = transition_schedule(keyframes)
    seconds = keyframes[-1][0]
    env = gym.make(ENV_ID, terrain=TerrainSpec.flat(), command=schedule,
                   max_episode_steps=int(seconds / CONTROL_DT_S) + 10).unwrapped
    obs, _ = env.reset(seed=seed)
    rows, fell, start = [], False, True
    for _ in range(int(round(seconds / CONTROL_DT_S))):
        action, _ = policy.predict(obs, episode_start=np.array([start]))
        start = False
        obs, _, terminated, _, info = env.step(action)
        tick = last_tick(policy)
        latent = tick.latent[dims] if isinstance(tick, GaitorTick) else np.zeros(2)
        rows.append((obs["time"][0], obs["command"][3], obs["foot_contact"].copy(), latent))
        if terminated:
            fell = info.get("termination_reason", "") != ""
            break
    t, g, c, z = (np.array(v) for v in zip(*rows, strict=True))
    return TransitionRun(seed, fell, len(t) * CONTROL_DT_S, t, g, c, z)


def _transition_worker(job) -> list[TransitionRun]:
    make_policy, seeds, keyframes = job
    policy = make_policy()
    return [run_transition(policy, seed, keyframes) for seed in seeds]


def run_transitions(make_policy, seeds, workers: int = 1,
                    keyframes=TRANSITION_KEYFRAMES) -> list[TransitionRun]:
    """Transition episodes of a fresh policy from ``make_policy`` (picklable) over ``seeds``,
    in ``workers`` processes, in seed order."""
    from gaitor_env.evaluation import map_seeds

    runs = map_seeds(lambda part: (make_policy, part, keyframes), _transition_worker, seeds,
                     workers)
    return sorted(runs, key=lambda r: r.seed)


def by_gait_label(run: TransitionRun, bins: np.ndarray | None = None) -> dict:
    """Duty factors and LF-LH lag per gait-label bin (centres of ``bins``, +-half a step;
    default: nine from -1 to 1)."""
    bins = np.linspace(-1, 1, 9) if bins is None else bins
    half = (bins[1] - bins[0]) / 2
    out = {"gait_label": [], "duty_factors": [], "lf_lh_lag": [], "ticks": []}
    # Lags are measured once over the whole run; a bin takes the LF cycles during which the
    # label stays in it (never a cycle spliced from two passes of the label through the bin).
    samples = metrics.phase_lag_samples(run.contact)
    for centre in bins:
        in_bin = np.abs(run.gait_label - centre) <= half + 1e-9
        if in_bin.sum() < int(1.0 / CONTROL_DT_S):  # under a second of data
            continue
        inside = [np.array([in_bin[int(a):int(b)].all() for a, b, _ in rows], dtype=bool)
                  for rows in samples]
        lags = metrics.mean_lags([rows[keep] for rows, keep in zip(samples, inside, strict=True)])
        out["gait_label"].append(float(centre))
        out["duty_factors"].append(metrics.duty_factors(run.contact[in_bin]).tolist())
        out["lf_lh_lag"].append(float(lags[1]))
        out["ticks"].append(int(in_bin.sum()))
    return out


def format_by_gait_label(table: dict) -> str:
    """The lines of a :func:`by_gait_label` (or open-loop) table, one per gait label."""
    return "\n".join(
        f"  g = {g:+.2f}   LF-LH phase lag {lag:.3f} cycles   duty factors "
        + " ".join(f"{d:.2f}" for d in duty)
        for g, lag, duty in zip(table["gait_label"], table["lf_lh_lag"], table["duty_factors"],
                                 strict=True))


def lag_monotone(table: dict) -> bool:
    """Whether the LF-LH lag moves monotonically from trot to pace, unwrapped from 0.5."""
    order = np.argsort(table["gait_label"])[::-1]  # trot (1) first
    lags = np.array(table["lf_lh_lag"])[order]
    lags = lags[np.isfinite(lags)]
    if len(lags) < 3:
        return False
    unwrapped = np.unwrap(2 * np.pi * lags) / (2 * np.pi)
    steps = np.diff(unwrapped)
    return bool(np.all(steps >= -0.03) or np.all(steps <= 0.03))


def plot_transition(run: TransitionRun) -> Figure:
    """Contact schedule over time with the gait label (paper, Fig. 1 bottom rows), and the
    z0-z1 trajectory where the label is held at trot, crawl and pace, its points coloured by
    the contact state (Fig. 1, second row)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from gaitor.analysis import CONTACT_COLOURS, contact_classes

    fig = Figure(figsize=(13, 5), dpi=110)
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(2, 5)
    ax = fig.add_subplot(grid[0, :2])
    for leg in range(NUM_LEGS):
        on = run.contact[:, leg] > 0
        ax.fill_between(run.time, leg - 0.4, leg + 0.4, where=on, step="mid", color="k", lw=0)
    ax.set_yticks(range(NUM_LEGS), list(LEGS))
    ax.set_title("contact schedule (black: foot down)")
    label = fig.add_subplot(grid[1, :2], sharex=ax)
    label.plot(run.time, run.gait_label)
    label.set_ylabel("gait label g")
    label.set_xlabel("time [s]")
    classes = contact_classes(run.contact)
    for k, (name, g) in enumerate(GAIT_LABELS.items()):
        plane = fig.add_subplot(grid[:, 2 + k])
        held = np.abs(run.gait_label - g) < 1e-6
        for cls, colour in CONTACT_COLOURS.items():
            m = held & (classes == cls)
            if m.any():
                plane.scatter(run.latent[m, 0], run.latent[m, 1], s=2, color=colour, label=cls)
        plane.set_xlabel("z0")
        plane.set_ylabel("z1")
        plane.set_aspect("equal")
        plane.set_title(f"g = {g:+.0f} ({name})" if held.any() else f"{name}: not reached")
        if held.any():
            plane.legend(markerscale=4, fontsize=6, loc="upper right")
    fig.tight_layout()
    return fig
