"""Rotation helpers on numpy arrays. Quaternions are (w, x, y, z), as MuJoCo stores them.

All functions accept a leading batch shape, so datasets can convert whole episodes at once.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np


def quat_to_matrix(quat: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) from unit quaternions (..., 4) in wxyz order."""
    quat = np.asarray(quat, dtype=float)
    if quat.ndim == 1:  # the per-tick case: one C call instead of a dozen numpy ops
        mat = np.empty(9)
        mujoco.mju_quat2Mat(mat, quat)
        return mat.reshape(3, 3)
    w, x, y, z = np.moveaxis(quat, -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def matrix_to_quat(rot: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) wxyz with w >= 0 from rotation matrices (..., 3, 3)."""
    rot = np.asarray(rot, dtype=float)
    m00, m11, m22 = rot[..., 0, 0], rot[..., 1, 1], rot[..., 2, 2]
    # Each candidate is 4x one component squared; take the largest for numerical safety.
    cand = np.stack([1 + m00 + m11 + m22, 1 + m00 - m11 - m22,
                     1 - m00 + m11 - m22, 1 - m00 - m11 + m22], -1)
    best = np.argmax(cand, axis=-1)
    s = np.sqrt(np.maximum(np.take_along_axis(cand, best[..., None], -1)[..., 0], 1e-12)) * 2
    r = rot
    options = np.stack(
        [
            np.stack([s / 4, (r[..., 2, 1] - r[..., 1, 2]) / s, (r[..., 0, 2] - r[..., 2, 0]) / s,
                      (r[..., 1, 0] - r[..., 0, 1]) / s], -1),
            np.stack([(r[..., 2, 1] - r[..., 1, 2]) / s, s / 4, (r[..., 0, 1] + r[..., 1, 0]) / s,
                      (r[..., 0, 2] + r[..., 2, 0]) / s], -1),
            np.stack([(r[..., 0, 2] - r[..., 2, 0]) / s, (r[..., 0, 1] + r[..., 1, 0]) / s, s / 4,
                      (r[..., 1, 2] + r[..., 2, 1]) / s], -1),
            np.stack([(r[..., 1, 0] - r[..., 0, 1]) / s, (r[..., 0, 2] + r[..., 2, 0]) / s,
                      (r[..., 1, 2] + r[..., 2, 1]) / s, s / 4], -1),
        ],
        -2,
    )
    quat = np.take_along_axis(options, best[..., None, None], -2)[..., 0, :]
    return quat * np.where(quat[..., :1] < 0, -1.0, 1.0)


def quat_from_yaw(yaw: np.ndarray | float) -> np.ndarray:
    """Quaternions (..., 4) wxyz of rotations by ``yaw`` [rad] about world z."""
    half = np.asarray(yaw, dtype=float) / 2
    zeros = np.zeros_like(half)
    return np.stack([np.cos(half), zeros, zeros, np.sin(half)], -1)


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products (..., 4) of wxyz quaternions ``a * b`` (rotate by b, then by a)."""
    aw, ax, ay, az = np.moveaxis(np.asarray(a, dtype=float), -1, 0)
    bw, bx, by, bz = np.moveaxis(np.asarray(b, dtype=float), -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw],
                    -1)


def roll_pitch_yaw(quat: np.ndarray) -> np.ndarray:
    """Z-Y-X Euler angles (..., 3) [rad] (roll, pitch, yaw) of wxyz quaternions (..., 4)."""
    quat = np.asarray(quat, dtype=float)
    if quat.ndim == 1:
        w, x, y, z = quat.tolist()
        return np.array([math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)),
                         math.asin(min(1.0, max(-1.0, 2 * (w * y - z * x)))),
                         math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))])
    w, x, y, z = np.moveaxis(quat, -1, 0)
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.stack([roll, pitch, yaw], -1)


def so3_log(rot: np.ndarray) -> np.ndarray:
    """Tangent-space vectors (..., 3) [rad] (axis times angle) of rotation matrices (..., 3, 3)."""
    rot = np.asarray(rot, dtype=float)
    if rot.shape == (3, 3):  # the per-tick case
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = rot.tolist()
        angle = math.acos(min(1.0, max(-1.0, (r00 + r11 + r22 - 1) / 2)))
        sin = math.sin(angle)
        scale = angle / (2 * sin) if sin > 1e-6 else 0.5 + angle * angle / 12
        return np.array([(r21 - r12) * scale, (r02 - r20) * scale, (r10 - r01) * scale])
    cos = np.clip((np.trace(rot, axis1=-2, axis2=-1) - 1) / 2, -1.0, 1.0)
    angle = np.arccos(cos)
    vee = np.stack([rot[..., 2, 1] - rot[..., 1, 2], rot[..., 0, 2] - rot[..., 2, 0],
                    rot[..., 1, 0] - rot[..., 0, 1]], -1)
    sin = np.sin(angle)
    # angle / (2 sin angle) -> 1/2 as angle -> 0; rotations near pi never occur between frames
    # a few milliseconds or a second apart on a walking robot.
    scale = np.where(sin > 1e-6, angle / np.maximum(2 * sin, 1e-12), 0.5 + angle**2 / 12)
    return vee * scale[..., None]


def so3_exp(vec: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) from tangent vectors (..., 3) [rad] (Rodrigues)."""
    vec = np.asarray(vec, dtype=float)
    angle = np.linalg.norm(vec, axis=-1)[..., None, None]
    x, y, z = np.moveaxis(vec, -1, 0)
    zero = np.zeros_like(x)
    hat = np.stack([np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1),
                    np.stack([-y, x, zero], -1)], -2)
    small = angle < 1e-8
    a = np.where(small, 1.0, np.sin(angle) / np.where(small, 1.0, angle))
    b = np.where(small, 0.5, (1 - np.cos(angle)) / np.where(small, 1.0, angle**2))
    return np.eye(3) + a * hat + b * (hat @ hat)


def rotation_yaw_pitch(yaw: float, pitch: float) -> np.ndarray:
    """Rz(yaw) @ Ry(pitch): a level-roll base turned by yaw and pitched (nose down > 0)."""
    cy, sy, cp, sp = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
    return np.array([[cy * cp, -sy, cy * sp], [sy * cp, cy, sy * sp], [-sp, 0.0, cp]])


def rot2d(yaw: np.ndarray) -> np.ndarray:
    """(..., 2, 2) planar rotations by ``yaw`` (...) [rad]."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)
