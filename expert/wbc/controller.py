"""The whole-body controller: one weighted QP per tick over accelerations and contact forces.

Hard constraints: the floating-base rows of the equations of motion (``M_b qdd + h_b = J_b^T f``),
stance feet without acceleration, linearised (pyramid) friction cones, normal-force bounds,
drive torque limits, and knee-bend bounds (no knee straightens through its singularity).
Tasks are weighted, not prioritised: COM position, base orientation, swing feet, joint
posture, and small regularisations of forces and accelerations (see :mod:`expert.wbc.tasks`).
The torques follow from the joint rows of the equations of motion; joint position and velocity
commands integrate the QP accelerations over one tick from the measured state, so the drives'
PD law only corrects what happens within the tick.

Each stance pattern's QP keeps its arrays (:mod:`expert.wbc.layout`) and is refilled in place
every tick; the targets of the tracking tasks are evaluated together
(:class:`~expert.wbc.tasks.TrackingTargets`). Both give the bits of summing the tasks' own cost
terms with ``WBCProblem.from_terms`` (tests/expert/test_wbc_layout.py).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from expert.kinematics import KNEE_BEND_SIGN, KNEE_JOINTS, Dynamics, RobotModel
from expert.wbc.layout import CostWeights, QPLayout
from expert.wbc.qp import QPBackend, QPSolver, WBCProblem
from expert.wbc.tasks import (
    NV,
    AccelerationTask,
    BaseOrientationTask,
    ComTask,
    ForceTask,
    PostureTask,
    SwingFootTask,
    TrackingTargets,
)
from gaitor_env.constants import CONTROL_DT_S, GRAVITY_MPS2, NUM_JOINTS, NUM_LEGS

_INF = 1e20


@dataclasses.dataclass(frozen=True)
class WBCConfig:
    """Gains, weights and limits of the whole-body QP."""

    friction_coefficient: float = 0.5  # of the pyramid; the env's floors have 0.5-1.2
    min_normal_force_n: float = 10.0
    max_normal_force_n: float = 800.0
    torque_limit_nm: float = 75.0  # the drives clip at 80: headroom for their PD corrections
    com_kp: tuple[float, float, float] = (80.0, 80.0, 200.0)
    com_kd: tuple[float, float, float] = (18.0, 18.0, 28.0)
    com_weight: float = 10.0
    # Dynamic gaits (trot, pace) stand on a line of two feet most of the time: the COM cannot
    # follow a horizontal position reference across it; foot placement regulates the
    # velocity instead, and the WBC only damps the velocity error (WBCReference.com_xy_stiff).
    dynamic_com_kp_xy: float = 0.0
    dynamic_com_kd_xy: float = 6.0
    orientation_kp: tuple[float, float, float] = (250.0, 250.0, 120.0)
    orientation_kd: tuple[float, float, float] = (30.0, 30.0, 22.0)
    orientation_weight: float = 10.0
    swing_kp: float = 1500.0
    swing_kd: float = 75.0
    swing_weight: float = 3.0  # below COM and orientation: carrying the body comes first
    posture_kp: float = 40.0
    posture_kd: float = 8.0
    posture_weight: float = 0.02
    force_weight: float = 1e-4
    acceleration_weight: float = 1e-5
    # Knees never straighten through their singularity: front knees bend with KFE < 0, hind
    # knees with KFE > 0. Bounds [rad] on |KFE|, enforced through the acceleration over a
    # look-ahead horizon.
    knee_min_bend_rad: float = 0.25
    knee_max_bend_rad: float = 2.6
    joint_limit_horizon_s: float = 0.05
    max_limit_acceleration: float = 400.0  # [rad/s^2] cap, so the bounds stay feasible
    relaxed_contact_weight: float = 1e3  # contacts as a cost in the fallback QP
    # Where the COM tracks a horizontal position (WBCReference.com_xy_stiff: static gaits),
    # its desired horizontal acceleration is capped at this fraction of mu g (mu: the tick's
    # friction pyramid), the most friction gives the whole robot: a step in the reference
    # then asks for no forces at the pyramid's corners, where a foot slides
    # (docs/experiments.md#com-acceleration-cap). None: no cap.
    com_acc_friction_fraction: float | None = None
    # [1/s] per world axis (x, y, z): a stance foot's acceleration is -this times its measured
    # velocity instead of zero: a foot that lands moving (or slides) is brought to rest, where
    # zero acceleration would hold its velocity and the joint commands would drive it on over
    # the ground. Zeros: off. WBCReference.stance_foot_damping overrides it per tick.
    stance_foot_damping: tuple[float, float, float] = (0.0, 0.0, 0.0)
    max_damping_acceleration: float = 20.0  # [m/s^2] per foot: a foot that flies or slides
    # fast (a fall) asks for no more than this
    control_dt_s: float = CONTROL_DT_S
    backend: QPBackend = "proxsuite"

    def __post_init__(self) -> None:
        cap = self.com_acc_friction_fraction
        if cap is not None and (isinstance(cap, bool) or not isinstance(cap, (int, float))
                                or not 0 < cap < float("inf")):
            raise ValueError("WBCConfig.com_acc_friction_fraction must be None or a finite "
                             f"number > 0, got {cap!r}")
        check_damping(self.stance_foot_damping, "WBCConfig.stance_foot_damping")
        cap = self.max_damping_acceleration
        if isinstance(cap, bool) or not isinstance(cap, (int, float)) or not 0 < cap < float("inf"):
            raise ValueError("WBCConfig.max_damping_acceleration must be a finite number > 0, "
                             f"got {cap!r}")


def check_damping(damping, where: str) -> None:
    """Raise a ValueError naming ``where`` unless ``damping`` is three finite numbers >= 0."""
    values = list(damping) if isinstance(damping, (tuple, list, np.ndarray)) else None
    if values is None or len(values) != 3 or not all(
            isinstance(k, (int, float, np.floating)) and not isinstance(k, bool)
            and 0 <= k < float("inf") for k in values):
        raise ValueError(f"{where} must be three finite numbers >= 0 [1/s] (x, y, z), got "
                         f"{damping!r}")


@dataclasses.dataclass(frozen=True)
class WBCReference:
    """What the motion planner asks of the WBC for one tick (world frame)."""

    stance: np.ndarray  # (4,) bool: feet that carry load this tick
    com_pos: np.ndarray  # (3,) [m]
    com_vel: np.ndarray  # (3,) [m/s]
    com_acc: np.ndarray  # (3,) [m/s^2]
    base_rot: np.ndarray  # (3, 3)
    base_ang_vel: np.ndarray  # (3,) [rad/s]
    base_ang_acc: np.ndarray  # (3,) [rad/s^2]
    foot_pos: np.ndarray  # (4, 3) [m]; used for swing feet
    foot_vel: np.ndarray  # (4, 3) [m/s]
    foot_acc: np.ndarray  # (4, 3) [m/s^2]
    joint_pos: np.ndarray  # (12,) [rad] posture reference
    max_normal_force: np.ndarray | None = None  # (4,) [N] per-foot cap (unloading)
    com_xy_stiff: bool = True  # track the horizontal COM position (static gaits) or only
    # damp its velocity error (dynamic gaits)
    friction_coefficient: float | None = None  # of the friction pyramid; None: the config's
    stance_foot_damping: np.ndarray | None = None  # (3,) [1/s]; None: the config's


@dataclasses.dataclass(frozen=True)
class WBCCommand:
    """The QP's answer, and the joint impedance command that realises it."""

    base_acc: np.ndarray  # (6,) pinocchio base acceleration (base frame)
    joint_acc: np.ndarray  # (12,) [rad/s^2]
    forces: np.ndarray  # (4, 3) [N], world; zero for swing feet
    torques: np.ndarray  # (12,) [N·m] feed-forward
    joint_pos: np.ndarray  # (12,) [rad] commanded positions
    joint_vel: np.ndarray  # (12,) [rad/s] commanded velocities


def _pyramid(mu: float) -> np.ndarray:
    """(5, 3) rows on one contact force: four friction-pyramid faces (<= 0) and the normal."""
    return np.array([[1, 0, -mu], [-1, 0, -mu], [0, 1, -mu], [0, -1, -mu], [0, 0, 1]], float)


class WholeBodyController:
    """Builds and solves the QP of one tick (see the module docstring).

    The QP of each stance pattern keeps its arrays (a :class:`~expert.wbc.layout.QPLayout`),
    refilled in place every tick.
    """

    def __init__(self, robot: RobotModel, config: WBCConfig = WBCConfig()):
        self.robot = robot
        self.config = c = config
        self.com_task = ComTask(np.array(c.com_kp), np.array(c.com_kd), c.com_weight)
        self.dynamic_com_task = ComTask(
            np.array([c.dynamic_com_kp_xy, c.dynamic_com_kp_xy, c.com_kp[2]]),
            np.array([c.dynamic_com_kd_xy, c.dynamic_com_kd_xy, c.com_kd[2]]),
            c.com_weight)
        self.orientation_task = BaseOrientationTask(np.array(c.orientation_kp),
                                                    np.array(c.orientation_kd),
                                                    c.orientation_weight)
        self.swing_task = SwingFootTask(c.swing_kp, c.swing_kd, c.swing_weight)
        self.posture_task = PostureTask(c.posture_kp, c.posture_kd, c.posture_weight)
        self.force_task = ForceTask(c.force_weight)
        self.acceleration_task = AccelerationTask(c.acceleration_weight)
        self.solver = QPSolver(c.backend)
        self._cone = _pyramid(c.friction_coefficient)
        self._damping = np.array(c.stance_foot_damping, float) if any(c.stance_foot_damping) \
            else None
        self._knee_cols = 6 + KNEE_JOINTS  # their columns in x
        self._knee_sign = KNEE_BEND_SIGN
        self._knees = list(zip(KNEE_JOINTS.tolist(), KNEE_BEND_SIGN.tolist(), strict=True))
        self._layouts: dict[tuple, QPLayout] = {}
        self._weights = CostWeights(
            self.com_task.weight, self.orientation_task.weight, self.swing_task.weight,
            self.posture_task.weight, self.acceleration_task.weight, c.relaxed_contact_weight)
        self._targets = {stiff: TrackingTargets(com, self.orientation_task, self.swing_task,
                                                self.posture_task)
                         for stiff, com in ((True, self.com_task),
                                            (False, self.dynamic_com_task))}
        self._default_caps = np.full(NUM_LEGS, max(c.max_normal_force_n, c.min_normal_force_n))
        # -0.0 - a is exactly -a: the negated dynamics and the torque bounds in one subtraction
        self._bound_offsets = np.concatenate([np.full(NV + 3 * NUM_LEGS, -0.0),
                                              np.full(NUM_JOINTS, -c.torque_limit_nm),
                                              np.full(NUM_JOINTS, c.torque_limit_nm)])

    def problem(self, dyn: Dynamics, ref: WBCReference, relaxed: bool = False) -> WBCProblem:
        """The QP of this tick (exposed for tests and for debugging a failure), in arrays of
        its own.

        ``relaxed`` turns the stance-foot constraints into a heavily weighted cost: that QP
        always has a solution (free base and joint accelerations absorb the rest).
        """
        return self._fill(dyn, ref, relaxed).problem.copy()

    def _fill(self, dyn: Dynamics, ref: WBCReference, relaxed: bool) -> QPLayout:
        """The layout of this tick's stance pattern, filled with this tick's QP."""
        layout = self._layout(ref, relaxed)
        targets = self._targets[bool(ref.com_xy_stiff)](
            dyn, (ref.com_pos, ref.com_vel, ref.com_acc),
            (ref.base_rot, ref.base_ang_vel, ref.base_ang_acc),
            (ref.foot_pos, ref.foot_vel, ref.foot_acc), ref.joint_pos)
        if self.config.com_acc_friction_fraction is not None and ref.com_xy_stiff:
            self._cap_com_acceleration(targets, dyn, ref.friction_coefficient)
        layout.fill_constraints(dyn.mass_matrix, dyn.foot_jac,
                                self._vector_source(dyn, ref))
        layout.fill_cost(dyn, targets, self._weights)
        return layout

    def _cap_com_acceleration(self, targets: np.ndarray, dyn: Dynamics,
                              mu: float | None) -> None:
        """Scale the horizontal COM rows of ``targets`` (30,) in place so the desired COM
        acceleration [m/s^2] (target plus drift) is at most the configured fraction of
        ``mu`` g (None: the config's mu)."""
        mu = self.config.friction_coefficient if mu is None else mu
        cap = self.config.com_acc_friction_fraction * mu * GRAVITY_MPS2
        drift = dyn.com_drift
        ax, ay = float(targets[0] + drift[0]), float(targets[1] + drift[1])
        norm = math.hypot(ax, ay)
        if norm > cap:
            scale = cap / norm
            targets[0], targets[1] = ax * scale - drift[0], ay * scale - drift[1]

    def _layout(self, ref: WBCReference, relaxed: bool) -> QPLayout:
        stance = np.asarray(ref.stance, dtype=bool)
        mu = ref.friction_coefficient
        key = (*stance.tolist(), relaxed, mu)
        layout = self._layouts.get(key)
        if layout is None:
            nc = int(stance.sum())
            force = self.force_task.cost(nc, self.robot.mass * GRAVITY_MPS2) if nc else None
            layout = self._layouts[key] = QPLayout(
                stance, relaxed, self._cone if mu is None else _pyramid(mu),
                self.config.min_normal_force_n, self._knee_cols, self._knee_sign, force)
        return layout

    def _vector_source(self, dyn: Dynamics, ref: WBCReference) -> np.ndarray:
        """The per-tick values of the constraint vectors (layout.VECTOR_SOURCE_SIZE)."""
        max_force = ref.max_normal_force
        h = dyn.nonlinear
        caps = (self._default_caps if max_force is None
                else np.maximum(max_force, self.config.min_normal_force_n))
        drift = dyn.foot_drift
        damping = self._damping if ref.stance_foot_damping is None else ref.stance_foot_damping
        if damping is not None and any(damping):
            acc = np.asarray(damping, float) * dyn.foot_vel  # (4, 3)
            norms = np.sqrt((acc * acc).sum(axis=1))
            over = norms > self.config.max_damping_acceleration
            if over.any():
                acc[over] *= (self.config.max_damping_acceleration / norms[over])[:, None]
            drift = drift + acc
        bounds = self._bound_offsets - np.concatenate([h, drift, h[6:], h[6:]], axis=None)
        return np.concatenate([bounds, self._knee_bounds(dyn), caps], axis=None)

    def _knee_bounds(self, dyn: Dynamics) -> list[float]:
        """The lower bounds of :meth:`_knee_acceleration_bounds` (4), then the upper (4)."""
        c = self.config
        h, cap = c.joint_limit_horizon_s, c.max_limit_acceleration
        q, v = dyn.q.tolist(), dyn.v.tolist()  # four knees: scalars beat small arrays
        low, high = [], []
        for joint, sign in self._knees:
            bend, bend_vel = sign * q[7 + joint], sign * v[6 + joint]  # >0 when bent right
            low.append(min(max(2 * (c.knee_min_bend_rad - bend - bend_vel * h) / (h * h),
                               -_INF), cap))
            high.append(min(max(2 * (c.knee_max_bend_rad - bend - bend_vel * h) / (h * h),
                                -cap), _INF))
        return low + high

    def _knee_acceleration_bounds(self, dyn: Dynamics):
        """Bounds on s*qdd_KFE (s = bend sign) that keep |KFE| inside its range over the
        look-ahead horizon h: q + qd h + qdd h^2 / 2 within the range."""
        bounds = np.array(self._knee_bounds(dyn))
        return bounds[:NUM_LEGS], bounds[NUM_LEGS:]

    def solve(self, dyn: Dynamics, ref: WBCReference, relaxed: bool = False) -> WBCCommand:
        """Solve this tick's QP (``relaxed``: see :meth:`problem`).

        Raises:
            WBCInfeasible: if the QP has no solution; the exception carries the problem.
        """
        layout = self._fill(dyn, ref, relaxed)
        x = self.solver.solve(layout.problem)
        stance = layout.stance
        qdd, f = x[:NV], x[NV:]
        jac = dyn.foot_jac[stance].reshape(3 * len(stance), NV)
        torques = dyn.mass_matrix[6:] @ qdd + dyn.nonlinear[6:] - jac[:, 6:].T @ f
        forces = np.zeros((NUM_LEGS, 3))
        forces[stance] = f.reshape(-1, 3)
        dt = self.config.control_dt_s
        q, v = dyn.q[7:], dyn.v[6:]
        joint_acc = qdd[6:]
        return WBCCommand(base_acc=qdd[:6], joint_acc=joint_acc, forces=forces, torques=torques,
                          joint_pos=q + v * dt + 0.5 * joint_acc * dt * dt,
                          joint_vel=v + joint_acc * dt)
