"""Names and fixed numbers of the ANYmal C model and its env, defined once for the whole project.

Every other module takes leg, joint, frame, body and site names from here; nobody else writes
those string literals. Leg order everywhere is the URDF's (and pinocchio's): LF, LH, RF, RH.
The per-gait numbers (labels, cadences, speeds) live in :mod:`gaitor_env.gaits`.
"""

from __future__ import annotations

import numpy as np

LEGS: tuple[str, ...] = ("LF", "LH", "RF", "RH")
"""Leg order used by every array with a leg axis."""

JOINT_KINDS: tuple[str, ...] = ("HAA", "HFE", "KFE")
"""Joints of one leg, hip to foot: hip abduction/adduction, hip and knee flexion/extension."""

JOINT_NAMES: tuple[str, ...] = tuple(f"{leg}_{kind}" for leg in LEGS for kind in JOINT_KINDS)
"""The 12 actuated joints in project order (URDF joint names)."""

NUM_LEGS = len(LEGS)
NUM_JOINTS = len(JOINT_NAMES)

BASE_LINK = "base"
"""URDF link (and MuJoCo body) of the floating base."""

FREE_JOINT = "root"
"""Name given to the MuJoCo free joint of the base."""

FOOT_LINKS: tuple[str, ...] = tuple(f"{leg}_FOOT" for leg in LEGS)
"""URDF foot links; the contact sphere sits in these links."""

FOOT_POINTS: tuple[str, ...] = tuple(f"{leg}_foot_center" for leg in LEGS)
"""Centre of each foot's contact sphere: a MuJoCo site and a pinocchio frame of the same name.
Whenever the project says "foot position" it means this point."""

FOOT_GEOMS: tuple[str, ...] = tuple(f"{leg}_foot" for leg in LEGS)
"""MuJoCo names of the foot contact spheres."""

THIGH_BODIES: tuple[str, ...] = tuple(f"{leg}_THIGH" for leg in LEGS)
"""MuJoCo bodies moved by HFE (after fixed links are fused); they carry the knee drive."""

SHANK_BODIES: tuple[str, ...] = tuple(f"{leg}_SHANK" for leg in LEGS)
"""MuJoCo bodies moved by KFE; they carry the shank, the foot adapter and the foot sphere."""

URDF_RELATIVE_PATH = (
    "cmeel.prefix/share/example-robot-data/robots/anymal_c_simple_description/urdf/anymal.urdf"
)
"""Where the `example-robot-data` distribution installs the ANYmal C URDF, relative to its
installation root."""

NOMINAL_JOINT_POS = np.array(
    [0.0, 0.4, -0.8,  # LF
     0.0, -0.4, 0.8,  # LH
     0.0, 0.4, -0.8,  # RF
     0.0, -0.4, 0.8],  # RH
)  # (12,) [rad], the nominal stance used by ETH's legged_gym for ANYmal C
NOMINAL_JOINT_POS.setflags(write=False)

LEG_IS_FRONT = np.array([True, False, True, False])  # (4,) per leg in LEGS order
LEG_IS_LEFT = np.array([True, True, False, False])  # (4,) per leg in LEGS order
LEG_IS_FRONT.setflags(write=False)
LEG_IS_LEFT.setflags(write=False)

ENV_ID = "GaitorPallet-v0"
"""The Gymnasium id under which importing :mod:`gaitor_env` registers the env."""

CONTROL_DT_S = 0.0025
"""Control period: 400 Hz, the paper's rate."""

PHYSICS_DT_S = 0.0005
"""Default MuJoCo time step: five physics steps per control tick."""

DEFAULT_EPISODE_SECONDS = 20.0
"""Episode length of the registered env's ``TimeLimit``."""

GRAVITY_MPS2 = 9.81
"""Magnitude of gravity, as MuJoCo's and pinocchio's defaults have it."""
