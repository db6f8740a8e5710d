"""The payload the robot carries, estimated from its own feet: the measured contact forces
against the model's weight.

Over a gait cycle the base neither rises nor falls on average, so the feet's vertical forces,
low-pass filtered, carry the robot's whole weight: their mean over ``g`` less the model's mass
is the mass the model lacks (a payload > 0, a lighter robot < 0). The whole-body controller's
dynamics know only the model's mass; :meth:`PayloadEstimator.vertical_feedforward` is the COM
acceleration [m/s^2] that makes its QP ask the feet for the weight the robot really has.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from gaitor_env.constants import CONTROL_DT_S, GRAVITY_MPS2


@dataclasses.dataclass(frozen=True)
class PayloadConfig:
    """How the payload is estimated and what of it the base's feed-forward uses."""

    enabled: bool = False  # the feed-forward walked worse with a payload on the validation
    # courses (docs/experiments.md#speed-schedule): the estimate alone is kept
    time_constant_s: float = 1.0  # low-pass of the feet's total vertical force
    deadband_kg: float = 2.0  # estimates this small are the gait's ripple: no feed-forward
    max_payload_kg: float = 20.0  # the estimate is clipped to +- this

    def __post_init__(self) -> None:
        for name in ("time_constant_s", "max_payload_kg"):
            value = getattr(self, name)
            if not value > 0:
                raise ValueError(f"PayloadConfig.{name} must be > 0, got {value!r}")
        if not 0 <= self.deadband_kg < self.max_payload_kg:
            raise ValueError(f"PayloadConfig.deadband_kg must be in [0, max_payload_kg), got "
                             f"{self.deadband_kg!r}")


class PayloadEstimator:
    """Low-passed total vertical foot force against the model's weight; :meth:`reset` at
    every episode start.

    Args:
        config: the estimate's filter and limits.
        model_mass_kg: [kg] total mass of the controller's model.
        dt_s: [s] control period.
    """

    def __init__(self, config: PayloadConfig, model_mass_kg: float,
                 dt_s: float = CONTROL_DT_S) -> None:
        if not model_mass_kg > 0:
            raise ValueError(f"model_mass_kg must be > 0, got {model_mass_kg!r}")
        self.config = config
        self.model_mass_kg = float(model_mass_kg)
        self._alpha = dt_s / (config.time_constant_s + dt_s)
        self.reset()

    def reset(self) -> None:
        """Start from the model's weight: no payload."""
        self._force_z = self.model_mass_kg * GRAVITY_MPS2  # [N] filtered total vertical force

    def update(self, foot_force: np.ndarray) -> None:
        """One tick of the filter on the measured (4, 3) [N] contact forces on the feet, world
        frame."""
        force = np.asarray(foot_force, dtype=float)
        if force.shape != (4, 3):
            raise ValueError(f"foot_force must be (4, 3) [N], got shape {force.shape}")
        total = float(force[:, 2].sum())
        self._force_z += self._alpha * (total - self._force_z)

    @property
    def payload_kg(self) -> float:
        """[kg] the estimated mass beyond the model's (clipped to +- max_payload_kg)."""
        limit = self.config.max_payload_kg
        return min(max(self._force_z / GRAVITY_MPS2 - self.model_mass_kg, -limit), limit)

    def vertical_feedforward(self) -> float:
        """[m/s^2] upward COM acceleration to add to the reference so the QP, which knows only
        the model's mass, loads the feet with the estimated weight less the deadband; 0 within
        the deadband or when disabled."""
        c = self.config
        payload = self.payload_kg
        if not c.enabled or abs(payload) <= c.deadband_kg:
            return 0.0
        # beyond the deadband the estimate counts from its edge: no step in the feed-forward
        beyond = payload - c.deadband_kg if payload > 0 else payload + c.deadband_kg
        return GRAVITY_MPS2 * beyond / self.model_mass_kg
