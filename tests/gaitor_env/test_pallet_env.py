"""GaitorPallet-v0 keeps the Gymnasium contract and simulates what it documents."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import gaitor_env  # registers the env
from gaitor_env import constants as C
from gaitor_env.action import ACTION_DIM, encode_action
from gaitor_env.terrain import Pallet, TerrainSpec

STAND = encode_action(C.NOMINAL_JOINT_POS, np.zeros(12), np.zeros(12))
STEP_COURSE = TerrainSpec(pallets=(Pallet((1.6, 0.0), (1.0, 1.5), 0.1),), goal_x=3.0)


def make(**kwargs):
    return gym.make(gaitor_env.ENV_ID, **kwargs)


def test_gymnasium_checker_warns_only_about_infinite_bounds():
    env = make()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    messages = {str(w.message) for w in caught}
    others = [m for m in messages if "infinity" not in m]
    assert not others, others
    env.close()


def test_stable_baselines3_checker_passes():
    env = make()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sb3_check_env(env)
    env.close()
    # SB3 reports through warnings: the only ones are its notes on the 2-D entries, which are
    # meant that way (the height map is a grid, feet are (4, 3)).
    noted = set()
    for w in caught:
        message = str(w.message)
        assert "unconventional shape" in message, message
        noted.add(message.split()[2])  # "Your observation <key> has ..."
    assert noted == {"foot_force", "foot_pos_base", "height_map"}


def rollout(env, seed, actions):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for a in actions:
        out.append(env.step(a)[0])
    return out


def test_same_seed_gives_bit_identical_observations(rng):
    actions = [np.clip(STAND + rng.normal(0, 0.01, ACTION_DIM), -1, 1) for _ in range(200)]
    a, b = make(), make()
    for oa, ob in zip(rollout(a, 3, actions), rollout(b, 3, actions), strict=True):
        for key in oa:
            assert np.array_equal(oa[key], ob[key]), key


def test_reset_really_resets():
    env = make()
    first, _ = env.reset(seed=11)
    for _ in range(300):
        env.step(np.clip(STAND + 0.05, -1, 1))
    again, _ = env.reset(seed=11)
    for key in first:
        assert np.array_equal(first[key], again[key]), key


def test_seed_draws_the_course_and_the_command():
    env = make()
    _, info_a = env.reset(seed=1)
    _, info_b = env.reset(seed=2)
    _, info_c = env.reset(seed=1)
    assert info_a["terrain"] == info_c["terrain"] and info_a["terrain"] != info_b["terrain"]
    assert info_a["command"] == info_c["command"]
    # The scene holds the drawn course: one box per pallet, where the pallet is.
    pallets = info_a["terrain"]["pallets"]
    model = env.unwrapped.scene.model
    boxes = [model.geom(i) for i in range(model.ngeom) if model.geom(i).name.startswith("pallet_")]
    assert len(boxes) == len(pallets) >= 1
    for box, pallet in zip(boxes, pallets, strict=True):
        np.testing.assert_allclose(box.pos, [*pallet["center"], pallet["height"] / 2])
        np.testing.assert_allclose(box.size, [pallet["size"][0] / 2, pallet["size"][1] / 2,
                                              pallet["height"] / 2])


@pytest.mark.slow
def test_pd_stand_stays_up_for_ten_seconds():
    env = make(terrain=TerrainSpec.flat())
    obs, _ = env.reset(seed=0)
    for _ in range(4000):
        obs, reward, terminated, truncated, info = env.step(STAND)
        assert not terminated and not truncated, info
    assert obs["base_pos"][2] > 0.45
    assert obs["foot_contact"].sum() == 4
    # The feet carry the robot's weight (52.1 kg).
    assert obs["foot_force"][:, 2].sum() == pytest.approx(52.135 * C.GRAVITY_MPS2, rel=0.02)


def test_dropped_from_ten_centimetres_it_lands_and_stands():
    env = make(terrain=TerrainSpec.flat(), start_height_offset_m=0.1, start_settle_seconds=0.0)
    obs, _ = env.reset(seed=0)
    start_height = obs["base_pos"][2]
    assert obs["foot_contact"].sum() == 0
    for _ in range(1200):
        obs, _, terminated, _, info = env.step(STAND)
        assert not terminated, info
    assert obs["foot_contact"].sum() == 4
    assert 0.45 < obs["base_pos"][2] < start_height - 0.1


def test_observation_reports_the_course_and_the_command_schedule():
    schedule = [{"t": 0.0, "vx": 0.3, "gait": 1.0}, {"t": 0.1, "vx": 0.1, "gait": 0.0}]
    env = make(terrain=STEP_COURSE, command=schedule)
    obs, _ = env.reset(seed=0)
    assert obs["command"][0] == 0.3 and obs["command"][3] == 1.0
    # Cells more than 1.1 m ahead of the base lie on the pallet, the rest on the ground.
    xs = env.unwrapped.config.height_map.local_points()[:, 0, 0] + obs["base_pos"][0]
    assert np.allclose(obs["height_map"][xs > 1.12], 0.1)
    assert np.allclose(obs["height_map"][xs < 1.08], 0.0)
    for _ in range(40):
        obs, *_ = env.step(STAND)
    assert obs["command"][0] == 0.1 and obs["command"][3] == 0.0
    assert obs["time"][0] == pytest.approx(0.1)


def test_reset_options_switch_terrain_and_command():
    env = make(terrain=TerrainSpec.flat())
    env.reset(seed=0, options={"terrain": STEP_COURSE.to_dict(), "command": {"vx": 0.2}})
    model = env.unwrapped.scene.model
    assert model.geom("pallet_0").size[2] == pytest.approx(0.05)
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"terrian": STEP_COURSE})


def test_torque_clipping_is_reported():
    env = make(terrain=TerrainSpec.flat())
    env.reset(seed=0)
    # Feed-forward and PD push the same way on every joint: all 12 drives saturate.
    full = encode_action(C.NOMINAL_JOINT_POS + 0.5, np.zeros(12), np.full(12, 80.0))
    _, _, _, _, info = env.step(full)
    assert info["torque_clipped"] == 12
    for _ in range(400):  # the kick passes, the stand settles again
        _, _, _, _, info = env.step(STAND)
    assert info["torque_clipped"] == 0


def test_limp_robot_falls_and_says_why():
    env = make(terrain=TerrainSpec.flat(), kp_nm_per_rad=0.0, kd_nms_per_rad=0.0)
    env.reset(seed=0)
    for _ in range(2000):
        _, _, terminated, _, info = env.step(np.zeros(ACTION_DIM))
        if terminated:
            break
    assert terminated and info["termination_reason"] in {"base_low", "body_contact"}
    assert not info["success"]


def test_crossing_the_goal_line_is_success():
    env = make(terrain=TerrainSpec.flat(goal_x=0.002))
    obs, _ = env.reset(seed=0)
    state = gaitor_env.RobotState.from_observation(obs)
    env.unwrapped.scene.place(gaitor_env.RobotState(
        state.base_pos + [0.05, 0, 0], *[getattr(state, k) for k in (
            "base_quat", "base_lin_vel", "base_ang_vel", "joint_pos", "joint_vel")]))
    _, _, terminated, _, info = env.step(STAND)
    assert info["success"] and terminated


def test_divergence_is_flagged_not_raised():
    env = make(terrain=TerrainSpec.flat())
    env.reset(seed=0)
    env.unwrapped.scene.data.qvel[:] = 1e12  # a state no integrator survives
    obs, _, terminated, _, info = env.step(STAND)
    assert terminated and info["diverged"] and info["termination_reason"] == "diverged"
    assert all(np.isfinite(np.asarray(v)).all() for v in obs.values())


def test_a_push_moves_the_base_for_its_duration_only():
    env = make(terrain=TerrainSpec.flat(), max_episode_steps=10_000).unwrapped
    env.reset(seed=0)
    env.push([0.0, 150.0], 0.2)  # 30 N·s sideways on 52 kg, standing on stiff legs
    peak = max(env.step(STAND)[0]["base_lin_vel"][1] for _ in range(80))
    assert peak > 0.05  # base frame: left
    for _ in range(800):
        obs, _, terminated, _, _ = env.step(STAND)
    assert not terminated and abs(obs["base_lin_vel"][1]) < 0.02  # the push has ended
    env.reset(seed=0)  # and a reset forgets a push in progress
    env.push([0.0, 150.0], 10.0)
    env.reset(seed=0)
    assert max(abs(env.step(STAND)[0]["base_lin_vel"][1]) for _ in range(80)) < 0.02
    with pytest.raises(ValueError, match="push force"):
        env.push([1.0, np.nan], 0.1)
    with pytest.raises(ValueError, match="push seconds"):
        env.push([1.0, 0.0], 0.0)


@pytest.mark.parametrize("action, match", [
    (np.zeros(ACTION_DIM - 1), "shape"), (np.full(ACTION_DIM, np.nan), "non-finite"),
    (np.full(ACTION_DIM, 2.0), "outside"),
])
def test_bad_actions_are_value_errors(action, match):
    env = make(terrain=TerrainSpec.flat())
    env.reset(seed=0)
    with pytest.raises(ValueError, match=match):
        env.step(action)


@pytest.mark.parametrize("kwargs, error, match", [
    ({"terrain": {"pallets": [{"center": [2, 0], "size": [1, 1], "height": 0.2}], "goal_x": 3}},
     ValueError, "height"),
    ({"command": {"vx": 0.5, "speed": 1}}, ValueError, "unknown command key"),
    ({"terrain": "/no/such/course.json"}, FileNotFoundError, "does not exist"),
    ({"kp": 3.0}, TypeError, "unknown GaitorPalletEnv option"),
    ({"render_mode": "movie"}, ValueError, "render_mode"),
])
def test_bad_construction_arguments_are_clear_errors(kwargs, error, match):
    with pytest.raises(error, match=match):
        make(**kwargs)


def test_added_payload_increases_the_mass():
    env = make(terrain=TerrainSpec.flat(), added_base_mass_kg=5.0)
    model = env.unwrapped.scene.model
    assert model.body_subtreemass[model.body("base").id] == pytest.approx(57.135, abs=0.01)


def test_rgb_array_rendering():
    env = make(render_mode="rgb_array", terrain=STEP_COURSE)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (480, 640, 3) and frame.dtype == np.uint8 and frame.std() > 5
    env.close()


def placed(env, roll_pitch, height_m):
    """``env`` after one standing tick from its settled stance moved to base height
    ``height_m`` [m] and turned by (roll, pitch) [rad]."""
    import dataclasses

    from gaitor_env.rotations import matrix_to_quat, so3_exp

    roll, pitch = roll_pitch
    state = env.scene.state()
    rot = so3_exp(np.array([roll, 0.0, 0.0])) if roll else so3_exp(np.array([0.0, pitch, 0.0]))
    env.scene.place(dataclasses.replace(state, base_pos=np.array([0.0, 0.0, height_m]),
                                        base_quat=matrix_to_quat(rot)))
    return env.step(STAND)


@pytest.mark.parametrize("roll_pitch, height_m, reason", [
    ((1.0, 0.0), 0.6, "tilt"), ((0.0, -1.0), 0.6, "tilt"),  # beyond 0.8 rad, legs in the air
    ((0.0, 0.5), 0.40, "body_contact"),  # nose down: the base's front touches the ground
    ((0.0, 0.5), 0.45, ""),  # the same attitude 5 cm higher: nothing touches
    ((0.7, 0.0), 0.6, ""),  # rolled, but within 0.8 rad
])
def test_tilt_and_body_contact_terminate_with_their_reason(roll_pitch, height_m, reason):
    env = make(terrain=TerrainSpec.flat(), command={"vx": 0.0, "gait": 1.0}).unwrapped
    env.reset(seed=0)
    _, _, terminated, _, info = placed(env, roll_pitch, height_m)
    assert info["termination_reason"] == reason and terminated == bool(reason)
    assert env.scene.body_contact() == (reason == "body_contact")


def test_reward_terms_are_the_documented_ones(rng):
    env = make(terrain=STEP_COURSE, command={"vx": 0.4, "vy": 0.1, "yaw_rate": 0.2,
                                             "gait": 1.0}).unwrapped
    env.reset(seed=0)
    for tick in range(120):
        before = env.scene.foot_positions()
        obs, reward, _, _, info = env.step(np.clip(STAND + rng.normal(0, 0.05, ACTION_DIM), -1, 1))
        speed = np.linalg.norm((env.scene.foot_positions() - before)[:, :2], axis=1) / 0.0025
        lin, yaw_rate = obs["base_lin_vel"], obs["base_ang_vel"][2]
        expected = {
            "tracking_lin": np.exp(-((lin[0] - 0.4) ** 2 + (lin[1] - 0.1) ** 2) / 0.25 ** 2),
            "tracking_yaw": 0.5 * np.exp(-(yaw_rate - 0.2) ** 2 / 0.25 ** 2),
            "alive": 0.5,
            "effort": -2e-5 * np.sum(obs["joint_torque"] ** 2),
            "slip": -0.5 * np.sum(speed * obs["foot_contact"]),
        }
        for key, value in expected.items():
            assert info[f"reward_{key}"] == pytest.approx(value, rel=1e-12, abs=1e-15), key
        assert reward == pytest.approx(sum(expected.values()), rel=1e-12)
        if tick == 119:
            assert obs["foot_contact"].sum() >= 2 and info["reward_slip"] < 0
