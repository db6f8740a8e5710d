"""Base motion: where the centre of mass and the base orientation should be, tick by tick.

- Velocity: the commanded base heading, ramped in at the start. The crawl integrates it into a
  position reference that never leads the robot by more than a few centimetres; the dynamic
  gaits (trot, pace) regulate velocity only, by foot placement, and their horizontal position
  reference is the measured one.
- Height: the gait's base height above the terrain under the footholds (stance feet where
  they stand, swing feet where they will land), filtered.
- Pitch: the control pitch, front minus hind foothold heights over their distance, filtered;
  roll stays level and yaw integrates the commanded yaw rate.
- Crawl: the centre of mass is kept inside the support triangle of the three feet that stay
  down during each swing (shrunk by a margin), and moves to the next triangle while all four
  feet are down (critically damped filter toward the next triangle).
- Pace: on one lateral pair the robot is an inverted pendulum beside its support line, so the
  centre of mass follows the periodic orbit of the linear inverted pendulum (LIPM): it
  crosses the centre line when the pairs switch, sways toward each support side and back
  (:func:`pace_sway`). A quintic pre-sway during the start delay launches the orbit.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from expert.gaits import Gait
from expert.swing import quintic_to
from gaitor_env.constants import CONTROL_DT_S, GRAVITY_MPS2, LEG_IS_FRONT, LEG_IS_LEFT, NUM_LEGS
from gaitor_env.rotations import rotation_yaw_pitch


@dataclasses.dataclass(frozen=True)
class BaseMotionConfig:
    command_ramp_s: float = 0.6  # the commanded velocity ramps in over this time
    max_lead_m: float = 0.03  # the crawl's position reference stays this close to the robot
    max_yaw_lead_rad: float = 0.1
    height_time_constant_s: float = 0.12
    pitch_time_constant_s: float = 0.15
    hip_x_m: float = 0.36  # |x| of the hips in the base frame
    # A hip stays at most this far above its foot centre: about the nominal posture, so a leg
    # stepping down is never stretched (the feet also sit off the hips horizontally) ...
    max_hip_height_m: float = 0.50
    min_hip_height_m: float = 0.34  # ... and at least this far (knee room)
    support_margin_m: float = 0.06  # crawl: COM this far inside the support triangle
    crawl_filter_period_s: float = 0.25  # natural period of the crawl COM-shift filter


def pace_sway(tau: float, swing_s: float, half_width_m: float, com_height_m: float,
              left_support: bool) -> tuple[float, float, float]:
    """Lateral COM offset [m], velocity, acceleration on the periodic LIPM orbit.

    The support line of the stance pair lies ``half_width_m`` to the side (+y for the left
    pair); ``tau`` [s] is the time since the pairs switched. The orbit starts and ends on the
    centre line, with the speed that makes it periodic, (d / Tc) tanh(T / 2 Tc).
    """
    tc = math.sqrt(com_height_m / GRAVITY_MPS2)
    d = half_width_m if left_support else -half_width_m
    v0 = d / tc * math.tanh(swing_s / (2 * tc))
    ch, sh = math.cosh(tau / tc), math.sinh(tau / tc)
    y = d * (1 - ch) + tc * v0 * sh
    return y, -d / tc * sh + v0 * ch, (y - d) / tc ** 2


@dataclasses.dataclass(frozen=True)
class BaseReference:
    com_pos: np.ndarray  # (3,) [m] world
    com_vel: np.ndarray  # (3,) [m/s]
    com_acc: np.ndarray  # (3,) [m/s^2]
    rot: np.ndarray  # (3, 3) base to world
    ang_vel: np.ndarray  # (3,) [rad/s] world
    base_pos: np.ndarray  # (3,) [m] world, the base origin that goes with com_pos
    foothold_pitch: float  # [rad] front minus hind foothold heights over their distance
    sway_offset: np.ndarray  # (2,) [m] world, the pace's planned COM offset from its centre
    # line (zero for trot and crawl)
    sway_velocity: np.ndarray  # (2,) [m/s] world, the gait's planned deviation from the
    # commanded velocity (the pace's lateral orbit; zero for trot and crawl)


_LF_RF_LH_RH = tuple(int(leg) for leg in np.flatnonzero(LEG_IS_FRONT)) + tuple(
    int(leg) for leg in np.flatnonzero(~LEG_IS_FRONT))  # the front legs, then the hind legs


def foothold_pitch(footholds: np.ndarray, foot_radius_m: float) -> float:
    """[rad] nose-up angle of the line from hind to front foothold heights (paper, Fig. 3);
    ``footholds`` (4, 3) [m] (an array, or its rows as lists)."""
    rows = footholds.tolist() if isinstance(footholds, np.ndarray) else footholds
    front, front2, hind, hind2 = (rows[leg] for leg in _LF_RF_LH_RH)
    rise = (front[2] + front2[2]) / 2 - (hind[2] + hind2[2]) / 2
    gap = np.array([(front[0] + front2[0]) / 2 - (hind[0] + hind2[0]) / 2,
                    (front[1] + front2[1]) / 2 - (hind[1] + hind2[1]) / 2])
    run = math.sqrt(gap.dot(gap))  # what np.linalg.norm computes, to the bit
    return math.atan2(rise, max(run, 0.3))


class SupportTerrain:
    """Height and pitch of the base over the terrain under the feet, filtered: stance feet
    where they stand, swing feet where they will land. The expert's base motion, and Gaitor's
    base references, follow it."""

    def __init__(self, config: BaseMotionConfig = BaseMotionConfig(), dt_s: float = CONTROL_DT_S):
        self.config = config
        self.dt = dt_s
        self.terrain_z = 0.0
        self.pitch = 0.0
        # [m] base-frame x of each hip
        self._hip_x = [config.hip_x_m if front else -config.hip_x_m for front in LEG_IS_FRONT]

    def reset(self, terrain_z: float) -> None:
        self.terrain_z = terrain_z
        self.pitch = 0.0

    def update(self, feet: np.ndarray, footholds: np.ndarray, stance: np.ndarray,
               foot_radius_m: float) -> tuple[np.ndarray, float]:
        """Advance one tick; returns the support (4, 3) and its (unfiltered) control pitch."""
        rows, pitch_c = self.update_rows(feet, footholds, stance, foot_radius_m)
        return np.array(rows), pitch_c

    def update_rows(self, feet: np.ndarray, footholds: np.ndarray, stance: np.ndarray,
                    foot_radius_m: float) -> tuple[list[list[float]], float]:
        """:meth:`update`, with the support as the rows (4 lists of 3 floats) of the array."""
        c, dt = self.config, self.dt
        rows = feet.tolist()
        for leg, (down, hold) in enumerate(zip(stance.tolist(), footholds.tolist(),
                                               strict=True)):
            if not down:
                rows[leg] = hold
        terrain = (rows[0][2] + rows[1][2] + rows[2][2] + rows[3][2]) / 4 - foot_radius_m  # the
        # mean, summed in numpy's order
        self.terrain_z += dt / (c.height_time_constant_s + dt) * (terrain - self.terrain_z)
        pitch_c = foothold_pitch(rows, foot_radius_m)
        self.pitch += dt / (c.pitch_time_constant_s + dt) * (-pitch_c - self.pitch)
        return rows, pitch_c

    def base_height(self, height_m: float, support: np.ndarray) -> float:
        """The base ``height_m`` over the filtered terrain, clamped so every hip stays within
        reach of its foot (pitch included); ``support`` (4, 3) [m] (an array, or its rows)."""
        c = self.config
        rows = support.tolist() if isinstance(support, np.ndarray) else support
        # A hip at base-frame x sits x*sin(pitch) below the base origin (nose down > 0).
        sin_pitch = math.sin(self.pitch)
        upper, lower = math.inf, -math.inf
        for row, hip_x in zip(rows, self._hip_x, strict=True):
            drop = hip_x * sin_pitch
            upper = min(upper, row[2] + c.max_hip_height_m + drop)
            lower = max(lower, row[2] + c.min_hip_height_m + drop)
        height = self.terrain_z + height_m
        return float(min(max(height, lower), upper)) if lower <= upper else float(upper)


class BaseMotionPlanner:
    """Stateful reference generator; :meth:`reset` at every episode start."""

    def __init__(self, config: BaseMotionConfig = BaseMotionConfig(), dt_s: float = CONTROL_DT_S,
                 start_delay_s: float = 0.4):
        self.config = config
        self.dt = dt_s
        self._start_delay = start_delay_s
        self.support = SupportTerrain(config, dt_s)  # the base's terrain height and pitch

    def reset(self, base_pos: np.ndarray, yaw: float, terrain_z: float,
              moving: bool = False) -> None:
        """Start at ``base_pos`` (3,) [m], ``yaw`` [rad] over ``terrain_z`` [m]; the command
        ramps in over ``command_ramp_s`` unless the robot is already ``moving``."""
        self.t = self.config.command_ramp_s if moving else 0.0
        self.pos = np.array(base_pos, dtype=float)  # base-origin reference, world
        self.yaw = yaw
        self.support.reset(terrain_z)
        self._crawl_prev = None  # COM offset target of the previous swing, for blending

    def update(self, *, base_pos: np.ndarray, yaw: float, command: np.ndarray, gait: Gait,
               phase: float, period_s: float, feet: np.ndarray, footholds: np.ndarray,
               stance: np.ndarray, com_offset: np.ndarray, foot_radius_m: float,
               start_progress: float | None = None) -> BaseReference:
        """Advance one tick.

        Args:
            base_pos: (3,) measured base position; yaw: measured yaw [rad].
            command: (5,) env command. gait, phase, period_s: the gait timing.
            feet: (4, 3) measured foot centres; footholds: (4, 3) next footholds.
            stance: (4,) legs in stance now. com_offset: (3,) COM minus base origin (world).
            start_progress: fraction of the start delay gone by, None once stepping.
        """
        c, dt = self.config, self.dt
        self.t += dt
        ramp = min(1.0, self.t / c.command_ramp_s)
        cy, sy = math.cos(self.yaw), math.sin(self.yaw)
        command_vx, command_vy, command_yaw_rate = command[:3].tolist()
        vx, vy = ramp * command_vx, ramp * command_vy
        vel = np.array([cy * vx - sy * vy, sy * vx + cy * vy, 0.0])
        yaw_rate = ramp * command_yaw_rate
        lead = self.yaw + yaw_rate * dt - yaw
        self.yaw = yaw + min(max(lead, -c.max_yaw_lead_rad), c.max_yaw_lead_rad)
        if gait.name == "crawl":
            x, y = (base_pos[:2] + np.clip(self.pos[:2] + vel[:2] * dt - base_pos[:2],
                                           -c.max_lead_m, c.max_lead_m)).tolist()
        else:  # dynamic gaits regulate velocity, not position: the reference is where it is
            x, y = base_pos[:2].tolist()
        rows, pitch_c = self.support.update_rows(feet, footholds, stance, foot_radius_m)
        # a new array each tick (the last tick's reference keeps its own)
        self.pos = np.array([x, y, self.support.base_height(gait.base_height_m, rows)])
        rot = rotation_yaw_pitch(self.yaw, self.support.pitch)

        com_pos, com_vel, com_acc = self.pos + com_offset, vel, np.zeros(3)
        sway_vel, sway_pos = np.zeros(2), np.zeros(2)
        if gait.name == "pace":
            com_height = com_pos[2] - self.support.terrain_z
            y, vy, ay = self._pace_sway(gait, phase, period_s, feet, com_height, start_progress)
            lateral = np.array([-math.sin(self.yaw), math.cos(self.yaw), 0.0])
            com_pos, com_vel, com_acc = com_pos + y * lateral, com_vel + vy * lateral, ay * lateral
            sway_vel, sway_pos = vy * lateral[:2], y * lateral[:2]
        if gait.name == "crawl":
            shift, shift_vel, shift_acc = self._crawl_shift(gait, phase, period_s,
                                                            np.array(rows), com_pos)
            com_pos = com_pos + shift
            com_vel = com_vel + shift_vel
            com_acc = com_acc + shift_acc
        return BaseReference(com_pos=com_pos, com_vel=com_vel, com_acc=com_acc, rot=rot,
                             ang_vel=np.array([0.0, 0.0, yaw_rate]), base_pos=self.pos,
                             foothold_pitch=pitch_c, sway_offset=sway_pos,
                             sway_velocity=sway_vel)

    def _pace_sway(self, gait: Gait, phase: float, period_s: float, feet: np.ndarray,
                   com_height: float, start_progress: float | None):
        """Lateral COM offset, velocity, acceleration (base-lateral axis) for the pace."""
        swing = (1 - gait.duty_factor) * period_s
        # Half the distance between the left and the right feet, across the heading.
        lateral = np.array([-math.sin(self.yaw), math.cos(self.yaw)])
        side = feet[:, :2] @ lateral
        half_width = 0.5 * (side[LEG_IS_LEFT].mean() - side[~LEG_IS_LEFT].mean())
        if start_progress is not None:
            # Launch: reach the centre line with the orbit's speed toward the first support
            # pair (the pair touching down at phase 0) as the first swing starts.
            first_left = bool(np.asarray(gait.offsets)[LEG_IS_LEFT].min() == 0.0)
            _, v0, _ = pace_sway(0.0, swing, half_width, com_height, first_left)
            return tuple(float(x) for x in quintic_to(
                np.array(start_progress), 0.0, 0.0, v0, self._start_delay))
        leg_phase = gait.leg_phases(phase)
        left_support = bool(leg_phase[LEG_IS_LEFT].max() < gait.duty_factor)
        tau = float(leg_phase[LEG_IS_LEFT if left_support else ~LEG_IS_LEFT].max()) * period_s
        return pace_sway(tau, swing, half_width, com_height, left_support)

    def _crawl_shift(self, gait: Gait, phase: float, period_s: float, support: np.ndarray,
                     com: np.ndarray):
        """Horizontal COM offset (3,) with its velocity and acceleration for the crawl.

        The goal is the next swing's support triangle; while a leg is in the air the goal is
        kept inside the present triangle too. A critically damped filter turns the goal into
        a smooth reference (so it moves early whenever the geometry allows, and crosses a
        diagonal only while all four feet are down).
        """
        margin = self.config.support_margin_m
        others = lambda leg: support[np.arange(NUM_LEGS) != leg, :2]  # noqa: E731
        upcoming = int(np.argmin(gait.time_to_liftoff(phase, period_s)))
        goal = _into_triangle(com[:2], others(upcoming), margin)
        in_swing = np.flatnonzero(gait.leg_phases(phase) >= gait.duty_factor)
        if len(in_swing):
            goal = _into_triangle(goal, others(int(in_swing[0])), margin)
        if self._crawl_prev is None:
            self._crawl_prev = (np.zeros(2), np.zeros(2))
        offset, vel = self._crawl_prev
        w = 2 * math.pi / (self.config.crawl_filter_period_s)
        acc = w * w * (goal - com[:2] - offset) - 2 * w * vel
        vel = vel + acc * self.dt
        offset = offset + vel * self.dt
        self._crawl_prev = (offset, vel)
        return np.append(offset, 0.0), np.append(vel, 0.0), np.append(acc, 0.0)


def _into_triangle(point: np.ndarray, corners: np.ndarray, margin: float) -> np.ndarray:
    """The point of the triangle ``corners`` (3, 2), shrunk by ``margin``, nearest ``point``."""
    centroid = corners.mean(axis=0)
    p = point.copy()
    for _ in range(3):  # project onto each shrunk edge half-plane in turn (converges fast)
        for i in range(3):
            a, b = corners[i], corners[(i + 1) % 3]
            edge = b - a
            normal = np.array([-edge[1], edge[0]]) / np.linalg.norm(edge)
            if normal @ (centroid - a) < 0:
                normal = -normal
            depth = normal @ (p - a) - margin
            if depth < 0:
                p = p - depth * normal
    return p
