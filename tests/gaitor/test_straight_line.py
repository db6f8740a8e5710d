"""Gaitor follows the commanded velocity in the world: the leaky velocity integral of
:class:`gaitor.policy.GaitorPolicy` (docs/experiments.md#velocity-integral)."""

import math

import gymnasium as gym
import numpy as np
import pytest

import gaitor_env
from gaitor.policy import GaitorPolicy, GaitorPolicyConfig
from gaitor_env.constants import CONTROL_DT_S
from gaitor_env.terrain import TerrainSpec


def test_velocity_integral_settings_are_checked():
    base = GaitorPolicyConfig()
    with pytest.raises(ValueError, match="velocity_integral_gain and max_velocity_correction"):
        base.with_overrides({"velocity_integral_gain": -1.0})
    with pytest.raises(ValueError, match="lateral_integral_leak_s finite and > 0"):
        base.with_overrides({"velocity_integral_leak_s": 0.0})
    with pytest.raises(ValueError, match="lateral_integral_leak_s finite and > 0"):
        base.with_overrides({"lateral_integral_leak_s": -1.0})
    with pytest.raises(ValueError, match="must be a finite number"):
        base.with_overrides({"max_velocity_correction_mps": math.inf})
    with pytest.raises(ValueError, match="velocity_integral_frame must be one of"):
        base.with_overrides({"velocity_integral_frame": "world"})


@pytest.mark.parametrize("frame", ["heading", "base"])
def test_the_integral_takes_the_error_in_its_frame(frame):
    """One tick, the base yawed 0.3 rad off the yaw reference and walking 0.4 m/s forward in
    its own frame: the "heading" error sees that velocity turned by -0.3 rad, "base" as is."""
    gain = 2.0
    config = GaitorPolicyConfig(velocity_integral_gain=gain, velocity_integral_frame=frame)
    policy = GaitorPolicy.load(config=config)
    env = gym.make(gaitor_env.ENV_ID, terrain=TerrainSpec.flat(),
                   command={"vx": 0.5, "gait": 1.0}).unwrapped
    obs, _ = env.reset(seed=0)
    policy.predict(obs, episode_start=np.array([True]))
    policy.velocity.reset()
    policy.lateral.reset()
    policy.reference.yaw -= 0.3  # the base heads 0.3 rad left of the reference
    obs = dict(obs, base_lin_vel=np.array([0.4, 0.0, 0.0]))
    yaw = policy.reference.yaw
    corrected = policy._corrected(policy_tick(policy, obs))
    rot_z = obs_rotation(obs)[:2, :2]
    world = rot_z @ np.array([0.4, 0.0])
    heading = np.array([[math.cos(yaw), math.sin(yaw)], [-math.sin(yaw), math.cos(yaw)]])
    measured = heading @ world if frame == "heading" else np.array([0.4, 0.0])
    expected = CONTROL_DT_S * gain * (np.array([0.5, 0.0]) - measured)
    np.testing.assert_allclose([policy.velocity.integral[0], policy.lateral.integral[1]],
                               expected, atol=1e-9)
    np.testing.assert_allclose(corrected.command[:2], [0.5, 0.0] + expected, atol=1e-6)
    if frame == "heading":  # walking left of the heading: the integral steers right
        assert policy.lateral.integral[1] == pytest.approx(-CONTROL_DT_S * gain * 0.4
                                                            * math.sin(0.3), rel=1e-3)


def policy_tick(policy, obs):
    from gaitor.tick_input import TickInput
    return TickInput.from_observation(obs, policy.robot, policy._maps)


def obs_rotation(obs):
    from gaitor_env.rotations import quat_to_matrix
    return quat_to_matrix(np.asarray(obs["base_quat"], dtype=float))


def straight_walk(run_controller, config, vx=0.5, seconds=8.0, settle_s=3.0):
    """(sideways drift per metre travelled, mean speed [m/s], fell) of flat trot at ``vx`` after
    the first ``settle_s`` of ``seconds``, heading +x."""
    result, log = run_controller(GaitorPolicy.load(config=config), {"vx": vx, "gait": 1.0},
                                 seconds)
    base = log.array("base_pos")[int(round(settle_s / CONTROL_DT_S)):, :2]
    travel = base[-1] - base[0]
    return abs(travel[1] / travel[0]), travel[0] / (len(base) * CONTROL_DT_S), result.fell


@pytest.mark.slow
def test_walks_straight_at_the_commanded_speed(run_controller):
    """Flat trot at 0.5 m/s: without the integral (the default) Gaitor drifts sideways and
    walks slow; with it (the expert's gain 1 /s) it holds the line and the speed."""
    drift, speed, fell = straight_walk(run_controller,
                                       GaitorPolicyConfig(velocity_integral_gain=1.0))
    assert not fell
    assert drift < 0.02 and abs(speed / 0.5 - 1) < 0.05  # 2 cm a metre, speed within 5 %
    off_drift, off_speed, _ = straight_walk(
        run_controller, GaitorPolicyConfig())
    assert off_drift > 0.10 and off_speed < 0.45
