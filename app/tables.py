"""What the app knows from fibersim's data: shipped accumulation planes, mode thresholds, the paper's points.

The shipped table (``fibersim.planes.shipped.load_planes()``, from ``fibersim/data/planes.csv``)
is optional: without it the app draws no z_c curves and says so. It is read
again whenever the file changes, so a table that appears while the server
runs is picked up by the next browser session or reset.
"""

from __future__ import annotations

import importlib
import math
import threading
from dataclasses import dataclass, field

from fibersim.planes.reference import PAPER_GAMMA0, PAPER_GAMMA1, PAPER_ZC_N10_WALLS

_lock = threading.Lock()
_cache: dict = {"key": None, "value": None}


@dataclass
class Planes:
    """The shipped accumulation-plane table, or why there is none."""

    frame: object = None  # pandas.DataFrame or None
    message: str = ""
    gamma0: float = sum(PAPER_GAMMA0) / 2
    gamma1: float = sum(PAPER_GAMMA1) / 2
    gamma_source: str = "midpoints of the paper's ranges"
    columns: tuple = field(default=("N", "A", "walls", "hydrodynamics", "z_c", "error", "status"))

    @property
    def available(self) -> bool:
        return self.frame is not None and len(self.frame) > 0

    def rows(self, N: int, hydrodynamics: str, walls: bool | None = None):
        """Rows for one fiber length and hydrodynamic level (and, if given, one system), sorted by A."""
        if not self.available:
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
        out = []
        for zc, err in zip(rows["z_c"], rows["error"], strict=True):
            if _finite(zc):
                out.append((float(zc), float(err) if _finite(err) else None))
        return out


def stable(rows):
    """The rows that are accumulation planes: not marked unstable (all rows when there is no stability column)."""
    if "stability" not in rows.columns:
        return rows
    return rows[rows["stability"].astype(str).str.lower() != "unstable"]


def unstable(rows):
    """The rows marked unstable (planes that separate the basins of the stable ones)."""
    if "stability" not in rows.columns:
        return rows.iloc[:0]
    return rows[rows["stability"].astype(str).str.lower() == "unstable"]


def _finite(x) -> bool:
    try:
        return math.isfinite(float(x))
    except (TypeError, ValueError):
        return False


def _file_key():
    """Modification time of the shipped CSV (None if absent): the cache key."""
    try:
        from importlib.resources import files

        path = files("fibersim") / "data" / "planes.csv"
        return path.stat().st_mtime if path.is_file() else None
    except Exception:
        return None


def load() -> Planes:
    """The shipped planes and mode thresholds; never raises."""
    key = _file_key()
    with _lock:
        if _cache["value"] is not None and _cache["key"] == key:
            return _cache["value"]
        planes = Planes()
        try:
            mod = importlib.import_module("fibersim.planes.shipped")
        except ImportError:
            mod = None
            planes.message = "no shipped table of accumulation planes (fibersim.planes.shipped is missing)"
        if mod is not None:
            g0, g1 = getattr(mod, "GAMMA0", None), getattr(mod, "GAMMA1", None)
            if _finite(g0) and _finite(g1):
                planes.gamma0, planes.gamma1 = float(g0), float(g1)
                planes.gamma_source = "measured (fibersim.planes.shipped)"
            try:
                df = mod.load_planes()
                missing = [c for c in planes.columns if c not in df.columns]
                if missing:
                    planes.message = f"no shipped table: planes.csv lacks columns {missing}"
                elif len(df) == 0:
                    planes.message = "no shipped table: planes.csv is empty"
                else:
                    planes.frame = df
                    planes.message = f"shipped table: {len(df)} planes (fibersim/data/planes.csv)"
            except Exception as exc:  # missing file or unreadable table: the app works without it
                planes.message = f"no shipped table of accumulation planes ({type(exc).__name__}: {exc})"
        _cache.update(key=key, value=planes)
        return planes


def paper_z_c(N: int, A: float, walls: bool) -> list[tuple[float, float | None]]:
    """The paper's planes for N = 10 with walls at this A (within 0.5 %), else []."""
    if N != 10 or not walls:
        return []
    for a, planes in PAPER_ZC_N10_WALLS.items():
        if abs(a / A - 1.0) < 5e-3:
            return list(planes)
    return []
