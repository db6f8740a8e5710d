"""The whole-body QP: feasibility, physics of its answer, failures, and its Jacobians."""

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from expert import ExpertConfig, ExpertController, WBCInfeasible
from expert.kinematics import RobotModel
from expert.wbc import QPSolver, WBCConfig, WBCReference, WholeBodyController
from gaitor_env import constants as C
from gaitor_env.state import RobotState


@pytest.fixture(scope="module")
def robot():
    return RobotModel()


def standing_state(height=0.52, joints=None):
    return RobotState(np.array([0.0, 0.0, height]), np.array([1.0, 0, 0, 0]), np.zeros(3),
                      np.zeros(3), C.NOMINAL_JOINT_POS.copy() if joints is None else joints,
                      np.zeros(12))


def reference(dyn, stance=(True, True, True, True)):
    return WBCReference(stance=np.array(stance), com_pos=dyn.com, com_vel=np.zeros(3),
                        com_acc=np.zeros(3), base_rot=np.eye(3), base_ang_vel=np.zeros(3),
                        base_ang_acc=np.zeros(3), foot_pos=dyn.foot_pos,
                        foot_vel=np.zeros((4, 3)), foot_acc=np.zeros((4, 3)),
                        joint_pos=C.NOMINAL_JOINT_POS.copy())


def check_physics(robot, dyn, cmd, mu):
    stance = np.flatnonzero(np.linalg.norm(cmd.forces, axis=1) > 0)
    qdd = np.concatenate([cmd.base_acc, cmd.joint_acc])
    jac = dyn.foot_jac[stance].reshape(-1, 18)
    tau = np.concatenate([np.zeros(6), cmd.torques])
    residual = dyn.mass_matrix @ qdd + dyn.nonlinear - tau - jac.T @ cmd.forces[stance].ravel()
    assert np.abs(residual).max() < 1e-6  # floating-base dynamics hold exactly
    f = cmd.forces[stance]
    assert (f[:, 2] >= 10.0 - 1e-6).all()
    assert (np.abs(f[:, :2]) <= mu * f[:, 2:3] + 1e-6).all()  # inside the friction pyramid
    assert np.abs(cmd.torques).max() <= 75.0 + 1e-6  # the QP keeps 5 N·m below the drive limit
    contact_acc = jac @ qdd + dyn.foot_drift[stance].ravel()
    assert np.abs(contact_acc).max() < 1e-5  # stance feet do not accelerate


def test_standing_qp_is_feasible_and_physical(robot):
    wbc = WholeBodyController(robot)
    dyn = robot.dynamics(standing_state())
    cmd = wbc.solve(dyn, reference(dyn))
    check_physics(robot, dyn, cmd, wbc.config.friction_coefficient)
    assert cmd.forces[:, 2].sum() == pytest.approx(robot.mass * C.GRAVITY_MPS2, rel=0.02)


def test_two_feet_with_a_swing_task(robot):
    wbc = WholeBodyController(robot)
    dyn = robot.dynamics(standing_state())
    ref = dataclasses.replace(reference(dyn, (True, False, False, True)),
                              foot_acc=np.tile([0.0, 0.0, 20.0], (4, 1)))
    cmd = wbc.solve(dyn, ref)
    check_physics(robot, dyn, cmd, wbc.config.friction_coefficient)
    assert (cmd.forces[[1, 2]] == 0).all()
    swing_acc = dyn.foot_jac[1] @ np.concatenate([cmd.base_acc, cmd.joint_acc]) + dyn.foot_drift[1]
    assert swing_acc[2] > 5.0  # the swing foot accelerates upward


def test_infeasible_qp_raises_with_the_problem(robot):
    wbc = WholeBodyController(robot, WBCConfig(torque_limit_nm=0.5))
    dyn = robot.dynamics(standing_state())
    with pytest.raises(WBCInfeasible) as err:
        wbc.solve(dyn, reference(dyn))
    assert err.value.problem is not None and err.value.problem.P.shape == (30, 30)


def test_backends_agree(robot):
    dyn = robot.dynamics(standing_state())
    ref = reference(dyn, (True, False, True, True))
    a = WholeBodyController(robot).solve(dyn, ref)
    b = WholeBodyController(robot, WBCConfig(backend="qpsolvers")).solve(dyn, ref)
    np.testing.assert_allclose(a.torques, b.torques, atol=1e-2)
    with pytest.raises(ValueError, match="backend"):
        QPSolver("gurobi")


def test_controller_falls_back_and_gives_up(robot):
    import gymnasium as gym

    import gaitor_env  # registers the env

    env = gym.make(gaitor_env.ENV_ID, terrain=gaitor_env.TerrainSpec.flat(),
                   command={"vx": 0.0, "gait": 1.0})
    config = ExpertConfig(wbc=WBCConfig(torque_limit_nm=0.5), max_qp_failures=10)
    ctrl = ExpertController(gait="trot", config=config)
    obs, _ = env.reset(seed=0)
    for _ in range(12):
        action, _ = ctrl.predict(obs)
        assert np.isfinite(action).all() and np.abs(action).max() <= 1.0
        assert ctrl.last_tick.qp_failed
        obs, *_ = env.step(action)
    # After K = 10 infeasible QPs in a row it gave up: it stops solving and holds the measured
    # joints without feed-forward.
    assert ctrl.last_tick.qp_failures == 10 and ctrl.last_tick.gave_up
    assert not ctrl.last_tick.torques.any()


def test_jacobians_match_finite_differences(robot, rng):
    state = standing_state(joints=C.NOMINAL_JOINT_POS + rng.uniform(-0.3, 0.3, 12))
    dyn = robot.dynamics(state)
    q, _ = state.to_pinocchio()
    eps = 1e-6
    for k in range(18):
        dv = np.zeros(18)
        dv[k] = eps
        moved = robot.dynamics(RobotState.from_pinocchio(pin.integrate(robot.model, q, dv),
                                                         np.zeros(18)))
        np.testing.assert_allclose((moved.foot_pos - dyn.foot_pos) / eps,
                                   dyn.foot_jac[:, :, k], atol=1e-5)
        np.testing.assert_allclose((moved.com - dyn.com) / eps, dyn.com_jac[:, k], atol=1e-5)


def test_inverse_kinematics_reaches_the_targets(robot, rng):
    base, rot = np.array([0.1, -0.2, 0.5]), np.eye(3)
    target = robot.foot_positions(base, rot, C.NOMINAL_JOINT_POS + rng.uniform(-0.2, 0.2, 12))
    joints = robot.inverse_kinematics(base, rot, target, C.NOMINAL_JOINT_POS, iterations=8)
    assert np.abs(robot.foot_positions(base, rot, joints) - target).max() < 1e-6


def test_fresh_solves_of_one_problem_give_the_same_bits(robot):
    # proxsuite's AVX builds vary in the last bits with where their buffers lie in memory;
    # expert.wbc loads the baseline build, which does not.
    dyn = robot.dynamics(standing_state())
    ref = dataclasses.replace(reference(dyn, (True, False, False, True)),
                              com_vel=np.array([0.3, 0.1, 0.0]))
    problem = WholeBodyController(robot).problem(dyn, ref)
    solutions, ballast = [], []
    for k in range(60):
        ballast.append(np.ones(1 + 977 * k % 6000))  # moves where the solver's buffers lie
        solutions.append(QPSolver().solve(problem))
    spread = np.abs(np.array(solutions) - solutions[0]).max()
    assert spread == 0.0


@pytest.mark.parametrize("com_acc", [(6.0, 0, 0), (-6.0, 0, 0), (0, 6.0, 0), (0, -6.0, 0)])
def test_forces_stay_in_the_friction_pyramid_when_the_com_task_pulls_out_of_it(robot, com_acc):
    """6 m/s^2 of horizontal COM acceleration needs about 0.6 of the weight sideways, more
    than mu = 0.5 gives: the QP's forces lie on the pyramid's faces, not beyond them."""
    wbc = WholeBodyController(robot)
    dyn = robot.dynamics(standing_state())
    ref = dataclasses.replace(reference(dyn), com_acc=np.array(com_acc))
    cmd = wbc.solve(dyn, ref)
    check_physics(robot, dyn, cmd, wbc.config.friction_coefficient)
    f = cmd.forces
    axis = int(np.flatnonzero(com_acc)[0])
    ratio = f[:, axis] / f[:, 2] * np.sign(com_acc[axis])  # along the pull, per foot
    assert ratio.min() > 0.49  # every foot pushes along the pull, at the face of its pyramid
    assert np.abs(f[:, 1 - axis]).max() < 1.0


def test_stance_foot_damping_brings_moving_stance_feet_to_rest(robot):
    """With damping k, the QP's stance feet accelerate at -k times their velocity (a foot that
    lands moving is stopped); without it they keep their velocity (zero acceleration)."""
    state = standing_state()
    state = dataclasses.replace(state, joint_vel=np.tile([0.3, -0.5, 0.8], 4))
    dyn = robot.dynamics(state)
    assert np.abs(dyn.foot_vel).max() > 0.1  # the feet move
    undamped = WholeBodyController(robot)
    for k, wbc, ref in (
            ((0.0, 0.0, 0.0), undamped, reference(dyn)),
            ((40.0, 40.0, 0.0), WholeBodyController(robot, WBCConfig(stance_foot_damping=(
                40.0, 40.0, 0.0))), reference(dyn)),
            ((10.0, 20.0, 30.0), undamped,  # the reference's damping, this tick only
             dataclasses.replace(reference(dyn), stance_foot_damping=np.array([10, 20, 30.0])))):
        cmd = wbc.solve(dyn, ref)
        qdd = np.concatenate([cmd.base_acc, cmd.joint_acc])
        foot_acc = np.einsum("fij,j->fi", dyn.foot_jac, qdd) + dyn.foot_drift
        np.testing.assert_allclose(foot_acc, -np.array(k) * dyn.foot_vel, atol=1e-5)
    # a fast foot asks for no more than the cap, along its velocity
    fast = WholeBodyController(robot, WBCConfig(stance_foot_damping=(400.0, 400.0, 400.0),
                                                max_damping_acceleration=20.0))
    cmd = fast.solve(dyn, reference(dyn))
    qdd = np.concatenate([cmd.base_acc, cmd.joint_acc])
    foot_acc = np.einsum("fij,j->fi", dyn.foot_jac, qdd) + dyn.foot_drift
    speed = np.linalg.norm(dyn.foot_vel, axis=1, keepdims=True)
    want = -np.minimum(400.0 * speed, 20.0) * dyn.foot_vel / speed
    np.testing.assert_allclose(foot_acc, want, atol=1e-5)
    assert (400.0 * speed > 20.0).all()  # every foot is capped here
    for bad in (-1.0, (1.0, 2.0), (0.0, 0.0, float("inf"))):
        with pytest.raises(ValueError, match="stance_foot_damping"):
            WBCConfig(stance_foot_damping=bad)
    with pytest.raises(ValueError, match="max_damping_acceleration"):
        WBCConfig(max_damping_acceleration=0.0)
