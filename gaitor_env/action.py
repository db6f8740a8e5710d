"""The env's action: a joint impedance command, normalised to [-1, 1] as Gymnasium recommends.

``action = [a_q(12), a_qd(12), a_tau(12)]`` in ``JOINT_NAMES`` order means::

    q_des  = NOMINAL_JOINT_POS + Q_RANGE_RAD * a_q      [rad]
    qd_des = QD_RANGE_RADPS * a_qd                      [rad/s]
    tau_ff = TAU_RANGE_NM * a_tau                       [N·m]

Controllers think in physical units and convert with :func:`encode_action`; the env converts
back with :func:`decode_action`. The ranges are fixed, so an action means the same thing in
every env configuration (a lower drive limit clips ``tau`` in the drives, not here).
"""

from __future__ import annotations

import numpy as np

from gaitor_env.constants import NOMINAL_JOINT_POS, NUM_JOINTS

Q_RANGE_RAD = np.pi
QD_RANGE_RADPS = 20.0
TAU_RANGE_NM = 80.0
ACTION_DIM = 3 * NUM_JOINTS
ACTION_TOLERANCE = 1e-6  # slack on the [-1, 1] bound of every action entry (rounding)
ACTION_LAYOUT = ("a_q(12): q_des = nominal + pi*a [rad]; a_qd(12): qd_des = 20*a [rad/s]; "
                 "a_tau(12): tau_ff = 80*a [N·m]; JOINT_NAMES order, each in [-1, 1]")


def encode_action(q_des: np.ndarray, qd_des: np.ndarray, tau_ff: np.ndarray) -> np.ndarray:
    """(36,) normalised action from joint targets (12,) [rad], velocities (12,) [rad/s] and
    feed-forward torques (12,) [N·m]. Entries beyond the ranges are clipped to [-1, 1]."""
    action = np.concatenate([(np.asarray(q_des) - NOMINAL_JOINT_POS) / Q_RANGE_RAD,
                             np.asarray(qd_des) / QD_RANGE_RADPS,
                             np.asarray(tau_ff) / TAU_RANGE_NM])
    return np.clip(action, -1.0, 1.0)


def checked_action(action, scratch: np.ndarray | None = None) -> np.ndarray:
    """``action`` as a (36,) float array, or a ValueError that says what is wrong with it (its
    shape, non-finite entries, entries outside [-1, 1]); ``scratch``: a (36,) buffer to use."""
    action = np.asarray(action, dtype=float)
    if action.shape == (ACTION_DIM,):
        size = np.abs(action, out=scratch)
        if size[size.argmax()] <= 1.0 + ACTION_TOLERANCE:  # the usual case (NaN fails below)
            return action
    if action.shape != (ACTION_DIM,):
        raise ValueError(f"action must have shape ({ACTION_DIM},) = {ACTION_LAYOUT}; got "
                         f"shape {action.shape}")
    if not np.isfinite(action).all():
        bad = np.flatnonzero(~np.isfinite(action)).tolist()
        raise ValueError(f"action has non-finite entries at indices {bad} ({ACTION_LAYOUT})")
    if np.abs(action).max() > 1.0 + ACTION_TOLERANCE:
        bad = np.flatnonzero(np.abs(action) > 1.0 + ACTION_TOLERANCE).tolist()
        raise ValueError(f"action entries {bad} lie outside [-1, 1] ({ACTION_LAYOUT}); build "
                         "actions with gaitor_env.action.encode_action")
    return action


class DriveCommand:
    """:func:`decode_action` fused with the drives' set-point ``kp q_des + kd qd_des + tau_ff``.

    The arithmetic is :func:`decode_action`'s and then the drives', operation by operation, so
    the set-point is bit-identical to computing it from the decoded targets; it runs in scratch
    buffers of its own, without allocating. ``kp`` [N·m/rad] and ``kd`` [N·m·s/rad] are the
    drives' gains.
    """

    def __init__(self, kp: float, kd: float):
        n = NUM_JOINTS
        self._scales = np.repeat([Q_RANGE_RAD, QD_RANGE_RADPS, TAU_RANGE_NM], n)  # (36,)
        self._gains = np.empty(2 * n)  # kp for the 12 targets, kd for the 12 velocities
        self._work = np.empty(ACTION_DIM)  # scaled action, then the three terms
        self._q, self._qd, self._tau = self._work[:n], self._work[n:2 * n], self._work[2 * n:]
        self._q_qd = self._work[:2 * n]
        self.set_gains(kp, kd)

    def set_gains(self, kp: float, kd: float) -> None:
        self._gains[:NUM_JOINTS], self._gains[NUM_JOINTS:] = kp, kd

    def set_point(self, action: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Write the set-point (12,) [N·m] of a (36,) normalised float action into ``out``."""
        np.multiply(self._scales, action, out=self._work)
        np.add(NOMINAL_JOINT_POS, self._q, out=self._q)  # q_des
        np.multiply(self._gains, self._q_qd, out=self._q_qd)  # kp q_des, kd qd_des
        np.add(self._q, self._qd, out=out)
        return np.add(out, self._tau, out=out)


def decode_action(action: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q_des, qd_des, tau_ff), each (12,), in physical units from a (36,) normalised action."""
    action = np.asarray(action, dtype=float)
    return (NOMINAL_JOINT_POS + Q_RANGE_RAD * action[:NUM_JOINTS],
            QD_RANGE_RADPS * action[NUM_JOINTS:2 * NUM_JOINTS],
            TAU_RANGE_NM * action[2 * NUM_JOINTS:])
