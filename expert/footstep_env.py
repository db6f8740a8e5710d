"""``FootholdEnv``: foothold selection as a Gymnasium env, for training the RL footstep planner.

One episode is one foothold decision (a contextual bandit, as RLOC's planner is trained per
step): a robot pose on a random pallet course, one leg about to be placed, a gait, a command.
The policy sees what the closed-loop planner will see and corrects the heuristic planner's
foothold (Raibert's nominal foothold moved to the nearest flat spot of the sensed height map);
the reward judges the corrected foothold with the exact terrain geometry. This
kinematic model costs microseconds per decision; the planner is evaluated in the full closed
loop of GaitorPallet-v0.

Observation (``Box``, flat vector, :class:`ObservationLayout`): the sensed height patch around
the heuristic foothold (heading frame, relative to its height, divided by 0.125 m), that
foothold's offset from the nominal one (heading frame, divided by ``max_dx_m``),
base velocity and command in the base frame, the leg's gait phase (sin, cos), the leg
(one-hot), the gait label. Action (``Box(-1, 1, (2,))``): the correction along and across the
heading, scaled by ``max_dx_m`` and ``max_dy_m``.

Reward: edge clearance (1 at 15 cm and beyond) minus penalties for a foot disk that straddles
a height change, for leaving the leg's reach, and for the size of the correction.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from expert.footstep import (
    FootstepState,
    HeuristicFootstepPlanner,
    nominal_foot_xy,
    nominal_footholds,
    planar_rotation,
)
from expert.gaits import Gait, gait_by_name
from gaitor_env.constants import NOMINAL_JOINT_POS, NUM_JOINTS, NUM_LEGS
from gaitor_env.gaits import PALLET_GAITS, gait_spec, speed_ranges
from gaitor_env.height_map import HeightMap, HeightMapSensor
from gaitor_env.rotations import quat_from_yaw, rot2d
from gaitor_env.state import RobotState
from gaitor_env.terrain import RandomCourseConfig

HEIGHT_SCALE_M = 0.125


@dataclasses.dataclass(frozen=True)
class FootholdEnvConfig:
    patch_half_along_m: float = 0.24  # the patch covers the corrections plus a foot's margin
    patch_half_across_m: float = 0.18
    patch_resolution_m: float = 0.03
    max_dx_m: float = 0.15  # correction range along the heading
    max_dy_m: float = 0.10  # ... and across it
    near_edge_fraction: float = 0.7  # scenarios whose nominal foothold is near an edge
    clearance_full_m: float = 0.15  # edge clearance earning the full reward
    foot_disk_m: float = 0.05  # a foothold needs this disk flat
    flatness_tol_m: float = 0.01
    flat_penalty: float = 1.0
    reach_penalty: float = 2.0
    correction_cost: float = 0.3
    scenarios_per_course: int = 16  # courses are reused: drawing one costs more than a step
    # (gait, low, high) [m/s]: the pallet gaits' commanded speed ranges of the gait table
    speeds: tuple[tuple[str, float, float], ...] = speed_ranges(PALLET_GAITS)

    @property
    def patch_shape(self) -> tuple[int, int]:
        return (int(round(2 * self.patch_half_along_m / self.patch_resolution_m)) + 1,
                int(round(2 * self.patch_half_across_m / self.patch_resolution_m)) + 1)


@dataclasses.dataclass(frozen=True)
class ObservationLayout:
    """Where each part of the flat observation lives."""

    patch: int  # number of patch cells

    @property
    def size(self) -> int:
        return self.patch + 2 + 2 + 3 + 2 + NUM_LEGS + 1


@functools.lru_cache(maxsize=8)
def patch_points(config: FootholdEnvConfig) -> np.ndarray:
    """(P, 2) [m] patch cell offsets in the heading frame (along, across); read-only (one
    array per config, shared)."""
    nx, ny = config.patch_shape
    xs = np.linspace(-config.patch_half_along_m, config.patch_half_along_m, nx)
    ys = np.linspace(-config.patch_half_across_m, config.patch_half_across_m, ny)
    points = np.stack(np.meshgrid(xs, ys, indexing="ij"), -1).reshape(-1, 2)
    points.setflags(write=False)
    return points


def foothold_observations(state: FootstepState, command: np.ndarray, base: np.ndarray,
                          height_at, config: FootholdEnvConfig,
                          legs=range(NUM_LEGS), nominal: np.ndarray | None = None,
                          ground: np.ndarray | None = None) -> np.ndarray:
    """(len(legs), obs) observations of the foothold decisions of ``legs`` around the (4, 2)
    footholds ``base`` to be corrected; the closed-loop planner and the training env build
    them with this one function. ``nominal``: the (4, 2) Raibert footholds
    (``nominal_footholds(state, command)``) and ``ground``: the (4,) sensed heights at ``base``,
    when they are known."""
    legs = list(legs)
    rot = planar_rotation(state.yaw)
    local = patch_points(config)  # (P, 2)
    centres = base[legs]  # (L, 2)
    heights = height_at(centres[:, None, :] + local @ rot.T)  # (L, P)
    ground = height_at(centres) if ground is None else ground[legs]  # (L,)
    cells = len(local)
    obs = np.empty((len(legs), ObservationLayout(cells).size))
    np.divide(heights - ground[:, None], HEIGHT_SCALE_M, out=obs[:, :cells])  # the patch
    # How far the heuristic already moved each foothold from Raibert's (heading frame): what is
    # left of the leg's reach.
    if nominal is None:
        nominal = nominal_footholds(state, command)
    obs[:, cells:cells + 2] = (centres - nominal[legs]) @ rot / config.max_dx_m
    obs[:, cells + 2:cells + 4] = state.robot.base_lin_vel[:2]
    obs[:, cells + 4:cells + 7] = command[:3]
    phases = state.gait.leg_phase_list(state.phase)
    leg_phase = [phases[leg] * 2 * math.pi for leg in legs]
    obs[:, cells + 7] = [math.sin(p) for p in leg_phase]
    obs[:, cells + 8] = [math.cos(p) for p in leg_phase]
    obs[:, cells + 9:cells + 9 + NUM_LEGS] = np.eye(NUM_LEGS)[legs]  # the leg, one-hot
    obs[:, -1] = state.gait.label
    return obs


def apply_correction(base: np.ndarray, action: np.ndarray, yaw: float,
                     config: FootholdEnvConfig) -> np.ndarray:
    """(L, 2) world footholds: ``base`` (L, 2) plus the scaled correction (L, 2) in [-1, 1]."""
    step = np.clip(action, -1.0, 1.0) * [config.max_dx_m, config.max_dy_m]
    return base + step @ planar_rotation(yaw).T


class FootholdEnv(gym.Env):
    """One foothold decision per episode (see the module docstring)."""

    metadata = {"render_modes": []}

    def __init__(self, config: FootholdEnvConfig | None = None,
                 course: RandomCourseConfig | None = None):
        self.config = config or FootholdEnvConfig()
        self.course = course or RandomCourseConfig()
        self.layout = ObservationLayout(len(patch_points(self.config)))
        self.observation_space = spaces.Box(-np.inf, np.inf, (self.layout.size,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self._sensor = HeightMapSensor()
        self._heuristic = HeuristicFootstepPlanner()
        self.terrain = None
        self._uses = 0

    def reset(self, *, seed: int | None = None,
              options: dict | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        rng = self.np_random
        if seed is not None or self.terrain is None or \
                self._uses >= self.config.scenarios_per_course:
            self.terrain, self._uses = self.course.sample(rng), 0
        self._uses += 1
        name, low, high = self.config.speeds[int(rng.integers(len(self.config.speeds)))]
        gait = gait_by_name(name)
        self.command = np.array([rng.uniform(low, high), 0.0, 0.0, gait.label, 0.0])
        self.command[4] = gait_spec(name).cadence_hz
        self.leg = int(rng.integers(NUM_LEGS))
        self.state = self._scenario(rng, gait)
        self.height_map = self._sense()
        self.base = self._heuristic.plan(self.state, self.command, self.height_map)[:, :2]
        obs = foothold_observations(self.state, self.command, self.base, self.height_map,
                                    self.config, [self.leg])[0]
        return obs.astype(np.float32), {"leg": self.leg, "gait": name}

    def _scenario(self, rng: np.random.Generator, gait: Gait) -> FootstepState:
        """A robot pose whose leg ``self.leg`` is about to be placed; near an edge mostly."""
        yaw = float(rng.uniform(-0.15, 0.15))
        period = 1.0 / self.command[4]
        # The leg is in its swing, somewhere between lift-off and touchdown.
        progress = rng.uniform(0.0, 0.7)
        phase = (gait.offsets[self.leg] - (1 - progress) * (1 - gait.duty_factor)) % 1.0
        velocity = np.array([self.command[0] + rng.normal(0, 0.05), rng.normal(0, 0.05), 0.0])
        base_xy = self._base_xy(rng, yaw, gait)
        ground = float(self.terrain.height_at(base_xy))
        robot = RobotState(np.array([base_xy[0], base_xy[1], ground + gait.base_height_m]),
                           quat_from_yaw(yaw), velocity, np.zeros(3), NOMINAL_JOINT_POS.copy(),
                           np.zeros(NUM_JOINTS))
        return FootstepState(robot, yaw, np.zeros((NUM_LEGS, 3)), gait, phase, period, 0.03,
                             gait.base_height_m)

    def _base_xy(self, rng: np.random.Generator, yaw: float, gait: Gait) -> np.ndarray:
        pallets = self.terrain.pallets
        if rng.random() < self.config.near_edge_fraction:
            pallet = pallets[int(rng.integers(len(pallets)))]
            corners = pallet.corners()
            a = int(rng.integers(4))
            edge_point = corners[a] + rng.uniform() * (corners[(a + 1) % 4] - corners[a])
            # Put the leg's nominal foothold within 0.25 m of that edge point.
            hip = rot2d(np.array(yaw)) @ nominal_foot_xy(gait)[self.leg]
            return edge_point - hip + rng.uniform(-0.25, 0.25, 2)
        return np.array([rng.uniform(0.0, self.terrain.goal_x), rng.uniform(-0.3, 0.3)])

    def _sense(self) -> HeightMap:
        base = self.state.robot.base_pos[:2]
        return HeightMap(self._sensor.measure(self.terrain, base, self.state.yaw), base,
                         self.state.yaw)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        action = np.asarray(action, dtype=float).reshape(1, 2)
        foothold = apply_correction(self.base[[self.leg]], action, self.state.yaw,
                                    self.config)[0]
        terms = self.reward_terms(foothold, action[0])
        reward = float(sum(terms.values()))
        obs = np.zeros(self.layout.size, dtype=np.float32)
        return obs, reward, True, False, {f"reward_{k}": v for k, v in terms.items()}

    def reward_terms(self, foothold: np.ndarray, action: np.ndarray) -> dict[str, float]:
        """Reward terms of a foothold (2,) [m] reached by ``action`` (2,)."""
        c = self.config
        clearance = float(self.terrain.edge_distance(foothold))
        angles = np.linspace(0, 2 * np.pi, 8, endpoint=False)
        disk = foothold + c.foot_disk_m * np.stack([np.cos(angles), np.sin(angles)], -1)
        heights = self.terrain.height_at(np.vstack([foothold, disk]))
        flat = heights.max() - heights.min() <= c.flatness_tol_m
        candidates = np.tile(foothold, (NUM_LEGS, 1, 1))  # (4, 1, 2), the reach mask's shape
        reachable = bool(
            self._heuristic.reachable(self.state, self.command)(candidates)[self.leg, 0])
        return {
            "clearance": min(clearance, c.clearance_full_m) / c.clearance_full_m,
            "flat": 0.0 if flat else -c.flat_penalty,
            "reach": 0.0 if reachable else -c.reach_penalty,
            "correction": -c.correction_cost * float(np.sum(np.square(action))),
        }

