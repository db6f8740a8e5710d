import numpy as np
import pytest

from gaitor_env.rotations import (
    matrix_to_quat,
    quat_from_yaw,
    quat_mul,
    quat_to_matrix,
    roll_pitch_yaw,
    so3_exp,
    so3_log,
)


def unit_quats(rng, n):
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return q * np.sign(q[:, :1])


def test_matrix_quaternion_round_trip_and_single_path(rng):
    quats = unit_quats(rng, 50)
    mats = quat_to_matrix(quats)
    eye = np.broadcast_to(np.eye(3), mats.shape)
    np.testing.assert_allclose(mats @ np.swapaxes(mats, 1, 2), eye, atol=1e-12)
    np.testing.assert_allclose(matrix_to_quat(mats), quats, atol=1e-12)
    for q, m in zip(quats[:5], mats[:5], strict=True):  # the single-quaternion fast path agrees
        np.testing.assert_allclose(quat_to_matrix(q), m, atol=1e-12)


def test_quat_mul_composes_rotations(rng):
    a, b = unit_quats(rng, 10), unit_quats(rng, 10)
    product = quat_to_matrix(a) @ quat_to_matrix(b)
    np.testing.assert_allclose(quat_to_matrix(quat_mul(a, b)), product, atol=1e-12)


def test_yaw_and_euler_angles():
    q = quat_from_yaw(0.7)
    np.testing.assert_allclose(roll_pitch_yaw(q), [0, 0, 0.7], atol=1e-12)
    batch = roll_pitch_yaw(np.stack([q, q]))
    np.testing.assert_allclose(batch[:, 2], 0.7)


@pytest.mark.parametrize("scale", [1e-9, 1e-3, 1.0, 2.5])
def test_so3_log_inverts_exp(rng, scale):
    vecs = rng.normal(size=(20, 3))
    vecs *= scale / np.linalg.norm(vecs, axis=1, keepdims=True)
    np.testing.assert_allclose(so3_log(so3_exp(vecs)), vecs, atol=1e-9)


@pytest.mark.parametrize("roll, pitch, yaw", [(0.3, 0.0, 0.0), (0.0, -0.4, 0.0),
                                              (0.5, -0.3, 1.2), (-1.1, 0.7, -2.5),
                                              (2.8, 1.3, 0.4)])
def test_roll_pitch_yaw_at_known_attitudes(roll, pitch, yaw):
    """R = Rz(yaw) Ry(pitch) Rx(roll) gives back (roll, pitch, yaw), on the one-quaternion
    path and the batched one."""
    rot = (so3_exp(np.array([0.0, 0.0, yaw])) @ so3_exp(np.array([0.0, pitch, 0.0]))
           @ so3_exp(np.array([roll, 0.0, 0.0])))
    q = matrix_to_quat(rot)
    np.testing.assert_allclose(roll_pitch_yaw(q), [roll, pitch, yaw], atol=1e-12)
    np.testing.assert_allclose(roll_pitch_yaw(np.stack([q, -q])), [[roll, pitch, yaw]] * 2,
                               atol=1e-12)
