"""The shipped Gaitor weights drive ANYmal C in GaitorPallet-v0 (gaitor.policy: its parts
have their own tests)."""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest
import torch

import gaitor_env
from gaitor.policy import DEFAULT_WEIGHTS, GaitorPolicy, GaitorPolicyConfig
from gaitor_env import metrics
from gaitor_env.terrain import TerrainSpec


@pytest.fixture(scope="module")
def policy():
    return GaitorPolicy.load()


@pytest.fixture
def run(run_controller):
    """``run(policy, command, seconds)``: an episode on flat ground through the evaluation's
    loop; (contacts (T, 4), fell, the final base position (3,) [m])."""
    def episode(policy, command, seconds, seed=0):
        result, log = run_controller(policy, command, seconds, seed=seed)
        return log.array("contact"), result.fell, log.array("base_pos")[-1]
    return episode


def test_shipped_weights_load_weights_only():
    data = torch.load(DEFAULT_WEIGHTS, weights_only=True)  # raises on anything but weights
    assert data["format"] == "gaitor.model/1" and len(data["latent_dims"]) == 2


@pytest.mark.slow
def test_walks_three_seconds_of_flat_trot(policy, run):
    contacts, fell, base = run(policy, {"vx": 0.4, "gait": 1.0}, 3.0)
    assert not fell
    assert base[0] > 0.5  # it walked forward
    lags = metrics.phase_lags(contacts)
    assert lags[1] == pytest.approx(0.5, abs=0.15)  # LH half a cycle behind LF: a trot
    assert policy.last_tick.qp_failures < 20


@pytest.mark.slow
def test_gait_label_changes_the_contact_schedule(policy, run):
    trot, fell_t, _ = run(policy, {"vx": 0.3, "gait": 1.0}, 3.0)
    crawl, fell_c, _ = run(policy, {"vx": 0.15, "gait": 0.0}, 3.0)
    assert not fell_t and not fell_c
    # A trot carries the robot on two feet, a crawl on three or four.
    assert metrics.duty_factors(crawl).mean() > metrics.duty_factors(trot).mean() + 0.1


def test_shipped_decoder_passes_through_intermediate_gaits(policy):
    from gaitor.analysis import intermediate_gaits
    from gaitor.transition import lag_monotone

    table = intermediate_gaits(policy.bundle, labels=np.linspace(1, -1, 9))
    lag = dict(zip(table["gait_label"], table["lf_lh_lag"], strict=True))
    assert lag[1.0] == pytest.approx(0.5, abs=0.05)  # trot: LH half a cycle behind LF
    assert lag[0.0] == pytest.approx(0.75, abs=0.05)  # crawl: LF, RH, RF, LH
    assert min(lag[-1.0], 1 - lag[-1.0]) < 0.05  # pace: LF and LH together
    assert lag_monotone(table)  # and in between, continuously from one to the next


@pytest.mark.slow
def test_staged_encoder_walks_like_the_per_tick_one(run):
    per_tick = GaitorPolicy.load(config=dataclasses.replace(GaitorPolicyConfig(), encoder_stages=1))
    staged = GaitorPolicy.load()
    assert staged.config.encoder_stages == 16
    ends = []
    for p in (per_tick, staged):
        contacts, fell, base = run(p, {"vx": 0.4, "gait": 1.0}, 2.0)
        assert not fell and base[0] > 0.4
        assert metrics.phase_lags(contacts)[1] == pytest.approx(0.5, abs=0.15)
        ends.append(base)
    # z0, z1 come from the planner every tick; the other eight dimensions and z_g change
    # slowly, so encoding both at 25 Hz leaves the walk where it was (1.1 mm apart after 2 s
    # when measured; encoder_stages=1 evaluates both encoders at every tick).
    assert np.linalg.norm(ends[0] - ends[1]) < 0.02


@pytest.mark.slow
def test_gait_clock_follows_the_predicted_contact_schedule(policy):
    """The clock that times the next footholds (the terrain input) runs on Gaitor's own
    contact schedule: its stance pattern matches the predicted one (a free-running clock
    agreed at 10-19 % of the ticks in trot, half a cycle off)."""
    from expert.gaits import TROT

    env = gym.make(gaitor_env.ENV_ID, terrain=TerrainSpec.flat(),
                   command={"vx": 0.4, "gait": 1.0}, max_episode_steps=1201)
    obs, _ = env.reset(seed=0)
    agree = []
    for tick in range(1200):
        action, _ = policy.predict(obs, episode_start=np.array([tick == 0]))
        if tick >= 400:
            agree.append(TROT.in_stance(policy.clock.phi) == policy.last_tick.stance)
        obs, *_ = env.step(action)
    assert np.mean(agree) > 0.85


@pytest.mark.slow
def test_decoded_footholds_predict_the_touchdowns(policy):
    """The terrain input's footholds are where Gaitor's feet then land: each foot decoded at
    the latent phase of its next touchdown, taken 0.1 s into each swing and compared with
    the foot at the touchdown that follows (flat trot; measured: median 3.5 cm, 90th
    percentile 6.6 cm, over 22 touchdowns)."""
    from expert.kinematics import RobotModel
    from gaitor_env.state import RobotState

    model = RobotModel()
    env = gym.make(gaitor_env.ENV_ID, terrain=TerrainSpec.flat(),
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


@pytest.mark.slow
def test_a_new_episode_resets_every_part():
    """The second episode of a policy acts as a fresh policy's first, bit for bit."""
    def actions(policy, ticks):
        env = gym.make(gaitor_env.ENV_ID, terrain=TerrainSpec.flat(),
                       command={"vx": 0.4, "gait": 1.0}).unwrapped
        obs, _ = env.reset(seed=3)
        out = []
        for tick in range(ticks):
            action, _ = policy.predict(obs, episode_start=np.array([tick == 0]))
            out.append(action)
            obs, *_ = env.step(action)
        return np.array(out)

    used = GaitorPolicy.load()
    first = actions(used, 150)
    again = actions(used, 100)
    np.testing.assert_array_equal(again, first[:100])
    assert used.last_tick.qp_failures == 0 and np.ptp(first[:, 0]) > 0


def test_the_policy_s_tick_record_is_typed():
    from gaitor.policy import GaitorTick
    from gaitor_env.policy import TickRecord

    assert issubclass(GaitorTick, TickRecord)
    fields = {f.name for f in dataclasses.fields(GaitorTick)}
    assert {"phase", "latent", "footholds", "planned_joint_pos", "gave_up"} <= fields


@pytest.mark.slow
def test_climbs_onto_a_ten_centimetre_pallet(run_controller):
    """The trot at 0.5 m/s onto the 10 cm pallet of the expert's climb test (1.0-2.2 m),
    the goal line on top of it at 1.9 m: Gaitor gets there standing (about 4.9 s), its hind
    feet up on the pallet and its base over it."""
    from gaitor_env.terrain import Pallet

    onto = TerrainSpec(pallets=(Pallet((1.6, 0.0), (1.2, 1.6), 0.10),), goal_x=1.9)
    result, log = run_controller(GaitorPolicy.load(), {"vx": 0.5, "gait": 1.0}, terrain=onto)
    assert result.success and not result.fell and result.termination_reason == ""
    assert result.distance_m > 1.85 and result.seconds < 7.0
    feet = log.array("foot_world")[-1]  # (4, 3) at the goal line
    hind = feet[[1, 3]]  # LH, RH: the front feet may be stepping off the far end already
    assert ((hind[:, 0] > 1.0) & (hind[:, 0] < 2.2)).all() and (hind[:, 2] > 0.11).all()
    assert log.array("base_pos")[-1, 2] > 0.10 + 0.4
