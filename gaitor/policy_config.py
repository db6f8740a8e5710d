"""The configuration of :class:`gaitor.policy.GaitorPolicy`, read by each of its parts."""

from __future__ import annotations

import dataclasses
import math
import typing
from typing import Any, Literal

from expert.base_motion import BaseMotionConfig
from expert.terrain_signal import TerrainFilterConfig
from expert.wbc import WBCConfig
from gaitor_env.config import with_finite_overrides

FootholdSource = Literal["decoded", "nominal"]
FOOTHOLD_SOURCES: tuple[str, ...] = typing.get_args(FootholdSource)
Runtime = Literal["numpy", "onnx"]  # what runs the networks (gaitor.runtime.GaitorRuntime)
RUNTIMES: tuple[str, ...] = typing.get_args(Runtime)
VelocityFrame = Literal["heading", "base"]  # the frame of the velocity integral's error
VELOCITY_FRAMES: tuple[str, ...] = typing.get_args(VelocityFrame)


@dataclasses.dataclass(frozen=True)
class GaitorPolicyConfig:
    """How Gaitor's outputs become the whole-body controller's references.

    Raises:
        ValueError: for a ``stance_threshold`` outside [0, 1], an unknown ``footholds``
            source, a negative or non-finite guard setting, a negative or non-finite
            velocity-integral setting (the leak > 0) or an unknown frame of it, a count
            below 1, an unknown ``runtime``, or an ``onnx_dir`` without ``runtime="onnx"``.
    """

    stance_threshold: float = 0.5  # contact probability above which a foot carries load
    unload_s: float = 0.04  # [s] a stance foot predicted to lift within this hands its load over
    wbc: WBCConfig = WBCConfig(dynamic_com_kd_xy=12.0)
    terrain_filter: TerrainFilterConfig = TerrainFilterConfig()
    max_qp_failures: int = 40  # infeasible QPs in a row before the controller gives up
    encoder_stages: int = 16  # ticks one evaluation of the robot encoder is spread over
    base: BaseMotionConfig = BaseMotionConfig()  # the filter of the base pitch (the expert's)
    # The next footholds (the terrain input, and the swing feet's in the base pitch):
    # "decoded", where the decoder puts each foot at the latent phase of its next touchdown
    # (the paper's "next predicted footholds"), or "nominal", the expert's Raibert rule.
    footholds: FootholdSource = "decoded"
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
    # What runs the learned part: "numpy" or "onnx" (onnxruntime, one thread; the onnx extra),
    # on the ONNX files of scripts/export_onnx.py in onnx_dir, or ("") exported at load.
    runtime: Runtime = "numpy"
    onnx_dir: str = ""
    # The expert's leaky integral of the velocity error (expert.velocity_correction), added
    # to the commanded (v_x, v_y) that the decoder, the footholds and the velocity reference
    # see; gain [1/s] 0 turns it off. Off by default: it holds the line and the speed on flat
    # ground but crossed fewer courses (docs/experiments.md#gaitor-velocity-integral); 1.0 is
    # the expert's gain.
    velocity_integral_gain: float = 0.0
    velocity_integral_leak_s: float = 10.0  # [s] time constant of the leak back to zero
    lateral_integral_leak_s: float = 10.0  # [s] the same for the v_y correction
    max_velocity_correction_mps: float = 0.2  # [m/s] bound of each component
    # "heading": the error of the measured world velocity in the yaw reference's heading (the
    # world direction the command means); "base": in the base frame, as the expert's.
    velocity_integral_frame: VelocityFrame = "heading"

    def __post_init__(self) -> None:
        if not 0.0 <= self.stance_threshold <= 1.0:  # also refuses nan
            raise ValueError(f"stance_threshold must be a finite number in [0, 1], "
                             f"got {self.stance_threshold}")
        if not 0.0 <= self.unload_s < math.inf:
            raise ValueError(f"unload_s must be a finite number >= 0 s, got {self.unload_s}")
        for name in ("max_qp_failures", "encoder_stages"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {getattr(self, name)}")
        if self.footholds not in FOOTHOLD_SOURCES:
            raise ValueError(f"footholds must be one of {FOOTHOLD_SOURCES}, "
                             f"got {self.footholds!r}")
        if not (self.riser_clearance_m >= 0 and self.riser_lookahead_m > 0):
            raise ValueError(f"riser_clearance_m must be >= 0 and riser_lookahead_m > 0, got "
                             f"{self.riser_clearance_m} and {self.riser_lookahead_m}")
        if not (self.landing_speed_mps >= 0 and self.landing_depth_m >= 0):
            raise ValueError(f"landing_speed_mps and landing_depth_m must be >= 0, got "
                             f"{self.landing_speed_mps} and {self.landing_depth_m}")
        if not (0.0 <= self.velocity_integral_gain < math.inf
                and 0.0 < self.velocity_integral_leak_s < math.inf
                and 0.0 < self.lateral_integral_leak_s < math.inf
                and 0.0 <= self.max_velocity_correction_mps < math.inf):
            raise ValueError(f"velocity_integral_gain and max_velocity_correction_mps must be "
                             f"finite numbers >= 0, velocity_integral_leak_s and "
                             f"lateral_integral_leak_s finite and > 0 s, got "
                             f"{self.velocity_integral_gain}, "
                             f"{self.max_velocity_correction_mps}, "
                             f"{self.velocity_integral_leak_s} and "
                             f"{self.lateral_integral_leak_s}")
        if self.velocity_integral_frame not in VELOCITY_FRAMES:
            raise ValueError(f"velocity_integral_frame must be one of {VELOCITY_FRAMES}, "
                             f"got {self.velocity_integral_frame!r}")
        if self.runtime not in RUNTIMES:
            raise ValueError(f"runtime must be one of {RUNTIMES}, got {self.runtime!r}")
        if self.onnx_dir and self.runtime != "onnx":
            raise ValueError(f"onnx_dir ({self.onnx_dir!r}) is read only with runtime='onnx', "
                             f"got runtime={self.runtime!r}")

    def with_overrides(self, overrides: dict[str, Any]) -> GaitorPolicyConfig:
        """A copy with ``overrides`` in place of the fields they name
        (:func:`gaitor_env.config.with_finite_overrides`); a nested config (``wbc``,
        ``terrain_filter``, ``base``) takes a dict of its own fields, e.g.
        ``{"stance_threshold": 0.6, "wbc": {"swing_weight": 10.0}}``."""
        return with_finite_overrides(self, overrides)


__all__ = ["FOOTHOLD_SOURCES", "RUNTIMES", "VELOCITY_FRAMES", "FootholdSource",
           "GaitorPolicyConfig", "Runtime", "VelocityFrame"]
