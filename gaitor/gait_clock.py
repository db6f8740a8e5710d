"""The gait clock that times Gaitor's next footholds, kept on its own predicted contacts."""

from __future__ import annotations

import math

import numpy as np

from expert.gaits import GaitClock, nearest_gait
from gaitor_env.constants import CONTROL_DT_S


class ContactSyncedClock(GaitClock):
    """A gait clock (phase :attr:`phi` in [0, 1) of the gait cycle) that follows the contact
    schedule of the performance predictor rather than running free from zero.

    The decoded gait runs at the latent phase, not at a clock started at zero
    (docs/experiments.md#gait-clock-sync). Each tick :meth:`sync` puts the clock where the
    predicted touchdowns imply it is, and :meth:`advance` moves it on by the cadence.
    """

    def __init__(self, phi: float = 0.0):
        super().__init__(phi)
        self._offsets: tuple[float, np.ndarray] | None = None  # a label, its gait's offsets

    def reset(self) -> None:
        """Back to phase 0 (an episode's start)."""
        self.phi = 0.0

    def sync(self, loaded: np.ndarray, label: float, cadence_hz: float) -> None:
        """Put the clock on the predicted contact schedule.

        A leg in swing now that ``loaded`` (M, 4) (the predicted stance of the next M ticks)
        has touching down in n + 1 ticks implies the clock is at that leg's touchdown phase in
        the gait nearest to ``label`` less n + 1 ticks of ``cadence_hz``; the phases implied
        by the legs landing within the horizon are averaged on the circle. Without a landing
        leg the clock is left as it is.
        """
        landing = ~loaded[0] & loaded.any(axis=0)
        if not landing.any():
            return
        ticks = np.argmax(loaded, axis=0)[landing] + 1
        if self._offsets is None or self._offsets[0] != label:
            self._offsets = (label, np.asarray(nearest_gait(label).offsets))
        offsets = self._offsets[1][landing]
        implied = 2 * np.pi * (offsets - ticks * cadence_hz * CONTROL_DT_S)
        mean = math.atan2(np.sin(implied).mean(), np.cos(implied).mean())
        self.phi = (mean / (2 * np.pi)) % 1.0


__all__ = ["ContactSyncedClock"]
