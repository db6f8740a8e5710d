"""``GaitorPolicy``: the trained Gaitor as a closed-loop controller (paper, Sec. 3.6).

Every 400 Hz tick the planner gives the radius for the current phase and terrain latent and
overwrites z0, z1 of the robot latent with R sin(phi), R sin(phi + pi/2); the decoder, given
the operator's base heading, the continuous gait label and z_g, predicts the next states and
the performance predictor the contacts; the expert's whole-body controller tracks them and
gives the env action. The phase advances by the cadence. The terrain input comes from the
height map at the next predicted footholds through the dataset's filter: each foot decoded at
the latent phase of its next touchdown (timed by a gait clock that follows the predicted
touchdowns), so Gaitor senses the ground where it will step; the base pitch follows the
average control pitch of the support, as the expert's does
(:class:`expert.base_motion.SupportTerrain`).

The robot encoder reads the 50 Hz history of the state. By default one evaluation is spread
over sixteen ticks (``encoder_stages``; its first layer, 4960 x 256 weights read from memory
at each evaluation, is most of the learned part's cost), so it encodes at 25 Hz, every
other sample of the history: the latent's other eight dimensions lag by 37-75 ms, while z0,
z1, which carry the fast gait phase, come from the planner at every tick.
``encoder_stages=1`` encodes the whole history at every tick. The terrain encoder, on its
slowly changing input, is evaluated once per encoder evaluation, half-way through it; with
each z_g the planner's radius is tabulated round the circle and interpolated per tick. The
next footholds are decoded at the history's 50 Hz.

What the WBC gets: from the decoder the joint posture, the feet (the first 8 decoded ticks,
fitted by a parabola for velocity and acceleration), the base roll and angular velocity;
from the performance predictor which feet carry load, with the load handed over before a
predicted lift-off. Three references come from outside the decoder, because the decoded ones
drift in closed loop (measured; see the README): the horizontal base velocity is the
operator's command, the base yaw is the heading its yaw rate integrates to, and the base
height is the gait's nominal height over the loaded feet. Two guards on the swing feet come
from the height map, as the expert's swing does, because the decoded swing knows how high
the next step is but not where the riser is or how far down the ground lies (measured: see
the README): lift before travel, a swing foot stepping up that would run into the riser
ahead of it is held horizontally and lifted above the riser's top first; and land on the
sensed ground, in the last ticks before the predictor lands a swing foot its reference is
brought down to the terrain it will land on, where the feet stand or land on different
heights (:mod:`gaitor.swing_guards`).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from expert.base_motion import BaseMotionConfig, SupportTerrain
from expert.footstep import FootstepState, nominal_footholds
from expert.gaits import GaitClock, blended, nearest_gait
from expert.kinematics import RobotModel
from expert.terrain_signal import TerrainFilter, TerrainFilterConfig, control_pitch
from gaitor_env.policy import Policy, TickRecord
from expert.wbc import WBCConfig, WBCReference, WholeBodyController, unloading_caps
from expert.wbc.guarded import GuardedWBC
from gaitor.numpy_mlp import NumpyMLP, StagedMLP
from gaitor.state import STATE_SLICES, instant_features, relative_pose
from gaitor.swing_guards import RISER_M, land_on_sensed_ground, lift_before_travel
from gaitor.training import GaitorBundle, load_checkpoint
from gaitor_env.action import encode_action
from gaitor_env.constants import CONTROL_DT_S, NUM_LEGS
from gaitor_env.height_map import HeightMapCache
from gaitor_env.robot import urdf_facts
from gaitor_env.rotations import quat_to_matrix, roll_pitch_yaw, rot2d, rotation_yaw_pitch, so3_exp
from gaitor_env.state import RobotState

DEFAULT_WEIGHTS = Path(__file__).parent / "weights" / "gaitor.pt"
FOOTHOLD_SOURCES = ("decoded", "nominal")
RADIUS_TABLE = 64  # phases at which the planner's radius is evaluated for each z_g
DECODED_STEPS = 8  # decoded states (20 ms) fitted by a parabola: position, velocity, acceleration


def decoded_outputs(state_dim: int) -> np.ndarray:
    """Indices of the decoder outputs the policy reads: the whole next state, then the feet of
    the first DECODED_STEPS states (the rest of the horizon is not evaluated)."""
    feet = np.arange(state_dim)[STATE_SLICES["ee"]]
    return np.concatenate([np.arange(state_dim)]
                          + [k * state_dim + feet for k in range(DECODED_STEPS)])


def parabola_fit(steps: int) -> np.ndarray:
    """(3, steps) least-squares map from samples at ticks 1..steps ahead to the value, the
    velocity and the acceleration at tick 1 of the parabola through them: smooth derivatives
    of decoded trajectories (finite differences of single ticks amplify the decoder's noise)."""
    t = np.arange(1, steps + 1, dtype=float)
    coef = np.linalg.pinv(np.stack([np.ones_like(t), t, t ** 2], axis=1))  # (3, steps): a, b, c
    dt = CONTROL_DT_S
    at_one = np.array([[1.0, 1.0, 1.0], [0.0, 1.0 / dt, 2.0 / dt], [0.0, 0.0, 2.0 / dt ** 2]])
    return (at_one @ coef).astype(np.float32)


@dataclasses.dataclass(frozen=True)
class GaitorPolicyConfig:
    stance_threshold: float = 0.5  # contact probability above which a foot carries load
    unload_s: float = 0.04  # a stance foot predicted to lift within this hands its load over
    wbc: WBCConfig = WBCConfig(dynamic_com_kd_xy=12.0)
    terrain_filter: TerrainFilterConfig = TerrainFilterConfig()
    max_qp_failures: int = 40
    encoder_stages: int = 16  # ticks one evaluation of the robot encoder is spread over
    base: BaseMotionConfig = BaseMotionConfig()  # the filter of the base pitch (the expert's)
    # The next footholds (the terrain input, and the swing feet's in the base pitch):
    # "decoded", where the decoder puts each foot at the latent phase of its next touchdown
    # (the paper's "next predicted footholds"), or "nominal", the expert's Raibert rule.
    footholds: str = "decoded"
    # Lift before travel: a swing foot stepping up that would run into the riser ahead of it
    # is held where it is horizontally and lifted this far above the riser's top (0 turns
    # this off); "ahead" is this far on towards its next foothold.
    riser_clearance_m: float = 0.04
    riser_lookahead_m: float = 0.06
    # Land on the sensed ground: in the last ticks before the predictor lands a swing foot,
    # its reference stays under a ceiling that comes down at this speed to landing_depth_m
    # below the highest sensed terrain within its radius (0 turns this off).
    landing_speed_mps: float = 1.0
    landing_depth_m: float = 0.02

    def __post_init__(self) -> None:
        if self.footholds not in FOOTHOLD_SOURCES:
            raise ValueError(f"footholds must be one of {FOOTHOLD_SOURCES}, "
                             f"got {self.footholds!r}")
        if not (self.riser_clearance_m >= 0 and self.riser_lookahead_m > 0):
            raise ValueError(f"riser_clearance_m must be >= 0 and riser_lookahead_m > 0, got "
                             f"{self.riser_clearance_m} and {self.riser_lookahead_m}")
        if not (self.landing_speed_mps >= 0 and self.landing_depth_m >= 0):
            raise ValueError(f"landing_speed_mps and landing_depth_m must be >= 0, got "
                             f"{self.landing_speed_mps} and {self.landing_depth_m}")

    def with_overrides(self, overrides: dict) -> "GaitorPolicyConfig":
        """A copy with ``overrides`` (plain values, e.g. parsed JSON) in place of the fields
        they name; a nested config (``wbc``, ``terrain_filter``, ``base``) takes a dict of its
        own fields, e.g. ``{"stance_threshold": 0.6, "wbc": {"swing_weight": 10.0}}``."""
        return _with_overrides(self, overrides, "GaitorPolicyConfig")


def _with_overrides(config, overrides, where: str):
    if not isinstance(overrides, dict):
        raise TypeError(f"{where}: expected a dict of field overrides, "
                        f"got {type(overrides).__name__}")
    fields = {f.name for f in dataclasses.fields(config)}
    unknown = sorted(set(overrides) - fields)
    if unknown:
        raise ValueError(f"{where}: unknown field(s) {unknown}; expected some of "
                         f"{sorted(fields)}")
    changes = {}
    for name, value in overrides.items():
        current = getattr(config, name)
        if dataclasses.is_dataclass(current):
            value = _with_overrides(current, value, f"{where}.{name}")
        elif isinstance(current, tuple) and isinstance(value, list):
            value = tuple(value)
        elif isinstance(current, float) and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, type(current)):
            raise TypeError(f"{where}.{name}: expected {type(current).__name__} like "
                            f"{current!r}, got {value!r}")
        changes[name] = value
    return dataclasses.replace(config, **changes)


@dataclasses.dataclass(frozen=True)
class GaitorTick(TickRecord):
    """What Gaitor decided at one tick (the same fields the evaluation reads of the expert)."""

    phase: float  # latent phase phi [rad]
    radius: float  # planner radius R
    latent: np.ndarray  # (10,) z_r after the planner's overwrite
    contact_probability: np.ndarray  # (4,) for the next tick
    stance: np.ndarray  # (4,) bool
    footholds: np.ndarray  # (4, 3) predicted next footholds (terrain input)
    terrain_signal: np.ndarray  # (2,) X_g


class GaitorPolicy(Policy):
    """Gaitor in the loop of GaitorPallet-v0 (stable-baselines3 ``predict`` protocol)."""

    def __init__(self, bundle: GaitorBundle, config: GaitorPolicyConfig = GaitorPolicyConfig()):
        self.bundle = bundle
        self.config = config
        self.window = bundle.window
        vae = bundle.vae
        # Only the posterior mean is used at deployment.
        encoder = NumpyMLP(vae.encoder, slice(0, vae.config.latent_dim))
        self.encoder = StagedMLP(encoder, config.encoder_stages)
        self.terrain_encoder = NumpyMLP(vae.terrain_encoder)
        c = vae.config
        decoder = NumpyMLP(vae.decoder)
        self.decoder = decoder.select(decoded_outputs(c.state_dim))
        self.predictor = NumpyMLP(vae.performance_predictor)
        self.foot_decoder = decoder.select(STATE_SLICES["ee"])  # the feet of tick 1
        self._fit = parabola_fit(DECODED_STEPS)
        self.planner = NumpyMLP(bundle.planner.net)
        self.bins = bundle.planner.bins.numpy().astype(np.float32)
        phases = 2 * np.pi * np.arange(RADIUS_TABLE) / RADIUS_TABLE
        self._table_input = np.zeros((RADIUS_TABLE, 2 + vae.config.terrain_latent_dim),
                                     dtype=np.float32)  # (sin, cos, z_g) of each table phase
        self._table_input[:, 0], self._table_input[:, 1] = np.sin(phases), np.cos(phases)
        self.stats = {k: (m.astype(np.float32), s.astype(np.float32))
                      for k, (m, s) in bundle.normalizer.stats.items()}
        feet = STATE_SLICES["ee"]
        self._decoded_stats = [np.concatenate([v, np.tile(v[feet], DECODED_STEPS)])
                               for v in self.stats["decoder"]]  # of the decoder's outputs
        # of each foot's own horizontal position in the foot decoder's output
        self._foot_stats = [v[feet].reshape(NUM_LEGS, 3)[:, :2] for v in self.stats["decoder"]]
        self.dims = bundle.latent_dims
        self.robot = RobotModel()
        self._guard = GuardedWBC(WholeBodyController(self.robot, config.wbc),
                                 config.max_qp_failures)
        self._maps = HeightMapCache()
        self._support = SupportTerrain(config.base, CONTROL_DT_S)
        self.foot_radius = urdf_facts().foot_radius_m
        self.last_tick: GaitorTick | None = None

    @classmethod
    def load(cls, path: str | Path | None = None, config: GaitorPolicyConfig = GaitorPolicyConfig()):
        """The policy from a checkpoint (default: the weights shipped in the package)."""
        return cls(load_checkpoint(path or DEFAULT_WEIGHTS), config)

    # --- one tick ----------------------------------------------------------------------------

    def act(self, obs: dict) -> np.ndarray:
        robot = RobotState.from_observation(obs)
        command = np.asarray(obs["command"], dtype=np.float32)
        rot = quat_to_matrix(robot.base_quat)
        instant = instant_features(obs).astype(np.float32)
        if not self._started:
            self._start(instant, robot, rot, command)
        self._push(instant, robot.base_pos, rot)
        footholds = self._footholds(obs, robot, command)
        xg = self.terrain_filter.step(control_pitch(footholds[:, 2] - self.foot_radius))
        if self._terrain is None:  # the history before the first tick repeats it (as in training)
            self._terrain = np.tile(xg.astype(np.float32), (self.window.terrain_history, 1))
        self._terrain = np.roll(self._terrain, -1, axis=0)
        self._terrain[-1] = xg
        z, z_g = self._latents()
        gait = np.float32(np.clip(command[3], -1.0, 1.0))
        self._context = np.concatenate([self._norm("command", command[:3]), [gait]])
        state, feet, contacts = self._decode(z, z_g, self._context)
        contact = contacts[0]
        q_des, qd_des, tau, failed, stance = self._whole_body(robot, rot, state, feet, contacts,
                                                              footholds, gait,
                                                              command.astype(float),
                                                              self._maps.get(obs))
        self._stance_changed = self.last_tick is not None and bool(
            (stance != self.last_tick.stance).any())
        self._sync_clock(contacts > self.config.stance_threshold, float(command[3]),
                         float(command[4]))
        self.clock.advance(float(command[4]), CONTROL_DT_S)
        self._yaw += float(command[2]) * CONTROL_DT_S
        self.phi += 2 * math.pi * float(command[4]) * CONTROL_DT_S
        self.last_tick = GaitorTick(
            phase=float(self.phi % (2 * math.pi)), radius=float(self._radius), latent=z.copy(),
            contact_probability=contact, stance=stance, footholds=footholds, terrain_signal=xg,
            planned_joint_pos=state[STATE_SLICES["q"]].astype(float),
            commanded_joint_pos=q_des, qp_failed=failed, qp_failures=self._guard.failures,
            gave_up=self._guard.gave_up)
        self._ticks += 1
        return encode_action(q_des, qd_des, tau)

    def _start(self, instant, robot: RobotState, rot, command) -> None:
        w = self.window
        length = w.lookback + 1
        # The state history: a ring of the last lookback + 1 ticks, the oldest at _oldest.
        self._instant = np.tile(instant, (length, 1))
        self._pos = np.tile(robot.base_pos, (length, 1))
        self._rot = np.tile(rot, (length, 1, 1))
        self._oldest = 0
        self._terrain = None
        self.terrain_filter = TerrainFilter(self.config.terrain_filter)
        self.clock = GaitClock(0.0)
        self.phi = None
        self._radius = 0.0
        self._ticks = 0
        self._decoded_xy = None
        self._stance_changed = False
        self._z_g = None
        self._mean = self.encoder(self._history())  # the first tick encodes at once
        self._yaw = float(roll_pitch_yaw(robot.base_quat)[2])
        self._guard.reset(robot.joint_pos)
        self._support.reset(float(self.robot.dynamics(robot).foot_pos[:, 2].mean())
                            - self.foot_radius)
        self._started = True

    def _push(self, instant, pos, rot) -> None:
        """The newest tick in place of the oldest."""
        i = self._oldest
        self._instant[i], self._pos[i], self._rot[i] = instant, pos, rot
        self._oldest = (i + 1) % len(self._pos)

    def _norm(self, key: str, value: np.ndarray) -> np.ndarray:
        mean, std = self.stats[key]
        return ((value - mean) / std).astype(np.float32)

    def _sync_clock(self, loaded: np.ndarray, label: float, cadence_hz: float) -> None:
        """Put the gait clock that times the next footholds on Gaitor's own contact schedule.

        The decoded gait runs at the latent phase, not at a clock started at zero (measured:
        the clock's trot stance agreed with the predicted one at 10-19 % of the ticks, half a
        cycle off). A leg in swing that the performance predictor has touching down in n + 1
        ticks puts the clock at its touchdown phase less n + 1 ticks of cadence; the legs that
        land within the horizon are averaged on the circle.
        """
        landing = ~loaded[0] & loaded.any(axis=0)
        if not landing.any():
            return
        ticks = np.argmax(loaded, axis=0)[landing] + 1
        offsets = np.asarray(nearest_gait(label).offsets)[landing]
        implied = 2 * np.pi * (offsets - ticks * cadence_hz * CONTROL_DT_S)
        mean = math.atan2(np.sin(implied).mean(), np.cos(implied).mean())
        self.clock.phi = (mean / (2 * np.pi)) % 1.0

    def _footholds(self, obs, robot: RobotState, command):
        """(4, 3) next footholds (``config.footholds``) at their sensed heights."""
        gait = nearest_gait(float(command[3]))
        if self.config.footholds == "decoded" and self.phi is not None:
            # Decoded at the history's 50 Hz (the terrain filter is slow), with the default
            # 16 encoder stages between the ticks that start an encoder evaluation (0) and
            # refresh z_g (8), and at once when a foot lifts or lands (its next foothold is
            # then a step further).
            stride = self.window.history_stride
            if (self._ticks % stride == stride // 2 or self._decoded_xy is None
                    or self._stance_changed):
                self._decoded_xy = self._decoded_footholds(robot, gait, command)
            xy = self._decoded_xy
        else:  # (the first tick has no phase yet)
            yaw = float(roll_pitch_yaw(robot.base_quat)[2])
            fs = FootstepState(robot, yaw, np.zeros((NUM_LEGS, 3)), gait, self.clock.phi,
                               1.0 / float(command[4]), self.foot_radius, gait.base_height_m)
            xy = nominal_footholds(fs, command.astype(float))
        heights = self._maps.get(obs).height_at(xy)
        return np.column_stack([xy, heights + self.foot_radius])

    def _decoded_footholds(self, robot: RobotState, gait, command) -> np.ndarray:
        """(4, 2) where Gaitor puts each foot at its next touchdown: the decoded foot at the
        latent phase of that touchdown (timed by the gait clock, with the planner's radius
        there and the last tick's other latents), the base moved on by the command meanwhile
        (the decoded feet are in the base frame; its small tilt is neglected here).

        Measured against the touchdowns that followed, predicted 0.1 s into each swing of a
        flat trot: 3.5 cm off (median), against 4.0 cm for the nominal rule; 0.15 s in on
        course 16: 2 cm short on average, against 5 cm long.
        """
        period = 1.0 / float(command[4])
        t = gait.time_to_touchdown(self.clock.phi, period)  # (4,) [s]
        phi = self.phi + 2 * np.pi * t / period
        radius = np.array([self._radius_at(p) for p in phi])
        x = np.tile(np.concatenate([self._mean, self._z_g, self._context]), (NUM_LEGS, 1))
        d0, d1 = self.dims
        x[:, d0], x[:, d1] = radius * np.sin(phi), radius * np.cos(phi)
        legs = np.arange(NUM_LEGS)
        mean, std = self._foot_stats
        own = self.foot_decoder(x).reshape(NUM_LEGS, NUM_LEGS, 3)[legs, legs, :2] * std + mean
        # the rotations to each foot's heading at its touchdown, and to the base's now
        yaw = float(roll_pitch_yaw(robot.base_quat)[2])
        rot = rot2d(np.append(yaw + float(command[2]) * t, yaw))
        moved = robot.base_pos[:2] + np.outer(t, rot[-1] @ command[:2])
        return moved + (rot[:-1] @ own[:, :, None])[:, :, 0]

    def _history(self) -> np.ndarray:
        """The encoder's input: the 50 Hz samples of x_k, normalised, flattened."""
        w = self.window
        rows = (self._oldest + np.arange(0, w.lookback + 1, w.history_stride)) % len(self._pos)
        old = rows[0]
        pose = relative_pose(self._pos[rows], self._rot[rows], self._pos[old], self._rot[old])
        history = np.concatenate([self._instant[rows], pose.astype(np.float32)], axis=-1)
        return self._norm("encoder", history).reshape(-1)

    def _encode(self) -> np.ndarray:
        """The posterior mean of z_r: an evaluation spread over ``encoder_stages`` ticks, the
        next one starting on the history of the tick after the last one ends."""
        if not self.encoder.busy:
            self.encoder.start(self._history())
        out = self.encoder.step()
        if out is not None:
            self._mean = out
        return self._mean

    def _refresh_terrain(self) -> None:
        """z_g from the terrain history, and the planner's radius for it at RADIUS_TABLE
        phases round the circle (one batched evaluation; :meth:`_radius_at` interpolates)."""
        self._z_g = self.terrain_encoder(self._norm("terrain", self._terrain).reshape(1, -1))[0]
        self._table_input[:, 2:] = self._z_g
        logits = self.planner(self._table_input)
        p = np.exp(logits - logits.max(axis=1, keepdims=True))
        self._radius_table = ((p / p.sum(axis=1, keepdims=True)) @ self.bins).tolist()

    def _radius_at(self, phi: float) -> float:
        """The planner's radius at the phase ``phi`` [rad], interpolated linearly in the table
        of :meth:`_refresh_terrain` (plain floats: numpy's per-call cost is most of this)."""
        x = (float(phi) / (2 * math.pi)) % 1.0 * RADIUS_TABLE
        i = int(x)
        f = x - i
        table = self._radius_table
        return (1.0 - f) * table[i % RADIUS_TABLE] + f * table[(i + 1) % RADIUS_TABLE]

    def _latents(self):
        mean = self._encode()
        # z_g (its input, the filtered control pitch, changes slowly) once per encoder
        # evaluation, half-way through it
        stages = self.config.encoder_stages
        if self._z_g is None or self._ticks % stages == stages // 2:
            self._refresh_terrain()
        z_g = self._z_g
        d0, d1 = self.dims
        if self.phi is None:  # start the phase where the encoding is
            self.phi = math.atan2(float(mean[d0]), float(mean[d1]))
        self._radius = self._radius_at(self.phi)
        z = mean.copy()
        z[d0] = self._radius * math.sin(self.phi)
        z[d1] = self._radius * math.sin(self.phi + math.pi / 2)
        return z.astype(np.float32), z_g.astype(np.float32)

    def _decode(self, z, z_g, context):
        """The decoded next state (physical units), the decoded feet (DECODED_STEPS, 4, 3) in
        the base frame from the next tick on, and the contact probabilities (M, 4) of the
        next M ticks."""
        c = self.bundle.vae.config
        mean, std = self._decoded_stats
        out = self.decoder(np.concatenate([z, z_g, context]))
        out = out * std + mean
        state, feet = out[:c.state_dim], out[c.state_dim:]
        logits = self.predictor(np.concatenate([z, context]))
        return (state, feet.reshape(DECODED_STEPS, NUM_LEGS, 3),
                1.0 / (1.0 + np.exp(-logits.reshape(c.horizon, c.contacts))))

    def _whole_body(self, robot: RobotState, rot, state, feet_base, contacts, footholds, gait,
                    command, height_map):
        """Track the decoded motion with the expert's WBC."""
        cfg, s = self.config, STATE_SLICES
        dyn = self.robot.dynamics(robot)
        loaded = contacts > cfg.stance_threshold  # (M, 4)
        stance = loaded[0]
        # Ticks until each stance foot is predicted to lift (M when not within the horizon).
        lift = np.where((~loaded).any(axis=0), np.argmax(~loaded, axis=0), len(loaded))
        caps = unloading_caps(stance, lift * CONTROL_DT_S, cfg.unload_s, cfg.wbc)
        fit = self._fit  # (3, K): value, velocity, acceleration at the next tick
        ee = feet_base.astype(float)  # (K, 4, 3) base frame
        roll = float(state[s["roll_pitch"]][0])
        yaw = self._yaw  # the heading the command's yaw rate integrates to
        # The paper's phase lead: the base pitch follows the average control pitch, as the
        # expert's does: filtered, of the stance feet where they stand and the swing feet where
        # they land (of the next footholds of all four, measured worse: the base levels while
        # the hind feet are still below a pallet, and a hind foot lands in the air).
        self._support.update(dyn.foot_pos, footholds, stance, self.foot_radius)
        base_rot = rotation_yaw_pitch(yaw, self._support.pitch) @ so3_exp(
            np.array([roll, 0.0, 0.0]))
        base_pos = robot.base_pos.copy()
        if stance.any():  # the gait's nominal height over the loaded feet (the height that
            # puts them where the decoder has them drifts: measured worse), blended between
            # the gaits so that it does not jump as g passes between them
            base_pos[2] = float(np.mean(dyn.foot_pos[stance, 2]) - self.foot_radius
                                + blended(float(gait), "base_height_m"))
        lin = rot @ state[s["c_dot"]][:3].astype(float)
        # The horizontal base velocity the operator asked for (the decoded one echoes the
        # robot's own drift: measured worse).
        lin[:2] = rotation_yaw_pitch(yaw, 0.0)[:2, :2] @ command[:2]
        ticks = np.arange(len(ee))[:, None, None]  # the base moves on with the command
        feet = base_pos + np.einsum("ij,ktj->kti", base_rot, ee) + lin * CONTROL_DT_S * ticks
        foot_pos, foot_vel, foot_acc = np.einsum("dk,kfi->dfi", fit, feet)
        r = self.foot_radius
        ground = height_map.height_at(dyn.foot_pos[:, :2])  # (4,) under the feet
        held = np.zeros(NUM_LEGS, dtype=bool)
        if cfg.riser_clearance_m > 0:
            held = lift_before_travel(height_map, dyn.foot_pos, ground, ~stance, footholds,
                                      foot_pos, foot_vel, foot_acc, radius=r,
                                      clearance=cfg.riser_clearance_m,
                                      lookahead=cfg.riser_lookahead_m)
        if cfg.landing_speed_mps > 0 and np.ptp(
                np.concatenate([ground, footholds[:, 2] - r])) > RISER_M:
            # (only where the feet stand or land on different heights: on level ground the
            # decoded landing is the data's own, and the guard cost the gait transition falls)
            land_on_sensed_ground(height_map, loaded, ~stance & ~held, foot_pos, foot_vel,
                                  foot_acc, radius=r, speed=cfg.landing_speed_mps,
                                  depth=cfg.landing_depth_m)
        com_offset = dyn.com - robot.base_pos
        ref = WBCReference(
            stance=stance, com_pos=base_pos + com_offset, com_vel=lin, com_acc=np.zeros(3),
            base_rot=base_rot, base_ang_vel=rot @ state[s["c_dot"]][3:].astype(float),
            base_ang_acc=np.zeros(3), foot_pos=foot_pos, foot_vel=foot_vel, foot_acc=foot_acc,
            joint_pos=state[s["q"]].astype(float), max_normal_force=caps,
            com_xy_stiff=False, friction_coefficient=blended(float(gait), "friction_coefficient"))
        return (*self._guard.command(dyn, ref, robot.joint_pos), stance)


__all__ = ["DEFAULT_WEIGHTS", "GaitorPolicy", "GaitorPolicyConfig", "GaitorTick"]
