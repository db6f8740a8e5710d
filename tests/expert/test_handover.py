"""The expert taking over an episode under way (`ExpertController.hand_over`): it goes on
walking from the gait phase it is given, instead of standing up from the start."""

import gymnasium as gym
import numpy as np
import pytest

from expert.controller import ExpertController
from expert.gait_timing import GaitTimer
from expert.gaits import TROT
from expert.legs import MIN_RESUMED_SWING_S, LegStates
from expert.swing import SwingConfig
from gaitor_env import ENV_ID
from gaitor_env.constants import CONTROL_DT_S
from gaitor_env.gaits import GAIT_TABLE
from gaitor_env.terrain import TerrainSpec

TAKEOVER = 800  # tick (2 s) where a second expert takes over from the first
TICKS = 1200


def _takeover_run(hand_over: bool) -> dict:
    """A flat trot at 0.5 m/s by one expert, a fresh one from TAKEOVER on (handed the first
    one's phase, or cold)."""
    env = gym.make(ENV_ID, terrain=TerrainSpec.flat()).unwrapped
    first, second = ExpertController("trot"), ExpertController("trot")
    obs, _ = env.reset(seed=0, options={"command": {"vx": 0.5, "gait": 1}})
    controller, out = first, {"vx": [], "fell": ""}
    for k in range(TICKS):
        if k == TAKEOVER:
            out["phase"] = first._timer.clock.phi
            out["contact"] = obs["foot_contact"] > 0.5
            if hand_over:
                second.hand_over(out["phase"])
            controller = second
        action, _ = controller.predict(obs)
        if k == TAKEOVER:
            out["tick"] = second.last_tick
        obs, _, terminated, _, info = env.step(action)
        out["vx"].append(float(obs["base_lin_vel"][0]))
        if terminated:
            out["fell"] = info["termination_reason"]
            break
    out["vx"] = np.array(out["vx"])
    return out


@pytest.fixture(scope="module")
def runs():
    return {mode: _takeover_run(mode) for mode in (True, False)}


def test_a_handed_over_expert_goes_on_trotting_from_the_phase(runs):
    run = runs[True]
    assert run["fell"] == ""
    tick = run["tick"]
    # the clock went on from the phase it was given, by one tick of the trot's cadence
    cadence = GAIT_TABLE["trot"].cadence_hz
    assert tick.phase == pytest.approx((run["phase"] + cadence * CONTROL_DT_S) % 1.0, abs=1e-9)
    # the legs in the air at the hand-over swing on; the others carry the robot
    np.testing.assert_array_equal(tick.swing_progress > 0, ~run["contact"])
    np.testing.assert_array_equal(tick.stance, run["contact"])
    # it walks on near the command; the cold start stands up first and lags
    after = slice(TAKEOVER, TICKS)
    assert run["vx"][after].mean() > 0.39
    assert runs[False]["vx"][after].mean() < 0.35


def test_a_cold_start_stands_all_four_feet_down(runs):
    tick = runs[False]["tick"]
    assert tick.stance.all() and not tick.swing_progress.any()


def test_hand_over_refuses_a_phase_outside_the_cycle():
    expert = ExpertController("trot")
    for bad in (-0.1, 1.0, float("nan")):
        with pytest.raises(ValueError, match=r"in \[0, 1\)"):
            expert.hand_over(bad)


def test_reset_forgets_a_pending_hand_over():
    env = gym.make(ENV_ID, terrain=TerrainSpec.flat()).unwrapped
    obs, _ = env.reset(seed=0, options={"command": {"vx": 0.5, "gait": 1}})
    expert = ExpertController("trot")
    expert.hand_over(0.3)  # the LF/RH pair would be in the air
    expert.reset()
    expert.predict(obs)
    assert expert.last_tick.stance.all() and expert.last_tick.phase == 0.0  # standing up


def test_the_timer_resumes_stepping_at_the_phase():
    timer = GaitTimer(start_delay_s=0.4, max_wait_s=0.2)
    timer.resume(TROT, 0.3)
    assert timer.stepping
    timing = timer.advance(2.0, lambda schedule: False)
    assert not timing.standing
    assert timing.phase == pytest.approx(0.3 + 2.0 * CONTROL_DT_S)


def test_resumed_legs_swing_from_where_they_are():
    legs = LegStates(0.55, 0.03, SwingConfig())
    feet = np.arange(12.0).reshape(4, 3)
    airborne = np.array([True, False, False, True])
    legs.resume(feet, ~airborne, airborne, np.array([0.3, 0.0, 0.0, 0.01]))
    np.testing.assert_array_equal(legs.swinging, airborne)
    np.testing.assert_array_equal(legs.swing_start, feet)
    np.testing.assert_allclose(legs.swing_duration[airborne], [0.3, MIN_RESUMED_SWING_S])
    assert not legs.progress.any()
    # no lift-off where the schedule stays as it was at the hand-over
    from expert.gait_timing import GaitTiming

    timing = GaitTiming(TROT, 0.6, 0.7, 1.0, 0.4, ~airborne)
    lifted = legs.update(timing, ~airborne, feet)
    assert not lifted.any() and legs.swinging.tolist() == airborne.tolist()
