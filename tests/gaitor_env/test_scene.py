"""The scene's per-tick readings: each fast reading equals, bit for bit, the plain computation it
replaces, and what the env hands out is fresh memory."""

import dataclasses

import mujoco
import numpy as np
import pytest

from gaitor_env import constants as C
from gaitor_env.action import DriveCommand, decode_action, encode_action
from gaitor_env.rotations import matrix_to_quat, quat_to_matrix, so3_exp
from gaitor_env.terrain import Pallet, TerrainSpec

STAND = encode_action(C.NOMINAL_JOINT_POS, np.zeros(12), np.zeros(12))
STEP_COURSE = TerrainSpec(pallets=(Pallet((1.2, 0.0), (1.0, 1.5), 0.1, 0.1),), goal_x=3.0)


def walked(make_env, rng, ticks=60, terrain=STEP_COURSE):
    """An env after ``ticks`` of noisy standing actions on ``terrain``."""
    env = make_env(terrain)
    env.reset(seed=3)
    for _ in range(ticks):
        env.step(np.clip(STAND + rng.normal(0, 0.05, 36), -1, 1))
    return env


def slow_peaks_count(scene, ctrl):
    """The drive-limit count of one tick the way the scene first computed it, on a copy."""
    m, d = scene.model, mujoco.MjData(scene.model)
    mujoco.mj_copyData(d, m, scene.data)
    d.ctrl[:] = ctrl
    peak = np.zeros(C.NUM_JOINTS)
    for _ in range(scene.config.substeps):
        mujoco.mj_step(m, d)
        np.maximum(peak, np.abs(d.actuator_force), out=peak)
    return int(np.count_nonzero(peak >= scene.torque_limits - 1e-9)), d


@pytest.mark.parametrize("kp, kd", [(300.0, 8.0), (123.4, 0.7), (0.0, 0.0)])
def test_the_fused_set_point_is_the_decoded_one_bit_for_bit(rng, kp, kd):
    drive = DriveCommand(kp, kd)
    out = np.empty(C.NUM_JOINTS)
    for _ in range(200):
        action = rng.uniform(-1, 1, 36)
        q_des, qd_des, tau_ff = decode_action(action)
        assert np.array_equal(drive.set_point(action, out), kp * q_des + kd * qd_des + tau_ff)


def test_gains_can_change_after_construction(rng):
    drive = DriveCommand(300.0, 8.0)
    drive.set_gains(10.0, 2.0)
    action = rng.uniform(-1, 1, 36)
    q_des, qd_des, tau_ff = decode_action(action)
    assert np.array_equal(drive.set_point(action, np.empty(12)),
                          10.0 * q_des + 2.0 * qd_des + tau_ff)


@pytest.mark.parametrize("tau", [0.0, 60.0, 80.0])
def test_a_tick_of_an_action_counts_the_drive_limits_as_the_plain_loop(make_env, tau):
    env = make_env()
    env.reset(seed=0)
    scene = env.scene
    action = encode_action(C.NOMINAL_JOINT_POS + 0.3, np.zeros(12), np.full(12, tau))
    q_des, qd_des, tau_ff = decode_action(action)
    expected, replay = slow_peaks_count(scene, 300.0 * q_des + 8.0 * qd_des + tau_ff)
    assert scene.apply_action(action) == expected
    assert np.array_equal(scene.data.qpos, replay.qpos)
    if tau == 80.0:  # feed-forward at the limit and PD pushing the same way: all saturate
        assert expected == 12


def test_state_arrays_are_the_layouts_state_and_fresh(make_env, rng):
    env = walked(make_env, rng)
    scene = env.scene
    arrays = scene.state_arrays()
    reference = scene.layout.state(scene.data.qpos, scene.data.qvel)
    for got, field in zip(arrays, dataclasses.fields(reference), strict=True):
        assert np.array_equal(got, getattr(reference, field.name)), field.name
        assert not np.shares_memory(got, scene.data.qpos)
        assert not np.shares_memory(got, scene.data.qvel)
    assert np.array_equal(arrays[2], quat_to_matrix(arrays[1]).T @ scene.data.qvel[:3])


def test_feet_speeds_and_contacts_equal_their_plain_forms(make_env, rng):
    env = walked(make_env, rng)
    scene = env.scene
    feet, feet_base = scene.feet_in_base()
    assert np.array_equal(feet, scene.foot_positions())
    base_pos = scene.state().base_pos
    assert np.array_equal(feet_base, (scene.foot_positions() - base_pos) @ scene.base_rotation())
    speeds = np.sqrt((scene.foot_velocities_xy() ** 2).sum(axis=1))
    assert np.array_equal(scene.foot_speeds_xy(feet), speeds)
    force_z = scene.foot_forces()[:, 2]
    contact = scene.foot_contact()
    assert contact.dtype == np.int8 and contact.sum() >= 2
    assert np.array_equal(contact, (force_z > 1.0).astype(np.int8))


def contacts_by_list(scene):
    """(body contact, shank contacts) read from the whole contact list, by body names."""
    m = scene.model
    fall = {m.body(b).id for b in (C.BASE_LINK, *C.THIGH_BODIES)}
    shanks = {m.body(b).id for b in C.SHANK_BODIES}
    spheres = {m.geom(g).id for g in C.FOOT_GEOMS}
    pairs = scene.data.contact.geom[: scene.data.ncon].tolist()
    body = any(m.geom_bodyid[g] in fall for pair in pairs for g in pair)
    shank = sum(any(m.geom_bodyid[g] in shanks and g not in spheres for g in pair)
                for pair in pairs)
    return body, shank


@pytest.mark.parametrize("pitch, height_m", [(0.0, None), (0.5, 0.40), (1.2, 0.30)])
def test_contact_checks_agree_with_the_whole_contact_list(make_env, pitch, height_m):
    env = make_env()
    env.reset(seed=0)
    scene = env.scene
    if height_m is not None:  # nose down: base, thighs or shanks on the ground
        state = scene.state()
        quat = np.array([np.cos(pitch / 2), 0.0, np.sin(pitch / 2), 0.0])
        scene.place(dataclasses.replace(state, base_pos=np.array([0.0, 0.0, height_m]),
                                        base_quat=quat))
    env.step(STAND)
    found = int(scene.data.sensordata[scene.layout.foot_sensor_adr].sum())
    body, shank = contacts_by_list(scene)
    assert (scene.body_contact(), scene.shank_contact()) == (body, shank)
    if height_m is None:  # standing: only the four feet touch, and the sensors count them
        assert found == scene.data.ncon == 4 and not body and shank == 0
    else:
        assert scene.data.ncon > found and (body or shank)


def test_divergence_check_sees_nan_and_keeps_huge_finite_states(make_env):
    env = make_env()
    env.reset(seed=0)
    scene = env.scene
    assert not scene.diverged()
    qvel = scene.data.qvel.copy()
    scene.data.qvel[:2] = 1e308  # finite entries whose sum overflows
    assert not scene.diverged()
    scene.data.qvel[0] = np.nan
    assert scene.diverged()
    scene.data.qvel[:] = qvel
    assert not scene.diverged()


def test_observations_are_fresh_arrays_every_tick(make_env, rng):
    env = walked(make_env, rng, ticks=5)
    data = env.scene.data
    live = [data.qpos, data.qvel, data.sensordata, data.actuator_force, data.site_xpos,
            data.xmat, data.ctrl]
    first, *_ = env.step(STAND)
    kept = {k: v.copy() for k, v in first.items()}
    second, *_ = env.step(STAND)
    for key, value in first.items():
        assert np.array_equal(value, kept[key]), f"{key} changed under its holder"
        assert not any(np.shares_memory(value, buf) for buf in live), key
        assert not any(np.shares_memory(value, other) for other in second.values()), key
    for a in first:  # no two entries of one observation overlap
        for b in first:
            assert a == b or not np.shares_memory(first[a], first[b]), (a, b)


def test_a_turned_base_reads_back_its_base_frame_velocity(make_env):
    env = make_env()
    env.reset(seed=0)
    scene = env.scene
    rot = so3_exp(np.array([0.1, -0.2, 0.7]))
    state = dataclasses.replace(scene.state(), base_lin_vel=np.array([0.3, -0.1, 0.05]))
    scene.place(dataclasses.replace(state, base_quat=matrix_to_quat(rot)))
    np.testing.assert_allclose(scene.state().base_lin_vel, [0.3, -0.1, 0.05], atol=1e-12)
