"""Trajectories as ``xarray.Dataset`` and their NetCDF files (model.md §5 observables).

Layout: ``positions (time, bead, xyz)``, ``z_m (time)``, ``kappa (time)``, and
the flip table on its own dimension ``flip``: ``t_f, z_f, tau, alpha_f,
kappa_f, gamma_f``. The attributes hold every model parameter, the package
version, the integrator's step counts and the event that ended the run
(``event = "t_end" | "wall_contact" | "error"``). Files are written
atomically (to a temporary name, then renamed).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import xarray as xr

from .files import replacing
from .observables import curvature, distance_to_wall, shear_to_bending, tumbling_times


def _version() -> str:
    from . import __version__

    return __version__


def flip_table(flips: list, A: float, h: float) -> dict:
    """Flip table columns from a list of `Flip`: t_f, z_f, tau (NaN for the first), alpha_f, kappa_f, gamma_f."""
    t_f = np.array([f.time for f in flips], dtype=float)
    z_f = np.array([f.z_f for f in flips], dtype=float)
    tau = np.concatenate([[np.nan], tumbling_times(t_f)]) if len(t_f) else np.empty(0)
    return {
        "t_f": t_f,
        "z_f": z_f,
        "tau": tau,
        "alpha_f": np.array([f.alpha for f in flips], dtype=float),
        "kappa_f": np.array([f.kappa for f in flips], dtype=float),
        "gamma_f": np.asarray(shear_to_bending(z_f, A, h), dtype=float),
    }


def _flip_shapes(flips: list, n: int) -> np.ndarray:
    return np.array([f.positions for f in flips]) if flips else np.empty((0, n, 3))


def to_dataset(sim, times: np.ndarray, positions: np.ndarray, error: Exception | None = None) -> xr.Dataset:
    """Build the trajectory Dataset of a `Simulation` from sampled times (S,) and positions (S, N, 3)."""
    m = sim.model
    flips = list(sim.flips)  # read once: a thread running the simulation may be appending to them
    table = flip_table(flips, m.A, m.h)
    ds = xr.Dataset(
        {
            "positions": (("time", "bead", "xyz"), positions),
            "z_m": (("time",), distance_to_wall(positions, m.h) if len(times) else np.empty(0)),
            "kappa": (("time",), curvature(positions) if len(times) else np.empty(0)),
            **{name: (("flip",), col) for name, col in table.items()},
            "positions_f": (("flip", "bead", "xyz"), _flip_shapes(flips, m.N)),
        },
        coords={"time": times, "bead": np.arange(1, m.N + 1), "xyz": ["x", "y", "z"]},
    )
    attrs = {key: (int(v) if isinstance(v, bool) else v) for key, v in m.describe().items()}
    attrs.update(
        fibersim_version=_version(),
        n_steps=int(sim.n_steps),
        n_rejected=int(sim.n_rejected),
        t_final=float(sim.time),
        event="t_end",
    )
    if sim.event is not None:
        attrs.update(
            event="wall_contact",
            event_time=float(sim.event.time),
            event_bead=int(sim.event.bead),
            event_wall=sim.event.wall,
        )
    if error is not None:
        attrs.update(event="error", error=f"{type(error).__name__}: {error}", event_time=float(error.time))
    ds.attrs.update(attrs)
    ds["positions"].attrs.update(units="bead diameters d", description="bead centres")
    ds["z_m"].attrs.update(units="d", description="centre-of-mass distance to the closer wall")
    ds["time"].attrs.update(units="t0 = d / v_m")
    return ds


def save(ds: xr.Dataset, path: str | os.PathLike) -> Path:
    """Write a trajectory to NetCDF (h5netcdf) atomically; return the path."""
    with replacing(path) as tmp:
        ds.to_netcdf(tmp, engine="h5netcdf")
    return Path(path)


def load(path: str | os.PathLike) -> xr.Dataset:
    """Read a trajectory written by `save` (fully into memory)."""
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        return ds.load()
