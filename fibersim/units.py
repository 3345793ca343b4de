"""Reduced units of the paper (model.md §1) and the physical scale of the app.

Bead diameter d = 1 (radius a = 1/2), maximal flow speed v_m = 1, force
f0 = π η d v_m = 1, time t0 = d / v_m = 1. Hence η = 1/π and the Stokes
mobility of one bead is μ0 = 1 / (6 π η a) = 1/3.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import levels

BEAD_RADIUS = 0.5
VISCOSITY = 1.0 / math.pi
MU0 = 1.0 / (6.0 * math.pi * VISCOSITY * BEAD_RADIUS)

#: hydrodynamic levels, in order of increasing physics (from `fibersim.levels`, where each is declared)
HYDRO_LEVELS = levels.NAMES
#: each level's integer code for the kernels
HYDRO_CODE = {level.name: level.code for level in levels.LEVELS}
#: the levels fast enough to watch live: the app's choices (`fibersim.levels.Level.live`)
LIVE_LEVELS = levels.LIVE


@dataclass(frozen=True)
class PhysicalScale:
    """A channel in SI units: converts reduced lengths and times (model.md §6 example)."""

    channel_width_m: float = 250e-6
    max_speed_m_s: float = 1e-3
    h_reduced: float = 50.0

    @property
    def length_m(self) -> float:
        """Bead diameter d in metres."""
        return self.channel_width_m / self.h_reduced

    @property
    def time_s(self) -> float:
        """Time unit t0 = d / v_m in seconds."""
        return self.length_m / self.max_speed_m_s

    def to_seconds(self, t: float) -> float:
        """Reduced time → seconds."""
        return t * self.time_s

    def to_micrometres(self, x: float) -> float:
        """Reduced length → micrometres."""
        return x * self.length_m * 1e6
