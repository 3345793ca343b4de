"""The shipped accumulation-plane tables (computed by scripts/make_tables.py), for the app's phase diagram.

``load_planes()`` returns ``fibersim/data/planes.csv`` as a DataFrame with
columns ``N, A, walls (0/1), hydrodynamics, z_c, error, stability, mode,
gamma, status`` (one row per plane; status 'ok', 'out' = no plane: fibers
leave the channel range, 'none' = nothing found). ``load_tumbling()`` gives
the measured tumbling frequencies 1/τ against z_f beside Jeffery's.
`GAMMA0` and `GAMMA1` are our estimates of the mode thresholds of
Γ = (h/2 - z_c)/A for N = 10 with walls (model.md §5), with their brackets
in `GAMMA0_RANGE`, `GAMMA1_RANGE`.
"""

from __future__ import annotations

import json
from functools import lru_cache
from importlib import resources

import pandas as pd


def _data(name: str):
    return resources.files("fibersim").joinpath("data", name)


@lru_cache(maxsize=1)
def _planes() -> pd.DataFrame:
    with _data("planes.csv").open("r", encoding="utf-8") as f:
        df = pd.read_csv(f)
    df["stability"] = df["stability"].fillna("")
    df["mode"] = pd.to_numeric(df["mode"], errors="coerce").astype("Int64")
    df["walls"] = df["walls"].astype(int)
    return df


def load_planes() -> pd.DataFrame:
    """The shipped plane table (a fresh copy each call)."""
    return _planes().copy()


def load_tumbling() -> pd.DataFrame:
    """Tumbling frequency 1/τ against z_f from the table runs: ``N, A, walls, z_f, inv_tau, jeffery``."""
    with _data("tumbling.csv").open("r", encoding="utf-8") as f:
        return pd.read_csv(f)


def load_thresholds() -> dict:
    """Γ0/Γ1 brackets per N and the timing of the table run, as computed by scripts/make_tables.py."""
    with _data("thresholds.json").open("r", encoding="utf-8") as f:
        return json.load(f)


def _n10(name: str) -> tuple[float, tuple[float, float]]:
    t = load_thresholds()["thresholds"]["10"][name]
    return float(t["estimate"]), (float(t["lo"]), float(t["hi"]))


#: Γ0 and Γ1 for N = 10 with walls, read from the shipped thresholds.json (`fibersim.planes.results.estimate_thresholds`
#: over the shipped table: the cut in Γ misclassifying the fewest stable planes; the range is the pair of measured
#: Γ around it). The paper: 36 ≤ Γ0 ≤ 42 and 260 < Γ1 < 298.
GAMMA0, GAMMA0_RANGE = _n10("gamma0")
GAMMA1, GAMMA1_RANGE = _n10("gamma1")
