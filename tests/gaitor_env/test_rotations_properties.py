"""Property-based tests of gaitor_env/rotations.py: every attitude, not a handful.

The references are built here from first principles (elementary rotations, the half-angle
quaternion of an axis and angle), never from the module under test.
"""

import math

import numpy as np
from hypothesis import assume, given
from hypothesis import strategies as st

from gaitor_env.rotations import (
    matrix_to_quat,
    quat_from_yaw,
    quat_mul,
    quat_to_matrix,
    roll_pitch_yaw,
    rot2d,
    rotation_yaw_pitch,
    so3_exp,
    so3_log,
)

ANGLE = st.floats(-math.pi, math.pi)
PITCH = st.floats(-math.pi / 2 + 0.05, math.pi / 2 - 0.05)  # away from gimbal lock
COMPONENT = st.floats(-1.0, 1.0)


@st.composite
def unit_quats(draw):
    """Unit quaternions (4,) wxyz of either sign (w < 0 included)."""
    q = np.array([draw(COMPONENT) for _ in range(4)])
    assume(np.linalg.norm(q) > 0.1)
    return q / np.linalg.norm(q)


@st.composite
def rotation_vectors(draw, max_angle=math.pi - 0.01):
    """Axis times angle (3,), angles in [0, max_angle] (log is ill-posed at pi)."""
    axis = np.array([draw(COMPONENT) for _ in range(3)])
    assume(np.linalg.norm(axis) > 0.1)
    angle = draw(st.one_of(st.floats(0.0, 1e-6), st.floats(0.0, max_angle)))
    return axis / np.linalg.norm(axis) * angle


def rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def axis_angle_quat(vec):
    """The half-angle quaternion wxyz of a rotation vector."""
    angle = np.linalg.norm(vec)
    axis = vec / angle if angle > 0 else np.array([1.0, 0.0, 0.0])
    return np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * axis])


def same_rotation_quat(a, b):
    """q and -q are the same rotation: the distance up to sign."""
    return min(np.abs(a - b).max(), np.abs(a + b).max())


def wrap(angle):
    return (angle + math.pi) % (2 * math.pi) - math.pi


@given(unit_quats())
def test_quaternion_matrix_round_trip_at_any_attitude(q):
    mat = quat_to_matrix(q)
    np.testing.assert_allclose(quat_to_matrix(-q), mat, atol=1e-12)  # both signs, one rotation
    np.testing.assert_allclose(mat @ mat.T, np.eye(3), atol=1e-12)
    assert abs(np.linalg.det(mat) - 1) < 1e-12
    back = matrix_to_quat(mat)
    assert back[0] >= 0 and abs(np.linalg.norm(back) - 1) < 1e-12
    assert same_rotation_quat(back, q) < 1e-12
    if abs(q[0]) > 1e-6:  # the canonical sign (w >= 0) is q's own when w is clearly signed
        np.testing.assert_allclose(back, q * np.sign(q[0]), atol=1e-12)
    batch = np.stack([q, -q, q])  # the batched path agrees with the one-quaternion path
    np.testing.assert_allclose(quat_to_matrix(batch), np.stack([mat] * 3), atol=1e-12)
    np.testing.assert_allclose(matrix_to_quat(np.stack([mat] * 3)), np.stack([back] * 3),
                               atol=1e-12)


@given(unit_quats())
def test_quaternion_matrix_rotates_as_the_axis_angle_rotation(q):
    # Rodrigues on the quaternion's own axis and angle, written out here.
    sin_half = math.hypot(*q[1:])  # hypot: no underflow for tiny vector parts
    angle = 2 * math.atan2(sin_half, q[0])
    axis = q[1:] / sin_half if sin_half > 0 else np.array([0.0, 0.0, 1.0])
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    expected = np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k
    np.testing.assert_allclose(quat_to_matrix(q), expected, atol=1e-12)


@given(ANGLE, PITCH, ANGLE, st.booleans())
def test_roll_pitch_yaw_recovers_the_angles_at_any_attitude(roll, pitch, yaw, negate):
    rot = rz(yaw) @ ry(pitch) @ rx(roll)
    q = matrix_to_quat(rot) * (-1.0 if negate else 1.0)
    np.testing.assert_allclose(quat_to_matrix(q), rot, atol=1e-12)
    expected = np.array([roll, pitch, yaw])
    for got in (roll_pitch_yaw(q), roll_pitch_yaw(np.stack([q, q]))[1]):
        err = np.array([wrap(a) for a in got - expected])  # roll and yaw are 2 pi periodic
        np.testing.assert_allclose(err, 0.0, atol=1e-9)


@given(ANGLE)
def test_quat_from_yaw_is_the_rotation_about_z(yaw):
    np.testing.assert_allclose(quat_to_matrix(quat_from_yaw(yaw)), rz(yaw), atol=1e-12)
    np.testing.assert_allclose(roll_pitch_yaw(quat_from_yaw(yaw)), [0, 0, yaw], atol=1e-12)


@given(unit_quats(), unit_quats())
def test_quat_mul_is_the_matrix_product(a, b):
    expected = quat_to_matrix(a) @ quat_to_matrix(b)  # rotate by b, then by a
    np.testing.assert_allclose(quat_to_matrix(quat_mul(a, b)), expected, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(quat_mul(a, b)), 1.0, atol=1e-12)
    np.testing.assert_allclose(quat_mul(np.stack([a, b]), np.stack([b, a])),
                               np.stack([quat_mul(a, b), quat_mul(b, a)]), atol=1e-15)


@given(rotation_vectors())
def test_so3_exp_is_rodrigues_and_log_inverts_it(vec):
    rot = so3_exp(vec)
    np.testing.assert_allclose(rot, quat_to_matrix(axis_angle_quat(vec)), atol=1e-12)
    np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=1e-12)
    assert abs(np.linalg.det(rot) - 1) < 1e-12
    np.testing.assert_allclose(so3_log(rot), vec, atol=1e-9)  # the (3, 3) per-tick path
    np.testing.assert_allclose(so3_log(np.stack([rot, rot]))[0], vec, atol=1e-9)  # batched
    np.testing.assert_allclose(so3_exp(np.stack([vec, -vec])), np.stack([rot, rot.T]),
                               atol=1e-12)


@given(unit_quats())
def test_so3_log_of_any_rotation_below_pi_exponentiates_back(q):
    rot = quat_to_matrix(q)
    assume(2 * math.atan2(np.linalg.norm(q[1:]), abs(q[0])) < math.pi - 0.01)
    vec = so3_log(rot)
    assert np.linalg.norm(vec) < math.pi
    np.testing.assert_allclose(so3_exp(vec), rot, atol=1e-9)


@given(ANGLE, ANGLE)
def test_rot2d_is_the_planar_rotation_and_composes(a, b):
    c, s = math.cos(a), math.sin(a)
    np.testing.assert_allclose(rot2d(a), [[c, -s], [s, c]], atol=1e-15)
    np.testing.assert_allclose(rot2d(a) @ [1.0, 0.0], [c, s], atol=1e-15)  # counter-clockwise
    np.testing.assert_allclose(rot2d(a) @ rot2d(b), rot2d(a + b), atol=1e-12)
    np.testing.assert_allclose(rot2d(np.array([a, b])), np.stack([rot2d(a), rot2d(b)]))
    np.testing.assert_allclose(rot2d(a), rz(a)[:2, :2], atol=1e-15)


@given(ANGLE, PITCH)
def test_rotation_yaw_pitch_is_rz_times_ry(yaw, pitch):
    rot = rotation_yaw_pitch(yaw, pitch)
    np.testing.assert_allclose(rot, rz(yaw) @ ry(pitch), atol=1e-12)
    np.testing.assert_allclose(roll_pitch_yaw(matrix_to_quat(rot)), [0.0, pitch, yaw],
                               atol=1e-9)
    nose = rot @ [1.0, 0.0, 0.0]  # nose down for pitch > 0
    assert math.copysign(1.0, -nose[2]) == math.copysign(1.0, pitch) or abs(pitch) < 1e-12
