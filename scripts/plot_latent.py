"""Latent-space analysis of a trained Gaitor: figures and the measured z0-z1 structure.

    python scripts/plot_latent.py --checkpoint gaitor/weights/gaitor.pt \\
        --data outputs/datasets/gaitor/pallets-v0 --out outputs/latent
"""

import argparse
import json
from pathlib import Path

import numpy as np

from gaitor import analysis
from gaitor.checkpoint import load_checkpoint
from gaitor.data import load_dataset, split_episodes
from gaitor_env.gaits import GAIT_LABELS, GAIT_NAMES
from gaitor_env.plotting import save_figure


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--checkpoint", type=Path, required=True)
    p.add_argument("--data", required=True, nargs="+",
                   help="the dataset folder(s) the model was trained on, in the same order "
                        "(its held-out episodes are analysed)")
    p.add_argument("--out", type=Path, default=Path("outputs/latent"))
    p.add_argument("--grid", type=int, default=7, help="ellipse amplitudes per axis")
    args = p.parse_args()
    bundle = load_checkpoint(args.checkpoint)
    data = load_dataset(args.data)
    _, val = split_episodes(len(data.starts), bundle.window)
    encoded = analysis.encode_episodes(bundle, data, val if len(val) else [0])
    report = {"latent_dims": list(bundle.latent_dims),
              "posterior_variance": bundle.posterior_variance.round(4).tolist(),
              "phase_monotone_fraction": {}, "phase_revolutions_per_cycle": {},
              "swing_axis_correlations": {}}
    save_figure(analysis.plot_variance(bundle), args.out / "posterior_variance.png")
    radius = float(np.median(np.hypot(encoded["z"][:, bundle.latent_dims[0]],
                                      encoded["z"][:, bundle.latent_dims[1]])))
    amplitudes = np.linspace(0.3, 1.7, args.grid) * max(radius, 1e-3)
    for gait in GAIT_NAMES:
        sel = encoded["gait"] == GAIT_LABELS[gait]
        if not sel.any():
            continue
        report["phase_monotone_fraction"][gait] = analysis.phase_monotonicity(
            encoded["z"][sel], bundle.latent_dims, encoded["episode"][sel])
        report["phase_revolutions_per_cycle"][gait] = analysis.revolutions_per_cycle(
            encoded["z"][sel], bundle.latent_dims, encoded["episode"][sel],
            encoded["contact"][sel])
        context = analysis.gait_context(bundle, gait, encoded)
        grid = analysis.swing_grid(bundle, context, amplitudes)
        report["swing_axis_correlations"][gait] = analysis.axis_correlations(grid)
        save_figure(analysis.plot_plane(encoded, bundle.latent_dims, gait),
                    args.out / f"plane_{gait}.png")
        save_figure(analysis.plot_isocontours(grid, gait), args.out / f"isocontours_{gait}.png")
        if gait == "trot":
            save_figure(analysis.plot_oscillations(bundle, context),
                        args.out / "oscillations_trot.png")
    (args.out / "latent_report.json").write_text(json.dumps(report, indent=2))
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
