"""The MuJoCo world of ``GaitorPallet-v0``: the robot (walker) plus a pallet course (arena).

:class:`Scene` is the only object that reads or writes ``MjModel``/``MjData``; the env asks it
for named arrays. Changing the course recompiles the model from a cached robot spec (about a
millisecond), so every episode simulates exactly the boxes of its :class:`TerrainSpec`.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from gaitor_env import constants as C
from gaitor_env.action import DriveCommand
from gaitor_env.robot import TERRAIN_CONAFFINITY, TERRAIN_CONTYPE, build_robot_spec, urdf_facts
from gaitor_env.state import MujocoLayout, RobotState
from gaitor_env.terrain import TerrainSpec

FLOOR_GEOM = "floor"
HOLD_GAINS = (300.0, 8.0)  # (kp [N·m/rad], kd [N·m·s/rad]) that settle the start pose
PALLET_RGBA = (0.72, 0.55, 0.33, 1.0)
MIN_BASE_MASS_KG = 10.0  # the lightest base a negative added_base_mass_kg may leave


def pallet_geom_name(index: int) -> str:
    return f"pallet_{index}"


class Scene:
    """Robot and terrain in MuJoCo, stepped by control ticks of joint impedance commands."""

    def __init__(self, config, terrain: TerrainSpec):
        self.config = config
        self.facts = urdf_facts()
        limit = config.torque_limit_nm
        self.torque_limits = (self.facts.effort_limit_nm.copy() if limit is None
                              else np.full(C.NUM_JOINTS, float(limit)))  # (12,) [N·m]
        self._robot_spec = self._robot(config)
        self._kp = config.kp_nm_per_rad
        self._kd = config.kd_nms_per_rad
        self._drive_command = DriveCommand(self._kp, self._kd)
        self._rot = np.empty((3, 3))  # scratch: the base rotation of the latest state
        self._rot_flat, self._rot_T = self._rot.reshape(9), self._rot.T
        self.set_terrain(terrain)

    # --- pickling ------------------------------------------------------------------------

    def __getstate__(self) -> dict:
        """What rebuilds this scene: the config and course (the MjSpec is not picklable and is
        rebuilt from them), the whole MjData (state, warm starts, warning counters and the
        quantities derived at the last physics step, which the next tick reads) and the
        Python-side state kept between ticks."""
        state = {"config": self.config, "terrain": self.terrain, "data": self.data,
                 "gains": (self._kp, self._kd), "warnings": self._warnings,
                 "prev_feet": self._prev_feet}
        if hasattr(self, "stance_torque"):
            state["stance_torque"] = self.stance_torque
        return state

    def __setstate__(self, state: dict) -> None:
        """Recompile the model of ``state``'s config and course and copy its MjData in."""
        self.__init__(state["config"], state["terrain"])
        self._set_gains(*state["gains"])
        mujoco.mj_copyData(self.data, self.model, state["data"])
        self._warnings, self._prev_feet = state["warnings"], state["prev_feet"]
        if "stance_torque" in state:
            self.stance_torque = state["stance_torque"]

    def _robot(self, config) -> mujoco.MjSpec:
        spec = build_robot_spec(physics_dt_s=config.physics_dt_s,
                                kp_nm_per_rad=config.kp_nm_per_rad,
                                kd_nms_per_rad=config.kd_nms_per_rad,
                                torque_limit_nm=config.torque_limit_nm)
        added = config.added_base_mass_kg
        if added > 0:  # a point payload at the base's origin
            payload = spec.body(C.BASE_LINK).add_body(name="payload")
            payload.mass = added
            payload.inertia = [1e-3, 1e-3, 1e-3]
            payload.explicitinertial = True
        elif added < 0:  # a lighter base: every fused part's mass and inertia scaled alike
            parts = _fused_parts(spec.body(C.BASE_LINK))
            mass = sum(part.mass for part in parts)
            if mass + added < MIN_BASE_MASS_KG:
                raise ValueError(f"added_base_mass_kg {added:g} leaves the base "
                                 f"{mass + added:.1f} kg; at least {MIN_BASE_MASS_KG:g} kg")
            scale = (mass + added) / mass
            for part in parts:
                part.mass *= scale
                part.inertia = scale * part.inertia
                part.fullinertia = scale * part.fullinertia
        spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
        spec.worldbody.add_light(pos=[0, 0, 6], dir=[0.2, 0.1, -1],
                                 type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
        return spec

    # --- building -------------------------------------------------------------------------

    def set_terrain(self, terrain: TerrainSpec) -> None:
        """Rebuild the model with ``terrain``'s floor friction and pallet boxes."""
        spec = self._robot_spec.copy()
        friction = [terrain.friction, 0.005, 0.0001]
        world = spec.worldbody
        world.add_geom(name=FLOOR_GEOM, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05],
                       friction=friction, priority=1, rgba=[0.55, 0.6, 0.65, 1],
                       contype=TERRAIN_CONTYPE, conaffinity=TERRAIN_CONAFFINITY)
        for i, p in enumerate(terrain.pallets):
            world.add_geom(
                name=pallet_geom_name(i), type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[p.size[0] / 2, p.size[1] / 2, p.height / 2],
                pos=[p.center[0], p.center[1], p.height / 2],
                quat=[np.cos(p.yaw / 2), 0, 0, np.sin(p.yaw / 2)],
                friction=friction, priority=1, rgba=list(PALLET_RGBA),
                contype=TERRAIN_CONTYPE, conaffinity=TERRAIN_CONAFFINITY)
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self.layout = MujocoLayout.of(self.model)
        drives = np.arange(C.NUM_JOINTS)
        if self.model.nu != C.NUM_JOINTS or not (self.layout.actuators == drives).all():
            raise RuntimeError("the robot's 12 drives must be the model's actuators 0-11")
        self._saturation = self.torque_limits - 1e-9
        self.terrain = terrain
        self._index_geoms()
        self._view_data()
        self._warnings = 0
        self._prev_feet = self.foot_positions()

    def _index_geoms(self) -> None:
        m = self.model
        fall_bodies = {m.body(C.BASE_LINK).id} | {m.body(b).id for b in C.THIGH_BODIES}
        shank_bodies = {m.body(b).id for b in C.SHANK_BODIES}
        feet = {m.geom(g).id for g in C.FOOT_GEOMS}
        body = m.geom_bodyid
        self._fall_geom = np.array([body[g] in fall_bodies for g in range(m.ngeom)])
        self._shank_geom = np.array([body[g] in shank_bodies and g not in feet
                                     for g in range(m.ngeom)])
        adr = self.layout.foot_sensor_adr
        self._force_index = adr[:, None] + np.arange(1, 4)  # (4, 3) into sensordata
        self._found_index = adr
        self._fall_list = self._fall_geom.tolist()
        self._shank_list = self._shank_geom.tolist()

    def _view_data(self) -> None:
        """Views into this MjData (rebuilt with it) and per-tick scratch, for the hot path."""
        d = self.data
        self._qpos, self._qvel, self._ctrl = d.qpos, d.qvel, d.ctrl
        layout = self.layout  # free joint, then the joints in JOINT_NAMES order
        self._qpos_order = np.r_[layout.free_qpos:layout.free_qpos + 7, layout.joint_qpos]
        self._qvel_order = np.r_[layout.free_qvel:layout.free_qvel + 6, layout.joint_qvel]
        self._actuator_force = d.actuator_force
        self._warning_count = d.warning.number  # (mjNWARNING,) live counters
        self._sites_flat = d.site_xpos.reshape(-1)
        self._foot_flat = (3 * self.layout.foot_sites[:, None] + np.arange(3)).reshape(-1)
        self._base_xmat = d.xmat[self.layout.base_body].reshape(3, 3)
        adr = self.layout.foot_sensor_adr
        self._force_view = self._found_view = self._sensor_z = None  # scattered: use the index
        if (adr == adr[0] + 4 * np.arange(C.NUM_LEGS)).all():
            slots = d.sensordata[adr[0]:adr[0] + 4 * C.NUM_LEGS].reshape(C.NUM_LEGS, 4)
            self._force_view = slots[:, 1:]  # (4, 3) minus the feet's contact forces [N]
            self._found_view = slots[:, 0]  # (4,) number of contacts of each foot sphere
            self._sensor_z = slots[:, 3]  # (4,) minus the normal forces [N]
        self._contact_limit = np.array(-self.config.contact_force_threshold_n)
        self._int8 = np.dtype(np.int8)
        self._base_tiled = np.tile(np.arange(layout.free_qpos, layout.free_qpos + 3), C.NUM_LEGS)
        self._peaks = np.zeros((self.config.substeps, C.NUM_JOINTS))  # |torque| per substep
        self._peak_rows = list(self._peaks)
        self._peaks_flat = self._peaks.reshape(-1)
        self._saturation_min = float(self._saturation.min())

    # --- state ----------------------------------------------------------------------------

    def place(self, state: RobotState) -> None:
        """Reset the simulation to ``state`` (time and warm starts cleared)."""
        mujoco.mj_resetData(self.model, self.data)
        self.layout.write(state, self.data.qpos, self.data.qvel)
        mujoco.mj_forward(self.model, self.data)
        self._warnings = 0
        self._prev_feet = self.foot_positions()

    def state(self) -> RobotState:
        return RobotState(*self.state_arrays())

    def state_arrays(self) -> tuple[np.ndarray, ...]:
        """The fields of :meth:`state` as fresh arrays, in RobotState's order, without the
        RobotState: (base_pos (3,), base_quat (4,), base_lin_vel (3,), base_ang_vel (3,),
        joint_pos (12,), joint_vel (12,)), same values as :meth:`MujocoLayout.state`."""
        q, v = self._qpos[self._qpos_order], self._qvel[self._qvel_order]  # fresh copies
        quat = q[3:7]
        mujoco.mju_quat2Mat(self._rot_flat, quat)  # as quat_to_matrix does it
        return q[:3], quat, self._rot_T.dot(v[:3]), v[3:6], q[7:], v[6:]

    def settle_stance(self) -> RobotState:
        """Nominal stance settled on flat ground at the origin, facing +x.

        The feet start just touching the floor, and the drives hold the nominal joints with
        a feed-forward that carries a quarter of the weight on each foot.
        """
        facts, m, d = self.facts, self.model, self.data
        stance = RobotState(np.array([0.0, 0.0, 1.0]), np.array([1.0, 0, 0, 0]), np.zeros(3),
                            np.zeros(3), C.NOMINAL_JOINT_POS.copy(), np.zeros(C.NUM_JOINTS))
        self.place(stance)
        lowest = self.foot_positions()[:, 2].min() - facts.foot_radius_m
        stance = RobotState(np.array([0.0, 0.0, 1.0 - lowest]), *[getattr(stance, k) for k in (
            "base_quat", "base_lin_vel", "base_ang_vel", "joint_pos", "joint_vel")])
        self.place(stance)
        weight = np.array([0.0, 0.0, m.body_subtreemass[self.layout.base_body] * C.GRAVITY_MPS2])
        jac = np.zeros((3, m.nv))
        tau = d.qfrc_bias[self.layout.joint_qvel].copy()
        for site in self.layout.foot_sites:
            mujoco.mj_jacSite(m, d, jac, None, int(site))
            tau -= jac[:, self.layout.joint_qvel].T @ (weight / C.NUM_LEGS)
        self.stance_torque = tau  # (12,) [N·m] feed-forward that holds the stance
        self.hold(C.NOMINAL_JOINT_POS, self.config.settle_seconds)
        return self.state()

    def hold(self, joint_pos: np.ndarray, seconds: float) -> None:
        """Hold ``joint_pos`` (12,) for ``seconds`` with the stance feed-forward.

        Holding uses :data:`HOLD_GAINS`, whatever gains the env's controller will get, so the
        start pose never depends on them.
        """
        zeros = np.zeros(C.NUM_JOINTS)
        self._set_gains(*HOLD_GAINS)
        try:
            for _ in range(int(round(seconds / self.config.control_dt_s))):
                self.apply(joint_pos, zeros, self.stance_torque)
        finally:
            self._set_gains(self.config.kp_nm_per_rad, self.config.kd_nms_per_rad)

    def _set_gains(self, kp: float, kd: float) -> None:
        self._kp, self._kd = kp, kd
        self._drive_command.set_gains(kp, kd)
        self.model.actuator_biasprm[:C.NUM_JOINTS, 1:3] = [-kp, -kd]

    # --- stepping -------------------------------------------------------------------------

    def apply(self, q_des: np.ndarray, qd_des: np.ndarray, tau_ff: np.ndarray) -> int:
        """Run one control tick of a joint impedance command (each (12,), physical units).

        Returns:
            How many joints hit the drive limit at some physics step of the tick.
        """
        # Actuators are the model's first 12, in JOINT_NAMES order (checked in set_terrain).
        self._ctrl[:C.NUM_JOINTS] = self._kp * q_des + self._kd * qd_des + tau_ff
        return self._run_tick()

    def apply_action(self, action: np.ndarray) -> int:
        """:meth:`apply` of a (36,) normalised float action (:mod:`gaitor_env.action`), decoded
        with the same arithmetic as :func:`~gaitor_env.action.decode_action`."""
        self._drive_command.set_point(action, self._ctrl)
        return self._run_tick()

    def _run_tick(self) -> int:
        """Step the physics through one tick of the set-point in ``ctrl``; count the joints
        whose torque reached the drive limit at some physics step."""
        m, d, step, force = self.model, self.data, mujoco.mj_step, self._actuator_force
        self._prev_feet = self.foot_positions()
        for row in self._peak_rows:
            step(m, d)
            row[...] = force
        flat = np.abs(self._peaks_flat, out=self._peaks_flat)
        if flat[flat.argmax()] < self._saturation_min:  # no joint near its limit (NaN: count)
            return 0
        return int(np.count_nonzero(np.maximum.reduce(self._peaks) >= self._saturation))

    def set_base_force(self, force_world: np.ndarray) -> None:
        """Apply a constant external force [N] (3,), world frame, at the base's origin."""
        self.data.xfrc_applied[self.layout.base_body, :3] = force_world
        self.data.xfrc_applied[self.layout.base_body, 3:] = 0.0

    def diverged(self) -> bool:
        """True after a NaN state or a new MuJoCo warning (MuJoCo then resets the data itself)."""
        warnings = sum(self._warning_count.tolist())
        new = warnings > self._warnings
        self._warnings = warnings
        qpos, qvel = self._qpos, self._qvel
        # A finite sum means every entry is finite; otherwise look closer (it may overflow).
        if math.isfinite(sum(qpos.tolist()) + sum(qvel.tolist())):
            return new
        return new or not (np.isfinite(qpos).all() and np.isfinite(qvel).all())

    # --- named readings -------------------------------------------------------------------

    def base_rotation(self) -> np.ndarray:
        """(3, 3) base-to-world rotation."""
        return self._base_xmat.copy()

    def foot_positions(self) -> np.ndarray:
        """(4, 3) [m] foot-sphere centres, world frame, LEGS order."""
        return self._sites_flat[self._foot_flat].reshape(C.NUM_LEGS, 3)

    def foot_velocities_xy(self) -> np.ndarray:
        """(4, 2) [m/s] horizontal foot velocities over the last tick, world frame."""
        return (self.foot_positions()[:, :2] - self._prev_feet[:, :2]) / self.config.control_dt_s

    def feet_in_base(self) -> tuple[np.ndarray, np.ndarray]:
        """(:meth:`foot_positions` (4, 3) [m], world frame, the same points relative to the base
        origin in the base frame (4, 3) [m]): ``(feet - base_pos) @ base_rotation()``."""
        flat = self._sites_flat[self._foot_flat]  # (12,)
        relative = np.subtract(flat, self._qpos[self._base_tiled]).reshape(C.NUM_LEGS, 3)
        return flat.reshape(C.NUM_LEGS, 3), relative.dot(self._base_xmat.copy())

    def foot_contact(self) -> np.ndarray:
        """(4,) int8, 1 where a foot's normal contact force exceeds the configured threshold."""
        if self._force_view is None:
            force_z = self.foot_forces()[:, 2]
            return (force_z > self.config.contact_force_threshold_n).view(np.int8)
        # -f_z > t exactly when f_z < -t: the sensor reports minus the force on the foot.
        return np.less(self._sensor_z, self._contact_limit).view(self._int8)

    def foot_speeds_xy(self, feet: np.ndarray) -> list[float]:
        """Horizontal speed [m/s] of each foot over the last tick, LEGS order, from the current
        :meth:`foot_positions` ``feet`` (4, 3): the row norms of :meth:`foot_velocities_xy`,
        with the same arithmetic in plain floats."""
        dt = self.config.control_dt_s
        speeds = []
        for (x, y, _), (x0, y0, _) in zip(feet.tolist(), self._prev_feet.tolist(), strict=True):
            vx, vy = (x - x0) / dt, (y - y0) / dt
            speeds.append(math.sqrt(vx * vx + vy * vy))
        return speeds

    def foot_forces(self) -> np.ndarray:
        """(4, 3) [N] net contact force of the terrain on each foot sphere, world frame."""
        # MuJoCo's contact sensor reports the force of the foot on the terrain.
        if self._force_view is not None:
            return -self._force_view
        return -self.data.sensordata[self._force_index]

    def joint_torques(self) -> np.ndarray:
        """(12,) [N·m] drive torques applied in the last physics step."""
        return self._actuator_force.copy()

    def _contact_pairs(self) -> list[list[int]]:
        """(geom, geom) ids of the current contacts; none where every contact is one of a foot
        sphere, which neither :meth:`body_contact` nor :meth:`shank_contact` counts."""
        found = self._found_view
        # Each contact pairs the terrain with one robot geom, and the foot sensors count the
        # foot spheres' contacts: equal totals leave no other contact to look at.
        if found is not None and self.data.ncon == sum(found.tolist()):
            return []
        return self.data.contact.geom[: self.data.ncon].tolist()

    def body_contact(self) -> bool:
        """True while the base or a thigh (with its knee drive) touches the terrain."""
        fall = self._fall_list
        return any(fall[a] or fall[b] for a, b in self._contact_pairs())

    def shank_contact(self) -> int:
        """Number of contacts between the terrain and a shank or foot adapter (not the sphere)."""
        shank = self._shank_list
        return sum(1 for a, b in self._contact_pairs() if shank[a] or shank[b])

    def tracking_camera(self) -> mujoco.MjvCamera:
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        cam.trackbodyid = self.layout.base_body
        cam.distance, cam.azimuth, cam.elevation = 3.0, 135.0, -20.0
        return cam


def _fused_parts(body: mujoco.MjsBody) -> list[mujoco.MjsBody]:
    """``body`` and its descendants through joint-less links: the parts the compiler fuses
    into one rigid body."""
    parts = [body]
    for child in body.bodies:
        if not child.joints:
            parts += _fused_parts(child)
    return parts
