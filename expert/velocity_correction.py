"""The leaky integral of the base-velocity error that corrects the command the planners see.

Raibert stepping leaves a steady-state velocity error (friction, impacts): the integral of
that error, leaking back to zero and clipped, is added to the commanded velocity. See
docs/experiments.md#velocity-integral. The forward correction never takes the corrected
speed past ``max_speed_mps`` (nor a command above it any further): a robot slowed by a climb
winds the integral up, and the speed it would then ask for on the level is past what the
trot's steps can catch (docs/experiments.md#speed-schedule).
"""

from __future__ import annotations

import math

import numpy as np

from gaitor_env.constants import CONTROL_DT_S


class VelocityCorrection:
    """Corrects ``command[:2]`` (v_x, v_y [m/s], base frame) by a leaky, clipped integral of
    the velocity error; :meth:`reset` at every episode start.

    Args:
        gain: [1/s] integral gain on the velocity error.
        leak_s: [s] time constant with which the integral leaks back to zero.
        limit_mps: [m/s] bound of each component of the correction.
        max_speed_mps: [m/s] bound of the corrected forward speed |v_x| (a command beyond it
            is not corrected further); None: no bound.
    """

    def __init__(self, gain: float, leak_s: float, limit_mps: float,
                 max_speed_mps: float | None = None) -> None:
        if max_speed_mps is not None and not max_speed_mps > 0:
            raise ValueError(f"max_speed_mps must be > 0 or None, got {max_speed_mps!r}")
        self.gain = gain
        self.leak_s = leak_s
        self.limit_mps = limit_mps
        self.max_speed_mps = max_speed_mps
        self.reset()

    def reset(self) -> None:
        """Forget the integral."""
        self._integral = (0.0, 0.0)  # [m/s] base frame, the correction now

    @property
    def integral(self) -> np.ndarray:
        """(2,) [m/s] base frame: the correction now."""
        return np.array(self._integral)

    def corrected(self, command: np.ndarray, base_lin_vel: np.ndarray,
                  active: bool) -> np.ndarray:
        """The (5,) command with the correction added to its (v_x, v_y); unchanged (and the
        integral left alone) while not ``active``.

        Args:
            command: (5,) env command (v_x, v_y, yaw rate, gait label, cadence).
            base_lin_vel: (3,) [m/s] measured base velocity, base frame.
            active: whether the robot is stepping (the start delay is over).
        """
        if not active:
            return command
        vx, vy, yaw_rate, label, cadence = command.tolist()
        measured_vx, measured_vy = base_lin_vel.tolist()[:2]
        gain, leak, limit = self.gain, self.leak_s, self.limit_mps
        ix, iy = self._integral
        ix += CONTROL_DT_S * (gain * (vx - measured_vx) - ix / leak)
        iy += CONTROL_DT_S * (gain * (vy - measured_vy) - iy / leak)
        ix, iy = min(max(ix, -limit), limit), min(max(iy, -limit), limit)
        bound = self.max_speed_mps
        if bound is not None and abs(vx + ix) > max(bound, abs(vx)):
            # the integral stops where the speed bound binds
            ix = math.copysign(max(bound - abs(vx), 0.0), vx)
        self._integral = (ix, iy)
        return np.array([vx + ix, vy + iy, yaw_rate, label, cadence])
