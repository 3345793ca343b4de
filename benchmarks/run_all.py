"""The benchmark figures (a)–(d) of docs/performance.md in one run: ``python -m benchmarks.run_all [--quick]``.

(a) one velocity evaluation, numba kernels vs the NumPy reference;
(b) time to an accumulation plane, ROS34PW2 stepper vs fixed-step RK4 (dt = 0.01);
(c) throughput in time units per wall second on one core;
(d) where a step's time goes, ``parallel=True`` and BLAS threads.

Every ratio is formed from timings taken in the same run, interleaved where
possible; the machine's load is recorded before and after each section. The
run is single-threaded (OpenBLAS and numba set to 1 thread) except where
threads are what is measured. Numba compiles into a fresh cache directory
(``cache=True`` does not notice edits of callees in other files, so a stale
project cache can silently run old kernels); ``--project-cache`` uses the
project's cache instead. Results go to ``benchmarks/results/last_run.json``
(``--json`` to change) and a summary is printed; ``--markdown`` prints the
tables of docs/performance.md.
"""

from __future__ import annotations

import os
import sys
import tempfile

# before numpy / numba are imported
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
if "--project-cache" not in sys.argv:
    os.environ.setdefault("NUMBA_CACHE_DIR", tempfile.mkdtemp(prefix="fibersim-bench-numba-"))

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import subprocess  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import numba as nb  # noqa: E402
import numpy as np  # noqa: E402

import fibersim as fs  # noqa: E402
from fibersim import integrate as ig  # noqa: E402
from fibersim import levels as registry  # noqa: E402
from fibersim.flow import poiseuille  # noqa: E402
from fibersim.hydro.velocity import bead_velocity  # noqa: E402

from . import reference_numpy as ref  # noqa: E402
from .kernels_parallel import bead_velocity_par, stresslet_matrices_par, translational_mobility_par  # noqa: E402
from .profile_step import component_times, step_breakdown, test_state  # noqa: E402
from .rk4 import run_rk4  # noqa: E402
from .timing import best_times, drive, load, machine, per_call  # noqa: E402

warnings.filterwarnings("ignore", category=nb.NumbaPerformanceWarning)
H = 50.0
FLOW = poiseuille(H).coefficients
#: every hydrodynamic level of the registry by name → code (the kernel section times each one asked for)
LEVELS = {level.name: level.code for level in registry.LEVELS}
#: the levels the kernel section times by default: the interacting ones the app offers
DEFAULT_KERNEL_LEVELS = tuple(level.name for level in registry.LEVELS if level.live and level.name != "none")
#: the levels `benchmarks.reference_numpy.velocity` implements: only these get a NumPy timing and agreement
REFERENCE_LEVELS = ("none", "rpy", "fts")
TARGETS = {
    "kernel_N20": 30.0,
    "accumulation": 20.0,
    "throughput_N10": 2000.0,
}


def log(msg: str) -> None:
    print(msg, flush=True)


# ------------------------------------------------------------------ (a) kernel
def bench_kernel(quick: bool, levels: tuple[str, ...] = DEFAULT_KERNEL_LEVELS) -> dict:
    """One velocity evaluation per level and N: the numba kernel, and the NumPy reference where there is one."""
    sizes = (5, 10, 20, 40)
    reps = 3 if quick else 7
    budget = 0.05 if quick else 0.15
    rows = []
    for n in sizes:
        pos = test_state(n)
        force = np.random.default_rng(n).standard_normal((n, 3))
        for name in levels:
            rows.append(_kernel_row(n, name, LEVELS[name], pos, force, reps, budget))
            r = rows[-1]
            if r["numpy_us_median"] is None:
                log(f"  N={n:2d} {name}: numba {r['numba_us_median']:8.1f} us (no NumPy reference)")
                continue
            log(
                f"  N={n:2d} {name}: numba {r['numba_us_median']:8.1f} us, numpy {r['numpy_us_median']:9.1f} us, "
                f"ratio {r['ratio_median']:6.1f} (mins {r['ratio_of_mins']:6.1f}), agree {r['agreement']:.1e}"
            )
    return {"rows": rows, "repeats": reps, "walls": True, "state": "profile_step.test_state(N), random forces"}


def _kernel_row(n: int, name: str, level: int, pos: np.ndarray, force: np.ndarray, reps: int, budget: float) -> dict:
    """Timings of one level at one N, interleaved with the NumPy reference's where it has one."""
    u_nb = bead_velocity(pos, force, level, True, H, FLOW)
    has_ref = name in REFERENCE_LEVELS
    t_nb, t_np = [], []
    for _ in range(reps):  # interleaved, so that both see the same load
        t_nb.append(per_call(lambda: bead_velocity(pos, force, level, True, H, FLOW), budget))
        if has_ref:
            t_np.append(per_call(lambda: ref.velocity(pos, force, level, True, H, FLOW), budget))
    row = {"N": n, "level": name, "numba_us_median": 1e6 * float(np.median(t_nb)), "numba_us_min": 1e6 * min(t_nb)}
    row |= dict.fromkeys(("numpy_us_median", "numpy_us_min", "ratio_median", "ratio_of_mins", "agreement"))
    if has_ref:
        u_np = ref.velocity(pos, force, level, True, H, FLOW)
        row.update(
            numpy_us_median=1e6 * float(np.median(t_np)),
            numpy_us_min=1e6 * min(t_np),
            ratio_median=float(np.median([b / a for a, b in zip(t_nb, t_np, strict=True)])),
            ratio_of_mins=min(t_np) / min(t_nb),
            agreement=float(np.max(np.abs(u_nb - u_np)) / np.max(np.abs(u_np))),
        )
    return row


# ------------------------------------------------------------------ (b) accumulation plane
def aitken(z: np.ndarray) -> float:
    """Limit of a geometrically converging sequence from three evenly spaced terms of its tail."""
    k = max(1, len(z) // 6)
    x1, x2, x3 = z[-1 - 2 * k], z[-1 - k], z[-1]
    den = (x3 - x2) - (x2 - x1)
    return float(x3 - (x3 - x2) ** 2 / den) if abs(den) > 1e-14 else float(x3)


def bench_accumulation(quick: bool, z0: float, rk4_full: bool) -> dict:
    """N = 10 to its plane with walls (fts): our stepper's wall time to reach it against RK4 at dt = 0.01."""
    out = {"N": 10, "A": 2.0, "walls": True, "hydro": "fts", "z0_requested": 4.0, "z0": z0}
    # the requested z0 = 4: does it reach a plane at all?
    sim4 = fs.Simulation(fs.FiberModel(N=10, A=2.0, z0=4.0))
    sim4.advance(2000.0, 10.0)
    out["z0_4"] = str(sim4.event) if sim4.event else f"{len(sim4.flips)} flips, no wall contact by t = 2000"
    log(f"  z0 = 4: {out['z0_4']}")

    model = fs.FiberModel(N=10, A=2.0, z0=z0)
    ft, zf = _long_run(model, 30000.0 if quick else 80000.0, out)
    t_reach = out["t_reach"]
    # our stepper, timed to t_reach (again after RK4, so that both see the load of the same stretch of time)
    n_ours = 1 if quick else 3
    walls_before, steps_ours = _time_ours(model, t_reach, n_ours)
    log(f"  ours to t_reach: {', '.join(f'{w:.2f}' for w in walls_before)} s, {steps_ours} steps")
    rk = _rk4_stretch(model, quick, rk4_full, t_reach)
    walls_after, _ = _time_ours(model, t_reach, n_ours)
    walls_ours = walls_before + walls_after
    ours = float(np.median(walls_ours))
    out.update(ours_wall_s=walls_ours, ours_wall_median_s=ours, ours_steps=steps_ours)
    log(f"  ours to t_reach after RK4: {', '.join(f'{w:.2f}' for w in walls_after)} s; median of all {ours:.2f} s")
    _compare_rk4(out, rk, ft, zf, rk4_full)
    return out


def _reach(z_f: np.ndarray, z_c: float) -> int:
    """Index of the first flip from which every z_f stays within 0.1 of ``z_c``."""
    far = np.nonzero(np.abs(z_f - z_c) > 0.1)[0]
    return int(far[-1] + 1) if far.size else 0


def _long_run(model, t_long: float, out: dict) -> tuple[np.ndarray, np.ndarray]:
    """Our stepper to ``t_long``: its flips' times and z_f; the extrapolated plane and its reach into ``out``."""
    sim = fs.Simulation(model)
    t0 = time.perf_counter()
    sim.advance(t_long, 100.0)
    wall_long = time.perf_counter() - t0
    if sim.event:
        raise RuntimeError(f"accumulation run stopped: {sim.event}")
    ft = np.array([f.time for f in sim.flips])
    zf = np.array([f.z_f for f in sim.flips])
    z_final = aitken(zf)
    i_reach = _reach(zf, z_final)
    t_reach = float(ft[i_reach])
    out.update(
        t_long=t_long,
        wall_long_s=wall_long,
        n_flips_long=len(zf),
        z_f_last=float(zf[-1]),
        z_c_extrapolated=z_final,
        flip_reach=i_reach + 1,
        t_reach=t_reach,
        z_f_at_reach=float(zf[i_reach]),
    )
    log(f"  ours to t = {t_long:.0f}: {wall_long:.2f} s, {len(zf)} flips, last z_f {zf[-1]:.4f}, z_c ≈ {z_final:.4f}")
    log(f"  within 0.1 of z_c from flip {i_reach + 1} at t = {t_reach:.1f} (z_f = {zf[i_reach]:.4f})")
    return ft, zf


def _time_ours(model, t_reach: float, k: int) -> tuple[list[float], int]:
    """Wall seconds of ``k`` fresh runs of our stepper to just past ``t_reach``, and the steps of one."""
    walls, steps = [], 0
    for _ in range(k):
        s = fs.Simulation(model)
        t0 = time.perf_counter()
        s.advance(t_reach + 1.0, 100.0)
        walls.append(time.perf_counter() - t0)
        steps = s.n_steps
    return walls, steps


def _rk4_stretch(model, quick: bool, rk4_full: bool, t_reach: float) -> dict:
    """RK4 at dt = 0.01 on the same rhs over a stretch (to past ``t_reach`` if ``rk4_full``), and its rate."""
    dt = 0.01
    run_rk4(model, 1.0, dt)  # compile
    t_stretch = 400.0 if quick else 1900.0
    if rk4_full:
        t_stretch = t_reach + 800.0
    t0 = time.perf_counter()
    rk = run_rk4(model, t_stretch, dt)
    wall_stretch = time.perf_counter() - t0
    rates = [wall_stretch / t_stretch]
    for _ in range(0 if quick else 2):
        t0 = time.perf_counter()
        run_rk4(model, 100.0, dt)
        rates.append((time.perf_counter() - t0) / 100.0)
    return {"run": rk, "dt": dt, "t_stretch": t_stretch, "wall_stretch": wall_stretch, "rates": rates}


def _compare_rk4(out: dict, rk4: dict, ft: np.ndarray, zf: np.ndarray, rk4_full: bool) -> None:
    """RK4's flips against ours, its wall time to t_reach (measured or extrapolated) and the ratio, into ``out``."""
    rk, dt, t_stretch, wall_stretch = rk4["run"], rk4["dt"], rk4["t_stretch"], rk4["wall_stretch"]
    t_reach, z_final, ours = out["t_reach"], out["z_c_extrapolated"], out["ours_wall_median_s"]
    rate = float(np.median(rk4["rates"]))
    n_common = min(len(rk["flip_times"]), len(ft))
    dz = np.abs(rk["z_f"][:n_common] - zf[:n_common])
    dtf = np.abs(rk["flip_times"][:n_common] - ft[:n_common]) / ft[:n_common]
    rk4_reach = rate * t_reach if not rk4_full else wall_stretch * t_reach / t_stretch
    out.update(
        rk4_dt=dt,
        rk4_status=rk["status"],
        rk4_stretch_t=t_stretch,
        rk4_stretch_wall_s=wall_stretch,
        rk4_s_per_t0=rk4["rates"],
        rk4_s_per_t0_median=rate,
        rk4_steps=rk["n_steps"],
        rk4_extrapolated=not rk4_full,
        rk4_wall_to_reach_s=rk4_reach,
        flips_compared=n_common,
        max_dz_f=float(dz.max()) if n_common else None,
        max_rel_dt_f=float(dtf.max()) if n_common else None,
        ratio=rk4_reach / ours,
    )
    if rk4_full and len(rk["z_f"]):
        out["rk4_z_f_last"] = float(rk["z_f"][-1])
        out["rk4_z_f_minus_z_c"] = float(rk["z_f"][-1] - z_final)
        i_rk = _reach(rk["z_f"], z_final)
        out["rk4_t_reach"] = float(rk["flip_times"][i_rk]) if i_rk < len(rk["z_f"]) else None
        log(f"  RK4 within 0.1 of z_c from flip {i_rk + 1} at t = {out['rk4_t_reach']}")
    log(
        f"  RK4 dt={dt}: {rate * 1e3:.2f} ms per t0 ({'measured to ' if rk4_full else 'on '}t = {t_stretch:.0f}); "
        f"{'measured' if rk4_full else 'extrapolated'} to t_reach: {rk4_reach:.0f} s"
    )
    log(
        f"  {n_common} flips compared: max |dz_f| = {out['max_dz_f']:.1e}, max rel dt_f = {out['max_rel_dt_f']:.1e}; "
        f"ratio RK4 / ours = {out['ratio']:.0f}"
    )


# ------------------------------------------------------------------ (c) throughput
def bench_throughput(quick: bool) -> dict:
    configs = [(10, 2.0, 6.0), (10, 0.2, 12.5), (20, 2.0, 12.5), (20, 0.2, 12.5)]
    rows = []
    for n, a_bend, z0 in configs:
        span = 600.0 if quick else 2000.0  # windows of a few flips: the step count varies along a tumbling orbit
        sim = fs.Simulation(fs.FiberModel(N=n, A=a_bend, z0=z0))
        sim.advance(200.0, 1.0)  # compile + transient
        rates, steps, us_step, walls = [], [], [], []
        for _ in range(3 if quick else 5):
            t_start, s0 = sim.time, sim.n_steps
            t0 = time.perf_counter()
            sim.advance(t_start + span, 1.0)
            wall = time.perf_counter() - t0
            walls.append(wall)
            rates.append((sim.time - t_start) / wall)
            steps.append((sim.n_steps - s0) / (sim.time - t_start))
            us_step.append(1e6 * wall / max(1, sim.n_steps - s0))
        rows.append(
            {
                "N": n,
                "A": a_bend,
                "z0": z0,
                "t_window": [200.0, float(sim.time)],
                "t0_per_s": rates,
                "t0_per_s_total": span * len(walls) / sum(walls),
                "t0_per_s_median": float(np.median(rates)),
                "t0_per_s_best": float(max(rates)),
                "steps_per_t0_windows": steps,
                "steps_per_t0": float(np.mean(steps)),
                "us_per_step_windows": us_step,
                "us_per_step": float(np.median(us_step)),
            }
        )
        r = rows[-1]
        log(
            f"  N={n} A={a_bend} z0={z0}: {r['t0_per_s_total']:.0f} t0/s over {span * len(walls):.0f} t0 "
            f"(windows {', '.join(f'{x:.0f}' for x in rates)}), {r['steps_per_t0']:.3f} steps/t0, "
            f"{r['us_per_step']:.0f} us/step"
        )
    return {"rows": rows, "dt_sample": 1.0, "threads": 1}


# ------------------------------------------------------------------ (d) profile, threads
def bench_profile(quick: bool) -> dict:
    out = {"components": {}, "breakdown": {}, "measured_step_us": {}}
    for n in (10, 20) if quick else (10, 20, 40):
        t = component_times(n, budget=0.02 if quick else 0.05)
        b = step_breakdown(t)
        m = fs.FiberModel(N=n, A=2.0, z0=12.5)
        drive(ig.advance, m, 10.0)
        r = drive(ig.advance, m, 300.0 if quick else 1000.0)
        out["components"][n] = {k: 1e6 * v for k, v in t.items()}
        out["breakdown"][n] = {k: 1e6 * v for k, v in b.items()}
        out["measured_step_us"][n] = 1e6 * r["wall"] / r["n_steps"]
        tot = sum(b.values())
        log(f"  N={n}: modelled step {1e6 * tot:.0f} us, measured {out['measured_step_us'][n]:.0f} us")
        for k, v in b.items():
            log(f"    {k:32s} {1e6 * v:9.1f} us  {100 * v / tot:5.1f} %")
        for k, v in t.items():
            log(f"      {k:50s} {1e6 * v:9.2f} us")
    return out


def bench_parallel(quick: bool) -> dict:
    """Serial core builders vs ``prange`` copies on 1 and on all numba threads; the fts velocity likewise."""
    from fibersim.hydro.rpy import translational_mobility
    from fibersim.hydro.stresslets import stresslet_matrices

    rows = []
    budget = 0.02 if quick else 0.05
    n_threads = nb.config.NUMBA_NUM_THREADS
    for n in (10, 40):
        pos = test_state(n)
        force = np.random.default_rng(n).standard_normal((n, 3))
        cases = {
            "M^UF (RPY + walls)": (
                lambda r: [translational_mobility(pos, True, H) for _ in range(r)],  # noqa: B023
                lambda r: [translational_mobility_par(pos, True, H) for _ in range(r)],  # noqa: B023
            ),
            "M^US, M^ES": (
                lambda r: [stresslet_matrices(pos) for _ in range(r)],  # noqa: B023
                lambda r: [stresslet_matrices_par(pos) for _ in range(r)],  # noqa: B023
            ),
            "fts velocity": (
                lambda r: [bead_velocity(pos, force, 2, True, H, FLOW) for _ in range(r)],  # noqa: B023
                lambda r: [bead_velocity_par(pos, force, 2, True, H, FLOW) for _ in range(r)],  # noqa: B023
            ),
        }
        agree = float(
            np.max(
                np.abs(bead_velocity_par(pos, force, 2, True, H, FLOW) - bead_velocity(pos, force, 2, True, H, FLOW))
            )
        )
        for what, (serial, par) in cases.items():
            variants = {
                "serial_us": (1, serial),
                "prange_1_thread_us": (1, par),
                f"prange_{n_threads}_threads_us": (n_threads, par),
            }
            fns = {k: _with_threads(th, fn) for k, (th, fn) in variants.items()}
            row = {"N": n, "what": what, "agreement": agree}
            row.update({k: 1e6 * v for k, v in best_times(fns, budget, repeats=7).items()})
            nb.set_num_threads(1)
            rows.append(row)
            log("  " + ", ".join(f"{k} {v:.1f}" if isinstance(v, float) else f"{k} {v}" for k, v in row.items()))
    return {
        "rows": rows,
        "numba_threads": n_threads,
        "threading_layer": _threading_layer(),
        "timing": "min of 7 interleaved rounds",
    }


def _with_threads(threads: int, fn):
    def run(reps):
        nb.set_num_threads(threads)
        return fn(reps)

    return run


def _threading_layer() -> str:
    try:
        return nb.threading_layer()
    except ValueError:
        return "not initialised"


_BLAS_SNIPPET = """
import time, numpy as np
from fibersim.hydro.velocity import bead_velocity
from fibersim.flow import poiseuille
from benchmarks.profile_step import test_state
flow = poiseuille(50.0).coefficients
out = {}
for n in (20, 40):
    pos = test_state(n); f = np.random.default_rng(n).standard_normal((n, 3))
    bead_velocity(pos, f, 2, True, 50.0, flow)
    best = 1e9
    for _ in range(5):
        t0 = time.perf_counter(); k = 0
        while time.perf_counter() - t0 < 0.1:
            bead_velocity(pos, f, 2, True, 50.0, flow); k += 1
        best = min(best, (time.perf_counter() - t0) / k)
    out[n] = best * 1e6
print(out)
"""


def bench_blas_threads() -> dict:
    """fts velocity at N = 20, 40 with OpenBLAS on 1 thread and on all cores (a subprocess each)."""
    res = {}
    for threads in ("1", str(os.cpu_count())):
        env = dict(os.environ, OPENBLAS_NUM_THREADS=threads, OMP_NUM_THREADS=threads)
        p = subprocess.run(
            [sys.executable, "-c", _BLAS_SNIPPET], env=env, capture_output=True, text=True, cwd=_root(), check=False
        )
        res[threads] = p.stdout.strip() or p.stderr.strip()[-300:]
        log(f"  OPENBLAS_NUM_THREADS={threads}: fts velocity us {res[threads]}")
    return res


def _root() -> str:
    return str(Path(__file__).resolve().parent.parent)


# ------------------------------------------------------------------ report
def markdown(res: dict) -> str:
    """The tables of docs/performance.md from a results dict."""
    lines = []
    a = res["kernel"]["rows"]
    lines += [
        "| N | level | numba (µs, median) | NumPy reference (µs, median) | ratio (median of interleaved pairs) |",
        "|---|---|---|---|---|",
    ]
    for r in a:
        if r["numpy_us_median"] is None:
            lines.append(f"| {r['N']} | {r['level']} | {r['numba_us_median']:.1f} | – | – |")
            continue
        lines.append(
            f"| {r['N']} | {r['level']} | {r['numba_us_median']:.1f} | {r['numpy_us_median']:.0f} | "
            f"**{r['ratio_median']:.0f}×** |"
        )
    b = res["accumulation"]
    lines += [
        "",
        f"z_c ≈ {b['z_c_extrapolated']:.4f} (Aitken on the z_f sequence to t = {b['t_long']:.0f}); "
        f"within 0.1 from flip {b['flip_reach']} at t_reach = {b['t_reach']:.0f}.",
        "",
        "| integrator | wall time to t_reach (s) | how |",
        "|---|---|---|",
        f"| ROS34PW2 (ours, rtol = atol = 1e-6) | {b['ours_wall_median_s']:.2f} | measured, median of "
        f"{len(b['ours_wall_s'])} (half before, half after RK4), {b['ours_steps']} steps |",
        f"| RK4, dt = 0.01 | {b['rk4_wall_to_reach_s']:.0f} | "
        + (
            f"extrapolated: {1e3 * b['rk4_s_per_t0_median']:.2f} ms per t0 measured on [0, {b['rk4_stretch_t']:.0f}]"
            if b["rk4_extrapolated"]
            else f"measured to t = {b['rk4_stretch_t']:.0f}"
        )
        + " |",
        f"| **ratio** | **{b['ratio']:.0f}×** | {b['flips_compared']} flips compared: max |Δz_f| = "
        f"{b['max_dz_f']:.1e}, max relative Δt_f = {b['max_rel_dt_f']:.1e} |",
    ]
    c = res["throughput"]["rows"]
    lines += [
        "",
        "| N | A | z0 | t0 per wall second (median) | steps per t0 | µs per step |",
        "|---|---|---|---|---|---|",
    ]
    for r in c:
        lines.append(
            f"| {r['N']} | {r['A']} | {r['z0']} | **{r['t0_per_s_median']:.0f}** | {r['steps_per_t0']:.3f} | "
            f"{r['us_per_step']:.0f} |"
        )
    p = res["profile"]
    for n, b in p["breakdown"].items():
        tot = sum(b.values())
        lines += ["", f"N = {n}: modelled step {tot:.0f} µs, measured {p['measured_step_us'][n]:.0f} µs per step", ""]
        lines += ["| part of a step | µs | share |", "|---|---|---|"]
        lines += [f"| {k} | {v:.1f} | {100 * v / tot:.0f} % |" for k, v in b.items()]
        lines += ["", "| component (one call) | µs |", "|---|---|"]
        lines += [f"| {k} | {v:.2f} |" for k, v in p["components"][n].items()]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.run_all", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="shorter runs and fewer repeats (about 2 minutes)")
    ap.add_argument("--z0", type=float, default=4.25, help="initial height for (b) (the requested 4 hits the wall)")
    ap.add_argument("--rk4-full", action="store_true", help="run RK4 all the way to t_reach instead of extrapolating")
    ap.add_argument("--only", default="abcd", help="sections to run, e.g. 'ac'")
    ap.add_argument(
        "--levels", nargs="+", choices=list(LEVELS), default=list(DEFAULT_KERNEL_LEVELS),
        help="hydrodynamic levels of (a), from the registry (default: the app's interacting levels)",
    )  # fmt: skip
    ap.add_argument("--json", default=str(Path(__file__).parent / "results" / "last_run.json"))
    ap.add_argument("--markdown", action="store_true", help="print the tables for docs/performance.md")
    ap.add_argument("--project-cache", action="store_true", help="use fibersim's own numba cache (may be stale)")
    args = ap.parse_args(argv)

    nb.set_num_threads(1)
    res = {"machine": machine(), "quick": args.quick, "numba_cache": os.environ.get("NUMBA_CACHE_DIR", "project")}
    res["started"] = time.strftime("%Y-%m-%d %H:%M:%S")
    log(f"machine: {res['machine']}")
    t0 = time.perf_counter()
    fs.Simulation(fs.FiberModel(N=10, A=2.0, z0=6.0)).advance(5.0, 1.0)
    ref.velocity(test_state(5), np.zeros((5, 3)), 2, True, H, FLOW)
    res["compile_s"] = time.perf_counter() - t0
    log(f"compile + first run: {res['compile_s']:.1f} s")
    sections = [
        ("a", "kernel", lambda: bench_kernel(args.quick, tuple(args.levels))),
        ("b", "accumulation", lambda: bench_accumulation(args.quick, args.z0, args.rk4_full)),
        ("c", "throughput", lambda: bench_throughput(args.quick)),
        ("d", "profile", lambda: bench_profile(args.quick)),
        ("d", "parallel", lambda: bench_parallel(args.quick)),
        ("d", "blas_threads", bench_blas_threads),
    ]
    for key, name, fn in sections:
        if key not in args.only:
            continue
        before = load()
        log(f"({key}) {name}   [load {before}]")
        s = time.perf_counter()
        res[name] = fn()
        res[name]["load_before"] = before
        res[name]["load_after"] = load()
        res[name]["wall_s"] = time.perf_counter() - s
    res["total_s"] = time.perf_counter() - t0

    summary = {}
    if "kernel" in res:
        r20 = [r for r in res["kernel"]["rows"] if r["N"] == 20 and r["ratio_median"] is not None]
        compared = ", ".join(r["level"] for r in r20)
        summary[f"kernel ratio at N = 20 ({compared})"] = [round(r["ratio_median"], 1) for r in r20]
        summary["kernel target ≥ 30× met"] = all(r["ratio_median"] >= TARGETS["kernel_N20"] for r in r20)
    if "accumulation" in res:
        b = res["accumulation"]
        summary["accumulation ratio"] = round(b["ratio"], 1)
        summary["accumulation target ≥ 20× met"] = b["ratio"] >= TARGETS["accumulation"]
    if "throughput" in res:
        r10 = [r["t0_per_s_total"] for r in res["throughput"]["rows"] if r["N"] == 10]
        summary["throughput N = 10 (t0/s)"] = [round(x) for x in r10]
        summary["throughput target ≥ 2000 met"] = min(r10) >= TARGETS["throughput_N10"]
    res["summary"] = summary
    log("summary: " + json.dumps(summary, ensure_ascii=False))
    path = Path(args.json)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(res, indent=1, default=_jsonable, ensure_ascii=False))
    log(f"results: {path}  (total {res['total_s']:.0f} s)")
    if args.markdown and all(k in res for k in ("kernel", "accumulation", "throughput", "profile")):
        print(markdown(res))
    return 0


def _jsonable(x):
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return str(x)


if __name__ == "__main__":
    raise SystemExit(main())
