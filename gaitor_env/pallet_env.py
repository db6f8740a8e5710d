"""``GaitorPallet-v0``: ANYmal C walking over a course of pallets in MuJoCo."""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Literal

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from gaitor_env import constants as C
from gaitor_env.action import ACTION_DIM, checked_action
from gaitor_env.commands import COMMAND_HIGH, COMMAND_LOW, CommandSchedule, random_command
from gaitor_env.config import EnvConfig
from gaitor_env.height_map import HeightMapSensor
from gaitor_env.rendering import display_available, make_renderer
from gaitor_env.rotations import quat_from_yaw, quat_mul, quat_to_matrix, roll_pitch_yaw
from gaitor_env.scene import Scene
from gaitor_env.state import RobotState
from gaitor_env.terrain import TerrainSpec

MAX_PUSH_FORCE_N = 1e4  # per component; the robot weighs about 500 N
MAX_PUSH_SECONDS = 60.0
RenderMode = Literal["rgb_array", "human"]
"""``"rgb_array"``: offscreen frames from :meth:`GaitorPalletEnv.render`; ``"human"``: a viewer."""


class GaitorPalletEnv(gym.Env):
    """ANYmal C on a pallet course, driven by joint impedance commands at 400 Hz.

    **Action** (``Box(-1, 1, (36,))``): a joint impedance command ``q_des(12) [rad],
    qd_des(12) [rad/s], tau_ff(12) [N·m]`` in ``JOINT_NAMES`` order (LF, LH, RF, RH × HAA, HFE,
    KFE), normalised as :mod:`gaitor_env.action` documents (``encode_action`` builds it from
    physical units). Every physics step (0.5 ms, 5 per control tick) each drive applies
    ``tau = kp (q_des - q) + kd (qd_des - qd) + tau_ff`` (kp 300 N·m/rad, kd 8 N·m·s/rad by
    default) clipped at the drive limit (80 N·m); ``info["torque_clipped"]`` counts the joints
    that hit the limit during the tick.

    **Observation** (``Dict``), nothing from the future:

    ===============  ========  ==================================================
    key              shape     meaning [unit], frame
    ===============  ========  ==================================================
    base_pos         (3,)      base origin [m], world
    base_quat        (4,)      base orientation, wxyz, base to world
    base_lin_vel     (3,)      base linear velocity [m/s], base frame
    base_ang_vel     (3,)      base angular velocity [rad/s], base frame
    joint_pos        (12,)     joint angles [rad]
    joint_vel        (12,)     joint velocities [rad/s]
    joint_torque     (12,)     torques applied in the last physics step [N·m]
    foot_pos_base    (4, 3)    foot-sphere centres [m], base frame, LEGS order
    foot_force       (4, 3)    contact force of the terrain on each foot [N], world
    foot_contact     (4,)      1 where the normal force exceeds 1 N (MultiBinary)
    height_map       (41, 26)  terrain heights [m, world z] on the robot-centric
                               grid of :mod:`gaitor_env.height_map`, scanned at
                               50 Hz (the latest scan)
    height_map_pose  (3,)      x, y [m], yaw [rad], world: where that scan was
                               centred and how it was turned
    command          (5,)      vx, vy [m/s], yaw_rate [rad/s] (base frame), gait
                               label (trot 1, crawl 0, pace -1), cadence [Hz]
    time             (1,)      time since reset [s]
    ===============  ========  ==================================================

    **Reward**: ``exp(-|v_xy - v_cmd|²/σ²) + 0.5 exp(-(ω_z - ω_cmd)²/σ²) + 0.5`` (alive) minus
    ``2e-5 Σ τ²`` (effort) and ``0.5 Σ |v_foot,xy|`` over feet in contact (slip); each
    weighted term is in ``info["reward_<term>"]``.

    **Termination**: a fall (base less than 0.28 m above the terrain under it, |roll| or
    |pitch| > 0.8 rad, or base/thigh contact with the terrain; ``info["termination_reason"]``
    says which), MuJoCo divergence (NaN state or a new entry in MuJoCo's warning counters;
    ``info["diverged"]``), or success (the base crosses the course's ``goal_x``;
    ``info["success"]``). Truncation at 20 s is ``TimeLimit``'s job (registration).

    **Terrain and command**: ``terrain`` is a :class:`TerrainSpec`, its dict, a JSON path, or
    ``None`` for a random course drawn from the reset seed; ``command`` is a command dict, a
    schedule (list of dicts with ``"t"``), a :class:`CommandSchedule`, or ``None`` for a random
    trot/crawl command. Both can be overridden per episode with ``reset(options={...})``.

    **Perception**: :class:`gaitor_env.HeightMap` ``.from_observation(obs)`` answers height
    queries at world points from the latest scan, exactly where the scan was taken.

    **Start**: the nominal stance, settled on flat ground at the course's start pose, with
    small joint and yaw noise from ``np_random``.

    **Rendering**: ``"rgb_array"`` uses MuJoCo's offscreen renderer on the backend
    ``MUJOCO_GL`` names; where it is unset and there is no display, EGL, then OSMesa
    (:mod:`gaitor_env.rendering`; :attr:`render_backend` says which), or a
    :class:`~gaitor_env.rendering.RenderingUnavailable` that names ``MUJOCO_GL``. ``"human"``
    opens MuJoCo's passive viewer and is offered only where a display exists.

    **Copies**: ``pickle`` and ``copy.deepcopy`` work at any point of an episode; the copy
    rebuilds the model from the config and course, takes the whole MjData and every state the
    env keeps between steps (RNGs, command, push, latest scan), and then steps exactly as the
    original does. Renderers and viewers are not copied (the copy opens its own).

    Version history: v0, first release.
    """

    metadata = {"render_modes": ["rgb_array"] + (["human"] if display_available() else []),
                "render_fps": 50}

    def __init__(self, terrain: TerrainSpec | dict | str | None = None,
                 command: CommandSchedule | dict | list | None = None,
                 render_mode: RenderMode | None = None, config: EnvConfig | None = None,
                 **config_overrides: Any):
        config = EnvConfig() if config is None else config
        if not isinstance(config, EnvConfig):
            raise TypeError(f"config must be an EnvConfig or None, got {type(config).__name__}")
        if config_overrides:
            fields = {f.name for f in dataclasses.fields(EnvConfig)}
            unknown = set(config_overrides) - fields
            if unknown:
                raise TypeError(f"unknown GaitorPalletEnv option(s) {sorted(unknown)}; "
                                f"EnvConfig fields are {sorted(fields)}")
            config = dataclasses.replace(config, **config_overrides)
        if render_mode == "human" and not display_available():
            raise ValueError("render_mode='human' needs a display (DISPLAY is not set); use "
                             "render_mode='rgb_array' with MUJOCO_GL=egl or osmesa instead")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or "
                             f"None, got {render_mode!r}")
        self.config = config
        self.render_mode = render_mode
        self._terrain_arg = None if terrain is None else TerrainSpec.coerce(terrain)
        self._command_arg = None if command is None else CommandSchedule.coerce(command)
        self._sensor = HeightMapSensor(config.height_map)
        # Settle on flat ground first: the start pose must not depend on the course.
        self.scene = Scene(config, TerrainSpec.flat())
        self._settled = self.scene.settle_stance()
        self.action_space = self._make_action_space()
        self.observation_space = self._make_observation_space()
        self.terrain: TerrainSpec = self.scene.terrain
        self.schedule = self._command_arg or CommandSchedule.constant(random_command(
            np.random.default_rng(0)))
        self._ticks = 0  # control ticks since reset (MuJoCo's clock restarts after divergence)
        self._push_ticks, self._push_force = 0, np.zeros(3)  # an external push in progress
        self._renderer = None
        self._viewer = None
        self.render_backend: str | None = None  # the OpenGL backend of the renderer, once made
        self._reward_names = {k: f"reward_{k}" for k, _ in config.reward_weights}
        self._ones_per_leg = np.ones(C.NUM_LEGS)
        self._action_size = np.empty(ACTION_DIM)  # scratch: |action|

    def __getstate__(self) -> dict:
        """Everything but the renderer and the viewer, which hold GL contexts and windows (the
        scene pickles itself: :meth:`Scene.__getstate__`)."""
        state = self.__dict__.copy()
        state.update(_renderer=None, _viewer=None, render_backend=None)
        return state

    # --- spaces ---------------------------------------------------------------------------

    def _make_action_space(self) -> spaces.Box:
        return spaces.Box(-1.0, 1.0, (ACTION_DIM,), dtype=np.float32)

    def _make_observation_space(self) -> spaces.Dict:
        inf = np.inf

        def box(low, high, shape):
            return spaces.Box(low, high, shape, dtype=np.float64)

        return spaces.Dict({
            "base_pos": box(-inf, inf, (3,)),
            "base_quat": box(-1.0, 1.0, (4,)),
            "base_lin_vel": box(-inf, inf, (3,)),
            "base_ang_vel": box(-inf, inf, (3,)),
            # MuJoCo's joint limits are soft: a hard fall can push a joint past them.
            "joint_pos": box(-inf, inf, (12,)),
            "joint_vel": box(-inf, inf, (12,)),
            "joint_torque": spaces.Box(-self.scene.torque_limits, self.scene.torque_limits,
                                       dtype=np.float64),
            "foot_pos_base": box(-2.0, 2.0, (4, 3)),
            "foot_force": box(-inf, inf, (4, 3)),
            "foot_contact": spaces.MultiBinary(4),
            "height_map": box(-1.0, 1.0, self.config.height_map.shape),
            "height_map_pose": box(-inf, inf, (3,)),
            "command": spaces.Box(COMMAND_LOW, COMMAND_HIGH, dtype=np.float64),
            "time": box(0.0, inf, (1,)),
        })

    # --- episode --------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None,
              options: dict | None = None) -> tuple[dict, dict]:
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int)):
            raise TypeError(f"reset seed must be None or an int >= 0, got {seed!r}")
        if seed is not None and seed < 0:
            raise ValueError(f"reset seed must be None or an int >= 0, got {seed}")
        if options is not None and not isinstance(options, dict):
            raise TypeError(f"reset options must be a dict with keys 'terrain' and/or "
                            f"'command', got {type(options).__name__}")
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - {"terrain", "command"}
        if unknown:
            raise ValueError(f"unknown reset option(s) {sorted(unknown)}; allowed: "
                             "'terrain', 'command'")
        terrain = options.get("terrain")
        terrain = TerrainSpec.coerce(terrain) if terrain is not None else self._terrain_arg
        if terrain is None:
            terrain = self.config.random_course.sample(self.np_random)
        command = options.get("command")
        schedule = CommandSchedule.coerce(command) if command is not None else self._command_arg
        self.schedule = schedule or CommandSchedule.constant(random_command(self.np_random))
        if terrain != self.scene.terrain:
            self.scene.set_terrain(terrain)
            self._close_renderer()
        self.terrain = terrain
        start = self._start_state(terrain)
        self.scene.place(start)
        self.scene.hold(start.joint_pos, self.config.start_settle_seconds)
        self._ticks = 0
        self._push_ticks = 0
        self.scene.set_base_force(np.zeros(3))
        obs = self._observation()
        info = {"terrain": terrain.to_dict(), "command": self.schedule.to_list(),
                "success": False, "termination_reason": "", "diverged": False}
        return obs, info

    def _start_state(self, terrain: TerrainSpec) -> RobotState:
        rng, cfg, s = self.np_random, self.config, self._settled
        x, y, yaw = terrain.start
        yaw = yaw + rng.uniform(-cfg.yaw_noise_rad, cfg.yaw_noise_rad)
        rot = quat_to_matrix(quat_from_yaw(yaw))
        return dataclasses.replace(
            s,
            base_pos=(np.array([x, y, s.base_pos[2] + cfg.start_height_offset_m])
                      + rot @ (s.base_pos * [1, 1, 0])),
            base_quat=quat_mul(quat_from_yaw(yaw), s.base_quat),
            joint_pos=s.joint_pos + rng.normal(0.0, cfg.joint_noise_rad, C.NUM_JOINTS),
            base_lin_vel=np.zeros(3), base_ang_vel=np.zeros(3), joint_vel=np.zeros(C.NUM_JOINTS),
        )

    def push(self, force_n, seconds: float) -> None:
        """Push the base with a constant force ``force_n`` [N] ((2,) horizontal or (3,)), world
        frame, for the next ``seconds`` of steps: a disturbance for robustness tests and for
        recovery data."""
        try:
            force = np.asarray(force_n, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            force = np.full(1, np.nan)
        if force.shape not in ((2,), (3,)) or not np.isfinite(force).all() \
                or np.abs(force).max() > MAX_PUSH_FORCE_N:
            raise ValueError(f"push force must be 2 or 3 finite numbers in [-{MAX_PUSH_FORCE_N:g}, "
                             f"{MAX_PUSH_FORCE_N:g}] N, got {force_n!r}")
        if isinstance(seconds, bool) or not isinstance(seconds, (int, float)) \
                or not 0 < seconds <= MAX_PUSH_SECONDS:
            raise ValueError("push seconds must be a finite number in "
                             f"(0, {MAX_PUSH_SECONDS:g}] s, got {seconds!r}")
        self._push_force = np.pad(force, (0, 3 - len(force)))
        self._push_ticks = max(1, int(round(seconds / self.config.control_dt_s)))

    def step(self, action: np.ndarray) -> tuple[dict, float, bool, bool, dict]:
        action = self._check_action(action)
        scene = self.scene
        pushing = self._push_ticks > 0
        if pushing:
            scene.set_base_force(self._push_force)
            self._push_ticks -= 1
        clipped = scene.apply_action(action)
        if pushing and self._push_ticks == 0:
            scene.set_base_force(np.zeros(3))
        self._ticks += 1
        diverged = scene.diverged()
        obs = self._observation()
        terms = self._reward_terms(obs, scene.foot_speeds_xy(self._feet))
        reward = float(sum(terms.values()))
        x, y, z = obs["base_pos"].tolist()
        reason = "diverged" if diverged else self._fall_reason(x, y, z, *self._rpy[:2])
        success = bool(not reason and x >= self.terrain.goal_x)
        terminated = bool(reason) or (success and self.config.terminate_on_success)
        names = self._reward_names
        info = {names[k]: v for k, v in terms.items()}
        info.update(torque_clipped=clipped, success=success, termination_reason=reason,
                    diverged=diverged, shank_contact=scene.shank_contact(),
                    distance=float(x - self.terrain.start[0]))
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, False, info

    def _check_action(self, action) -> np.ndarray:
        return checked_action(action, self._action_size)

    # --- observation, reward, termination -------------------------------------------------

    def _observation(self) -> dict:
        """The observation of the current state; keeps this tick's foot positions [m] (4, 3),
        world frame, and (roll, pitch, yaw) [rad] for the reward and the termination."""
        scene, cfg = self.scene, self.config
        base_pos, base_quat, lin_vel, ang_vel, joint_pos, joint_vel = scene.state_arrays()
        self._rpy = rpy = roll_pitch_yaw(base_quat).tolist()
        if self._ticks % cfg.height_map_period_ticks == 0:
            self._scan = self._sensor.measure(self.terrain, base_pos[:2], rpy[2], self.np_random)
            self._scan_pose = np.array([base_pos[0], base_pos[1], rpy[2]])
        self._feet, feet_base = scene.feet_in_base()
        t = self._ticks * cfg.control_dt_s
        return {
            "base_pos": base_pos,
            "base_quat": base_quat,
            "base_lin_vel": lin_vel,
            "base_ang_vel": ang_vel,
            "joint_pos": joint_pos,
            "joint_vel": joint_vel,
            "joint_torque": scene.joint_torques(),
            "foot_pos_base": feet_base,
            "foot_force": scene.foot_forces(),
            "foot_contact": scene.foot_contact(),
            "height_map": self._scan.copy(),
            "height_map_pose": self._scan_pose.copy(),
            "command": self.schedule.at(t),
            "time": np.array([t]),
        }

    def _reward_terms(self, obs: dict, foot_speeds: list[float]) -> dict[str, float]:
        """Weighted reward terms of ``obs``; ``foot_speeds``: each foot's horizontal speed [m/s]
        over the tick."""
        sigma2 = self.config.reward_tracking_sigma ** 2
        vx, vy, yaw_rate, *_ = obs["command"].tolist()
        lin_x, lin_y, _ = obs["base_lin_vel"].tolist()
        lin_err = (lin_x - vx) ** 2 + (lin_y - vy) ** 2
        yaw_err = (obs["base_ang_vel"].tolist()[2] - yaw_rate) ** 2
        torque = obs["joint_torque"]
        # Contact-weighted speeds, summed by the same BLAS dot as speeds @ contact would be.
        weighted = np.array([s * c for s, c in zip(foot_speeds, obs["foot_contact"].tolist(),
                                                   strict=True)])
        raw = {
            "tracking_lin": math.exp(-lin_err / sigma2),
            "tracking_yaw": math.exp(-yaw_err / sigma2),
            "alive": 1.0,
            "effort": -float(torque.dot(torque)),
            "slip": -float(weighted.dot(self._ones_per_leg)),
        }
        return {k: w * raw[k] for k, w in self.config.reward_weights}

    def _fall_reason(self, x: float, y: float, z: float, roll: float, pitch: float) -> str:
        """Why the robot has fallen ("" if it has not), from its base position ``x, y, z`` [m],
        world frame, and its base roll and pitch [rad]."""
        if z - self.terrain.height_at_point(x, y) < self.config.min_base_height_m:
            return "base_low"
        if max(abs(roll), abs(pitch)) > self.config.max_tilt_rad:
            return "tilt"
        if self.scene.body_contact():
            return "body_contact"
        return ""

    # --- rendering ------------------------------------------------------------------------

    def render(self) -> np.ndarray | None:
        if self.render_mode == "rgb_array":
            if self._renderer is None:
                self._renderer, self.render_backend = self._make_renderer()
            self._renderer.update_scene(self.scene.data, camera=self.scene.tracking_camera())
            return self._renderer.render()
        if self.render_mode == "human":
            if self._viewer is None:
                from mujoco import viewer

                self._viewer = viewer.launch_passive(self.scene.model, self.scene.data)
            self._viewer.sync()
        return None

    def _make_renderer(self) -> tuple[object, str]:
        """An offscreen renderer of the configured size and its backend; the model's offscreen
        buffer is enlarged to fit it (it only sizes the framebuffer, nothing the physics
        reads)."""
        width, height = self.config.render_width, self.config.render_height
        buffer = self.scene.model.vis.global_
        buffer.offwidth, buffer.offheight = max(buffer.offwidth, width), \
            max(buffer.offheight, height)
        return make_renderer(self.scene.model, height, width)

    def _close_renderer(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None

    def close(self) -> None:
        self._close_renderer()

