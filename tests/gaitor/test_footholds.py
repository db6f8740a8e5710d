"""Gaitor's next footholds (gaitor.footholds), with a stand-in for the networks."""

import numpy as np
import pytest

from expert.footstep import FootstepState, nominal_footholds
from expert.gaits import TROT
from gaitor.footholds import FootholdPredictor
from gaitor.gait_clock import ContactSyncedClock
from gaitor.tick_input import TickInput
from gaitor_env.height_map import HeightMap, HeightMapConfig
from gaitor_env.rotations import rot2d
from gaitor_env.state import RobotState

R = 0.03  # [m] foot radius
OWN = np.array([[0.3, 0.2], [-0.3, 0.2], [0.3, -0.2], [-0.3, -0.2]])  # base frame


class Runtime:
    """The runtime's two members the predictor reads; counts the decodings."""

    def __init__(self, phi):
        self.phi, self.calls = phi, []

    def own_feet_at(self, phi):
        self.calls.append(np.array(phi))
        return OWN


def tick_input(yaw=np.pi / 2, command=(0.4, 0.0, 0.0, 1.0, 1.25), ground_m=0.05):
    quat = np.array([np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)])  # wxyz, about z
    robot = RobotState(np.array([1.0, 2.0, 0.55]), quat, np.zeros(3), np.zeros(3),
                       np.zeros(12), np.zeros(12))
    height_map = HeightMap(np.full(HeightMapConfig().shape, ground_m), robot.base_pos[:2], yaw)
    return TickInput(robot=robot, rot=np.eye(3), dyn=None, yaw=yaw,
                     instant=np.zeros(56, np.float32),
                     command=np.asarray(command, dtype=np.float32),
                     gait=np.float32(command[3]), height_map=height_map)


def predictor(phi=0.7, source="decoded"):
    runtime, clock = Runtime(phi), ContactSyncedClock()
    clock.phi = 0.1
    return FootholdPredictor(source, runtime, clock, 8, R), runtime


def test_decoded_footholds_are_the_decoded_feet_where_the_base_will_be():
    feet, runtime = predictor()
    tick = tick_input()
    out = feet.predict(tick, 0)
    period = 1 / 1.25
    t = TROT.time_to_touchdown(0.1, period)  # (4,) [s] until each touchdown
    np.testing.assert_allclose(runtime.calls[0], 0.7 + 2 * np.pi * t / period)
    heading = rot2d(np.array(np.pi / 2))  # facing +y: the command's v_x moves the base along y
    expected = np.array([1.0, 2.0]) + np.outer(t, heading @ [0.4, 0.0]) + OWN @ heading.T
    np.testing.assert_allclose(out[:, :2], expected, atol=1e-6)
    np.testing.assert_allclose(out[:, 2], 0.05 + R)  # at the sensed height, plus the radius


def test_a_turning_base_turns_each_foot_by_its_own_time_to_touchdown():
    feet, _ = predictor()
    out = feet.predict(tick_input(yaw=0.0, command=(0.0, 0.0, 0.5, 1.0, 1.25)), 0)
    t = TROT.time_to_touchdown(0.1, 0.8)
    for leg in range(4):
        np.testing.assert_allclose(out[leg, :2], [1.0, 2.0] + rot2d(np.array(0.5 * t[leg]))
                                   @ OWN[leg], atol=1e-6)


def test_decoded_at_50_hz_and_when_the_stance_changes():
    feet, runtime = predictor()
    tick = tick_input()
    for i in range(9):  # the first tick, then tick 4 (stride 8: 8 // 2), not the others
        feet.predict(tick, i)
    assert len(runtime.calls) == 2
    stance = np.array([True, False, False, True])
    feet.observe_stance(stance)
    feet.observe_stance(stance.copy())  # unchanged
    feet.predict(tick, 9)
    assert len(runtime.calls) == 2
    feet.observe_stance(~stance)  # a foot lifted or landed
    feet.predict(tick, 10)
    assert len(runtime.calls) == 3
    feet.reset()
    feet.predict(tick, 11)  # nothing decoded yet in this episode
    assert len(runtime.calls) == 4


@pytest.mark.parametrize("phi, source", [(None, "decoded"), (0.7, "nominal")])
def test_the_first_tick_and_the_nominal_source_take_the_raibert_rule(phi, source):
    feet, runtime = predictor(phi, source)
    tick = tick_input()
    out = feet.predict(tick, 4)
    state = FootstepState(tick.robot, np.pi / 2, np.zeros((4, 3)), TROT, 0.1, 0.8, R,
                          TROT.base_height_m)
    np.testing.assert_allclose(out[:, :2], nominal_footholds(state, tick.command.astype(float)))
    assert not runtime.calls


def test_heights_are_sensed_anew_on_a_new_scan_and_a_new_decoding():
    """Between decodings the footholds keep their points; their heights follow each new scan
    (a new height map), and what a tick is given is its own copy."""
    feet, runtime = predictor()
    low, high = tick_input(ground_m=0.05), tick_input(ground_m=0.20)
    first = feet.predict(low, 0)
    first[:, 2] = -1.0  # the caller's copy: the predictor's is untouched
    again = feet.predict(low, 1)
    np.testing.assert_allclose(again[:, 2], 0.05 + R)
    later = feet.predict(high, 2)  # a new scan, no new decoding
    assert len(runtime.calls) == 1
    np.testing.assert_array_equal(later[:, :2], again[:, :2])
    np.testing.assert_allclose(later[:, 2], 0.20 + R)
    np.testing.assert_allclose(feet.predict(low, 3)[:, 2], 0.05 + R)
