"""Accumulation planes of a mapped population: the shipped tables, log-A interpolation between their cells, or the
plane finder (locally or on Dask), each finder result cached on disk."""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd

from ..model import FiberModel
from ..planes.runs import RunResult, RunSpec, execute_run
from ..planes.shipped import load_planes
from .units import K_SPRING, L0

#: the shipped tables' channel width, spring constant and bond length (fibersim/data/planes.csv)
TABLE_H, TABLE_K, TABLE_L0 = 50.0, 80.0, 1.01
#: an h within this relative distance of the tables' is taken as theirs (the model's h is rounded the same way)
H_MATCH = 0.01
#: environment variable overriding the finder cache's folder
CACHE_ENV = "FIBERSIM_DESIGN_CACHE"
#: the error of the log-A interpolation between neighbouring cells with the same planes and modes, in bead
#: diameters, per (N, walls): the largest |Δz_c| measured by scripts/designer_interpolation.py
#: (docs/data/designer_interpolation_error.json, docs/designer.md): N = 10 with walls against finder runs at
#: held-out A, the others by leaving shipped cells out (twice the spacing: an upper estimate)
INTERPOLATION_ERROR: dict[tuple[int, bool], float] = {
    (10, True): 0.0935, (5, True): 0.2536, (20, True): 0.1186, (10, False): 0.3514, (20, False): 0.5433,
}  # fmt: skip
INTERPOLATION_ERROR_DEFAULT = max(INTERPOLATION_ERROR.values())


def default_level() -> str:
    """The hydrodynamic level of `fibersim.FiberModel` by default (the shipped tables' level)."""
    return str(FiberModel.param.hydrodynamics.default)


def cache_dir(path: str | os.PathLike | None = None) -> Path:
    """The finder cache: ``path``, else $FIBERSIM_DESIGN_CACHE, else $XDG_CACHE_HOME/fibersim/design (~/.cache)."""
    if path is not None:
        return Path(path)
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "fibersim" / "design"


def interpolation_error(N: int, walls: bool) -> float:
    """The measured log-A interpolation error (bead diameters) for (N, walls), or the largest measured one."""
    return INTERPOLATION_ERROR.get((int(N), bool(walls)), INTERPOLATION_ERROR_DEFAULT)


def table_cells(N: int, walls: bool, level: str) -> dict[float, dict]:
    """The shipped cells of (N, walls, level): {A: {'status', 'planes': [{'z_c', 'error', 'mode'}] by z_c}}."""
    df = load_planes()
    df = df[(df["N"] == N) & (df["walls"] == int(walls)) & (df["hydrodynamics"] == level)]
    df = df[np.isclose(df["h"], TABLE_H) & np.isclose(df["k"], TABLE_K) & np.isclose(df["l0"], TABLE_L0)]
    cells: dict[float, dict] = {}
    for A, rows in df.groupby("A"):
        status = str(rows["status"].iloc[0])
        planes = [
            {"z_c": float(r.z_c), "error": float(r.error), "mode": None if pd.isna(r.mode) else int(r.mode)}
            for r in rows.itertuples()
            if r.status == "ok" and r.stability == "stable"
        ]  # fmt: skip
        cells[float(A)] = {"status": status, "planes": sorted(planes, key=lambda p: p["z_c"])}
    return cells


def signature(cell: dict) -> tuple:
    """What must agree between two cells for z_c to be interpolated between them: status, plane count, modes."""
    return (cell["status"], tuple(p["mode"] for p in cell["planes"]))


def covered(N: int, h: float, walls: bool, level: str) -> bool:
    """True if the shipped tables hold (N, h, walls, level) at some A."""
    return abs(h / TABLE_H - 1.0) <= H_MATCH and bool(table_cells(N, walls, level))


def table_planes(N: int, A: float, h: float, walls: bool, level: str) -> tuple[list[dict], str, str] | None:
    """Planes of (N, A) from the shipped tables: (planes, source, note), or None where the tables do not answer.

    At a cell's A (relative 1e-6) its planes ('table'); strictly between two neighbouring cells with the same
    status, number of planes and modes, z_c and the error bar linear in log A ('interpolated'), each plane's
    ``interpolation_error`` set to the measured one; elsewhere (outside the A range, across a mode change or
    a change in the number of planes) None.
    """
    if not covered(N, h, walls, level):
        return None
    cells = table_cells(N, walls, level)
    As = sorted(cells)
    for a in As:
        if abs(A / a - 1.0) <= 1e-6:
            return [dict(p, interpolation_error=0.0) for p in cells[a]["planes"]], "table", cells[a]["status"]
    i = int(np.searchsorted(As, A))
    if i == 0 or i == len(As):
        return None
    lo, hi = cells[As[i - 1]], cells[As[i]]
    if signature(lo) != signature(hi):
        return None
    w = (math.log(A) - math.log(As[i - 1])) / (math.log(As[i]) - math.log(As[i - 1]))
    err = interpolation_error(N, walls)
    planes = [
        {
            "z_c": (1 - w) * p["z_c"] + w * q["z_c"], "error": (1 - w) * p["error"] + w * q["error"],
            "mode": p["mode"], "interpolation_error": err,
        }
        for p, q in zip(lo["planes"], hi["planes"], strict=True)
    ]  # fmt: skip
    return planes, "interpolated", lo["status"]


def finder_planes(
    N: int,
    A: float,
    h: float,
    walls: bool,
    level: str,
    *,
    cache: str | os.PathLike | None = None,
    scheduler: str | None = None,
    budget: str = "standard",
    progress: bool = False,
    runner: Callable[[RunSpec], RunResult] | None = None,
) -> tuple[list[dict], str, str]:
    """Planes of (N, A, h) from the plane finder, cached: (planes, 'finder', status); A and h to 6 digits.

    The cache is a `fibersim.planes.sweeps.TableStore` per (h, budget) under `cache_dir` (one JSON file per cell):
    the same question again reads the file. ``scheduler``: None runs here, serially; an address runs on that
    Dask cluster.
    """
    from ..planes.sweeps import Cell, run_table

    A, h = float(f"{A:.6g}"), float(f"{h:.6g}")
    folder = cache_dir(cache) / f"h{h:g}_k{K_SPRING:g}_l0{L0:g}_{budget}"
    cell = Cell(int(N), A, bool(walls), level)
    results = run_table(
        [cell], folder / "planes.csv", budget=budget, scheduler=scheduler or "sync", progress=progress,
        runner=runner or execute_run, cells_dir=folder / "cells", h=h, k=K_SPRING, l0=L0,
    )  # fmt: skip
    res = results[0]
    planes = [
        {"z_c": float(p.z_c), "error": float(p.error), "mode": p.mode, "interpolation_error": 0.0, "note": p.note}
        for p in res.stable
    ]
    return sorted(planes, key=lambda p: p["z_c"]), "finder", res.status
