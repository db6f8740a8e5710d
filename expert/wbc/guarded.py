"""The whole-body controller with the fallbacks every controller of the project needs."""

from __future__ import annotations

import numpy as np

from expert.errors import WBCInfeasible
from expert.kinematics import Dynamics
from expert.wbc.controller import WBCReference, WholeBodyController
from gaitor_env.constants import NUM_JOINTS


class GuardedWBC:
    """Never returns ``None`` or NaN: when the QP is infeasible the relaxed QP (contacts as a
    heavy cost) commands the tick; if even that fails, the previous command with damping
    (its joints and torques, zero velocity). After ``max_failures`` infeasible ticks in a row
    it gives up: it holds the measured joints without feed-forward until :meth:`reset`.
    """

    def __init__(self, wbc: WholeBodyController, max_failures: int):
        self.wbc = wbc
        self.max_failures = max_failures
        self.reset(np.zeros(NUM_JOINTS))

    def reset(self, joint_pos: np.ndarray) -> None:
        self.failures = 0  # infeasible QPs since the reset
        self._in_row = 0
        self.gave_up = False
        self._last = (np.array(joint_pos, dtype=float), np.zeros(NUM_JOINTS))
        self.wbc.solver.reset()

    def command(self, dyn: Dynamics, ref: WBCReference,
                joint_pos: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
        """(q_des, qd_des, tau_ff, failed) for this tick."""
        zeros = np.zeros(NUM_JOINTS)
        if self.gave_up:
            return np.array(joint_pos, dtype=float), zeros, zeros.copy(), True
        failed = False
        try:
            cmd = self.wbc.solve(dyn, ref)
        except WBCInfeasible:
            failed = True
            self.failures += 1
            try:
                cmd = self.wbc.solve(dyn, ref, relaxed=True)
            except WBCInfeasible:
                cmd = None
        self._in_row = self._in_row + 1 if failed else 0
        if self._in_row >= self.max_failures:
            self.gave_up = True
        if cmd is None:
            q_des, tau = self._last
            return q_des.copy(), zeros, tau.copy(), True
        self._last = (cmd.joint_pos, cmd.torques)
        return cmd.joint_pos, cmd.joint_vel, cmd.torques, failed
