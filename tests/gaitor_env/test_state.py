"""The MuJoCo <-> pinocchio conversion of the floating-base state."""

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from gaitor_env import constants as C
from gaitor_env.robot import build_pinocchio_model, build_robot_spec
from gaitor_env.state import MujocoLayout, RobotState


@pytest.fixture(scope="module")
def setup():
    mj_model = build_robot_spec(physics_dt_s=C.PHYSICS_DT_S, kp_nm_per_rad=0,
                                kd_nms_per_rad=0).compile()
    pin_model, feet = build_pinocchio_model()
    return mj_model, MujocoLayout.of(mj_model), pin_model, feet


def random_state(rng):
    quat = rng.normal(size=4)
    return RobotState(rng.uniform(-1, 1, 3), quat / np.linalg.norm(quat), rng.normal(size=3),
                      rng.normal(size=3), C.NOMINAL_JOINT_POS + rng.uniform(-0.4, 0.4, 12),
                      rng.normal(size=12))


def test_round_trip_mujoco_state_pinocchio(setup, rng):
    mj_model, layout, _, _ = setup
    data = mujoco.MjData(mj_model)
    for _ in range(10):
        data.qpos[:] = 0
        data.qvel[:] = 0
        state = random_state(rng)
        layout.write(state, data.qpos, data.qvel)
        back = RobotState.from_pinocchio(*layout.state(data.qpos, data.qvel).to_pinocchio())
        for key in ("base_pos", "base_quat", "base_lin_vel", "base_ang_vel", "joint_pos",
                    "joint_vel"):
            np.testing.assert_allclose(getattr(back, key), getattr(state, key), atol=1e-12)
        qpos, qvel = data.qpos.copy(), data.qvel.copy()
        layout.write(back, data.qpos, data.qvel)
        np.testing.assert_allclose(data.qpos, qpos, atol=1e-12)
        np.testing.assert_allclose(data.qvel, qvel, atol=1e-12)


def test_velocity_frames_agree_on_foot_velocities(setup, rng):
    """A foot's world velocity is the same whether MuJoCo or pinocchio computes it."""
    mj_model, layout, pin_model, feet = setup
    data, pdata = mujoco.MjData(mj_model), pin_model.createData()
    state = random_state(rng)
    layout.write(state, data.qpos, data.qvel)
    mujoco.mj_forward(mj_model, data)
    q, v = state.to_pinocchio()
    pin.forwardKinematics(pin_model, pdata, q, v)
    pin.updateFramePlacements(pin_model, pdata)
    jac = np.zeros((3, mj_model.nv))
    for leg, frame in enumerate(feet):
        mujoco.mj_jacSite(mj_model, data, jac, None, int(layout.foot_sites[leg]))
        mj_vel = jac @ data.qvel
        pin_vel = pin.getFrameVelocity(pin_model, pdata, frame,
                                       pin.LOCAL_WORLD_ALIGNED).linear
        np.testing.assert_allclose(pin_vel, mj_vel, atol=1e-9)
