"""Property-based tests of gaitor_env/action.py: the documented layout, round trips, clipping."""

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from gaitor_env.action import (
    ACTION_DIM,
    Q_RANGE_RAD,
    QD_RANGE_RADPS,
    TAU_RANGE_NM,
    decode_action,
    encode_action,
)
from gaitor_env.constants import NOMINAL_JOINT_POS, NUM_JOINTS

UNIT = st.floats(-1.0, 1.0)
WIDE = st.floats(-3.0, 3.0)  # up to three times each range: beyond the limits too
RANGES = (Q_RANGE_RAD, QD_RANGE_RADPS, TAU_RANGE_NM)


def vectors(element, n=NUM_JOINTS):
    return st.lists(element, min_size=n, max_size=n).map(np.array)


@given(vectors(UNIT, ACTION_DIM))
def test_decode_is_the_documented_layout_and_encode_inverts_it(action):
    q, qd, tau = decode_action(action)
    assert q.shape == qd.shape == tau.shape == (NUM_JOINTS,)
    np.testing.assert_allclose(q, NOMINAL_JOINT_POS + np.pi * action[:12], atol=1e-12)
    np.testing.assert_allclose(qd, 20.0 * action[12:24], atol=1e-12)
    np.testing.assert_allclose(tau, 80.0 * action[24:], atol=1e-12)
    np.testing.assert_allclose(encode_action(q, qd, tau), action, atol=1e-12)


@given(vectors(WIDE), vectors(WIDE), vectors(WIDE))
def test_encode_clips_to_the_limits_and_decode_gives_the_clipped_targets(a_q, a_qd, a_tau):
    # Physical targets at a_* times each range: beyond the range where |a_*| > 1.
    q = NOMINAL_JOINT_POS + Q_RANGE_RAD * a_q
    qd, tau = QD_RANGE_RADPS * a_qd, TAU_RANGE_NM * a_tau
    action = encode_action(q, qd, tau)
    assert action.shape == (ACTION_DIM,)
    assert np.all(np.abs(action) <= 1.0)  # within the action space, exactly
    expected = np.clip(np.concatenate([a_q, a_qd, a_tau]), -1.0, 1.0)
    np.testing.assert_allclose(action, expected, atol=1e-12)
    beyond = np.abs(np.concatenate([a_q, a_qd, a_tau])) >= 1.0
    np.testing.assert_array_equal(np.abs(action[beyond]), 1.0)  # saturated on the right side
    np.testing.assert_array_equal(np.sign(action[beyond]),
                                  np.sign(np.concatenate([a_q, a_qd, a_tau])[beyond]))
    q2, qd2, tau2 = decode_action(action)
    for got, target, scale, centre in ((q2, q, Q_RANGE_RAD, NOMINAL_JOINT_POS),
                                       (qd2, qd, QD_RANGE_RADPS, 0.0),
                                       (tau2, tau, TAU_RANGE_NM, 0.0)):
        np.testing.assert_allclose(got, np.clip(target, centre - scale, centre + scale),
                                   atol=1e-9)


BELOW = st.floats(-1.0, 0.85)  # room for a step of 0.1 of the range before the limit


@given(vectors(BELOW), vectors(BELOW), vectors(BELOW), st.integers(0, 2),
       st.integers(0, NUM_JOINTS - 1))
def test_each_joint_target_moves_only_its_own_entry(a_q, a_qd, a_tau, block, joint):
    targets = [NOMINAL_JOINT_POS + Q_RANGE_RAD * a_q, QD_RANGE_RADPS * a_qd,
               TAU_RANGE_NM * a_tau]
    before = encode_action(*targets)
    targets[block] = targets[block].copy()
    targets[block][joint] += 0.1 * RANGES[block]
    delta = encode_action(*targets) - before
    entry = block * NUM_JOINTS + joint
    assert np.flatnonzero(np.abs(delta) > 1e-12).tolist() == [entry]
    assert abs(delta[entry] - 0.1) < 1e-9
