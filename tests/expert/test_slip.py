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


def _slide(detector, ticks, force, feet, leg=0, speed_mps=0.5):
    """``leg`` dragged along x at ``speed_mps`` for ``ticks`` under the (3,) ``force`` [N]
    (the others stand, loaded with 100 N each); returns the ticks at which it fired."""
    forces = np.tile([0.0, 0.0, 100.0], (4, 1))
    forces[leg] = force
    fired = []
    for tick in range(ticks):
        feet[leg, 0] += speed_mps * CONTROL_DT_S
        if detector.update(feet, ALL_DOWN, forces):
            fired.append(tick)
    return fired


def test_the_friction_estimate_reads_the_sliding_foot_and_sets_the_pyramid():
    config = SlipConfig(estimate_friction=True, friction_margin=0.5, recover_s=0.5)
    detector = SlipDetector(config)
    _, feet = _drive(detector, 20)
    assert detector.friction_coefficient(0.5) == 0.5 and detector.estimate is None
    # sliding (along +x, against the force) at |f_x| + |f_y| = 0.4 f_z: the ground's friction
    # where a foot slides
    assert _slide(detector, config.ticks, [-120.0, -40.0, 400.0], feet) == [config.ticks - 1]
    assert detector.estimate == pytest.approx(0.4)
    assert detector.friction_coefficient(0.5) == pytest.approx(0.2)  # the margin of 0.5
    assert detector.friction_coefficient(0.5, least=0.3) == 0.3  # not below the gait's least
    assert detector.friction_coefficient(0.15) == 0.15  # nor above the gait's own
    _drive(detector, 2, feet=feet)  # the slide ends: the next one is a new slip
    # a later slip that reads more friction does not raise the estimate; one that reads less
    # lowers it
    _slide(detector, config.ticks, [-200.0, 100.0, 400.0], feet, leg=1)
    assert detector.estimate == pytest.approx(0.4)
    _slide(detector, config.ticks, [-100.0, 0.0, 400.0], feet, leg=2)
    assert detector.estimate == pytest.approx(0.25)
    assert detector.friction_coefficient(0.5) == pytest.approx(0.125)
    _drive(detector, int(round(config.recover_s / CONTROL_DT_S)) + 1, feet=feet)
    assert not detector.slipping and detector.friction_coefficient(0.5) == 0.5
    assert detector.estimate is None  # quiet long enough: the next slip reads afresh


def test_a_lightly_loaded_slide_or_no_forces_fall_back_to_the_slippery_coefficient():
    for forces, config in (([30.0, 0.0, 40.0], SlipConfig(estimate_friction=True)),
                           ([-120.0, 0.0, 400.0], SlipConfig(estimate_friction=False))):
        detector = SlipDetector(config)
        _, feet = _drive(detector, 20)
        assert _slide(detector, config.ticks, forces, feet) == [config.ticks - 1]
        assert detector.estimate is None
        assert detector.friction_coefficient(0.5) == config.slippery_friction
    detector = SlipDetector(SlipConfig(estimate_friction=True))
    _, feet = _drive(detector, 20)
    _drive(detector, 6, speed_mps=0.5, feet=feet)  # no forces given: no estimate
    assert detector.slipping and detector.estimate is None


@pytest.mark.parametrize("force, slips", [
    ([-100.0, 0.0, 400.0], True),  # straight against the motion: a slide
    ([-60.0, 80.0, 400.0], True),  # cos = -0.6, within the default's 0.3
    ([-20.0, 98.0, 400.0], False),  # cos = -0.2: nearly across the motion
    ([0.0, 100.0, 400.0], False),  # across it
    ([100.0, 0.0, 400.0], False),  # along it: the foot is pushed, not sliding on friction
    ([100.0, 0.0, 40.0], True),  # too lightly loaded to tell: judged by its motion alone
])
def test_a_loaded_foot_slips_only_against_its_force(force, slips):
    detector = SlipDetector(SlipConfig())
    _, feet = _drive(detector, 20)
    assert (_slide(detector, 20, force, feet) != []) is slips
    assert detector.slipping is slips
    if slips and force[2] > SlipConfig().estimate_min_force_n:
        assert detector.estimate == pytest.approx((abs(force[0]) + abs(force[1])) / force[2])
    off = SlipDetector(SlipConfig(min_opposition=-1.0))  # the check off: the motion alone
    _, feet = _drive(off, 20)
    assert _slide(off, 20, force, feet) == [SlipConfig().ticks - 1]


def test_the_stance_feet_are_damped_only_while_slipping():
    detector = SlipDetector(SlipConfig(slipping_foot_damping=(50.0, 50.0, 0.0), recover_s=0.5))
    _, feet = _drive(detector, 20)
    assert detector.foot_damping() is None  # the WBC's own damping
    _drive(detector, 6, speed_mps=0.5, feet=feet)
    np.testing.assert_array_equal(detector.foot_damping(), [50.0, 50.0, 0.0])
    _drive(detector, int(round(0.5 / CONTROL_DT_S)) + 1, feet=feet)
    assert detector.foot_damping() is None
    quiet = SlipDetector(SlipConfig(slipping_foot_damping=(0.0, 0.0, 0.0)))
    _, feet = _drive(quiet, 20)
    _drive(quiet, 6, speed_mps=0.5, feet=feet)
    assert quiet.slipping and quiet.foot_damping() is None  # zeros: the WBC's own, always


@pytest.mark.parametrize("kwargs", [{"friction_margin": 0.0}, {"estimate_min_force_n": -1.0},
                                    {"min_estimate": 2.0}, {"estimate_friction": 1},
                                    {"slipping_foot_damping": (1.0, -1.0, 0.0)},
                                    {"min_opposition": 1.5}, {"min_opposition": float("nan")}])
def test_bad_estimate_settings_are_refused_by_name(kwargs):
    with pytest.raises(ValueError, match=next(iter(kwargs)).split("_")[0]):
        SlipConfig(**kwargs)
