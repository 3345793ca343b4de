"""The simulation side of the app: one `Run` per fiber, advanced continuously in a thread of its own.

A `Run` wraps a `fibersim.Simulation` and a worker thread that calls `Simulation.run_to` in natural
chunks (about 0.1 s of computing each, never cut per frame; numba's kernels release the interpreter
lock) while someone watching wants more. Its samples (time, positions, z_m, κ) go into a bounded
history that views read at display rate and the NetCDF export saves. Runs are shared: `acquire`
returns the running `Run` of the same model to everyone who asks for it, `release` stops it when
its last watcher leaves.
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
from collections import deque

import numpy as np

import fibersim as fs
from fibersim import levels as registry
from fibersim.observables import curvature, distance_to_wall
from fibersim.observers import Sampler
from fibersim.trajectory import resume

#: trajectory samples kept (thinned by half when full): the views' replay and the NetCDF export
HISTORY_LENGTH = 8000
#: computing seconds of one `Simulation.advance` call (a chunk ends on a clipped step: not too many)
CHUNK_S = 0.1
#: a watcher's wish holds this many seconds unless renewed (each frame renews it)
WANT_S = 1.0


class Turns:
    """At most ``n`` chunks computing at once, first come first served: the computing is shared fairly between
    the runs, and the event loop (drawing, HTTP) keeps a core of its own."""

    def __init__(self, n: int):
        self.n = n
        self._queue: deque = deque()
        self._busy = 0
        self._cond = threading.Condition()

    def __enter__(self) -> None:
        me = object()
        with self._cond:
            self._queue.append(me)
            while self._queue[0] is not me or self._busy >= self.n:
                self._cond.wait()
            self._queue.popleft()
            self._busy += 1
            self._cond.notify_all()

    def __exit__(self, *exc) -> None:
        with self._cond:
            self._busy -= 1
            self._cond.notify_all()


#: the computing turns of this process: one core fewer than the machine has (at least one)
TURNS = Turns(max(1, (os.cpu_count() or 2) - 1))


#: seconds that readying each level's kernels took in this process (`ensure_compiled`)
_compiled: dict[str, float] = {}
_compile_lock = threading.Lock()


def ensure_compiled(level: str) -> float:
    """Compile (or load from numba's cache) the kernels of ``level`` with its probe run, once per process; return
    the seconds it took then.

    A run calls it before its first chunk, outside the computing turns (`TURNS`): a level's first use on a fresh
    machine compiles for 20–70 s, and meanwhile the runs of compiled levels go on computing in their turns.
    """
    if level not in _compiled:
        with _compile_lock:
            if level not in _compiled:
                _compiled[level] = fs.compile_levels((level,))[level]
    return _compiled[level]


def warm_up() -> float:
    """Ready the default level's kernels (what a session starts with), once per process; return seconds."""
    return ensure_compiled(fs.FiberModel.param["hydrodynamics"].default)


_precompile: dict = {"proc": None}

#: the app's levels besides the default one, which `warm_up` compiles in the server (`fibersim.levels.Level.live`)
OTHER_LIVE_LEVELS = tuple(name for name in registry.LIVE if name != fs.FiberModel.param["hydrodynamics"].default)


def precompile_in_background(levels: tuple[str, ...] = OTHER_LIVE_LEVELS) -> subprocess.Popen | None:
    """Compile the other levels' kernels into numba's disk cache in a separate, niced process; once per process.

    A level compiles on its first use (20–60 s on a fresh machine); done here, the server later loads it from
    the cache in about a second. ``FIBERSIM_PRECOMPILE=0`` turns it off. Returns the process (None when off
    or already started).
    """
    if os.environ.get("FIBERSIM_PRECOMPILE", "1") == "0" or _precompile["proc"] is not None:
        return None
    cmd = [sys.executable, "-m", "fibersim", "warm", "--quiet", "--hydro", *levels]
    nice = (lambda: os.nice(10)) if hasattr(os, "nice") else None
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, preexec_fn=nice)
    _precompile["proc"] = proc
    threading.Thread(target=proc.wait, name="precompile-reaper", daemon=True).start()  # no zombie left
    return proc


def nice_step(x: float) -> float:
    """``x`` rounded down to 1, 2 or 5 times a power of ten (a stable sampling grid)."""
    if not (x > 0 and math.isfinite(x)):
        return 1.0
    e = math.floor(math.log10(x))
    m = x / 10**e
    return float((5 if m >= 5 else 2 if m >= 2 else 1) * 10**e)


def model_key(model: fs.FiberModel) -> tuple:
    """What makes two runs the same: every parameter of the model."""
    return tuple(sorted((k, repr(v)) for k, v in model.param.values().items() if k != "name"))


class Run:
    """One fiber in one system, computed in its own thread while a watcher wants more of it."""

    def __init__(self, model: fs.FiberModel, sim: fs.Simulation | None = None):
        """The run of ``model`` from its start, or from ``sim`` (a simulation of ``model`` to go on with)."""
        self.model = model
        self.walls = bool(model.walls)
        self.label = "walls" if self.walls else "no walls"
        self.sim = fs.Simulation(model) if sim is None else sim  # raises ParameterError for a bad model
        self.error: fs.SimulationError | None = None
        self.rate = 1000.0 * (10.0 / model.N) ** 2  # simulated time per computing second, learned
        self.dt_sample = 1.0
        self.watchers = 0
        self._wants: dict[int, tuple[float, float]] = {}  # watcher id -> (simulated time it wants, when asked)
        self._lock = threading.Lock()  # the history and the simulation's state
        self._wake = threading.Condition(self._lock)
        self._stopped = False
        self._thread: threading.Thread | None = None
        self._progress: deque = deque(maxlen=64)  # (wall seconds, simulated time) at the end of each chunk
        pos = self.sim.positions
        self.t = np.array([self.sim.time])
        self.pos = pos[None].copy()
        self.zm = np.atleast_1d(distance_to_wall(self.pos, model.h)).astype(float)
        self.kappa = np.nan_to_num(np.atleast_1d(curvature(self.pos)).astype(float))
        self.flips: list = []
        #: what `acquire` shares it under
        self.key: tuple = model_key(model)
        #: the simulated time up to which the history came from a saved trajectory (`from_dataset`), else 0
        self.replayed = 0.0

    @classmethod
    def from_dataset(cls, model: fs.FiberModel, ds) -> Run:
        """The run of ``model`` whose history is the saved trajectory ``ds`` (fibersim's Dataset, `fibersim.load`),
        continued from its last sample: nothing is computed until a watcher wants more than ``ds`` holds.

        Its flips, its end and its error are the file's (`fibersim.trajectory.resume`, which raises ValueError when
        ``ds`` is not a trajectory of ``model`` or its samples cannot be continued); so does a file too long to keep.
        """
        sim, error = resume(ds, model)
        run = cls(model, sim)
        run.error = error
        t = np.asarray(ds["time"], dtype=float)
        pos = np.asarray(ds["positions"], dtype=float)
        if len(t) > HISTORY_LENGTH:
            raise ValueError(f"the trajectory holds {len(t)} samples, more than the {HISTORY_LENGTH} a run keeps")
        run.t, run.pos = t, pos
        run.zm = np.atleast_1d(distance_to_wall(pos, model.h)).astype(float)
        run.kappa = np.nan_to_num(np.atleast_1d(curvature(pos)).astype(float))
        run.flips = list(run.sim.flips)
        run.replayed = float(t[-1])
        return run

    @property
    def time(self) -> float:
        """The simulated time computed so far."""
        return float(self.t[-1])

    @property
    def done(self) -> bool:
        """The run cannot go on: a wall contact or a numerical fault stopped it."""
        return self.sim.stopped or self.error is not None

    @property
    def alive(self) -> bool:
        """Whether its thread runs."""
        return self._thread is not None and self._thread.is_alive()

    def progress(self, window: float = 2.0) -> float | None:
        """Simulated time computed per wall second, from the end of the last chunk but one that ended at least
        ``window`` seconds ago (else the first) until now; None before two chunks. A run that waits seconds for its
        turns gets a steady rate, so its viewers play smoothly a chunk behind it."""
        with self._lock:
            now, entries = time.perf_counter(), list(self._progress)
        if len(entries) < 2:
            return None
        start = next((p for p in reversed(entries[:-1]) if p[0] <= now - window), entries[0])
        return (entries[-1][1] - start[1]) / max(now - start[0], 1e-3)

    def want(self, watcher: int, until: float, speed: float) -> None:
        """``watcher`` wants the run computed up to ``until`` (t0), sampled for play at ``speed`` (t0/s)."""
        with self._wake:
            self._wants[watcher] = (until, time.perf_counter())
            # about 60 samples per second of play, at the speed that play reaches (chosen, or as fast as computed)
            dt = nice_step(min(speed, self.rate) / 60.0)
            self.dt_sample = max(self.dt_sample, dt) if len(self._wants) > 1 else dt
            if self._thread is None and not self._stopped:
                self._thread = threading.Thread(target=self._work, name=f"fibersim-run-{id(self):x}", daemon=True)
                self._thread.start()
            self._wake.notify()

    def unwant(self, watcher: int) -> None:
        """``watcher`` wants nothing more for now (paused)."""
        with self._wake:
            self._wants.pop(watcher, None)

    def _goal(self) -> float | None:
        fresh = time.perf_counter() - WANT_S  # a watcher that stopped asking (a closed page) wants nothing
        wanted = max((until for until, at in self._wants.values() if at >= fresh), default=-math.inf)
        if self._stopped or self.done or wanted <= self.time:
            return None
        return min(wanted, self.sim.time + max(self.rate * CHUNK_S, 4.0 * self.sim.step_size))

    def _work(self) -> None:
        """The worker thread: advance in chunks, each in its turn (`TURNS`), while a watcher wants more.

        Before its first chunk the level's kernels are made ready (`ensure_compiled`), outside the turns."""
        ready = False
        while True:
            with self._wake:
                while (goal := self._goal()) is None:
                    if self._stopped:
                        return
                    self._wake.wait()
                dt_sample = self.dt_sample
            if not ready:
                ready = True
                try:
                    ensure_compiled(self.model.hydrodynamics)
                except Exception:  # the chunk meets the same fault and reports it
                    pass
            with TURNS:
                self._chunk(goal, dt_sample)

    def _chunk(self, goal: float, dt_sample: float) -> None:
        """Advance to ``goal`` (one chunk of `Simulation.run_to`) and append its samples to the history."""
        t0, c0 = self.sim.time, time.perf_counter()
        sampler = Sampler(self.model.N)
        try:  # one chunk of the driver loop; numba releases the lock meanwhile
            self.sim.run_to(goal, dt_sample, [sampler], chunk=goal - t0)
        except fs.SimulationError as exc:
            sampler(self.sim, np.array([exc.time]), np.asarray(exc.positions)[None])  # the last good state
            self.error = exc
        except Exception as exc:  # never die silently: the views show it
            self.error = fs.SimulationError(f"{type(exc).__name__}: {exc}", self.sim.time, self.sim.positions)
        times, pos = sampler.times, sampler.positions
        elapsed = time.perf_counter() - c0
        if elapsed > 1e-3 and self.sim.time > t0:
            self.rate = 0.5 * self.rate + 0.5 * (self.sim.time - t0) / elapsed
        if self.error is None and self.sim.time > (times[-1] if len(times) else self.t[-1]):
            times, pos = np.r_[times, self.sim.time], np.concatenate([pos, self.sim.positions[None]])  # chunk end
        keep = times > self.t[-1]
        times, pos = times[keep], pos[keep]
        zm = np.atleast_1d(distance_to_wall(pos, self.model.h)).astype(float) if len(times) else np.empty(0)
        kappa = np.nan_to_num(np.atleast_1d(curvature(pos)).astype(float)) if len(times) else np.empty(0)
        with self._lock:
            self.t, self.pos = np.r_[self.t, times], np.concatenate([self.pos, pos])
            self.zm, self.kappa = np.r_[self.zm, zm], np.r_[self.kappa, kappa]
            self.flips = list(self.sim.flips)
            self._progress.append((time.perf_counter(), self.time))
            if len(self.t) > HISTORY_LENGTH:
                thin = np.r_[np.arange(0, len(self.t) - 1, 2), len(self.t) - 1]
                self.t, self.pos, self.zm, self.kappa = (a[thin] for a in (self.t, self.pos, self.zm, self.kappa))

    def history(self, t_from: float, t_to: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The samples with ``t_from < t ≤ t_to``: times, z_m, κ."""
        with self._lock:
            i, j = np.searchsorted(self.t, [t_from, t_to], side="right")
            return self.t[i:j], self.zm[i:j], self.kappa[i:j]

    def state(self, t: float) -> tuple[float, np.ndarray, list]:
        """The last sample at or before ``t``: its time, positions (N, 3), and the flips until then."""
        with self._lock:
            i = max(int(np.searchsorted(self.t, t, side="right")) - 1, 0)
            ts = float(self.t[i])
            return ts, self.pos[i], [f for f in self.flips if f.time <= ts]

    def stop(self) -> None:
        """End the worker thread (it finishes the chunk it computes)."""
        with self._wake:
            self._stopped = True
            self._wake.notify()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=5.0)

    def dataset(self):
        """The trajectory so far (thinned when long) as fibersim's Dataset."""
        from fibersim.trajectory import to_dataset

        with self._lock:
            t, pos = self.t.copy(), self.pos.copy()
        ds = to_dataset(self.sim, t, pos, error=self.error)  # (it reads the flips once: the thread may add one)
        ds.attrs["app_note"] = f"recorded by the fibersim app: at most {HISTORY_LENGTH} samples, older ones thinned"
        return ds

    def netcdf_bytes(self) -> io.BytesIO:
        """The trajectory so far (`dataset`) as NetCDF bytes in fibersim's format (the app's download)."""
        fd, tmp = tempfile.mkstemp(suffix=".nc")
        os.close(fd)
        try:
            fs.save(self.dataset(), tmp)
            with open(tmp, "rb") as f:
                return io.BytesIO(f.read())
        finally:
            os.unlink(tmp)


_runs: dict[tuple, Run] = {}
_runs_lock = threading.Lock()


def acquire(model: fs.FiberModel, replay=None) -> Run:
    """The run of ``model``: the one already running for someone else, else a new one (computed once).

    With ``replay`` (a saved trajectory of ``model``, fibersim's Dataset) the run starts as that trajectory and
    continues from its end (`Run.from_dataset`); such runs are shared among those who ask with the same replay.
    """
    key = model_key(model)
    if replay is not None:  # the same saved trajectory: the same model, end and number of samples
        key = (key, "replay", float(replay["time"][-1]), int(replay.sizes["time"]))
    with _runs_lock:
        run = _runs.get(key)
        if run is None:
            run = Run(model) if replay is None else Run.from_dataset(model, replay)
            run.key = key
            _runs[key] = run
        run.watchers += 1
        return run


def release(run: Run | None, watcher: int) -> None:
    """``watcher`` leaves ``run``; the last one out stops it."""
    if run is None:
        return
    run.unwant(watcher)
    with _runs_lock:
        run.watchers -= 1
        if run.watchers > 0:
            return
        if _runs.get(run.key) is run:
            del _runs[run.key]
    run.stop()


def running() -> list[Run]:
    """The runs now shared in this process."""
    with _runs_lock:
        return list(_runs.values())
