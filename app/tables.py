"""What the app shows from fibersim's data: the shipped accumulation planes, the mode thresholds, the paper's planes.

The shipped table (``fibersim.planes.shipped.load_planes()``, from ``fibersim/data/planes.csv``) is read once per
process; without it (a file removed or unreadable) the app draws no z_c curves and says so.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

from fibersim.planes import shipped
from fibersim.planes.reference import PAPER_ZC_N10_WALLS


@dataclass
class Planes:
    """The shipped accumulation-plane table (None without one), what the page says of it, and Γ0 < Γ1 (N = 10)."""

    frame: object = None  # pandas.DataFrame or None
    message: str = ""
    gamma0: float = shipped.GAMMA0
    gamma1: float = shipped.GAMMA1

    def rows(self, N: int, hydrodynamics: str, walls: bool | None = None):
        """Rows for one fiber length and hydrodynamic level (and, if given, one system), sorted by A; None without
        a table."""
        if self.frame is None:
            return None
        df = self.frame
        sel = (df["N"] == N) & (df["hydrodynamics"] == hydrodynamics)
        if walls is not None:
            sel &= df["walls"].astype(int) == int(walls)
        return df[sel].sort_values("A")

    def z_c(self, N: int, A: float, walls: bool, hydrodynamics: str) -> list[tuple[float, float | None]]:
        """Measured planes (z_c, error) for exactly these parameters (A within 0.5 %), else []."""
        rows = self.rows(N, hydrodynamics, walls)
        if rows is None or len(rows) == 0:
            return []
        rows = stable(rows[(abs(rows["A"] / A - 1.0) < 5e-3) & (rows["status"] == "ok")])
        return [
            (float(zc), float(err) if math.isfinite(err) else None)
            for zc, err in zip(rows["z_c"].astype(float), rows["error"].astype(float), strict=True)
            if math.isfinite(zc)
        ]


def stable(rows):
    """The rows that are accumulation planes: not marked unstable."""
    return rows[rows["stability"].astype(str).str.lower() != "unstable"]


def unstable(rows):
    """The rows marked unstable (planes that separate the basins of the stable ones)."""
    return rows[rows["stability"].astype(str).str.lower() == "unstable"]


@functools.cache
def load() -> Planes:
    """The shipped planes and mode thresholds, once per process; never raises."""
    try:
        df = shipped.load_planes()
    except (OSError, ValueError) as exc:  # a missing or unreadable table: the app works without it
        return Planes(message=f"no shipped table of accumulation planes ({type(exc).__name__}: {exc})")
    return Planes(frame=df, message=f"shipped table: {len(df)} planes (fibersim/data/planes.csv)")


def paper_z_c(N: int, A: float, walls: bool) -> list[tuple[float, float | None]]:
    """The paper's planes for N = 10 with walls at this A (within 0.5 %), else []."""
    if N != 10 or not walls:
        return []
    for a, planes in PAPER_ZC_N10_WALLS.items():
        if abs(a / A - 1.0) < 5e-3:
            return list(planes)
    return []
