"""The slip detector: it fires on a stance foot dragged over the ground, stays quiet on feet
that stand, land or swing, and in a normal trot; the friction it assumes while slipping."""

import gymnasium as gym
import numpy as np
import pytest

import gaitor_env
from expert.controller import ExpertController
from expert.gaits import CRAWL, PACE, TROT, Gait
from expert.slip import SlipConfig, SlipDetector
from gaitor_env.constants import CONTROL_DT_S
from gaitor_env.terrain import TerrainSpec

FEET = np.array([[0.35, 0.3, 0.03], [0.35, -0.3, 0.03], [-0.35, 0.3, 0.03], [-0.35, -0.3, 0.03]])
ALL_DOWN = np.ones(4, bool)


def _drive(detector, ticks, speed_mps=0.0, leg=0, stance=ALL_DOWN, feet=None):
    """Step ``detector`` for ``ticks`` with ``leg`` moving along x at ``speed_mps``; returns
    the ticks (0-based within this call) at which it fired, and the feet."""
    feet = FEET.copy() if feet is None else feet
    fired = []
    for tick in range(ticks):
        feet[leg, 0] += speed_mps * CONTROL_DT_S
        if detector.update(feet, stance):
            fired.append(tick)
    return fired, feet


def test_a_dragged_stance_foot_is_detected_after_the_configured_ticks():
    config = SlipConfig(speed_mps=0.2, ticks=6, settle_ticks=12)
    detector = SlipDetector(config)
    fired, feet = _drive(detector, 40)  # standing: past the settling, never a slip
    assert fired == [] and not detector.slipping
    fired, _ = _drive(detector, 40, speed_mps=0.3, feet=feet)
    assert fired[0] == config.ticks - 1  # the 6th tick in a row of moving too fast
    assert len(fired) == 1  # one slip, however long the drag: counted once per run
    assert detector.slips == 1 and detector.slipping


def test_slow_creep_landing_and_swinging_feet_are_not_slips():
    detector = SlipDetector(SlipConfig(speed_mps=0.2, ticks=6, settle_ticks=12))
    fired, feet = _drive(detector, 40)
    assert _drive(detector, 400, speed_mps=0.19, feet=feet)[0] == []  # below the speed
    detector.reset()
    # a foot that slides as it lands: its first 12 ticks down are not judged
    stance = np.array([False, True, True, True])
    fired, feet = _drive(detector, 20, speed_mps=1.0, stance=stance)  # swinging fast
    assert fired == []
    fired, feet = _drive(detector, 12, speed_mps=1.0, feet=feet)  # the landing
    assert fired == []
    fired, _ = _drive(detector, 6, speed_mps=1.0, feet=feet)  # still sliding after it
    assert fired == [5]


def test_the_friction_is_lowered_while_slipping_and_restored_after_quiet():
    config = SlipConfig(slippery_friction=0.25, recover_s=0.5)
    detector = SlipDetector(config)
    _, feet = _drive(detector, 20)
    assert detector.friction_coefficient(0.5) == 0.5
    fired, feet = _drive(detector, config.ticks, speed_mps=0.5, feet=feet)
    assert fired == [config.ticks - 1]  # the slip is this call's last tick
    assert detector.friction_coefficient(0.5) == 0.25
    assert detector.friction_coefficient(0.2) == 0.2  # never above the gait's own
    assert detector.friction_coefficient(0.5, least=0.3) == 0.3  # nor below the gait's least
    assert detector.friction_coefficient(PACE.friction_coefficient,
                                         PACE.least_friction_coefficient) == 0.75
    quiet = int(round(config.recover_s / CONTROL_DT_S))
    _drive(detector, quiet - 2, feet=feet)
    assert detector.slipping
    _drive(detector, 2, feet=feet)
    assert not detector.slipping and detector.friction_coefficient(0.5) == 0.5
    detector.reset()
    assert detector.slips == 0 and not detector.slipping


@pytest.mark.parametrize("kwargs", [{"speed_mps": 0.0}, {"ticks": 0}, {"settle_ticks": 1.5},
                                    {"slippery_friction": float("nan")}, {"recover_s": -1.0}])
def test_bad_slip_settings_are_refused_by_name(kwargs):
    with pytest.raises(ValueError, match=next(iter(kwargs))):
        SlipConfig(**kwargs)


def _trot_slips(friction: float, seconds: float = 3.0) -> int:
    env = gym.make(gaitor_env.ENV_ID, terrain=TerrainSpec.flat(friction=friction)).unwrapped
    expert = ExpertController("trot")
    obs, _ = env.reset(seed=0, options={"command": {"vx": 0.5, "gait": 1.0}})
    for _ in range(int(seconds / CONTROL_DT_S)):
        obs, _, terminated, _, _ = env.step(expert.predict(obs)[0])
        if terminated:
            break
    return expert.slip.slips


@pytest.mark.slow
def test_quiet_in_a_normal_trot_and_firing_on_ice():
    assert _trot_slips(1.0) == 0
    assert _trot_slips(0.2) > 0


def test_only_the_pace_keeps_its_pyramid_while_slipping():
    """The pace needs its whole 0.75 (docs/experiments.md#pace-slip); trot and crawl may shrink."""
    assert PACE.least_friction_coefficient == PACE.friction_coefficient == 0.75
    assert TROT.least_friction_coefficient == CRAWL.least_friction_coefficient == 0.0
    with pytest.raises(ValueError, match="least_friction_coefficient must be in"):
        Gait("trot", 1.0, 0.5, (0.0, 0.5, 0.5, 0.0), 0.5, 0.08, least_friction_coefficient=0.6)
