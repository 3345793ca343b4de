"""The simulation side of the app: one `Run` per fiber, advanced by the session's worker thread.

A `Run` wraps a `fibersim.Simulation`. The worker calls `Run.advance` (which
moves the fiber within a compute budget); the UI thread calls `Run.take` (new
samples and a consistent snapshot of the state). They share only those, under
a lock. Everything kept is bounded: the pending samples are drained every
frame, the export history is thinned when it fills.
"""

from __future__ import annotations

import io
import math
import os
import subprocess
import sys
import tempfile
import threading
import time

import numpy as np

import fibersim as fs

#: trajectory samples kept for the NetCDF export (thinned by half when full)
HISTORY_LENGTH = 8000

_warm_lock = threading.Lock()
_warm = {"done": False, "seconds": None}


def warm_up() -> float:
    """Compile (or load from numba's cache) the kernels with a tiny run, once per process; return seconds."""
    with _warm_lock:
        if not _warm["done"]:
            level = fs.FiberModel.hydrodynamics  # the default level: what a session starts with
            _warm.update(done=True, seconds=fs.compile_levels((level,))[level])
        return _warm["seconds"]


_precompile: dict = {"proc": None}


def precompile_in_background(levels: tuple[str, ...] = ("rpy", "none", "sd", "mbsd")) -> subprocess.Popen | None:
    """Compile the other levels' kernels into numba's disk cache in a separate, niced process; once per process.

    Each level compiles on its first use (about 20 s, and 60 s for ``sd``, on a fresh machine), and a compile
    holds the interpreter lock: done in the server, it would stall every session when a user first picks
    another level. Done here, the server later loads that level from the cache in about a second.
    ``FIBERSIM_PRECOMPILE=0`` turns it off. Returns the process (None when off or already started).
    """
    if os.environ.get("FIBERSIM_PRECOMPILE", "1") == "0" or _precompile["proc"] is not None:
        return None
    cmd = [sys.executable, "-m", "fibersim", "warm", "--quiet", "--hydro", *levels]
    nice = (lambda: os.nice(10)) if hasattr(os, "nice") else None
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, preexec_fn=nice)
    _precompile["proc"] = proc
    threading.Thread(target=proc.wait, name="precompile-reaper", daemon=True).start()  # no zombie left
    return proc


def fmt(x, digits: int = 4, unit: str = "") -> str:
    """A number for a readout; '–' for anything missing or not finite (the app never shows NaN)."""
    try:
        v = float(x)
    except (TypeError, ValueError):
        return "–"
    if not math.isfinite(v):
        return "–"
    s = f"{v:.{digits}g}"
    return f"{s} {unit}".rstrip()


class Run:
    """One fiber in one system (walls or no walls)."""

    def __init__(self, model: fs.FiberModel):
        self.model = model
        self.walls = bool(model.walls)
        self.label = "walls" if self.walls else "no walls"
        self.sim = fs.Simulation(model)  # raises ParameterError for a bad model
        self.lock = threading.Lock()  # pending samples and snapshot
        self.step_lock = threading.Lock()  # held while the simulation moves
        self.error: fs.SimulationError | None = None
        self.rate = 1500.0 * (10.0 / model.N) ** 2  # simulated time per compute second, learned
        self.achieved = 0.0  # simulated time advanced in the last frame
        self._pending_t: list[np.ndarray] = []
        self._pending_p: list[np.ndarray] = []
        pos = self.sim.positions
        self.snapshot = (self.sim.time, pos, 0, None, None)  # (t, positions, n_flips, event, error)
        self.hist_t = np.array([self.sim.time])
        self.hist_p = pos[None].copy()

    @property
    def done(self) -> bool:
        """The run cannot go on: a wall contact or a numerical fault stopped it."""
        return self.sim.stopped or self.error is not None

    def _keep(self, t: np.ndarray, p: np.ndarray) -> None:
        self.hist_t = np.concatenate([self.hist_t, t])
        self.hist_p = np.concatenate([self.hist_p, p])
        if len(self.hist_t) > HISTORY_LENGTH:
            keep = np.r_[np.arange(0, len(self.hist_t) - 1, 2), len(self.hist_t) - 1]
            self.hist_t, self.hist_p = self.hist_t[keep], self.hist_p[keep]

    def advance(self, span: float, budget: float, dt_sample: float) -> float:
        """Move by up to ``span`` of simulated time within ``budget`` seconds of compute; return the time moved."""
        if self.done or span <= 0:
            self.achieved = 0.0
            return 0.0
        t_start = time.perf_counter()
        t_sim0 = self.sim.time
        # one call per frame: each call re-evaluates the Jacobian and ends on a clipped step, so
        # cutting a frame into smaller calls costs more than it gives (numba holds the GIL meanwhile).
        # At least one natural step: where one step costs more than the budget (mbsd), a goal from the
        # rate alone clips every step shorter, the measured rate falls, and the run crawls to a halt
        goal = t_sim0 + min(span, max(0.9 * self.rate * budget, self.sim.step_size))
        with self.step_lock:
            try:
                times, pos = self.sim.advance(goal, dt_sample)
            except fs.SimulationError as exc:
                self.error = exc
                times, pos = np.empty(0), np.empty((0, self.model.N, 3))
        with self.lock:
            if len(times):
                self._pending_t.append(times)
                self._pending_p.append(pos)
                self._keep(times, pos)
            if self.error is not None:
                err = self.error
                self.snapshot = (err.time, np.asarray(err.positions), len(self.sim.flips), None, err)
            else:
                self.snapshot = (self.sim.time, self.sim.positions, len(self.sim.flips), self.sim.event, None)
        elapsed = time.perf_counter() - t_start
        moved = self.sim.time - t_sim0
        if elapsed > 1e-4 and moved > 0 and not self.done:
            # down at once (a flip starts: smaller steps), up slowly: a frame rarely overruns its budget
            measured = moved / elapsed
            self.rate = max(measured if measured < self.rate else 0.7 * self.rate + 0.3 * measured, 1.0)
        self.achieved = moved
        return moved

    def take(self):
        """New samples since the last call and the latest state: (times, positions, t, pos, n_flips, event, error)."""
        with self.lock:
            t = np.concatenate(self._pending_t) if self._pending_t else np.empty(0)
            p = np.concatenate(self._pending_p) if self._pending_p else np.empty((0, self.model.N, 3))
            self._pending_t, self._pending_p = [], []
            return (t, p, *self.snapshot)

    def flips(self, n: int | None = None) -> list:
        """The first ``n`` flips (all when None)."""
        flips = self.sim.flips
        return list(flips if n is None else flips[:n])

    def dataset(self):
        """The trajectory so far (thinned when long) as fibersim's Dataset."""
        from fibersim.trajectory import to_dataset

        with self.step_lock, self.lock:
            ds = to_dataset(self.sim, self.hist_t.copy(), self.hist_p.copy(), error=self.error)
        ds.attrs["app_note"] = f"recorded by the fibersim app: at most {HISTORY_LENGTH} samples, older ones thinned"
        return ds

    def netcdf_bytes(self) -> io.BytesIO:
        """The trajectory so far (`dataset`) as NetCDF bytes in fibersim's format (the app's download)."""
        ds = self.dataset()
        fd, tmp = tempfile.mkstemp(suffix=".nc")
        os.close(fd)
        try:
            fs.save(ds, tmp)
            with open(tmp, "rb") as f:
                return io.BytesIO(f.read())
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
