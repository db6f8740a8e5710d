"""Gaitor's next footholds: where its feet will land, the terrain input's sampling points."""

from __future__ import annotations

import numpy as np

from expert.footstep import FootstepState, nominal_footholds
from expert.gaits import Gait, nearest_gait
from gaitor.gait_clock import ContactSyncedClock
from gaitor.policy_config import FootholdSource
from gaitor.runtime import GaitorRuntime
from gaitor.tick_input import TickInput
from gaitor_env.constants import NUM_LEGS
from gaitor_env.height_map import HeightMap
from gaitor_env.rotations import rot2d


class FootholdPredictor:
    """The (4, 3) next footholds [m] (world frame) at their sensed heights plus the foot radius.

    With ``source`` "decoded" each foot is decoded at the latent phase of its next touchdown
    (:meth:`decoded_footholds`), at the history's 50 Hz (the terrain filter is slow): at the
    ticks ``tick % stride == stride // 2`` (with the default 16 encoder stages, between the
    ticks that start an encoder evaluation and refresh z_g), and at once when a foot lifts or
    lands (its next foothold is then a step further). "nominal", and the first tick of an
    episode (it has no phase yet), take the expert's Raibert rule
    (:func:`expert.footstep.nominal_footholds`) at the gait clock's phase.
    (docs/experiments.md#decoded-footholds)

    Args:
        source: "decoded" or "nominal".
        runtime: the networks and the latent phase.
        clock: the gait clock that times the touchdowns.
        stride: ticks between the decodings (the history's stride).
        foot_radius: [m] of the foot spheres.
    """

    def __init__(self, source: FootholdSource, runtime: GaitorRuntime,
                 clock: ContactSyncedClock, stride: int, foot_radius: float):
        self.source = source
        self._runtime = runtime
        self._clock = clock
        self.stride = stride
        self.foot_radius = foot_radius
        self.reset()

    def reset(self) -> None:
        """Forget the episode's decoded footholds and stance."""
        self._decoded_xy: np.ndarray | None = None  # (4, 2) [m] the last decoded footholds
        self._stance: np.ndarray | None = None  # (4,) bool the last tick's stance
        self._stance_changed = False
        # the footholds (4, 3) last given, with the xy array and height map they came from
        self._last: tuple[np.ndarray, HeightMap, np.ndarray] | None = None
        self._gait: tuple[float, Gait] | None = None  # the last label and its nearest gait

    def observe_stance(self, stance: np.ndarray) -> None:
        """The stance (4,) bool the WBC was given this tick: a change re-decodes next tick."""
        self._stance_changed = self._stance is not None and bool((stance != self._stance).any())
        self._stance = stance

    def predict(self, tick: TickInput, tick_index: int) -> np.ndarray:
        """(4, 3) [m] the next footholds for the observation ``tick``, episode tick
        ``tick_index``."""
        gait = self._nearest_gait(float(tick.command[3]))
        if self.source == "decoded" and self._runtime.phi is not None:
            stride = self.stride
            if (tick_index % stride == stride // 2 or self._decoded_xy is None
                    or self._stance_changed):
                self._decoded_xy = self.decoded_footholds(tick, gait)
            xy = self._decoded_xy
        else:
            xy = self._nominal(tick, gait)
        last = self._last
        if last is None or last[0] is not xy or last[1] is not tick.height_map:
            # the same points on the same scan have the same heights: sensed only anew
            heights = tick.height_map.height_at(xy)
            last = self._last = (xy, tick.height_map,
                                 np.column_stack([xy, heights + self.foot_radius]))
        return last[2].copy()

    def _nearest_gait(self, label: float) -> Gait:
        """:func:`expert.gaits.nearest_gait` of ``label``, kept while the label stays."""
        if self._gait is None or self._gait[0] != label:
            self._gait = (label, nearest_gait(label))
        return self._gait[1]

    def _nominal(self, tick: TickInput, gait: Gait) -> np.ndarray:
        """(4, 2) [m] the expert's nominal footholds at the clock's phase."""
        command = tick.command
        fs = FootstepState(tick.robot, tick.yaw, np.zeros((NUM_LEGS, 3)), gait, self._clock.phi,
                           1.0 / float(command[4]), self.foot_radius, gait.base_height_m)
        return nominal_footholds(fs, command.astype(float))

    def decoded_footholds(self, tick: TickInput, gait: Gait) -> np.ndarray:
        """(4, 2) [m] world frame: where Gaitor puts each foot at its next touchdown.

        The touchdown is timed by the gait clock in ``gait`` at the cadence ``tick.command[4]``;
        the foot is decoded at the latent phase of that touchdown
        (:meth:`GaitorRuntime.own_feet_at`), and the base moved on by the command (v_x, v_y,
        yaw rate) meanwhile. The decoded feet are in the base frame; its small tilt is
        neglected here.
        """
        robot, command, yaw = tick.robot, tick.command, tick.yaw
        period = 1.0 / float(command[4])
        t = gait.time_to_touchdown(self._clock.phi, period)  # (4,) [s]
        own = self._runtime.own_feet_at(self._runtime.phi + 2 * np.pi * t / period)
        # the rotations to each foot's heading at its touchdown, and to the base's now
        rot = rot2d(np.append(yaw + float(command[2]) * t, yaw))
        moved = robot.base_pos[:2] + np.outer(t, rot[-1] @ command[:2])
        return moved + (rot[:-1] @ own[:, :, None])[:, :, 0]


__all__ = ["FootholdPredictor"]
