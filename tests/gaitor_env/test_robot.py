"""The two robot models come from one URDF and agree with each other."""

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from gaitor_env import constants as C
from gaitor_env.robot import build_pinocchio_model, build_robot_spec, urdf_facts, urdf_path
from gaitor_env.state import MujocoLayout, RobotState


@pytest.fixture(scope="module")
def models():
    spec = build_robot_spec(physics_dt_s=C.PHYSICS_DT_S, kp_nm_per_rad=300, kd_nms_per_rad=8)
    mj_model = spec.compile()
    pin_model, feet = build_pinocchio_model()
    return mj_model, pin_model, feet


def test_urdf_is_found_in_the_installed_package():
    path = urdf_path()
    assert path.name == "anymal.urdf" and "example-robot-data" in str(path)
    facts = urdf_facts()
    assert facts.foot_radius_m == pytest.approx(0.03)
    np.testing.assert_allclose(facts.effort_limit_nm, 80.0)
    np.testing.assert_allclose(facts.velocity_limit_radps, 7.5)
    assert facts.lower_limit_rad[0] == pytest.approx(-0.72)  # LF_HAA


def test_total_mass_agrees_within_one_percent(models):
    mj_model, pin_model, _ = models
    pin_mass = pin.computeTotalMass(pin_model)
    mj_mass = mj_model.body_subtreemass[mj_model.body(C.BASE_LINK).id]
    assert pin_mass == pytest.approx(52.1, abs=0.1)
    assert mj_mass == pytest.approx(pin_mass, rel=0.01)


def test_joint_order_and_limits_agree(models):
    mj_model, pin_model, _ = models
    assert tuple(pin_model.names)[2:] == C.JOINT_NAMES
    layout = MujocoLayout.of(mj_model)
    mj_names = [mj_model.joint(int(i)).name for i in
                [np.flatnonzero(mj_model.jnt_qposadr == a)[0] for a in layout.joint_qpos]]
    assert tuple(mj_names) == C.JOINT_NAMES
    assert tuple(mj_model.actuator(i).name for i in range(12)) == C.JOINT_NAMES
    np.testing.assert_allclose(mj_model.actuator_forcerange[:, 1], 80.0)


def test_foot_positions_agree_within_a_millimetre(models, rng):
    mj_model, pin_model, feet = models
    layout = MujocoLayout.of(mj_model)
    mj_data, pin_data = mujoco.MjData(mj_model), pin_model.createData()
    worst = 0.0
    for _ in range(20):
        quat = rng.normal(size=4)
        state = RobotState(rng.uniform(-1, 1, 3), quat / np.linalg.norm(quat), np.zeros(3),
                           np.zeros(3), C.NOMINAL_JOINT_POS + rng.uniform(-0.5, 0.5, 12),
                           np.zeros(12))
        layout.write(state, mj_data.qpos, mj_data.qvel)
        mujoco.mj_kinematics(mj_model, mj_data)
        q, _ = state.to_pinocchio()
        pin.framesForwardKinematics(pin_model, pin_data, q)
        pin_feet = np.array([pin_data.oMf[f].translation for f in feet])
        worst = max(worst, np.abs(pin_feet - mj_data.site_xpos[layout.foot_sites]).max())
    assert worst < 1e-3


def test_nominal_stance_matches_the_design_numbers(models):
    _, pin_model, feet = models
    data = pin_model.createData()
    q = np.concatenate([[0, 0, 0, 0, 0, 0, 1], C.NOMINAL_JOINT_POS])
    pin.framesForwardKinematics(pin_model, data, q)
    lf = data.oMf[feet[0]].translation
    # DESIGN.md: feet about 0.54 m below the base, +-0.46 m along x, +-0.30 m along y.
    assert lf[0] == pytest.approx(0.45, abs=0.02)
    assert lf[1] == pytest.approx(0.30, abs=0.01)
    assert lf[2] == pytest.approx(-0.52, abs=0.03)
