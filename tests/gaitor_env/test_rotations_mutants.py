"""Rotation helpers on batches of any shape, at the branches of their formulas."""

import math

import numpy as np

from gaitor_env.rotations import matrix_to_quat, quat_mul, quat_to_matrix, so3_exp, so3_log

# each of the four branches of matrix_to_quat (w, x, y, z the largest component)
BRANCH_QUATS = np.array([[0.9, 0.1, -0.3, 0.2], [0.2, 0.9, 0.1, -0.3],
                         [-0.3, 0.2, 0.9, 0.1], [0.1, -0.3, 0.2, 0.9]])
BRANCH_QUATS /= np.linalg.norm(BRANCH_QUATS, axis=1, keepdims=True)


def test_matrix_to_quat_inverts_quat_to_matrix_on_a_2x4_batch():
    quats = np.stack([BRANCH_QUATS, -BRANCH_QUATS[::-1]])  # (2, 4, 4)
    back = matrix_to_quat(quat_to_matrix(quats))
    assert back.shape == (2, 4, 4)
    expected = quats * np.where(quats[..., :1] < 0, -1.0, 1.0)  # w >= 0
    np.testing.assert_allclose(back, expected, atol=1e-12)
    single = matrix_to_quat(quat_to_matrix(BRANCH_QUATS[2]).tolist())  # a nested list
    np.testing.assert_allclose(single, -BRANCH_QUATS[2], atol=1e-12)


def test_so3_exp_on_a_2x3_batch_inverts_so3_log():
    vecs = np.array([[[0.3, -0.2, 0.1], [0.0, 0.0, 1.0], [-1.0, 0.5, 0.2]],
                     [[0.1, 0.1, 0.1], [2.0, 0.0, 0.0], [0.0, -0.4, 0.0]]])
    rots = so3_exp(vecs)
    assert rots.shape == (2, 3, 3, 3)
    np.testing.assert_allclose(so3_log(rots), vecs, atol=1e-12)
    np.testing.assert_allclose(rots[0, 1], [[math.cos(1), -math.sin(1), 0],
                                            [math.sin(1), math.cos(1), 0], [0, 0, 1]], atol=1e-12)
    axis_angle = so3_exp([[0, 0, 1]])  # a list, batch of one
    np.testing.assert_allclose(axis_angle[0], rots[0, 1], atol=1e-12)


def test_so3_exp_of_tiny_and_zero_vectors_is_first_order_exact():
    np.testing.assert_array_equal(so3_exp(np.zeros(3)), np.eye(3))
    tiny = so3_exp(np.array([1e-9, 0.0, 0.0]))
    np.testing.assert_allclose(tiny, [[1, 0, 0], [0, 1, -1e-9], [0, 1e-9, 1]], rtol=0,
                               atol=1e-17)


def test_composing_rotations_matches_the_product_of_their_matrices():
    a, b = BRANCH_QUATS[0], BRANCH_QUATS[3]
    np.testing.assert_allclose(quat_to_matrix(quat_mul(a, b)),
                               quat_to_matrix(a) @ quat_to_matrix(b), atol=1e-12)


def test_so3_log_clamps_a_trace_rounded_past_its_range():
    """A product of rotations can have (trace - 1) / 2 a few ulp past 1 or -1: the angle is
    then 0 or pi, not a domain error (per tick) or NaN (batch)."""
    identity = np.eye(3) * (1 + 1e-12)
    half_turn = np.diag([1.0, -1.0, -1.0]) * (1 + 1e-12)
    for rot in (identity, half_turn):
        np.testing.assert_array_equal(so3_log(rot), np.zeros(3))
        np.testing.assert_array_equal(so3_log(np.stack([rot, np.eye(3)])), np.zeros((2, 3)))


def test_so3_log_of_a_tiny_rotation_keeps_its_series_term():
    """At 0.9 µrad sin < 1e-6 takes the series 1/2 + angle^2 / 12 of angle / (2 sin angle):
    the angle comes back to a few ulp (a wrong series term is off by 1e-14 to 1e-7)."""
    rot = so3_exp([0.0, 0.0, 9e-7])
    np.testing.assert_allclose(so3_log(rot), [0.0, 0.0, 9e-7], rtol=2e-15, atol=0)
    np.testing.assert_allclose(so3_log(rot[None]), [[0.0, 0.0, 9e-7]], rtol=2e-15, atol=0)


def test_roll_pitch_yaw_at_a_pitch_rounded_past_90_degrees_and_on_a_3d_batch():
    """A quaternion a few ulp off unit length at pitch +-90 deg: the sine is clamped to +-1,
    not a domain error (per tick) or NaN (batch); a (3, 1, 4) batch keeps its shape."""
    from gaitor_env.rotations import roll_pitch_yaw

    h = math.sqrt(0.5) * (1 + 1e-12)
    for quat, pitch in (([h, 0.0, h, 0.0], math.pi / 2), ([h, 0.0, -h, 0.0], -math.pi / 2)):
        assert roll_pitch_yaw(np.array(quat))[1] == pitch
        assert roll_pitch_yaw(np.array([quat, [1.0, 0, 0, 0]]))[0, 1] == pitch
    batch = np.tile([math.cos(0.2), 0.0, 0.0, math.sin(0.2)], (3, 1, 1))
    np.testing.assert_allclose(roll_pitch_yaw(batch), np.tile([0.0, 0.0, 0.4], (3, 1, 1)),
                               atol=1e-12)


def test_quat_to_matrix_takes_integer_quaternions():
    np.testing.assert_array_equal(quat_to_matrix([1, 0, 0, 0]), np.eye(3))
    np.testing.assert_array_equal(quat_to_matrix([0, 0, 0, 1]), np.diag([-1.0, -1.0, 1.0]))


def test_quat_from_yaw_on_a_batch():
    from gaitor_env.rotations import quat_from_yaw

    np.testing.assert_allclose(quat_from_yaw(np.array([0.0, math.pi])),
                               [[1.0, 0, 0, 0], [0.0, 0, 0, 1.0]], atol=1e-15)
