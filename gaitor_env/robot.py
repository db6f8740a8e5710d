"""The ANYmal C model, built for MuJoCo and for pinocchio from the one URDF of `example-robot-data`.

Both builders start from :func:`urdf_path`, so the two models cannot drift apart; the tests
compare their mass, joint order and foot positions. The foot point of the project is the centre
of the URDF's foot collision sphere (``FOOT_POINTS``): a site in MuJoCo, a frame in pinocchio.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib.metadata
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from gaitor_env import constants as C

if TYPE_CHECKING:
    import pinocchio as pin

# Collision bits: robot geoms collide with the terrain and never with each other.
ROBOT_CONTYPE, ROBOT_CONAFFINITY = 2, 1
TERRAIN_CONTYPE, TERRAIN_CONAFFINITY = 1, 2


@dataclasses.dataclass(frozen=True)
class UrdfFacts:
    """What the project reads from the URDF besides what the physics engines import themselves."""

    foot_offset_m: np.ndarray  # (3,) [m], sphere centre in the foot link frame
    foot_radius_m: float  # [m]
    effort_limit_nm: np.ndarray  # (12,) [N·m], JOINT_NAMES order
    velocity_limit_radps: np.ndarray  # (12,) [rad/s]
    lower_limit_rad: np.ndarray  # (12,) [rad]
    upper_limit_rad: np.ndarray  # (12,) [rad]


def urdf_path() -> Path:
    """Locate the ANYmal C URDF inside the installed `example-robot-data` distribution.

    Raises:
        FileNotFoundError: if the distribution is not installed or lacks the file.
    """
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as err:
        raise FileNotFoundError(
            "the ANYmal C model comes from the 'example-robot-data' package, which is not "
            "installed; run `pip install example-robot-data`"
        ) from err
    path = Path(dist.locate_file(C.URDF_RELATIVE_PATH))
    if not path.is_file():
        raise FileNotFoundError(
            f"example-robot-data {dist.version} is installed but has no {C.URDF_RELATIVE_PATH} "
            f"(looked at {path})"
        )
    return path


@functools.cache
def urdf_facts(path: Path | None = None) -> UrdfFacts:
    """Read the foot contact sphere and the joint limits from the URDF."""
    root = ET.parse(path or urdf_path()).getroot()
    foot = root.find(f"link[@name='{C.FOOT_LINKS[0]}']")
    sphere = next(
        col for col in foot.findall("collision") if col.find("geometry/sphere") is not None
    )
    offset = np.array([float(v) for v in sphere.find("origin").get("xyz").split()])
    radius = float(sphere.find("geometry/sphere").get("radius"))
    limits = {j.get("name"): j.find("limit") for j in root.findall("joint")}

    def column(attr: str) -> np.ndarray:
        return np.array([float(limits[name].get(attr)) for name in C.JOINT_NAMES])

    return UrdfFacts(
        foot_offset_m=offset,
        foot_radius_m=radius,
        effort_limit_nm=column("effort"),
        velocity_limit_radps=column("velocity"),
        lower_limit_rad=column("lower"),
        upper_limit_rad=column("upper"),
    )


def build_robot_spec(
    *,
    physics_dt_s: float,
    kp_nm_per_rad: float,
    kd_nms_per_rad: float,
    torque_limit_nm: float | None = None,
) -> mujoco.MjSpec:
    """MuJoCo spec of ANYmal C with a free base, PD torque actuators and foot contact sensors.

    Each actuator computes ``tau = ctrl - kp*q - kd*qd`` at every physics step and MuJoCo clips
    it to the drive limit; the env writes ``ctrl = kp*q_des + kd*qd_des + tau_ff`` once per
    control tick, so the impedance law runs at the physics rate inside ``mj_step``.

    Args:
        physics_dt_s: physics time step [s].
        kp_nm_per_rad: joint stiffness of the drives' PD law.
        kd_nms_per_rad: joint damping of the drives' PD law.
        torque_limit_nm: drive limit; ``None`` takes the URDF's effort limit.
    """
    facts = urdf_facts()
    spec = mujoco.MjSpec.from_file(str(urdf_path()))
    # As shipped the URDF does not compile: camera links have unbalanced inertias, links without
    # an <inertial> would get geom-derived masses, and dozens of fixed links only add bodies.
    spec.compiler.balanceinertia = True
    spec.compiler.boundinertia = 1e-6
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.compiler.fusestatic = True
    spec.compiler.discardvisual = True
    spec.option.timestep = physics_dt_s
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST

    spec.body(C.BASE_LINK).add_freejoint(name=C.FREE_JOINT)
    for geom in spec.geoms:
        geom.contype, geom.conaffinity = ROBOT_CONTYPE, ROBOT_CONAFFINITY
    _name_feet(spec, facts)

    limits = facts.effort_limit_nm if torque_limit_nm is None else np.full(12, torque_limit_nm)
    for name, limit in zip(C.JOINT_NAMES, limits, strict=True):
        act = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        act.gainprm[0] = 1.0
        act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        act.biasprm[:3] = [0.0, -kp_nm_per_rad, -kd_nms_per_rad]
        act.forcelimited = True
        act.forcerange = [-limit, limit]
    return spec


def _name_feet(spec: mujoco.MjSpec, facts: UrdfFacts) -> None:
    """Name the foot spheres, put a site at their centres and a net-force sensor on each."""
    for link, geom_name, site_name in zip(C.FOOT_LINKS, C.FOOT_GEOMS, C.FOOT_POINTS, strict=True):
        body = spec.body(link)
        sphere = next(g for g in body.geoms if g.type == mujoco.mjtGeom.mjGEOM_SPHERE)
        sphere.name = geom_name
        body.add_site(name=site_name, pos=facts.foot_offset_m.tolist())
        sensor = spec.add_sensor(
            name=geom_name, type=mujoco.mjtSensor.mjSENS_CONTACT,
            objtype=mujoco.mjtObj.mjOBJ_GEOM, objname=geom_name,
        )
        # data = found | force, reduce = net force, one slot: (found, fx, fy, fz) per foot.
        sensor.intprm[:3] = [3, 3, 1]


def build_pinocchio_model() -> tuple[pin.Model, tuple[int, ...]]:
    """Pinocchio model with a free-flyer root and one frame per foot point.

    Returns:
        (model, foot_frame_ids): the ``pinocchio.Model`` and the frame ids (4 ints) of FOOT_POINTS.
    """
    import pinocchio as pin

    facts = urdf_facts()
    model = pin.buildModelFromUrdf(str(urdf_path()), pin.JointModelFreeFlyer())
    names = list(model.names)[2:]
    if tuple(names) != C.JOINT_NAMES:
        raise RuntimeError(f"pinocchio joint order {names} differs from {C.JOINT_NAMES}")
    ids = []
    for link, point in zip(C.FOOT_LINKS, C.FOOT_POINTS, strict=True):
        foot = model.frames[model.getFrameId(link)]
        placement = foot.placement * pin.SE3(np.eye(3), facts.foot_offset_m)
        frame = pin.Frame(point, foot.parentJoint, model.getFrameId(link), placement,
                          pin.FrameType.OP_FRAME)
        ids.append(model.addFrame(frame, False))
    return model, tuple(ids)
