"""Timing helpers and the machine description for the benchmarks (shared, noisy 2-core machines)."""

from __future__ import annotations

import os
import platform
import subprocess
import time

import numpy as np

from fibersim import integrate as ig


def best_time(fn, budget: float = 0.05, repeats: int = 5) -> float:
    """Seconds per repetition of ``fn(reps)``: ``reps`` calibrated to fill ``budget``, min over ``repeats``."""
    fn(1)
    reps = 1
    while True:
        t0 = time.perf_counter()
        fn(reps)
        dt = time.perf_counter() - t0
        if dt >= budget / 4 or reps >= 1 << 24:
            break
        reps *= 4
    reps = max(1, int(reps * budget / max(dt, 1e-9)))
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(reps)
        best = min(best, (time.perf_counter() - t0) / reps)
    return best


def best_times(fns: dict, budget: float = 0.05, repeats: int = 7) -> dict:
    """Like `best_time` for several ``fn(reps)`` at once, interleaved: each round times every function once.

    On a loaded machine this keeps the ratios between the functions meaningful
    (each round sees about the same load); the min over rounds is returned.
    """
    reps = {}
    for name, fn in fns.items():
        fn(1)
        r = 1
        while True:
            t0 = time.perf_counter()
            fn(r)
            dt = time.perf_counter() - t0
            if dt >= budget / 4 or r >= 1 << 24:
                break
            r *= 4
        reps[name] = max(1, int(r * budget / max(dt, 1e-9)))
    best = dict.fromkeys(fns, float("inf"))
    for _ in range(repeats):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            fn(reps[name])
            best[name] = min(best[name], (time.perf_counter() - t0) / reps[name])
    return best


def per_call(fn, budget: float) -> float:
    """Seconds per call of ``fn()`` from Python, calls repeated to fill ``budget`` (one sample)."""
    fn()
    n = 0
    t0 = time.perf_counter()
    while True:
        fn()
        n += 1
        dt = time.perf_counter() - t0
        if dt >= budget:
            return dt / n


def load() -> str:
    """The 1, 5 and 15 minute load averages."""
    return "{:.2f} {:.2f} {:.2f}".format(*os.getloadavg())


def machine() -> dict:
    """CPU model, core counts, versions and the commit, for docs/performance.md."""
    import numba
    import numpy
    import scipy

    model = "unknown"
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        env = {k: v for k, v in os.environ.items() if k not in ("OMP_NUM_THREADS", "OMP_THREAD_LIMIT")}
        nproc = subprocess.run(["nproc"], capture_output=True, text=True, check=True, env=env).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        nproc = str(len(os.sched_getaffinity(0)))
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--", "fibersim"], capture_output=True, text=True, check=True
        ).stdout.strip()
        commit += " (fibersim/ modified)" if dirty else ""
    except (OSError, subprocess.CalledProcessError):
        commit = "unknown"
    return {
        "cpu": model,
        "nproc": nproc,
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "numba": numba.__version__,
        "scipy": scipy.__version__,
        "commit": commit,
        "threads": {k: os.environ.get(k, "") for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "NUMBA_NUM_THREADS")},
    }


def drive(stepper, model, t_end: float, dt_sample: float = 1.0) -> dict:
    """Run ``stepper`` (e.g. ``integrate.advance``) from the model's initial state to ``t_end``.

    A minimal driver (no downstream re-centring, flips located with
    ``integrate.locate``), so that steppers compare like for like.
    """
    y = model.initial_positions().reshape(-1).copy()
    args = (
        model.hydro_code, bool(model.walls), float(model.h), model.flow.coefficients,
        np.array([model.k, model.l0, model.A], dtype=np.float64), float(model.rtol), float(model.atol),
        float(model.max_step),
    )  # fmt: skip
    t, dt, t_sample = 0.0, 1e-2, 0.0
    flips, n_steps, status = [], 0, ig.DONE
    buf = np.empty((4000 + 3, y.size))
    tbuf = np.empty(buf.shape[0])
    t0 = time.perf_counter()
    while t < t_end:
        t_stop = min(t_end, t + 4000 * dt_sample)
        res = stepper(y, t, dt, t_stop, t_sample, dt_sample, buf, tbuf, *args)
        status, t, y, dt, _, t_sample, t_prev, y_prev, f_prev, f, nst, _ = res
        n_steps += nst
        if status == ig.FLIP:
            theta = ig.locate(y_prev, f_prev, y, f, t - t_prev, ig.FLIP, float(model.h))
            yf = ig.hermite(y_prev, f_prev, y, f, t - t_prev, theta)
            zbar = yf[2::3].mean()
            flips.append((t_prev + theta * (t - t_prev), min(zbar, model.h - zbar)))
        elif status not in (ig.DONE, ig.BUFFER_FULL):
            break
        y = y.copy()
    return {"wall": time.perf_counter() - t0, "status": int(status), "t": t, "n_steps": n_steps, "flips": flips}


def bent_fiber_state():
    """The levels' common test state: N = 10, walls, after 100 t0 of A = 0.5 from z0 = 8 at ``sd``.

    Returns ``(sim, pos (N, 3), model, elastic force (N, 3), flow coefficients)``.
    """
    import fibersim as fs

    sim = fs.Simulation(fs.FiberModel(N=10, A=0.5, z0=8.0, hydrodynamics="sd"))
    sim.advance(100.0, 100.0)
    pos = np.ascontiguousarray(sim.positions)
    m = sim.model
    return sim, pos, m, fs.forces.elastic_force(pos, m.k, m.l0, m.A), m.flow.coefficients
