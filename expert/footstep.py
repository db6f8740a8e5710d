"""Footstep planning: where each foot lands next.

Every planner implements :class:`FootstepPlanner`: ``plan(state, command, height_at)`` returns
the (4, 3) world positions of the foot-sphere centres at each leg's next touchdown (for a leg in
swing, the foothold it is swinging to; for a leg in stance, the one after its coming swing).

:class:`HeuristicFootstepPlanner` is Raibert's rule with capture-point velocity feedback,
followed by a search for a flat foothold near the nominal one, so feet land a margin away from
pallet edges. The RL planner of :mod:`expert.rl_footstep` corrects the same nominal footholds.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Protocol

import numpy as np

from expert.gaits import Gait
from gaitor_env.constants import GRAVITY_MPS2, LEG_IS_FRONT, LEG_IS_LEFT, NUM_LEGS
from gaitor_env.height_map import HeightFn
from gaitor_env.state import RobotState

ReachMask = Callable[[np.ndarray], np.ndarray]
"""World candidates (4, K, 2) -> (4, K) bool: within each leg's reach."""

NOMINAL_FOOT_X_M = 0.45
"""[m] nominal |x| of the feet in the yaw-aligned base frame (the URDF's nominal stance, see
tests/test_robot.py); the nominal |y| is the gait's ``foot_y_m``."""


def planar_rotation(yaw: float) -> np.ndarray:
    """(2, 2) rotation by ``yaw`` [rad]: ``gaitor_env.rotations.rot2d`` of one angle."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


def nominal_foot_xy(gait: Gait) -> np.ndarray:
    """(4, 2) [m] nominal foot offsets from the base in the yaw-aligned base frame, LEGS order."""
    return np.array(_nominal_foot_rows(gait))


def _nominal_foot_rows(gait: Gait) -> list[list[float]]:
    """:func:`nominal_foot_xy` as 4 rows of 2 floats."""
    return [[NOMINAL_FOOT_X_M if front else -NOMINAL_FOOT_X_M,
             gait.foot_y_m if left else -gait.foot_y_m]
            for front, left in zip(LEG_IS_FRONT.tolist(), LEG_IS_LEFT.tolist(), strict=True)]


@dataclasses.dataclass(frozen=True)
class FootstepState:
    """What a footstep planner may know: the robot, its feet and its gait timing."""

    robot: RobotState
    yaw: float  # [rad] base yaw
    feet: np.ndarray  # (4, 3) [m] world foot centres now
    gait: Gait
    phase: float  # gait phase phi in [0, 1)
    period_s: float  # gait cycle duration
    foot_radius_m: float
    base_height_m: float  # nominal base height above the terrain
    sway_velocity: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(2))
    # (2,) [m/s] world: the gait's planned deviation from the commanded velocity (pace)
    sway_offset: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(2))
    # (2,) [m] world: the planned COM offset from the gait's centre line now (pace); the sway
    # returns to the centre line at every touchdown

    def time_to_touchdown(self) -> np.ndarray:
        return self.gait.time_to_touchdown(self.phase, self.period_s)

    @property
    def stance_duration_s(self) -> float:
        return self.gait.duty_factor * self.period_s


class FootstepPlanner(Protocol):
    def plan(self, state: FootstepState, command: np.ndarray, height_at: HeightFn) -> np.ndarray:
        """(4, 3) [m] world foot-centre positions at each leg's next touchdown."""


def neutral_points(state: FootstepState, command: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(4, 2) [m] world positions of each leg's neutral point (its nominal foot position
    under the base) at the next touchdown and at the lift-off that follows, predicted with
    the measured velocity and the commanded one."""
    rot = planar_rotation(state.yaw)
    # Predict from the centre line with the mean velocity: a swaying base (pace) is back on
    # the centre line at every touchdown.
    mean_x, mean_y = (rot @ state.robot.base_lin_vel[:2] - state.sway_velocity).tolist()
    centre_x, centre_y = (state.robot.base_pos[:2] - state.sway_offset).tolist()
    step_x, step_y = ((rot @ command[:2]) * state.stance_duration_s).tolist()
    yaw, yaw_rate = state.yaw, float(command[2])
    at_td, at_lo = [], []
    for t, (foot_x, foot_y) in zip(state.time_to_touchdown().tolist(),
                                   _nominal_foot_rows(state.gait), strict=True):
        # the nominal foot turned by the yaw at touchdown
        c, s = math.cos(yaw + yaw_rate * t), math.sin(yaw + yaw_rate * t)
        x = centre_x + mean_x * t + (c * foot_x + -s * foot_y)
        y = centre_y + mean_y * t + (s * foot_x + c * foot_y)
        at_td.append([x, y])
        at_lo.append([x + step_x, y + step_y])
    return np.array(at_td), np.array(at_lo)


def nominal_footholds(state: FootstepState, command: np.ndarray,
                      feedback_gain: float | None = None,
                      neutral: np.ndarray | None = None) -> np.ndarray:
    """(4, 2) [m] Raibert footholds in the world: under the hip at mid-stance, plus
    capture-point feedback on the velocity error. ``command`` is the env's (5,) command;
    ``neutral``: the neutral points at touchdown (4, 2) when they are known
    (:func:`neutral_points`)."""
    rot = planar_rotation(state.yaw)
    v_world = rot @ state.robot.base_lin_vel[:2]  # (2,) [m/s] (ignores the small tilt)
    v_cmd = rot @ command[:2]
    if feedback_gain is None:
        feedback_gain = math.sqrt(state.base_height_m / GRAVITY_MPS2)
    at_td = neutral_points(state, command)[0] if neutral is None else neutral
    # The feedback acts on the deviation from the planned motion, which for the pace includes
    # its lateral sway.
    error = v_world - v_cmd - state.sway_velocity
    return at_td + v_cmd * state.stance_duration_s / 2 + feedback_gain * error


def travel_direction(yaw: float, command: np.ndarray) -> float:
    """[rad] world direction of the commanded base velocity (the heading when standing)."""
    if math.hypot(command[0], command[1]) < 0.05:
        return yaw
    return yaw + math.atan2(command[1], command[0])


@dataclasses.dataclass(frozen=True)
class HeuristicFootholds:
    """What :meth:`HeuristicFootstepPlanner.search` found."""

    xy: np.ndarray  # (4, 2) [m] world footholds
    ground: np.ndarray  # (4,) [m] sensed terrain height at them
    nominal: np.ndarray  # (4, 2) [m] world Raibert footholds they were searched around
    reachable: ReachMask  # the reach of the legs (HeuristicFootstepPlanner.reachable)


@dataclasses.dataclass(frozen=True)
class HeuristicPlannerConfig:
    """Foothold search around the nominal foothold."""

    edge_margin_m: float = 0.07  # radius of the flat disk a foothold needs
    flatness_tol_m: float = 0.01  # height range allowed over that disk
    search_ahead_m: float = 0.27  # the search reaches this far ahead of the nominal foothold
    search_behind_m: float = 0.15  # ... this far behind it
    search_y_m: float = 0.06  # half range across the heading
    search_step_m: float = 0.03
    behind_cost: float = 1.5  # a step shortened by d costs like one lengthened by 1.5 d
    # A foothold stays within an ellipse around the neutral point, at touchdown and at the
    # lift-off that follows, so no leg stretches toward its singularity during the stance.
    reach_along_m: float = 0.23  # half axis along the heading (the knee's working range)
    reach_across_m: float = 0.23  # half axis across it (HAA abduction)
    feedback_gain: float | None = None  # None: sqrt(h / g), the capture-point gain


class HeuristicFootstepPlanner:
    """Raibert footholds moved to the nearest flat spot (see the module docstring)."""

    FIRST_LOOK = 8  # the search first looks at this many of the cheapest candidates

    def __init__(self, config: HeuristicPlannerConfig = HeuristicPlannerConfig()):
        self.config = config
        c = config
        xs = np.arange(-c.search_behind_m, c.search_ahead_m + 1e-9, c.search_step_m)
        ys = np.arange(-c.search_y_m, c.search_y_m + 1e-9, c.search_step_m)
        grid = np.stack(np.meshgrid(xs, ys, indexing="ij"), -1).reshape(-1, 2)  # (K, 2)
        # Shortening a step slows the robot down, lengthening it does not: rank the offsets
        # (x along the direction of travel) by a distance that weighs steps backward more.
        cost = np.hypot(np.where(grid[:, 0] < 0, c.behind_cost, 1.0) * grid[:, 0], grid[:, 1])
        order = np.argsort(cost, kind="stable")
        self._offsets, self._cost = grid[order], cost[order]
        angles = np.linspace(0, 2 * np.pi, 8, endpoint=False)
        ring = c.edge_margin_m * np.stack([np.cos(angles), np.sin(angles)], -1)
        self._disk = np.vstack([[0.0, 0.0], ring, 0.5 * ring])  # (17, 2) samples of a foothold

    def plan(self, state: FootstepState, command: np.ndarray, height_at: HeightFn) -> np.ndarray:
        xy = self.search(state, command, height_at).xy
        return np.column_stack([xy, height_at(xy) + state.foot_radius_m])

    def search(self, state: FootstepState, command: np.ndarray,
               height_at: HeightFn) -> HeuristicFootholds:
        """The footholds of :meth:`plan`, with what they were found from."""
        neutral = neutral_points(state, command)
        nominal = nominal_footholds(state, command, self.config.feedback_gain, neutral[0])
        reach = self._reach_mask(state, neutral)
        xy, ground = self._flat_nearest(nominal, travel_direction(state.yaw, command), height_at,
                                        reach)
        return HeuristicFootholds(xy, ground, nominal, reach)

    def _heights(self, candidates: np.ndarray, height_at: HeightFn):
        """Centre, lowest and highest terrain height over each candidate's disk (each (4, K)).

        A :class:`~gaitor_env.height_map.HeightMap` answers all three in one pass from its
        min/max-filtered grids; any other ``height_at`` callable is sampled on the disk.
        """
        both = getattr(height_at, "heights_and_span", None)
        if both is not None:
            return both(candidates, self.config.edge_margin_m)
        heights = height_at(candidates[:, :, None, :] + self._disk)  # (4, K, D)
        return heights[:, :, 0], heights.min(axis=2), heights.max(axis=2)

    def reachable(self, state: FootstepState, command: np.ndarray) -> ReachMask:
        """Callable: (4, K, 2) world candidates -> (4, K) bool, within each leg's reach."""
        return self._reach_mask(state, neutral_points(state, command))

    def _reach_mask(self, state: FootstepState,
                    neutral: tuple[np.ndarray, np.ndarray]) -> ReachMask:
        """:meth:`reachable` around the ``neutral`` points (:func:`neutral_points`)."""
        c = self.config
        rot_t = planar_rotation(state.yaw).T  # world -> heading frame

        def mask(candidates: np.ndarray) -> np.ndarray:
            ok = np.ones(candidates.shape[:2], dtype=bool)
            for point in neutral:
                d = (candidates - point[:, None, :]) @ rot_t.T
                ok &= (d[..., 0] / c.reach_along_m) ** 2 + (d[..., 1] / c.reach_across_m) ** 2 <= 1
            return ok

        return mask

    def acceptable(self, candidates: np.ndarray, state: FootstepState, command: np.ndarray,
                   height_at: HeightFn) -> np.ndarray:
        """(4, K) bool: the world candidates (4, K, 2) are flat and within each leg's reach."""
        return self.assess(candidates, height_at,
                           self.reachable(state, command))[0]

    def assess(self, candidates: np.ndarray, height_at: HeightFn,
               reachable: ReachMask) -> tuple[np.ndarray, np.ndarray]:
        """(4, K) bool: the world candidates (4, K, 2) are flat and ``reachable`` (see
        :meth:`acceptable`); with the (4, K) [m] sensed terrain heights at them."""
        centre, low, high = self._heights(candidates, height_at)
        return (high - low <= self.config.flatness_tol_m) & reachable(candidates), centre

    def flat_nearest(self, nominal: np.ndarray, direction: float, height_at: HeightFn,
                     reachable=None) -> np.ndarray:
        """(4, 2) the cheapest flat candidates around the nominal footholds (4, 2), with
        "ahead" along the world angle ``direction`` [rad]; with ``reachable`` (see
        :meth:`reachable`) only candidates within reach."""
        return self._flat_nearest(nominal, direction, height_at, reachable)[0]

    def _flat_nearest(self, nominal: np.ndarray, direction: float, height_at: HeightFn,
                      reachable=None) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`flat_nearest`, with the (4,) [m] sensed terrain heights there."""
        rot = planar_rotation(direction)
        candidates = nominal[:, None, :] + self._offsets @ rot.T  # (4, K, 2)
        # Most footholds are flat within the first few offsets: look there first (the first
        # flat candidate of all is the first one there, if any is).
        near = candidates[:, :self.FIRST_LOOK]
        centre, low, high = self._heights(near, height_at)
        flat = high - low <= self.config.flatness_tol_m
        if reachable is not None:
            flat &= reachable(near)
        found = flat.any(axis=1)
        legs = np.arange(NUM_LEGS)
        if found.all():
            best = flat.argmax(axis=1)
            return candidates[legs, best], centre[legs, best]
        centre, low, high = self._heights(candidates, height_at)  # each (4, K)
        reach = (np.ones(candidates.shape[:2], dtype=bool) if reachable is None
                 else reachable(candidates))
        spread = high - low
        flat = (spread <= self.config.flatness_tol_m) & reach
        # Where nothing is flat, take the flattest spot that is not the bottom of a crack
        # (a centre lower than the disk around it), preferring spots near the nominal one.
        crack = centre < high - 0.5 * spread - 1e-3
        score = spread + 0.1 * self._cost + np.where(crack, 1.0, 0.0) + np.where(reach, 0, 10.0)
        # Offsets are sorted by cost: the first flat candidate is the cheapest one.
        best = np.where(flat.any(axis=1), flat.argmax(axis=1), score.argmin(axis=1))
        return candidates[legs, best], centre[legs, best]
