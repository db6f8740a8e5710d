"""The paper's robot state ``x_k``, built by one set of functions for dataset, training and policy.

``x_k = [q (12), ee (12), tau (12), lambda (12), c_dot (6), roll, pitch (2), delta_c (6)]``:
joint angles [rad], foot positions in the base frame [m], joint torques [N·m], contact forces
in the base frame [N], base twist in the base frame [m/s, rad/s], base roll and pitch [rad],
and the base-pose evolution: position [m] and orientation (tangent space, [rad]) relative to
a reference frame (the encoder: the earliest frame of its window; the decoder: the previous
step).

The first 56 entries depend on one instant only (:func:`instant_features`); ``delta_c`` depends
on a pair of frames (:func:`relative_pose`).
"""

from __future__ import annotations

import numpy as np

from gaitor_env.rotations import quat_to_matrix, roll_pitch_yaw, so3_log

INSTANT_DIM = 56
POSE_DIM = 6
STATE_DIM = INSTANT_DIM + POSE_DIM
STATE_SLICES = {"q": slice(0, 12), "ee": slice(12, 24), "tau": slice(24, 36),
                "lambda": slice(36, 48), "c_dot": slice(48, 54), "roll_pitch": slice(54, 56),
                "delta_c": slice(56, 62)}
OBS_KEYS = ("base_pos", "base_quat", "base_lin_vel", "base_ang_vel", "joint_pos",
            "joint_torque", "foot_pos_base", "foot_force")


def instant_features(obs: dict) -> np.ndarray:
    """(..., 56) the single-instant part of x_k from observation arrays with leading shape
    (...) (one GaitorPallet-v0 observation, or stacked ones)."""
    quat = np.asarray(obs["base_quat"], dtype=float)
    rot = quat_to_matrix(quat)  # (..., 3, 3)
    force_world = np.asarray(obs["foot_force"], dtype=float)  # (..., 4, 3)
    force_base = np.einsum("...ji,...kj->...ki", rot, force_world)  # R^T f per foot
    lead = quat.shape[:-1]
    rp = roll_pitch_yaw(quat)[..., :2]
    return np.concatenate([
        np.asarray(obs["joint_pos"], dtype=float),
        np.asarray(obs["foot_pos_base"], dtype=float).reshape(lead + (12,)),
        np.asarray(obs["joint_torque"], dtype=float),
        force_base.reshape(lead + (12,)),
        np.asarray(obs["base_lin_vel"], dtype=float),
        np.asarray(obs["base_ang_vel"], dtype=float),
        rp,
    ], axis=-1)


def instant_features_of(obs: dict, rot: np.ndarray) -> np.ndarray:
    """(56,) float32 :func:`instant_features` of one GaitorPallet-v0 observation whose base
    rotation ``rot`` (3, 3) (base to world) is known already: the same values, written into
    one array (the policy's per-tick path)."""
    s = STATE_SLICES
    out = np.empty(INSTANT_DIM, dtype=np.float32)
    force_world = np.asarray(obs["foot_force"], dtype=float)  # (4, 3)
    out[s["q"]] = obs["joint_pos"]
    out[s["ee"]] = np.ravel(obs["foot_pos_base"])
    out[s["tau"]] = obs["joint_torque"]
    out[s["lambda"]] = np.einsum("...ji,...kj->...ki", rot, force_world).ravel()  # R^T f
    c_dot = s["c_dot"].start
    out[c_dot:c_dot + 3] = obs["base_lin_vel"]
    out[c_dot + 3:s["c_dot"].stop] = obs["base_ang_vel"]
    out[s["roll_pitch"]] = roll_pitch_yaw(np.asarray(obs["base_quat"], dtype=float))[:2]
    return out


def relative_pose(pos: np.ndarray, rot: np.ndarray, ref_pos: np.ndarray,
                  ref_rot: np.ndarray) -> np.ndarray:
    """(..., 6) pose of frames (pos (..., 3), rot (..., 3, 3)) in reference frames
    (broadcastable): position in the reference frame, then the tangent vector of
    ref_rot^T rot."""
    rel_rot = np.swapaxes(ref_rot, -1, -2) @ rot
    rel_pos = np.einsum("...ji,...j->...i", ref_rot, pos - ref_pos)
    return np.concatenate([rel_pos, so3_log(rel_rot)], axis=-1)


def step_deltas(pos: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """(T, 6) pose of each frame relative to the previous one (zeros for the first)."""
    out = np.zeros(pos.shape[:-1] + (POSE_DIM,))
    out[1:] = relative_pose(pos[1:], rot[1:], pos[:-1], rot[:-1])
    return out


def poses(obs: dict) -> tuple[np.ndarray, np.ndarray]:
    """(positions (..., 3), rotations (..., 3, 3)) of the base from observation arrays."""
    return np.asarray(obs["base_pos"], dtype=float), quat_to_matrix(obs["base_quat"])
