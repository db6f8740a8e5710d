"""Train Gaitor on the expert dataset: VAE + terrain autoencoder + performance predictor (GECO),
then the latent planner.

    python scripts/train_gaitor.py --data outputs/datasets/gaitor/pallets-v0 [DAGGER ...] \\
        --out gaitor/weights/gaitor.pt [--device cpu|cuda] [--epochs 10] [--seed 0]

``--phase-epochs 0`` leaves out the phase-consistency stage, which the paper does not have.
"""

import argparse
import json
import time
from pathlib import Path

import torch

from gaitor.losses import LossConfig
from gaitor.training import TrainConfig, train_gaitor


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--data", required=True, nargs="+",
                   help="dataset folder (scripts/generate_dataset.py), or several: the "
                        "reference dataset and DAgger rounds (scripts/dagger.py)")
    p.add_argument("--out", type=Path, required=True, help="checkpoint to write")
    p.add_argument("--device", default="cpu", choices=["cpu", "cuda"])
    p.add_argument("--epochs", type=int, default=TrainConfig.epochs)
    p.add_argument("--phase-epochs", type=int, default=TrainConfig.phase_epochs,
                   help="epochs of the phase-consistency stage after z0, z1 are identified "
                        "(beyond the paper; 0 skips it)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--reconstruction-target", type=float,
                   default=LossConfig.reconstruction_target,
                   help="GECO's tolerance on the normalised reconstruction MSE")
    p.add_argument("--log", type=Path, default=None, help="loss CSV (default: next to --out)")
    args = p.parse_args()
    if args.device == "cuda" and not torch.cuda.is_available():
        p.error("--device cuda: no CUDA device is available")
    if args.epochs < 1 or args.phase_epochs < 0:
        p.error(f"--epochs must be >= 1 and --phase-epochs >= 0, got {args.epochs} and "
                f"{args.phase_epochs}")
    config = TrainConfig(epochs=args.epochs, phase_epochs=args.phase_epochs, seed=args.seed,
                         device=args.device)
    loss = LossConfig(reconstruction_target=args.reconstruction_target)
    log = args.log or args.out.with_suffix(".csv")
    command = (f"python scripts/train_gaitor.py --data {' '.join(args.data)} --out {args.out} "
               f"--device {args.device} --epochs {args.epochs} "
               f"--phase-epochs {args.phase_epochs} --seed {args.seed} "
               f"--reconstruction-target {args.reconstruction_target}")
    start = time.time()
    metrics = train_gaitor(args.data, args.out, config=config, loss=loss, log_csv=log,
                           provenance={"command": command, "dataset": " ".join(args.data)})
    metrics.pop("posterior_variance")
    print(json.dumps({"checkpoint": str(args.out), "loss_log": str(log),
                      "wall_minutes": round((time.time() - start) / 60, 2), **metrics},
                     indent=2))


if __name__ == "__main__":
    main()
