"""Gaitor's windows, losses, GECO, training and checkpoints (tiny settings)."""

import pickle

import numpy as np
import pytest
import torch

from gaitor import data as gdata
from gaitor.checkpoint import load_checkpoint
from gaitor.data import Normalizer, WindowConfig
from gaitor.losses import GECO, LossConfig, phase_rotation_loss, rotate_phase, vae_losses
from gaitor.model import (
    GaitorConfig,
    GaitorVAE,
    LatentPlanner,
    latent_phase_radius,
    planner_latents,
)
from gaitor.state import STATE_DIM, STATE_SLICES
from gaitor.training import TrainConfig, train_gaitor


@pytest.fixture(scope="module")
def arrays(tiny_dataset):
    return gdata.load_dataset(tiny_dataset[0])


def test_window_shapes_and_frames(arrays):
    window = WindowConfig()
    ends = gdata.window_ends(arrays, np.arange(len(arrays.starts)), window)
    assert ends.min() == 0  # windows start at the first tick, their history padded with it
    start = gdata.build_windows(arrays, ends[:1], window)["encoder"][0]
    np.testing.assert_array_equal(start, np.broadcast_to(start[-1], start.shape))
    ends = ends[ends >= window.lookback]
    w = gdata.build_windows(arrays, ends[:5], window)
    assert w["encoder"].shape == (5, 80, STATE_DIM) and w["decoder"].shape == (5, 20, STATE_DIM)
    assert w["terrain"].shape == (5, 80, 2) and w["contact"].shape == (5, 20, 4)
    pose = w["encoder"][..., STATE_SLICES["delta_c"]]
    np.testing.assert_allclose(pose[:, 0], 0.0, atol=1e-6)  # relative to the earliest frame
    # Over 1.58 s of pacing the base has moved forward in the first frame's axes.
    assert (pose[:, -1, 0] > 0.05).all()
    steps = w["decoder"][..., STATE_SLICES["delta_c"]]
    assert np.abs(steps[..., :3]).max() < 0.01  # one tick of motion at 400 Hz


def test_loss_falls_over_fifty_steps(arrays):
    torch.manual_seed(0)
    window = WindowConfig()
    train, _ = gdata.split_episodes(len(arrays.starts), window)
    ends = gdata.window_ends(arrays, train, window)
    norm = Normalizer.fit(arrays, ends, window)
    vae = GaitorVAE(GaitorConfig())
    opt = torch.optim.Adam(vae.parameters(), lr=1e-3)
    windows = gdata.build_windows(arrays, ends[::max(1, len(ends) // 256)], window)
    batch = {k: torch.as_tensor(v) for k, v in norm.apply(windows).items()}
    losses = []
    for _ in range(50):
        terms = vae_losses(vae(batch), batch, beta=1e-3)
        opt.zero_grad()
        terms["total"].backward()
        opt.step()
        losses.append(terms["total"].item())
    assert losses[-1] < 0.5 * losses[0]


def test_geco_moves_beta_the_right_way():
    config = LossConfig(reconstruction_target=0.05, beta_init=1e-2)
    violated, met = GECO(config), GECO(config)
    for _ in range(100):
        violated.update(0.2)  # reconstruction worse than the target
        met.update(0.01)  # better than the target
    assert violated.beta < 1e-2 < met.beta


def test_geco_step_moving_average_fixed_point_and_bounds():
    """log(beta) moves by -step * constraint / target, the constraint being the moving
    average of MSE - target (the first update takes it whole); at the target beta stays;
    beta stays within [beta_min, beta_max]."""
    import math

    config = LossConfig(reconstruction_target=0.1, beta_init=1e-2, geco_step=0.05,
                        geco_smoothing=0.9)
    geco = GECO(config)
    assert geco.update(0.3) == pytest.approx(1e-2 * math.exp(-0.05 * 0.2 / 0.1))
    assert geco.constraint == pytest.approx(0.2)
    beta = geco.beta
    geco.update(0.0)  # the average moves a tenth of the way to -0.1
    assert geco.constraint == pytest.approx(0.9 * 0.2 + 0.1 * -0.1)
    assert geco.beta == pytest.approx(beta * math.exp(-0.05 * 0.17 / 0.1))
    at_target = GECO(config)
    for _ in range(5):
        assert at_target.update(0.1) == pytest.approx(1e-2)
    low, high = GECO(config), GECO(config)
    for _ in range(2000):
        low.update(10.0)
        high.update(0.0)
    assert low.beta == config.beta_min and high.beta == config.beta_max
    assert low.state_dict() == {"beta": config.beta_min, "constraint": low.constraint}


def test_planner_polar_conventions():
    phi, radius = latent_phase_radius(torch.tensor([1.0]), torch.tensor([0.0]))
    assert float(phi) == pytest.approx(np.pi / 2) and float(radius) == pytest.approx(1.0)
    planner = LatentPlanner(GaitorConfig(), max_radius=3.0)
    r, logits = planner(torch.zeros(4), torch.zeros(4, 10))
    assert r.shape == (4,) and logits.shape == (4, 32) and (0 <= r).all() and (r <= 3).all()


def test_phase_rotation_loss():
    radius, phi = torch.full((64,), 1.3), torch.linspace(-3, 3, 64)
    advance = torch.full((64,), 0.4)
    early = torch.stack(planner_latents(radius, phi), dim=-1)
    late = torch.stack(planner_latents(radius, phi + advance), dim=-1)
    # Turning by the advance is the planner's step along phi.
    np.testing.assert_allclose(torch.stack(rotate_phase(early[:, 0], early[:, 1], advance), -1),
                               late, atol=1e-6)
    assert float(phase_rotation_loss(early, late, advance)) < 1e-10
    backward = torch.stack(planner_latents(radius, phi - advance), dim=-1)
    wrong = float(phase_rotation_loss(early, backward, advance))
    # |e^{i0.8} - 1|^2 = 2 - 2 cos 0.8, whatever the ring's size.
    assert wrong == pytest.approx(2 - 2 * np.cos(0.8), rel=1e-5)
    assert float(phase_rotation_loss(0.01 * early, 0.01 * backward, advance)) == \
        pytest.approx(wrong, rel=1e-4)


def test_phase_stage_turns_the_phase_at_the_gait_rate(arrays, tmp_path):
    """The fine-tuning stage lowers the phase-consistency error on the training pairs."""
    from gaitor.training import _pairs, _phase_advance

    window = WindowConfig()
    train, _ = gdata.split_episodes(len(arrays.starts), window)
    early, late = _pairs(arrays, gdata.window_ends(arrays, train, window)[::7], window, (2, 40),
                         np.random.default_rng(1))
    advance = torch.as_tensor(_phase_advance(arrays, early, late))
    errors = {}
    for phase_epochs in (0, 2):
        config = TrainConfig(epochs=2, phase_epochs=phase_epochs, planner_epochs=1,
                             validation_windows=500)
        train_gaitor(arrays, tmp_path / f"g{phase_epochs}.pt", config=config, progress=False)
        bundle = load_checkpoint(tmp_path / f"g{phase_epochs}.pt")
        d = list(bundle.latent_dims)
        z = []
        for ends in (early, late):
            history = bundle.normalizer.apply(gdata.build_windows(arrays, ends, window))["encoder"]
            with torch.no_grad():
                z.append(bundle.vae.encode(torch.as_tensor(history))[0][:, d])
        errors[phase_epochs] = float(phase_rotation_loss(z[0], z[1], advance.float()))
    assert errors[2] < 0.5 * errors[0]


def test_checkpoint_round_trip_and_malicious_pickle(arrays, tmp_path):
    out = tmp_path / "g.pt"
    metrics = train_gaitor(arrays, out, config=TrainConfig(epochs=1, planner_epochs=1,
                                                           phase_epochs=1,
                                                           validation_windows=500),
                           progress=False)
    bundle = load_checkpoint(out)
    assert len(bundle.latent_dims) == 2 and bundle.latent_dims[0] != bundle.latent_dims[1]
    # z0, z1 are the lowest-variance dimensions when they are identified, before the
    # phase stage.
    variance = np.asarray(metrics["posterior_variance_before_phase_stage"])
    assert variance[list(bundle.latent_dims)].max() <= np.sort(variance)[1] + 1e-9
    # The loaded networks and normaliser give, on the training's validation windows (drawn
    # first from its seeded generator), the metrics the training measured; a fresh network
    # does not.
    from gaitor.training import evaluate_vae

    window = WindowConfig()
    _, val_eps = gdata.split_episodes(len(arrays.starts), window)
    val_ends = gdata.window_ends(arrays, val_eps, window, stride=1)
    val_ends = np.random.default_rng(0).choice(val_ends, size=min(500, len(val_ends)),
                                               replace=False)
    again = evaluate_vae(bundle.vae, arrays, val_ends, bundle.normalizer, window)
    assert again["contact_accuracy"] == pytest.approx(metrics["validation_contact_accuracy"],
                                                      abs=1e-6)
    assert again["mse"] == pytest.approx(metrics["validation_mse"], rel=1e-5)
    torch.manual_seed(1)
    fresh = evaluate_vae(GaitorVAE(GaitorConfig.for_window(window)), arrays, val_ends,
                         bundle.normalizer, window)
    assert abs(fresh["mse"] - again["mse"]) > 0.01 * again["mse"]

    class Evil:
        def __reduce__(self):
            return (print, ("arbitrary code ran",))

    with open(tmp_path / "evil.pt", "wb") as f:
        pickle.dump({"format": "gaitor.model/1", "payload": Evil()}, f)
    with pytest.raises(ValueError, match="weights-only"):
        load_checkpoint(tmp_path / "evil.pt")


def test_phase_monotonicity_and_contact_classes():
    from gaitor.analysis import contact_classes, phase_monotonicity, revolutions_per_cycle

    t = np.linspace(0, 4 * np.pi, 200)
    circle = np.column_stack([np.sin(t), np.cos(t)])  # phi = atan2(z0, z1) = t
    episode = np.zeros(len(t), dtype=int)
    assert phase_monotonicity(circle, (0, 1), episode) == 1.0
    # Back and forth along a line beside the origin: phi swings forth and back, half the time
    # against its dominant direction.
    line = np.column_stack([np.sin(t), np.zeros_like(t) + 1e-3])
    assert phase_monotonicity(line, (0, 1), episode) == pytest.approx(0.5, abs=0.05)
    # Four gait cycles of 100 samples, LF down for the first half of each: once round per
    # cycle on the circle, however unevenly (phi stalls for a quarter of each cycle here);
    # swinging back and forth over a quarter circle gets nowhere.
    tt = np.arange(400)
    lf = (tt % 100 < 50).astype(int)
    contact, one = np.column_stack([lf, lf, lf, lf]), np.zeros(len(tt), dtype=int)
    uneven = 2 * np.pi * (tt // 100 + np.clip((tt % 100) / 75, 0, 1))
    ring = np.column_stack([np.sin(uneven), np.cos(uneven)])
    assert revolutions_per_cycle(ring, (0, 1), one, contact) == pytest.approx(1.0, abs=1e-9)
    swing = np.pi / 4 * (1 + np.sin(tt / 10))
    back_and_forth = np.column_stack([np.sin(swing), np.cos(swing)])
    assert revolutions_per_cycle(back_and_forth, (0, 1), one, contact) < 0.1
    contacts = np.array([[1, 0, 0, 1], [0, 1, 1, 0], [1, 1, 0, 0], [0, 0, 1, 1], [1, 1, 1, 0],
                         [1, 1, 1, 1], [1, 0, 0, 0]])
    assert contact_classes(contacts).tolist() == ["LF+RH", "RF+LH", "LF+LH", "RF+RH", "three",
                                                  "all four", "other"]
