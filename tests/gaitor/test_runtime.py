"""Gaitor's networks at the control rate (gaitor.runtime), on the shipped weights."""

import math

import numpy as np
import pytest
import torch

from gaitor.checkpoint import load_checkpoint
from gaitor.history import StateHistory, TerrainHistory
from gaitor.policy import DEFAULT_WEIGHTS, GaitorPolicyConfig
from gaitor.runtime import DECODED_STEPS, GaitorRuntime
from gaitor.state import INSTANT_DIM, STATE_SLICES
from gaitor_env.constants import CONTROL_DT_S as DT


@pytest.fixture(scope="module")
def bundle():
    return load_checkpoint(DEFAULT_WEIGHTS)


def histories(bundle, runtime, seed=0):
    rng = np.random.default_rng(seed)
    history = StateHistory(bundle.window, runtime.stats["encoder"])
    mean, std = runtime.stats["encoder"]
    history.reset((mean + std * rng.standard_normal(len(mean)))[:INSTANT_DIM], np.zeros(3),
                  np.eye(3))
    terrain = TerrainHistory(bundle.window.terrain_history, GaitorPolicyConfig().terrain_filter,
                             runtime.stats["terrain"])
    terrain.step(np.array([0.1, 0.0, 0.1, 0.0]))
    return history, terrain


def test_decode_gives_the_model_s_states_and_contacts(bundle):
    """The runtime evaluates only the decoder outputs it reads; they are the torch model's."""
    runtime, rng = GaitorRuntime(bundle, 16), np.random.default_rng(0)
    vae, c = bundle.vae, bundle.vae.config
    z, z_g = (rng.standard_normal((1, n)).astype(np.float32)
              for n in (c.latent_dim, c.terrain_latent_dim))
    context = rng.standard_normal((1, 4)).astype(np.float32)
    motion = runtime.decode(z[0], z_g[0], context[0])
    t = [torch.from_numpy(v) for v in (z, z_g, context[:, :3], context[:, 3:])]
    with torch.no_grad():
        states = vae.decode(*t)[0].numpy()
        probabilities = torch.sigmoid(vae.contact_logits(t[0], *t[2:]))[0].numpy()
    mean, std = runtime.stats["decoder"]
    states = states * std + mean
    np.testing.assert_allclose(motion.state, states[0], rtol=1e-4, atol=1e-4)
    assert motion.feet.shape == (DECODED_STEPS, 4, 3)
    np.testing.assert_allclose(motion.feet.reshape(DECODED_STEPS, -1),
                               states[:DECODED_STEPS, STATE_SLICES["ee"]], rtol=1e-4, atol=1e-4)
    np.testing.assert_allclose(motion.contacts, probabilities, rtol=1e-4, atol=1e-5)


def test_radius_table_matches_the_planner(bundle):
    """The radius interpolated in the table made with each z_g is the planner's own."""
    runtime = GaitorRuntime(bundle, 16)
    runtime.refresh_terrain(histories(bundle, runtime)[1])
    phi = np.random.default_rng(0).uniform(-10.0, 10.0, 200)
    x = np.column_stack([np.sin(phi), np.cos(phi), np.tile(runtime.z_g, (len(phi), 1))])
    with torch.no_grad():
        exact = bundle.planner(torch.as_tensor(phi, dtype=torch.float32),
                               torch.as_tensor(x[:, 2:], dtype=torch.float32))[0].numpy()
    assert np.ptp(exact) > 0.05  # the radius does change round the circle
    table = np.array([runtime.radius_at(p) for p in phi])
    assert np.abs(table - exact).max() < 0.01 * exact.mean()


def test_latents_the_staged_encoder_and_the_phase(bundle):
    """One encoder stage a tick, the mean replaced when an evaluation ends; z_g refreshed
    half-way; z0, z1 the planner's R sin(phi), R cos(phi); the phase advanced by the cadence."""
    runtime = GaitorRuntime(bundle, 4)
    history, terrain = histories(bundle, runtime)
    runtime.reset(history)
    first = runtime.mean.copy()
    d0, d1 = bundle.latent_dims
    rng, refreshed, z_g_before = np.random.default_rng(1), [], None
    for tick in range(4):  # as the policy does: push, then the latents
        instant = history.instant[0] + 0.5 * rng.standard_normal(INSTANT_DIM).astype(np.float32)
        history.push(instant, np.array([0.02 * (tick + 1), 0, 0]), np.eye(3))
        terrain.step(np.array([0.1, 0.0, 0.1, 0.0]) * tick)
        if tick == 0:
            frozen = history.encoder_input()  # the input of the evaluation started now
        z, z_g = runtime.latents(tick, history, terrain)
        refreshed.append(runtime.z_g is not z_g_before)
        z_g_before = runtime.z_g
        if tick == 0:
            assert runtime.phi == pytest.approx(math.atan2(first[d0], first[d1]))
        if tick < 3:
            np.testing.assert_array_equal(runtime.mean, first)
    assert refreshed == [True, False, True, False]  # at the first tick and at 4 // 2
    np.testing.assert_allclose(runtime.mean, runtime.encoder(frozen), rtol=1e-6)
    assert not np.allclose(runtime.mean, first)
    others = [i for i in range(10) if i not in (d0, d1)]
    np.testing.assert_array_equal(z[others], runtime.mean[others])
    radius = runtime.radius_at(runtime.phi)
    assert runtime.radius == radius
    assert z[d0] == pytest.approx(radius * math.sin(runtime.phi), rel=1e-6)
    assert z[d1] == pytest.approx(radius * math.cos(runtime.phi), rel=1e-6)
    phi = runtime.phi
    runtime.advance(1.25)
    assert runtime.phi == pytest.approx(phi + 2 * math.pi * 1.25 * DT)
    runtime.reset(history)
    assert runtime.phi is None and runtime.z_g is None and not runtime.encoder.busy


def test_own_feet_are_the_decoded_feet_at_each_leg_s_phase(bundle):
    runtime = GaitorRuntime(bundle, 16)
    history, terrain = histories(bundle, runtime)
    runtime.reset(history)
    z, z_g = runtime.latents(0, history, terrain)
    context = runtime.command_context(np.array([0.4, 0.0, 0.0], np.float32), np.float32(1.0))
    phi = np.array([0.3, 1.5, 2.8, 4.0])
    own = runtime.own_feet_at(phi)
    d0, d1 = bundle.latent_dims
    mean, std = runtime.stats["decoder"]
    for leg in range(4):
        zr = runtime.mean.copy()
        radius = runtime.radius_at(phi[leg])
        zr[d0], zr[d1] = radius * np.sin(phi[leg]), radius * np.cos(phi[leg])
        t = [torch.from_numpy(v[None]) for v in (zr, z_g, context[:3], context[3:])]
        with torch.no_grad():
            state = bundle.vae.decode(*t)[0, 0].numpy() * std + mean
        foot = state[STATE_SLICES["ee"]].reshape(4, 3)[leg, :2]
        np.testing.assert_allclose(own[leg], foot, rtol=1e-4, atol=1e-4)


def test_the_command_context_follows_the_command(bundle):
    """The context is the normalised command and the gait label, renewed when either changes
    (and kept as :attr:`context`)."""
    runtime = GaitorRuntime(bundle, 16)
    mean, std = runtime.stats["command"]
    contexts = []
    for command, gait in (([0.4, 0.0, 0.0], 1.0), ([0.4, 0.0, 0.0], 1.0),
                          ([0.2, 0.1, 0.3], 1.0), ([0.2, 0.1, 0.3], 0.0)):
        command = np.array(command, np.float32)
        context = runtime.command_context(command, np.float32(gait))
        assert context is runtime.context and context.dtype == np.float32
        np.testing.assert_array_equal(context[:3], ((command - mean) / std).astype(np.float32))
        assert context[3] == gait
        contexts.append(context)
    runtime.reset(histories(bundle, runtime)[0])
    assert runtime.context is None
    np.testing.assert_array_equal(runtime.command_context(np.array([0.2, 0.1, 0.3], np.float32),
                                                          np.float32(0.0)), contexts[-1])
