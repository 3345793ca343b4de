"""Where an ``sd`` evaluation's time goes, and its throughput (docs/performance.md).

Per call (ms, best of 7 calibrated loops): ``sd_velocity`` (a stage evaluation), ``sd_mobility_and_ambient`` (the
Jacobian's mobility, once per step), ``sd_lubrication`` and the walled ``grand_mobility``; then
``Simulation.advance`` over 300 t0 (t0/s); beside them a dense solve of the 11N × 11N size of ``sd``'s mixed problem
and an ``fts`` evaluation, and what an evaluation would still cost against ``fts``'s with the far field held (the
lubrication and the solve: ``held_far_field_floor_over_fts``); and how fast that solve would converge refined with
the matrix factorised at the step's start (``refinement_radius_*``, one refinement iteration ``refine_iteration_ms``).
N = 10, walls, a fiber after 100 t0 of A = 0.5 from z0 = 8.
To compare two checkouts, alternate them on one machine, e.g.::

    for r in 1 2 3; do for w in ../base .; do PYTHONPATH=$w OPENBLAS_NUM_THREADS=1 \\
        python -m benchmarks.sd_parts; done; done
"""

from __future__ import annotations

import json
import time

import numpy as np
import scipy.linalg

import fibersim as fs
from benchmarks.timing import bent_fiber_state, best_time, load
from fibersim.hydro import stokesian as st
from fibersim.hydro import velocity
from fibersim.units import HYDRO_CODE


def best_ms(fn, *args) -> float:
    """Milliseconds per call of ``fn(*args)`` (`benchmarks.timing.best_time`)."""

    def calls(reps: int) -> None:
        for _ in range(reps):
            fn(*args)

    return 1e3 * best_time(calls, budget=0.1, repeats=7)


def refinement_radius(pos: np.ndarray, force: np.ndarray, m, flow: np.ndarray, dt: float) -> float:
    """Spectral radius of ``I − A(y)⁻¹ A(y + dt v)`` (A: ``sd``'s mixed matrix, v its velocities at y): the error
    factor per iteration of a solve at the stage ``y + dt v`` refined with A factorised at the step's start y."""
    a0 = st._sd_system(pos, True, m.h, flow)[0]
    moved = np.ascontiguousarray(pos + dt * st.sd_velocity(pos, force, True, m.h, flow))
    a1 = st._sd_system(moved, True, m.h, flow)[0]
    return float(np.max(np.abs(np.linalg.eigvals(np.eye(len(a0)) - np.linalg.solve(a0, a1)))))


def main() -> None:
    sim, pos, m, force, flow = bent_fiber_state()
    fs.compile_levels(("fts", "sd"))
    a = np.random.default_rng(0).standard_normal((11 * m.N, 11 * m.N))
    spd, rhs = a @ a.T + 11 * m.N * np.eye(11 * m.N), np.ones(11 * m.N)
    out = {
        "source": fs.__file__,
        "load": load(),
        "velocity_ms": best_ms(st.sd_velocity, pos, force, True, m.h, flow),
        "mobility_ms": best_ms(st.sd_mobility_and_ambient, pos, True, m.h, flow),
        "lubrication_ms": best_ms(st.sd_lubrication, pos, True, m.h),
        "grand_mobility_walls_ms": best_ms(st.grand_mobility, pos, True, m.h),
        "solve_11N_ms": best_ms(np.linalg.solve, spd, rhs),  # a dense solve of sd's size (its mixed problem)
        "fts_velocity_ms": best_ms(velocity.VELOCITY_AT_LEVEL[HYDRO_CODE["fts"]], pos, force, True, m.h, flow),
    }
    lu = scipy.linalg.lu_factor(spd)
    out["refine_iteration_ms"] = best_ms(lambda: scipy.linalg.lu_solve(lu, rhs - spd @ (spd @ rhs)))  # 2 products
    for frac in (0.5, 1.0):  # a stage at half a step and at a whole one
        out[f"refinement_radius_{frac:g}_step"] = refinement_radius(pos, force, m, flow, frac * sim.step_size)
    # what an evaluation would still cost with the far field held (not recomputed): the lubrication and the solve
    out["held_far_field_floor_over_fts"] = (out["lubrication_ms"] + out["solve_11N_ms"]) / out["fts_velocity_ms"]
    run = fs.Simulation(fs.FiberModel(N=10, A=0.5, z0=8.0, hydrodynamics="sd"), positions=sim.positions, time=sim.time)
    t0 = time.perf_counter()
    run.advance(sim.time + 300.0, 300.0)
    out["advance_t0_per_s"] = 300.0 / (time.perf_counter() - t0)
    print(json.dumps({k: (round(v, 4) if isinstance(v, float) else v) for k, v in out.items()}))


if __name__ == "__main__":
    main()
