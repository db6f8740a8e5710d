"""The whole-body QP of one stance pattern at a fixed layout, filled in place every tick.

A :class:`QPLayout` holds the QP's arrays for one set of stance feet, one friction pyramid and
one mode (strict, or relaxed: contacts as a cost). What does not change between ticks (the
pyramid rows, the knee rows, the one-sided bounds, the force-regularisation block of the cost)
is written once; the rows that come from the dynamics are gathered from the mass matrix and
the foot Jacobians with precomputed indices.

Rows, with ``nc`` stance feet and ``x = [qdd (18), f (3 nc)]``:

- equalities: the six floating-base rows of ``M qdd + h = J^T f``, then ``J_c qdd = -J̇_c v``
  for the stance feet (in the relaxed mode only the first six are constraints);
- inequalities: per stance foot the four pyramid faces (<= 0) and the normal force in
  ``[min, cap]``; the twelve joint torques ``M_j qdd + h_j - J_j^T f`` within the torque
  limit; four knee rows on the knees' bend accelerations.

The cost is that of :func:`expert.wbc.qp.accumulate_terms` over the tasks' terms in the
controller's order (COM, orientation, swing feet, posture, accelerations, forces, then the
relaxed contacts), with the same operations on the same values.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from expert.wbc.qp import WBCProblem
from expert.wbc.tasks import COM_ROWS, FOOT_ROWS, NV, ORIENTATION_ROWS, POSTURE_ROWS, CostTerm
from gaitor_env.constants import NUM_JOINTS, NUM_LEGS

_INF = 1e20
_KNEE_ROWS = NUM_LEGS
_JAC_SIZE = NUM_LEGS * 3 * NV
# The per-tick source of the constraint vectors, in this order (see QPLayout._vector_gather):
# -h (18), -J̇v of the feet (12), torque bounds low (12) and high (12), knee bounds low (4)
# and high (4), normal-force caps (4).
VECTOR_SOURCE_SIZE = NV + 3 * NUM_LEGS + 2 * NUM_JOINTS + 3 * NUM_LEGS


@dataclasses.dataclass(frozen=True)
class CostWeights:
    """Weights of the cost terms that a layout accumulates (see :class:`WBCConfig`)."""

    com: float
    orientation: float
    swing: float
    posture: float
    acceleration: float
    relaxed_contact: float


class QPLayout:
    """The QP arrays of one stance pattern, strict or relaxed, for one friction pyramid.

    Args:
        stance: (4,) bool, the feet that carry load.
        relaxed: stance-foot constraints as a weighted cost instead of equalities.
        cone: (5, 3) the pyramid rows of one contact force (see ``controller._pyramid``).
        min_normal_force_n: lower bound of every normal force [N].
        knee_cols: (4,) the knees' columns in ``x``; knee_sign: (4,) their bend signs.
        force_term: the force regularisation's cost term for ``nc`` stance feet.
    """

    def __init__(self, stance: np.ndarray, relaxed: bool, cone: np.ndarray,
                 min_normal_force_n: float, knee_cols: np.ndarray, knee_sign: np.ndarray,
                 force_term: CostTerm | None):
        self.stance = np.flatnonzero(stance)  # (nc,) leg indices
        self.swing = np.flatnonzero(~stance)
        self.relaxed = relaxed and len(self.stance) > 0
        nc = self.nc = len(self.stance)
        n = NV + 3 * nc
        neq, nin = 6 + 3 * nc, 5 * nc + NUM_JOINTS + _KNEE_ROWS
        rows = np.zeros((neq + nin, n))  # [equalities (all, also relaxed) | inequalities]
        self.eq_matrix, ineq = rows[:neq], rows[neq:]
        for k in range(nc):
            ineq[5 * k:5 * k + 5, NV + 3 * k:NV + 3 * k + 3] = cone
        # As the controller has always built them: the fancy-indexed assignment broadcasts
        # the signs into every knee row (docs/results.md).
        ineq[5 * nc + NUM_JOINTS:, knee_cols] = knee_sign
        self._rows = rows[:neq + 5 * nc + NUM_JOINTS].reshape(-1)  # what the gather writes
        self._matrix_index, self._matrix_consts = self._matrix_gather(n, ineq)
        vectors = np.zeros(neq + 2 * nin)  # [eq vector | lower | upper]
        self.eq_vector, lower, upper = np.split(vectors, [neq, neq + nin])
        self._vectors = vectors
        self._vector_index = self._vector_gather(nin)
        self._vector_consts = np.array([-_INF, 0.0, min_normal_force_n])
        eq = slice(0, 6) if self.relaxed else slice(0, neq)
        self.problem = WBCProblem(np.zeros((n, n)), np.zeros(n), self.eq_matrix[eq],
                                  self.eq_vector[eq], ineq, lower, upper)
        self._cost_views(force_term)

    def _cost_views(self, force_term: CostTerm | None) -> None:
        """The force block of the cost (constant), and views on the parts that change."""
        p, n = self.problem, len(self.problem.gradient)
        if force_term is not None:
            cols = slice(NV, n)
            p.hessian.reshape(-1)[:: n + 1][cols] += force_term.weight
            p.gradient[cols] -= force_term.weight * force_term.target
        self._hessian, self._gradient = p.hessian[:NV, :NV], p.gradient[:NV]
        self._hessian_rot, self._gradient_rot = p.hessian[3:6, 3:6], p.gradient[3:6]
        self._diagonal = p.hessian.reshape(-1)[:: n + 1][:NV]
        self._diagonal_joints, self._gradient_joints = self._diagonal[6:], p.gradient[6:NV]
        self._swing_rows = (FOOT_ROWS.start + 3 * self.swing[:, None] + np.arange(3)).ravel()

    # --- what is gathered from where -----------------------------------------------------

    def _matrix_gather(self, n: int, ineq: np.ndarray):
        """Flat indices into ``[M (18 x 18), J (4 x 3 x 18), -J, constants]`` of the
        equality rows, the pyramid rows and the torque rows (contiguous in memory), and the
        constants (0, then the pyramid rows' entries)."""
        nc = self.nc
        m_at = np.arange(NV * NV).reshape(NV, NV)
        j_at = NV * NV + np.arange(_JAC_SIZE).reshape(NUM_LEGS, 3, NV)
        j_rows = j_at[self.stance].reshape(3 * nc, NV)  # (3 nc, 18)
        neg_j_rows = j_rows + _JAC_SIZE
        consts = NV * NV + 2 * _JAC_SIZE
        eq = np.full((6 + 3 * nc, n), consts)
        eq[:6, :NV] = m_at[:6]
        eq[:6, NV:] = neg_j_rows[:, :6].T
        eq[6:, :NV] = j_rows
        cones = consts + 1 + np.arange(5 * nc * n).reshape(5 * nc, n)
        tau = np.empty((NUM_JOINTS, n), dtype=int)
        tau[:, :NV] = m_at[6:]
        tau[:, NV:] = neg_j_rows[:, 6:].T
        index = np.concatenate([eq.ravel(), cones.ravel(), tau.ravel()])
        return index, np.concatenate([[0.0], ineq[:5 * nc].ravel()])

    def _vector_gather(self, nin: int) -> np.ndarray:
        """Indices into ``[VECTOR_SOURCE, constants (-inf, 0, min normal force)]`` of the
        equality vector, the lower and the upper bounds."""
        neg_h, neg_drift, tau_low, tau_high = 0, NV, NV + 12, NV + 24
        knee_low, knee_high, caps = NV + 36, NV + 40, NV + 44
        minus_inf, zero, min_force = VECTOR_SOURCE_SIZE + np.arange(3)
        drift = (neg_drift + 3 * self.stance[:, None] + np.arange(3)).ravel()
        eq = np.concatenate([neg_h + np.arange(6), drift])
        lower, upper = np.full(nin, minus_inf), np.full(nin, zero)
        lower[4:5 * self.nc:5], upper[4:5 * self.nc:5] = min_force, caps + self.stance
        joints = slice(5 * self.nc, 5 * self.nc + NUM_JOINTS)
        lower[joints], upper[joints] = tau_low + np.arange(12), tau_high + np.arange(12)
        lower[-_KNEE_ROWS:] = knee_low + np.arange(4)
        upper[-_KNEE_ROWS:] = knee_high + np.arange(4)
        return np.concatenate([eq, lower, upper])

    # --- one tick --------------------------------------------------------------------------

    def fill_constraints(self, mass_matrix: np.ndarray, foot_jac: np.ndarray,
                         vector_source: np.ndarray) -> None:
        """Write this tick's constraint rows and vectors from the (18, 18) mass matrix, the
        (4, 3, 18) foot Jacobians and the (VECTOR_SOURCE_SIZE,) values of the vectors."""
        matrices = np.concatenate([mass_matrix, foot_jac, np.negative(foot_jac),
                                   self._matrix_consts], axis=None)
        np.take(matrices, self._matrix_index, out=self._rows)
        np.take(np.concatenate([vector_source, self._vector_consts]), self._vector_index,
                out=self._vectors)

    def fill_cost(self, dyn, targets: np.ndarray, w: CostWeights) -> None:
        """The cost of this tick from the (30,) tracking targets (``TrackingTargets``); the
        equality rows must be filled first (the relaxed mode puts the contacts in the cost).
        """
        hessian, gradient = self._hessian, self._gradient
        weighted = w.com * dyn.com_jac.T
        hessian[...] = weighted @ dyn.com_jac  # onto zeros: the first term of the sums
        np.subtract(0.0, weighted @ targets[COM_ROWS], out=gradient)
        rot = dyn.base_rot
        weighted = w.orientation * rot.T
        self._hessian_rot += weighted @ rot
        self._gradient_rot -= weighted @ targets[ORIENTATION_ROWS]
        if len(self.swing):
            feet = dyn.foot_jac[self.swing].reshape(-1, NV)
            weighted = w.swing * feet.T
            hessian += weighted @ feet
            gradient -= weighted @ targets[self._swing_rows]
        self._diagonal_joints += w.posture
        self._gradient_joints -= w.posture * targets[POSTURE_ROWS]
        self._diagonal += w.acceleration  # its target is zero: the gradient keeps its bits
        if self.relaxed:
            contacts = self.eq_matrix[6:, :NV]
            weighted = w.relaxed_contact * contacts.T
            hessian += weighted @ contacts
            gradient -= weighted @ self.eq_vector[6:]
