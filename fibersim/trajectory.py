"""Trajectories as ``xarray.Dataset`` and their NetCDF files (model.md §5 observables).

Layout: ``positions (time, bead, xyz)``, ``z_m (time)``, ``kappa (time)``, and
the flip table on its own dimension ``flip``: ``t_f, z_f, tau, alpha_f,
kappa_f, gamma_f``. The attributes hold every model parameter, the package
version, the integrator's step counts and the event that ended the run
(``event = "t_end" | "wall_contact" | "error"``). Files are written
atomically (to a temporary name, then renamed). `resume` continues a saved
trajectory from its last sample.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import xarray as xr

from .files import replacing
from .observables import curvature, distance_to_wall, shear_to_bending, tumbling_times

if TYPE_CHECKING:
    from .model import FiberModel
    from .simulation import Simulation, SimulationError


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


def check_model(ds: xr.Dataset, model: FiberModel) -> None:
    """Raise ValueError naming the first parameter of `FiberModel` ``model`` that trajectory ``ds`` was not run with."""
    for key, wanted in model.describe().items():
        saved = ds.attrs.get(key)
        saved = saved.item() if isinstance(saved, np.generic) else saved  # as written: 0.2, not np.float64(0.2)
        if isinstance(wanted, str):
            same = saved == wanted
        else:
            same = saved is not None and math.isclose(float(saved), float(wanted), rel_tol=1e-12, abs_tol=1e-12)
        if not same:
            raise ValueError(f"the trajectory holds {key} = {saved!r}, the model {wanted!r}: not a run of it")


def resume(ds: xr.Dataset, model: FiberModel) -> tuple[Simulation, SimulationError | None]:
    """The `Simulation` of ``model`` at trajectory ``ds``'s last sample, with the file's flips and the event that
    ended it (a wall contact stops it there too), and the file's error (a `SimulationError`, or None).

    Raises ValueError when ``ds`` is not a trajectory of ``model`` (`check_model`) or its samples are not finite,
    increasing times with positions (samples, N, 3); `ParameterError` for an impossible last state.
    """
    from .simulation import Flip, Simulation, SimulationError, WallContact

    check_model(ds, model)
    t = np.asarray(ds["time"], dtype=float)
    pos = np.asarray(ds["positions"], dtype=float)
    if t.ndim != 1 or len(t) < 1 or pos.shape != (len(t), model.N, 3):
        raise ValueError(f"the trajectory's positions have shape {pos.shape}, not (samples, {model.N}, 3)")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(pos)) and np.all(np.diff(t) > 0)):
        raise ValueError("the trajectory's times must be finite and increasing, its positions finite")
    sim = Simulation(model, positions=pos[-1], time=float(t[-1]))
    if ds.sizes.get("flip", 0):
        table = [np.asarray(ds[k], dtype=float) for k in ("t_f", "z_f", "alpha_f", "kappa_f", "positions_f")]
        for t_f, z_f, alpha, kappa, shape in zip(*table, strict=True):
            sim.flips.append(Flip(float(t_f), float(z_f), float(alpha), float(kappa), shape))
    attrs, error = ds.attrs, None
    if attrs.get("event") == "wall_contact":
        at, bead, wall = float(attrs["event_time"]), int(attrs["event_bead"]), str(attrs["event_wall"])
        sim.event = WallContact(at, bead, wall, pos[-1])
    elif attrs.get("event") == "error":
        error = SimulationError(str(attrs.get("error", "error")), float(t[-1]), pos[-1])
    return sim, error
