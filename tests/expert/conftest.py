"""Fixtures of the expert's tests: the recorded whole-body QP cases of a walking expert
(tests/data/wbc_cases.npz, written by benchmarks/record_wbc_cases.py)."""

import pathlib

import numpy as np
import pytest

from expert.kinematics import Dynamics
from expert.wbc import WBCReference

CASES = pathlib.Path(__file__).parents[1] / "data" / "wbc_cases.npz"
DYN_FIELDS = list(Dynamics.__dataclass_fields__)
REF_ARRAYS = ("stance", "com_pos", "com_vel", "com_acc", "base_rot", "base_ang_vel",
              "base_ang_acc", "foot_pos", "foot_vel", "foot_acc", "joint_pos")


@pytest.fixture(scope="session")
def wbc_case_data() -> dict[str, np.ndarray]:
    """The recorded arrays: ``dyn_*`` and ``ref_*`` per case, the IK queries ``ik_*``, and
    the answers of the code before the speed work (``strict_*``, ``relaxed_*``, ``warm_*``,
    ``ik_joints``)."""
    with np.load(CASES) as npz:
        return dict(npz)


@pytest.fixture(scope="session")
def wbc_cases(wbc_case_data) -> list[tuple[Dynamics, WBCReference]]:
    """The recorded (Dynamics, WBCReference) of every case, in the file's order."""
    data = wbc_case_data
    cases = []
    for k in range(len(data["tick"])):
        cap = data["ref_max_normal_force"][k]
        mu = float(data["ref_friction_coefficient"][k])
        ref = WBCReference(**{f: data[f"ref_{f}"][k] for f in REF_ARRAYS},
                           max_normal_force=None if np.isnan(cap).all() else cap,
                           com_xy_stiff=bool(data["ref_com_xy_stiff"][k]),
                           friction_coefficient=None if np.isnan(mu) else mu)
        cases.append((Dynamics(**{f: data[f"dyn_{f}"][k] for f in DYN_FIELDS}), ref))
    return cases
