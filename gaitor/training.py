"""Training Gaitor: the VAE with terrain autoencoder and performance predictor (GECO), then the
latent planner by behavioural cloning; the result is written by
:func:`gaitor.checkpoint.save_checkpoint`.

Between the two, beyond the paper, a fine-tuning stage (``TrainConfig.phase_epochs``) adds a
phase-consistency term: once z0, z1 are identified, the encoder is asked to turn them at the
expert's gait-phase rate, as the deployed planner does
(:func:`gaitor.losses.phase_rotation_loss`; docs/experiments.md#phase-stage).
"""

from __future__ import annotations

import csv
import dataclasses
import time
from pathlib import Path

import numpy as np
import torch

from gaitor.checkpoint import save_checkpoint
from gaitor.data import (
    EpisodeArrays,
    Normalizer,
    WindowConfig,
    build_windows,
    load_dataset,
    split_episodes,
    window_ends,
)
from gaitor.losses import (
    GECO,
    LossConfig,
    contact_accuracy,
    phase_rotation_loss,
    planner_loss,
    vae_losses,
)
from gaitor.model import GaitorConfig, GaitorVAE, LatentPlanner, latent_phase_radius


@dataclasses.dataclass(frozen=True)
class TrainConfig:
    epochs: int = 10
    batch_size: int = 512
    learning_rate: float = 1e-3
    weight_decay: float = 1e-6
    seed: int = 0
    device: str = "cpu"
    threads: int = 2
    validation_windows: int = 8000
    planner_epochs: int = 15
    planner_stride: int = 8  # every 8th tick of the training episodes feeds the planner
    planner_batch_size: int = 1024
    planner_learning_rate: float = 1e-3
    log_every: int = 50  # steps
    # Phase-consistency fine-tuning after z0, z1 are identified (beyond the paper); 0 skips it.
    phase_epochs: int = 3
    phase_learning_rate: float = 3e-4
    phase_gap_ticks: tuple[int, int] = (2, 40)  # the later window of a pair, 5-100 ms on


def _tensors(windows: dict, device: str) -> dict:
    return {k: torch.as_tensor(v, device=device) for k, v in windows.items()}


def _batches(ends: np.ndarray, size: int, rng: np.random.Generator):
    order = rng.permutation(len(ends))
    for i in range(0, len(order), size):
        yield ends[order[i:i + size]]


def _pairs(data: EpisodeArrays, ends: np.ndarray, window: WindowConfig, gaps: tuple[int, int],
           rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Windows ``ends`` and partners a random 5-100 ms later in the same episode; windows
    without room for one are dropped."""
    late = ends + rng.integers(gaps[0], gaps[1] + 1, size=len(ends))
    e = data.episode[ends]
    keep = late <= data.starts[e] + data.lengths[e] - 1 - window.horizon
    return ends[keep], late[keep]


def _phase_advance(data: EpisodeArrays, early: np.ndarray, late: np.ndarray) -> np.ndarray:
    """[rad] the expert's gait-phase advance from rows ``early`` to rows ``late`` (each under
    one cycle later)."""
    return 2 * np.pi * np.mod(data.phase[late] - data.phase[early], 1.0)


class CsvLog:
    """Append rows to a CSV file, flushed after every row."""

    FIELDS = ("phase", "epoch", "step", "total", "mse", "kl", "bce", "terrain", "rotation",
              "beta", "val_mse", "val_contact_accuracy", "planner_loss", "seconds")

    def __init__(self, path: Path | None):
        self._file = None
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
            self._file = open(path, "w", newline="")
            self._writer = csv.DictWriter(self._file, self.FIELDS)
            self._writer.writeheader()

    def row(self, **values) -> None:
        if self._file is not None:
            self._writer.writerow({k: values.get(k, "") for k in self.FIELDS})
            self._file.flush()

    def close(self) -> None:
        if self._file is not None:
            self._file.close()


@torch.no_grad()
def evaluate_vae(vae: GaitorVAE, data: EpisodeArrays, ends: np.ndarray, norm: Normalizer,
                 window: WindowConfig, device: str = "cpu", batch: int = 1024) -> dict:
    """Normalised reconstruction MSE (z = posterior mean), contact accuracy, mean posterior
    variance per latent dimension, over the windows ending at ``ends``."""
    vae.eval()
    mse, acc, var, n = 0.0, 0.0, 0.0, 0
    for i in range(0, len(ends), batch):
        chunk = ends[i:i + batch]
        b = _tensors(norm.apply(build_windows(data, chunk, window)), device)
        out = vae(b, sample=False)
        mse += float(torch.mean((out["recon"] - b["decoder"]) ** 2)) * len(chunk)
        acc += float(contact_accuracy(out["contact_logits"], b["contact"])) * len(chunk)
        var = var + out["logvar"].exp().sum(dim=0).cpu().numpy()
        n += len(chunk)
    vae.train()
    return {"mse": mse / n, "contact_accuracy": acc / n, "posterior_variance": var / n}


def train_gaitor(data: EpisodeArrays | str | Path | list[str | Path], out: str | Path, *,
                 config: TrainConfig = TrainConfig(), window: WindowConfig | None = None,
                 model_config: GaitorConfig | None = None, loss: LossConfig | None = None,
                 log_csv: str | Path | None = None, progress: bool = True,
                 provenance: dict | None = None) -> dict:
    """Train on a dataset (a folder, several, or loaded arrays) and write the checkpoint to
    ``out``.

    ``window`` and ``loss`` default to ``WindowConfig()`` and ``LossConfig()``;
    ``model_config`` defaults to :meth:`GaitorConfig.for_window` of ``window``, and one given
    must have ``window``'s sizes. Returns the training metrics (also stored in the checkpoint).

    Raises:
        ValueError: if ``model_config``'s sizes do not match ``window``'s, or the dataset has
            no complete training window.
    """
    window, model_config, loss = _configs(window, model_config, loss)
    torch.manual_seed(config.seed)
    torch.set_num_threads(config.threads)
    rng = np.random.default_rng(config.seed)
    started = time.time()
    if not isinstance(data, EpisodeArrays):
        data = load_dataset(data)
    train_eps, val_eps = split_episodes(len(data.starts), window)
    train_ends = window_ends(data, train_eps, window)
    val_ends = window_ends(data, val_eps if len(val_eps) else train_eps, window, stride=1)
    val_ends = rng.choice(val_ends, size=min(config.validation_windows, len(val_ends)),
                          replace=False)
    if len(train_ends) == 0:
        raise ValueError(f"the dataset has no complete training window (episodes need more "
                         f"than {window.horizon} ticks)")
    norm = Normalizer.fit(data, train_ends, window, seed=config.seed)
    vae = GaitorVAE(model_config).to(config.device)
    geco, log = GECO(loss), CsvLog(Path(log_csv) if log_csv else None)
    run = dict(data=data, norm=norm, window=window, geco=geco, loss=loss, log=log,
               val_ends=val_ends, config=config, rng=rng, started=started, progress=progress)
    val = _vae_stage(vae, train_ends, config.epochs, config.learning_rate, "vae", **run)
    variance = val["posterior_variance"]
    z0, z1 = (int(i) for i in np.argsort(variance)[:2])
    if config.phase_epochs > 0 and loss.phase_weight > 0:
        val = _vae_stage(vae, train_ends, config.phase_epochs, config.phase_learning_rate,
                         "phase", dims=(z0, z1), **run)
    planner, planner_metrics = train_planner(vae, data, train_eps, norm, window, (z0, z1),
                                             model_config, config, log, rng, progress)
    log.close()
    metrics = {"validation_mse": val["mse"], "validation_contact_accuracy": val["contact_accuracy"],
               "posterior_variance": val["posterior_variance"].tolist(),
               "posterior_variance_before_phase_stage": variance.tolist(),
               "latent_dims": [z0, z1],
               "beta": geco.beta, "training_minutes": (time.time() - started) / 60,
               "train_windows": int(len(train_ends)), "train_episodes": int(len(train_eps)),
               "validation_episodes": int(len(val_eps)), **planner_metrics}
    save_checkpoint(out, vae, planner, norm, (z0, z1), window, model_config, loss, metrics,
                    provenance or {})
    return metrics


def _configs(window: WindowConfig | None, model_config: GaitorConfig | None,
             loss: LossConfig | None) -> tuple[WindowConfig, GaitorConfig, LossConfig]:
    """The training's configs, defaults in place of None; the model's sizes checked against
    the window's (:meth:`GaitorConfig.check_window`)."""
    window = WindowConfig() if window is None else window
    model_config = GaitorConfig.for_window(window) if model_config is None else model_config
    model_config.check_window(window)
    return window, model_config, LossConfig() if loss is None else loss


def _vae_stage(vae: GaitorVAE, train_ends: np.ndarray, epochs: int, learning_rate: float,
               name: str, *, data, norm, window, geco, loss, log, val_ends, config, rng,
               started, progress, dims: tuple[int, int] | None = None) -> dict:
    """``epochs`` of the VAE losses (GECO's beta carried on), cosine-annealed from
    ``learning_rate``; with ``dims`` (z0, z1) each batch is pairs of windows and the
    phase-consistency term is added. Returns the last validation metrics."""
    from tqdm import tqdm

    optim = torch.optim.AdamW(vae.parameters(), lr=learning_rate,
                              weight_decay=config.weight_decay)
    steps_per_epoch = int(np.ceil(len(train_ends) / config.batch_size))
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(optim, epochs * steps_per_epoch)
    bar = tqdm(total=epochs * steps_per_epoch, desc=name, disable=not progress)
    step, d = 0, list(dims or ())
    for epoch in range(epochs):
        for ends in _batches(train_ends, config.batch_size, rng):
            if dims is not None:  # the batch's first half and a later partner of each
                early, late = _pairs(data, ends[:len(ends) // 2], window,
                                     config.phase_gap_ticks, rng)
                ends = np.concatenate([early, late])
            b = _tensors(norm.apply(build_windows(data, ends, window)), config.device)
            out = vae(b)
            terms = vae_losses(out, b, geco.beta, loss)
            if dims is not None and len(early):  # (a last batch of one window has no pair)
                n = len(early)
                terms["rotation"] = phase_rotation_loss(
                    out["mean"][:n, d], out["mean"][n:, d],
                    torch.as_tensor(_phase_advance(data, early, late), dtype=torch.float32,
                                    device=config.device))
                terms["total"] = terms["total"] + loss.phase_weight * terms["rotation"]
            optim.zero_grad()
            terms["total"].backward()
            optim.step()
            sched.step()
            geco.update(terms["mse"].item())
            step += 1
            bar.update()
            if step % config.log_every == 0:
                bar.set_postfix(mse=f"{terms['mse'].item():.4f}", beta=f"{geco.beta:.1e}")
                log.row(phase=name, epoch=epoch, step=step, beta=geco.beta,
                        seconds=round(time.time() - started, 1),
                        **{k: v.item() for k, v in terms.items()})
        val = evaluate_vae(vae, data, val_ends, norm, window, config.device)
        log.row(phase=f"validation_{name}", epoch=epoch, step=step, val_mse=val["mse"],
                val_contact_accuracy=val["contact_accuracy"],
                seconds=round(time.time() - started, 1))
    bar.close()
    return val


def train_planner(vae: GaitorVAE, data: EpisodeArrays, episodes: np.ndarray, norm: Normalizer,
                  window: WindowConfig, dims: tuple[int, int], model_config: GaitorConfig,
                  config: TrainConfig, log: CsvLog, rng,
                  progress: bool) -> tuple[LatentPlanner, dict]:
    """Behavioural cloning of the expert's latent ellipse: encode its windows, (z0, z1) ->
    (phi, R*), learn R from (phi, z_g)."""
    from tqdm import tqdm

    ends = window_ends(data, episodes, window, stride=config.planner_stride)
    phases, radii, terrains = [], [], []
    vae.eval()
    with torch.no_grad():
        for i in range(0, len(ends), 2048):
            b = _tensors(norm.apply(build_windows(data, ends[i:i + 2048], window)), config.device)
            mean, _ = vae.encode(b["encoder"])
            phi, radius = latent_phase_radius(mean[:, dims[0]], mean[:, dims[1]])
            phases.append(phi)
            radii.append(radius)
            terrains.append(vae.encode_terrain(b["terrain"]))
    vae.train()
    phase, radius, z_g = torch.cat(phases), torch.cat(radii), torch.cat(terrains)
    max_radius = float(torch.quantile(radius, 0.995)) * 1.1
    planner = LatentPlanner(model_config, max_radius).to(config.device)
    optim = torch.optim.Adam(planner.parameters(), lr=config.planner_learning_rate)
    n = len(radius)
    bar = tqdm(total=config.planner_epochs, desc="planner", disable=not progress)
    for epoch in range(config.planner_epochs):
        order = torch.as_tensor(rng.permutation(n))
        for i in range(0, n, config.planner_batch_size):
            idx = order[i:i + config.planner_batch_size]
            pred, logits = planner(phase[idx], z_g[idx])
            value = planner_loss(pred, logits, radius[idx], planner.bin_of(radius[idx]))
            optim.zero_grad()
            value.backward()
            optim.step()
        log.row(phase="planner", epoch=epoch, planner_loss=value.item())
        bar.update()
    bar.close()
    with torch.no_grad():
        pred, _ = planner(phase, z_g)
        rmse = float(torch.sqrt(torch.mean((pred - radius) ** 2)))
    return planner, {"planner_radius_rmse": rmse, "planner_radius_mean": float(radius.mean()),
                     "planner_max_radius": max_radius}
