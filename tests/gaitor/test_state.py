"""The robot state x_k's single-instant part (gaitor.state)."""

import numpy as np

from gaitor.state import INSTANT_DIM, instant_features, instant_features_of
from gaitor_env.rotations import quat_to_matrix


def observation(rng):
    quat = rng.standard_normal(4)
    return {"base_quat": quat / np.linalg.norm(quat), "joint_pos": rng.standard_normal(12),
            "foot_pos_base": rng.standard_normal((4, 3)),
            "joint_torque": 50 * rng.standard_normal(12),
            "foot_force": 200 * rng.standard_normal((4, 3)),
            "base_lin_vel": rng.standard_normal(3), "base_ang_vel": rng.standard_normal(3)}


def test_the_per_tick_features_are_the_batched_ones_bit_for_bit():
    """instant_features_of (the policy's path, rotation given) writes the float32 values of
    instant_features(obs).astype(float32), and a fresh array each call."""
    rng = np.random.default_rng(0)
    for _ in range(200):
        obs = observation(rng)
        rot = quat_to_matrix(obs["base_quat"])
        got = instant_features_of(obs, rot)
        want = instant_features(obs).astype(np.float32)
        assert got.dtype == np.float32 and got.shape == (INSTANT_DIM,)
        assert got.tobytes() == want.tobytes()
        assert instant_features_of(obs, rot) is not got
