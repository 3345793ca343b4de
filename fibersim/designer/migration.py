"""Channel length: runs from the inlet heights, and when (and how far downstream) a share of them sit at a plane."""

from __future__ import annotations

import hashlib
import json
import math
import os
from pathlib import Path

import numpy as np

from ..model import FiberModel
from .lookup import cache_dir
from .units import K_SPRING, L0

#: simulated time per start when the caller gives none, in t0 = d / v_m (N = 10 at `fts`: ~10 s of one core)
DEFAULT_T_END = 1.0e5
#: samples of z_m(t) kept per start in the result (the arrival is found on the full sampling)
KEPT_SAMPLES = 400


def inlet_heights(inlet: tuple[float, float], n_inlets: int, h: float, N: int) -> np.ndarray:
    """``n_inlets`` starting heights (reduced): the midpoints of equal parts of ``inlet`` (fractions of h).

    Midpoints, not the ends: a straight fiber started on the centreline (0.5) sits on the symmetric fixed point
    of the flow and never moves.
    """
    lo, hi = inlet
    fr = lo + (np.arange(n_inlets) + 0.5) * (hi - lo) / n_inlets
    return np.clip(fr * h, 0.5 + 1e-3, h / 2)


def _key(**kw) -> str:
    return hashlib.sha256(json.dumps(kw, sort_keys=True).encode()).hexdigest()[:24]


def start_run(
    N: int, A: float, h: float, walls: bool, level: str, z0: float, t_end: float, cache: str | os.PathLike | None
) -> dict:
    """One start's z_m(t) and x_cm(t) (reduced), from the cache or from `fibersim.run`: {'t', 'z', 'x', 'event'}."""
    from ..simulation import SimulationError, run

    spec = dict(N=int(N), A=float(f"{A:.6g}"), h=float(f"{h:.6g}"), walls=bool(walls), level=level,
                z0=round(float(z0), 6), t_end=float(f"{t_end:.6g}"), k=K_SPRING, l0=L0)  # fmt: skip
    path = Path(cache_dir(cache)) / "migration" / f"{_key(**spec)}.npz"
    if path.is_file():
        with np.load(path) as f:
            return {"t": f["t"], "z": f["z"], "x": f["x"], "event": str(f["event"])}
    model = FiberModel(
        N=spec["N"], A=spec["A"], h=spec["h"], walls=walls, hydrodynamics=level, z0=spec["z0"], k=K_SPRING, l0=L0
    ).validate()
    try:
        traj = run(model, spec["t_end"])
    except SimulationError as exc:
        traj = exc.trajectory
    pos = traj["positions"].values
    x = pos[:, :, 0].mean(axis=1)
    out = {"t": traj["time"].values, "z": traj["z_m"].values, "x": x - (x[0] if len(x) else 0.0),
           "event": str(traj.attrs["event"])}  # fmt: skip
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.npz")
    np.savez(tmp, **out)
    os.replace(tmp, path)
    return out


def arrival(t: np.ndarray, z: np.ndarray, planes: list[float], tol: float) -> tuple[float | None, int | None]:
    """The time after which z stays within ``tol`` of one plane to the end of the run, and that plane's index."""
    if len(t) == 0 or not planes:
        return None, None
    dist = np.abs(z[:, None] - np.asarray(planes)[None, :])
    j = int(np.argmin(dist[-1]))
    outside = np.flatnonzero(dist[:, j] > tol)
    if len(outside) == 0:
        return float(t[0]), j
    k = outside[-1] + 1
    if k >= len(t):
        return None, None
    return float(t[k]), j


def quantile_arrival(values: list[float | None], fraction: float) -> float | None:
    """The value by which ``fraction`` of the starts have arrived (None counts as never), or None."""
    n = len(values)
    need = max(1, math.ceil(fraction * n - 1e-9))
    done = sorted(v for v in values if v is not None)
    return done[need - 1] if len(done) >= need else None
