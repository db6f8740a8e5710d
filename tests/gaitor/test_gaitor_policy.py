"""The shipped Gaitor weights drive ANYmal C in GaitorPallet-v0."""

import gymnasium as gym
import numpy as np
import pytest
import torch

import gaitor_env  # noqa: F401
from gaitor_env import metrics
from gaitor.policy import DEFAULT_WEIGHTS, GaitorPolicy, GaitorPolicyConfig
from gaitor_env.terrain import TerrainSpec


@pytest.fixture(scope="module")
def policy():
    return GaitorPolicy.load()


def run(policy, command, seconds, seed=0):
    env = gym.make("GaitorPallet-v0", terrain=TerrainSpec.flat(), command=command,
                   max_episode_steps=int(seconds * 400) + 1)
    obs, _ = env.reset(seed=seed)
    contacts, fell = [], False
    for tick in range(int(seconds * 400)):
        action, _ = policy.predict(obs, episode_start=np.array([tick == 0]))
        obs, _, terminated, _, info = env.step(action)
        contacts.append(obs["foot_contact"].copy())
        if terminated:
            fell = True
            break
    return np.array(contacts), fell, obs


def test_shipped_weights_load_weights_only():
    data = torch.load(DEFAULT_WEIGHTS, weights_only=True)  # raises on anything but weights
    assert data["format"] == "gaitor.model/1" and len(data["latent_dims"]) == 2


def test_walks_three_seconds_of_flat_trot(policy):
    contacts, fell, obs = run(policy, {"vx": 0.4, "gait": 1.0}, 3.0)
    assert not fell
    assert obs["base_pos"][0] > 0.5  # it walked forward
    lags = metrics.phase_lags(contacts)
    assert lags[1] == pytest.approx(0.5, abs=0.15)  # LH half a cycle behind LF: a trot
    assert policy.last_tick.qp_failures < 20


def test_gait_label_changes_the_contact_schedule(policy):
    trot, fell_t, _ = run(policy, {"vx": 0.3, "gait": 1.0}, 3.0)
    crawl, fell_c, _ = run(policy, {"vx": 0.15, "gait": 0.0}, 3.0)
    assert not fell_t and not fell_c
    # A trot carries the robot on two feet, a crawl on three or four.
    assert metrics.duty_factors(crawl).mean() > metrics.duty_factors(trot).mean() + 0.1


def test_parabola_fit_is_exact_on_a_parabola():
    from gaitor.policy import parabola_fit
    from gaitor_env.constants import CONTROL_DT_S as dt

    t = np.arange(1, 9) * dt
    samples = 0.3 + 1.5 * t - 4.0 * t ** 2  # position [m] at ticks 1..8 ahead
    pos, vel, acc = parabola_fit(8).astype(float) @ samples
    assert pos == pytest.approx(0.3 + 1.5 * dt - 4.0 * dt ** 2, abs=1e-6)
    assert vel == pytest.approx(1.5 - 8.0 * dt, abs=1e-3)
    assert acc == pytest.approx(-8.0, rel=1e-2)


def test_shipped_decoder_passes_through_intermediate_gaits(policy):
    from gaitor.analysis import intermediate_gaits
    from gaitor.transition import lag_monotone

    table = intermediate_gaits(policy.bundle, labels=np.linspace(1, -1, 9))
    lag = dict(zip(table["gait_label"], table["lf_lh_lag"]))
    assert lag[1.0] == pytest.approx(0.5, abs=0.05)  # trot: LH half a cycle behind LF
    assert lag[0.0] == pytest.approx(0.75, abs=0.05)  # crawl: LF, RH, RF, LH
    assert min(lag[-1.0], 1 - lag[-1.0]) < 0.05  # pace: LF and LH together
    assert lag_monotone(table)  # and in between, continuously from one to the next


def test_staged_mlp_spreads_one_evaluation_exactly(policy):
    from gaitor.numpy_mlp import NumpyMLP, StagedMLP

    full = NumpyMLP(policy.bundle.vae.encoder, slice(0, 10))
    staged = StagedMLP(full, 8)
    x = np.random.default_rng(0).standard_normal(full.layers[0][0].shape[0]).astype(np.float32)
    staged.start(x)
    outputs = [staged.step() for _ in range(8)]
    assert all(o is None for o in outputs[:7]) and not staged.busy
    np.testing.assert_allclose(outputs[7], full(x[None])[0], rtol=1e-5, atol=1e-5)
    with pytest.raises(ValueError, match="stages"):
        StagedMLP(full, 0)
    with pytest.raises(RuntimeError, match="start"):
        staged.step()


def test_decode_gives_the_model_s_states_and_contacts(policy):
    """The policy evaluates only the decoder outputs it reads; they are the torch model's."""
    from gaitor.policy import DECODED_STEPS
    from gaitor.state import STATE_SLICES

    vae, rng = policy.bundle.vae, np.random.default_rng(0)
    c = vae.config
    z, z_g = (rng.standard_normal((1, n)).astype(np.float32)
              for n in (c.latent_dim, c.terrain_latent_dim))
    context = rng.standard_normal((1, 4)).astype(np.float32)
    state, feet, contacts = policy._decode(z[0], z_g[0], context[0])
    t = [torch.from_numpy(v) for v in (z, z_g, context[:, :3], context[:, 3:])]
    with torch.no_grad():
        states = vae.decode(*t)[0].numpy()
        probabilities = torch.sigmoid(vae.contact_logits(t[0], *t[2:]))[0].numpy()
    mean, std = policy.stats["decoder"]
    states = states * std + mean
    np.testing.assert_allclose(state, states[0], rtol=1e-4, atol=1e-4)
    np.testing.assert_allclose(feet.reshape(DECODED_STEPS, -1),
                               states[:DECODED_STEPS, STATE_SLICES["ee"]], rtol=1e-4, atol=1e-4)
    np.testing.assert_allclose(contacts, probabilities, rtol=1e-4, atol=1e-5)


def test_history_ring_gives_the_last_ticks_oldest_first():
    """After more ticks than the ring holds, the encoder's input is the 50 Hz samples of the
    last lookback + 1 ticks, oldest first, with the pose relative to the oldest."""
    from gaitor.state import relative_pose
    from gaitor_env.rotations import so3_exp

    policy = GaitorPolicy.load()
    env = gym.make("GaitorPallet-v0", terrain=TerrainSpec.flat(), command={"vx": 0.4})
    obs, _ = env.reset(seed=0)
    policy.predict(obs, episode_start=np.array([True]))
    rng, size = np.random.default_rng(1), len(policy._pos)
    pushed = [(rng.standard_normal(policy._instant.shape[1]).astype(np.float32),
               rng.standard_normal(3), so3_exp(0.3 * rng.standard_normal(3)))
              for _ in range(size + 37)]
    for tick in pushed:
        policy._push(*tick)
    w = policy.window
    kept = pushed[-size:][::w.history_stride]
    assert len(kept) == w.lookback // w.history_stride + 1
    instant, pos, rot = (np.array([t[i] for t in kept]) for i in range(3))
    pose = relative_pose(pos, rot, pos[0], rot[0]).astype(np.float32)
    expected = policy._norm("encoder", np.concatenate([instant, pose], axis=-1)).reshape(-1)
    np.testing.assert_allclose(policy._history(), expected, rtol=1e-5, atol=1e-6)


def test_staged_encoder_walks_like_the_per_tick_one():
    import dataclasses

    from gaitor.policy import GaitorPolicyConfig

    per_tick = GaitorPolicy.load(config=dataclasses.replace(GaitorPolicyConfig(), encoder_stages=1))
    staged = GaitorPolicy.load()
    assert staged.config.encoder_stages == 16
    ends = []
    for p in (per_tick, staged):
        contacts, fell, obs = run(p, {"vx": 0.4, "gait": 1.0}, 2.0)
        assert not fell and obs["base_pos"][0] > 0.4
        assert metrics.phase_lags(contacts)[1] == pytest.approx(0.5, abs=0.15)
        ends.append(obs["base_pos"])
    # z0, z1 come from the planner every tick; the other eight dimensions and z_g change
    # slowly, so encoding both at 25 Hz leaves the walk where it was (1.1 mm apart after 2 s
    # when measured; encoder_stages=1 evaluates both encoders at every tick).
    assert np.linalg.norm(ends[0] - ends[1]) < 0.02


def test_gait_clock_follows_the_predicted_contact_schedule(policy):
    """The clock that times the next footholds (the terrain input) runs on Gaitor's own
    contact schedule: its stance pattern matches the predicted one (a free-running clock
    agreed at 10-19 % of the ticks in trot, half a cycle off)."""
    from expert.gaits import TROT

    env = gym.make("GaitorPallet-v0", terrain=TerrainSpec.flat(),
                   command={"vx": 0.4, "gait": 1.0}, max_episode_steps=1201)
    obs, _ = env.reset(seed=0)
    agree = []
    for tick in range(1200):
        action, _ = policy.predict(obs, episode_start=np.array([tick == 0]))
        if tick >= 400:
            agree.append(TROT.in_stance(policy.clock.phi) == policy.last_tick.stance)
        obs, *_ = env.step(action)
    assert np.mean(agree) > 0.85


def test_decoded_footholds_predict_the_touchdowns(policy):
    """The terrain input's footholds are where Gaitor's feet then land: each foot decoded at
    the latent phase of its next touchdown, taken 0.1 s into each swing and compared with
    the foot at the touchdown that follows (flat trot; measured: median 3.5 cm, 90th
    percentile 6.6 cm, over 22 touchdowns)."""
    from expert.kinematics import RobotModel
    from gaitor_env.state import RobotState

    model = RobotModel()
    env = gym.make("GaitorPallet-v0", terrain=TerrainSpec.flat(),
                   command={"vx": 0.4, "gait": 1.0}, max_episode_steps=1601)
    obs, _ = env.reset(seed=0)
    swing_ticks, pending, errors = np.zeros(4, dtype=int), [None] * 4, []
    for tick in range(1600):
        action, _ = policy.predict(obs, episode_start=np.array([tick == 0]))
        last = policy.last_tick
        swing_ticks = np.where(last.stance, 0, swing_ticks + 1)
        for leg in np.flatnonzero(swing_ticks == 40):
            pending[leg] = (last.footholds[leg, :2].copy(), tick)
        obs, _, terminated, _, _ = env.step(action)
        assert not terminated
        feet = model.dynamics(RobotState.from_observation(obs)).foot_pos
        for leg in range(4):
            landed = obs["foot_contact"][leg] and pending[leg] is not None
            if landed and tick - pending[leg][1] > 20:
                errors.append(feet[leg, :2] - pending[leg][0])
                pending[leg] = None
    errors = np.array(errors)
    assert len(errors) >= 16  # four touchdowns per leg at least
    distance = np.linalg.norm(errors, axis=1)
    assert np.median(distance) < 0.05, np.median(distance)
    assert np.percentile(distance, 90) < 0.09, np.percentile(distance, 90)


def test_foothold_source_is_checked():
    from gaitor.policy import GaitorPolicyConfig

    with pytest.raises(ValueError, match="footholds must be one of"):
        GaitorPolicyConfig(footholds="raibert")


def test_radius_table_matches_the_planner(policy):
    """The per-tick radius, interpolated in the table made with each z_g, is the planner's own
    (measured: within 0.0073 of it, the radius 1.14 on average and 0.39 from low to high)."""
    env = gym.make("GaitorPallet-v0", terrain=TerrainSpec.flat(),
                   command={"vx": 0.4, "gait": 1.0})
    obs, _ = env.reset(seed=0)
    policy.predict(obs, episode_start=np.array([True]))
    phi = np.random.default_rng(0).uniform(-10.0, 10.0, 200)
    x = np.column_stack([np.sin(phi), np.cos(phi), np.tile(policy._z_g, (len(phi), 1))])
    logits = policy.planner(x.astype(np.float32))
    p = np.exp(logits - logits.max(axis=1, keepdims=True))
    exact = (p / p.sum(axis=1, keepdims=True)) @ policy.bins
    assert np.ptp(exact) > 0.05  # the radius does change round the circle
    table = np.array([policy._radius_at(p) for p in phi])
    assert np.abs(table - exact).max() < 0.01 * exact.mean()


def test_config_overrides_nested_fields_and_reject_bad_ones():
    base = GaitorPolicyConfig()
    changed = base.with_overrides({"unload_s": 0.08, "wbc": {"com_kp": [1, 2, 3]}})
    assert changed.unload_s == 0.08 and base.unload_s == 0.04
    assert changed.wbc.com_kp == (1, 2, 3)
    assert changed.wbc.swing_weight == base.wbc.swing_weight
    with pytest.raises(ValueError, match="unknown field.*stance_treshold"):
        base.with_overrides({"stance_treshold": 0.6})
    with pytest.raises(ValueError, match=r"GaitorPolicyConfig\.wbc: unknown field"):
        base.with_overrides({"wbc": {"swing": 1.0}})
    with pytest.raises(TypeError, match="stance_threshold: expected float"):
        base.with_overrides({"stance_threshold": "high"})
    with pytest.raises(TypeError, match="expected a dict"):
        base.with_overrides({"wbc": 3.0})
    with pytest.raises(ValueError, match="footholds must be one of"):
        base.with_overrides({"footholds": "raibert"})
    with pytest.raises(ValueError, match="riser_clearance_m must be >= 0"):
        base.with_overrides({"riser_lookahead_m": 0.0})
    with pytest.raises(ValueError, match="landing_speed_mps and landing_depth_m must be >= 0"):
        base.with_overrides({"landing_depth_m": -0.01})


def test_riser_guard_lifts_a_swing_foot_before_it_travels_into_a_step(policy):
    """A swing foot below the top of the riser ahead, with its next foothold on top, is held
    horizontally and lifted to the top plus the clearance; a foot already above the top, a
    foot stepping on flat ground and a stance foot keep their references."""
    from gaitor.swing_guards import lift_before_travel
    from gaitor_env.height_map import HeightMap, HeightMapConfig

    grid = HeightMapConfig()
    step = np.where(grid.local_points()[..., 0] > 0.30, 0.12, 0.0)  # a 12 cm riser at x = 0.3
    height_map = HeightMap(step, np.zeros(2), 0.0, grid)
    r = policy.foot_radius
    feet = np.array([[0.27, 0.2, r + 0.05],  # below the top, 3 cm before the riser
                     [0.27, -0.2, 0.12 + r + 0.01],  # already above the top
                     [-0.3, 0.2, r + 0.05],  # stepping on flat ground
                     [0.27, -0.2, r + 0.05]])  # like the first, but in stance
    footholds = np.array([[0.40, 0.2, 0.12 + r], [0.40, -0.2, 0.12 + r],
                          [-0.1, 0.2, r], [0.40, -0.2, 0.12 + r]])
    stance = np.array([False, False, False, True])
    pos = feet + np.array([0.05, 0.0, -0.01])  # the decoded references: forward and down
    vel = np.tile([0.5, 0.0, -0.1], (4, 1))
    acc = np.ones((4, 3))
    new = [pos.copy(), vel.copy(), acc.copy()]
    lift_before_travel(height_map, feet, height_map.height_at(feet[:, :2]), ~stance, footholds,
                       *new, radius=r, clearance=0.03, lookahead=0.04)
    np.testing.assert_allclose(new[0][0], [0.27, 0.2, 0.12 + r + 0.03])
    np.testing.assert_allclose(new[1][0], 0.0)
    np.testing.assert_allclose(new[2][0], 0.0)
    for leg in (1, 2, 3):
        np.testing.assert_array_equal(new[0][leg], pos[leg])
        np.testing.assert_array_equal(new[1][leg], vel[leg])
        np.testing.assert_array_equal(new[2][leg], acc[leg])


def test_landing_brings_a_swing_foot_down_to_the_sensed_ground(policy):
    """A swing foot the predictor lands in k ticks is kept under a ceiling landing_speed * k
    ticks above the sensed touchdown height (the highest terrain within its radius, less the
    landing depth), and comes down at that speed; a foot already below it, a foot not landing
    within the horizon and a stance foot keep their references."""
    from gaitor.swing_guards import land_on_sensed_ground
    from gaitor_env.constants import CONTROL_DT_S as dt
    from gaitor_env.height_map import HeightMap, HeightMapConfig

    grid = HeightMapConfig()
    pallet = np.where(grid.local_points()[..., 0] > 0.30, 0.12, 0.0)  # 12 cm from x = 0.3 on
    height_map = HeightMap(pallet, np.zeros(2), 0.0, grid)
    r = policy.foot_radius
    pos = np.array([[-0.2, 0.2, 0.15],  # 15 cm up over the ground, landing in 5 ticks
                    [0.5, -0.2, 0.12 + r - 0.01],  # over the pallet, already low enough
                    [-0.2, -0.2, 0.15],  # not landing within the horizon
                    [0.5, 0.2, 0.30]])  # in stance
    vel = np.tile([0.3, 0.0, -0.2], (4, 1))
    acc = np.ones((4, 3))
    loaded = np.zeros((20, 4), dtype=bool)
    loaded[5:, 0] = loaded[5:, 1] = True
    loaded[:, 3] = True
    new = [pos.copy(), vel.copy(), acc.copy()]
    land_on_sensed_ground(height_map, loaded, ~loaded[0], *new, radius=r, speed=1.0,
                          depth=0.02)
    assert new[0][0, 2] == pytest.approx(r - 0.02 + 1.0 * 5 * dt)
    assert new[1][0, 2] == -1.0 and new[2][0, 2] == 0.0
    np.testing.assert_array_equal(new[0][0, :2], pos[0, :2])  # only the height changes
    for leg in (1, 2, 3):
        np.testing.assert_array_equal(new[0][leg], pos[leg])
        np.testing.assert_array_equal(new[1][leg], vel[leg])
        np.testing.assert_array_equal(new[2][leg], acc[leg])
