"""The plane finder's results: one `Plane` per fixed point of the flip-to-flip map, a cell's `PlanesResult`,
and the settings (`run_settings`) a cell's numbers depend on (model.md §5, §6).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from ..model import FiberModel, ParameterError
from .runs import Budget, get_budget

# ---------------------------------------------------------------------------
# results


@dataclass
class Plane:
    """One fixed point of the flip-to-flip map."""

    z_c: float
    error: float
    stability: str  #: 'stable' | 'unstable'
    mode: int | None
    gamma: float
    irregularity: float = float("nan")
    converged: bool = False
    z_fit: float = float("nan")  #: zero of a linear fit of the drift over both sides' last flips
    no_wall_match: bool | None = None
    irregularity_parts: dict = field(default_factory=dict)  #: cv_tau, cv_kappa, dz_scatter of the more irregular side
    period: int = 1  #: flips after which the tumbling repeats (`tumbling_period`; 1: every flip alike or irregular)
    runs: list = field(default_factory=list)
    note: str = ""
    #: one of a stable/unstable pair closer than the budget's min_bracket, kept (not cancelled as a blip of the
    #: map) because the runs around it tumble irregularly and its confirmation stayed in its bracket
    rescued: bool = False

    def to_dict(self) -> dict:
        d = asdict(self)
        for key, v in d.items():
            if isinstance(v, float):
                d[key] = None if math.isnan(v) else round(v, 5)
        d["irregularity_parts"] = {k: (None if math.isnan(v) else v) for k, v in self.irregularity_parts.items()}
        return d


@dataclass
class PlanesResult:
    """All planes of one (N, A, walls, hydrodynamics) cell, the runs used and the tumbling data."""

    N: int
    A: float
    walls: bool
    hydrodynamics: str
    h: float
    budget: str
    status: str  #: 'ok' | 'out' | 'none'
    planes: list
    runs: list
    map_points: list  #: [(z, drift per flip)] of the map runs
    tumbling: list  #: [(z_f, 1/τ, Jeffery 1/τ_J)]
    message: str = ""
    wall_s: float = 0.0
    sim_time: float = 0.0
    settings: dict = field(default_factory=dict)  #: `run_settings`: version, h, k, l0, tolerances, budget
    map_range: tuple | None = None  #: the map runs' range of starting heights when the caller narrowed it

    @property
    def stable(self) -> list:
        return [p for p in self.planes if p.stability == "stable"]

    def to_dict(self) -> dict:
        return {
            "N": self.N,
            "A": self.A,
            "walls": self.walls,
            "hydrodynamics": self.hydrodynamics,
            "h": self.h,
            "budget": self.budget,
            "status": self.status,
            "message": self.message,
            "planes": [p.to_dict() for p in self.planes],
            "runs": self.runs,
            "map_points": [[round(z, 5), round(d, 7)] for z, d in self.map_points],
            "tumbling": [[round(a, 5), round(b, 8), round(c, 8)] for a, b, c in self.tumbling],
            "wall_s": round(self.wall_s, 2),
            "sim_time": round(self.sim_time, 1),
            **({} if self.map_range is None else {"map_range": list(self.map_range)}),
            **self.settings,
        }

    @classmethod
    def from_dict(cls, d: dict) -> PlanesResult:
        def f(v):
            return float("nan") if v is None else v

        planes = []
        for p in d["planes"]:
            p = dict(p)
            for key in ("z_c", "error", "gamma", "irregularity", "z_fit"):
                p[key] = f(p.get(key))
            planes.append(Plane(**p))
        return cls(
            N=d["N"], A=d["A"], walls=d["walls"], hydrodynamics=d["hydrodynamics"], h=d["h"], budget=d["budget"],
            status=d["status"], planes=planes, runs=d["runs"], map_points=[tuple(x) for x in d["map_points"]],
            tumbling=[tuple(x) for x in d["tumbling"]], message=d.get("message", ""), wall_s=d.get("wall_s", 0.0),
            sim_time=d.get("sim_time", 0.0), settings=settings_of(d),
            map_range=tuple(d["map_range"]) if d.get("map_range") else None,
        )  # fmt: skip

    def rows(self) -> list[dict]:
        """Rows of the shipped table (fibersim/data/planes.csv): one per plane, or one 'out'/'none' row."""
        base = {"N": self.N, "A": self.A, "walls": int(self.walls), "hydrodynamics": self.hydrodynamics}
        st = self.settings
        base.update({name: st.get(name, self.h if name == "h" else float("nan")) for name in FINDER_DEFAULTS})
        base.update(budget=st.get("budget", self.budget), fibersim_version=st.get("fibersim_version", ""))
        if self.status != "ok" or not self.planes:
            nan = float("nan")
            return [dict(base, z_c=nan, error=nan, stability="", mode=nan, gamma=nan, status=self.status)]
        return [
            dict(
                base,
                z_c=p.z_c,
                error=p.error,
                stability=p.stability,
                mode=float("nan") if p.mode is None else p.mode,
                gamma=p.gamma,
                status="ok",
            )  # fmt: skip
            for p in sorted(self.planes, key=lambda p: -p.z_c)
        ]


# ---------------------------------------------------------------------------
# settings


#: the keyword arguments of `plane_finder` beyond the cell itself, with their defaults
FINDER_DEFAULTS: dict[str, float] = {
    name: float(FiberModel.param[name].default) for name in ("h", "k", "l0", "rtol", "atol")
}


def run_settings(budget: str | Budget, **model_kw: float) -> dict:
    """What a cell's result depends on besides (N, A, walls, level): fibersim version, h, k, l0, rtol, atol, budget."""
    from .. import __version__

    unknown = set(model_kw) - set(FINDER_DEFAULTS)
    if unknown:
        raise ParameterError(f"unknown plane-finder setting(s) {sorted(unknown)}; allowed: {sorted(FINDER_DEFAULTS)}")
    b = get_budget(budget)
    values = {name: float(model_kw.get(name, default)) for name, default in FINDER_DEFAULTS.items()}
    return {"fibersim_version": __version__, **values, "budget": b.name, "budget_fields": asdict(b)}


SETTINGS_KEYS = ("fibersim_version", *FINDER_DEFAULTS, "budget", "budget_fields")


def settings_of(d: dict) -> dict:
    """The `run_settings` recorded in a cell's dict (written by `PlanesResult.to_dict`); {} if it has none."""
    return {k: d[k] for k in SETTINGS_KEYS if k in d} if "fibersim_version" in d else {}


def estimate_thresholds(rows) -> dict:
    """Γ0 and Γ1 from stable planes with modes (a DataFrame or list of dicts with ``gamma``, ``mode``, ``stability``).

    Γ0 separates modes 1 and 2, Γ1 regular (modes 1, 2) from irregular (3)
    tumbling: the cut in Γ that misclassifies the fewest planes (e.g. mode 1
    above Γ0 or mode 2 below it). The
    bracket ``(lo, hi)`` is the pair of neighbouring measured Γ around the
    best cut (the lowest one if several are equally good), ``estimate`` its
    midpoint and ``overlaps`` the number of planes on the wrong side.
    Returns ``{'gamma0': {...}, 'gamma1': {...}}``, NaN where a mode is missing.
    """
    import pandas as pd

    df = pd.DataFrame(rows)
    if "stability" in df:
        df = df[df["stability"] == "stable"]
    df = df.dropna(subset=["gamma", "mode"])
    out = {}
    for name, (lo_modes, m_hi) in {"gamma0": ((1,), 2), "gamma1": ((1, 2), 3)}.items():
        sub = df[df["mode"].isin([*lo_modes, m_hi])].sort_values("gamma")
        g = sub["gamma"].to_numpy(float)
        m = np.where(sub["mode"].to_numpy(int) == m_hi, m_hi, 0)
        m_lo = 0
        res = {"lo": float("nan"), "hi": float("nan"), "estimate": float("nan"), "overlaps": 0}
        if (m == m_lo).any() and (m == m_hi).any():
            errors = [int((m[k:] == m_lo).sum() + (m[:k] == m_hi).sum()) for k in range(1, len(g))]
            k = 1 + int(np.argmin(errors))
            lo, hi = float(g[k - 1]), float(g[k])
            res = {"lo": lo, "hi": hi, "estimate": (lo + hi) / 2, "overlaps": int(min(errors))}
        out[name] = res
    return out
