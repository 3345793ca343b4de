"""How each level's cost grows with the number of beads N, measured in one process (docs/performance.md).

For each N, a fiber after 100 t0 of A = 0.5 from z0 = 12 at ``fts`` (walls) is the common state; every level
is timed on it per velocity evaluation (its own compiled kernel, the levels interleaved: `best_times`) and per
simulated time (`Simulation.advance` continuing from that state, `per_time`). ``mbsd-mr``'s
per-evaluation figure is its standalone kernel, which recomputes the correction at every call (the stepper holds
it): only its t0/s says what it costs in a run. Usage::

    OPENBLAS_NUM_THREADS=1 python -m benchmarks.cost_vs_n [--levels none rpy fts sd mbsd] [--N 5 10 20 40]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

import fibersim as fs
from benchmarks.timing import best_times, load
from fibersim.hydro import velocity
from fibersim.units import HYDRO_CODE


def common_state(N: int) -> fs.Simulation:
    """The state every level is timed on at this N."""
    sim = fs.Simulation(fs.FiberModel(N=N, A=0.5, z0=12.0, hydrodynamics="fts"))
    sim.advance(100.0, 100.0)
    return sim


def per_evaluation(levels: list[str], sim: fs.Simulation) -> dict[str, float]:
    """Seconds per velocity evaluation of each level on the state of ``sim``, interleaved."""
    pos = np.ascontiguousarray(sim.positions)
    m = sim.model
    force, flow = fs.forces.elastic_force(pos, m.k, m.l0, m.A), m.flow.coefficients

    def evaluation(level: str):
        kernel = velocity.VELOCITY_AT_LEVEL[HYDRO_CODE[level]]

        def fn(reps: int) -> None:
            for _ in range(reps):
                kernel(pos, force, True, m.h, flow)

        return fn

    return best_times({lv: evaluation(lv) for lv in levels}, budget=0.1, repeats=3)


def per_time(level: str, start: fs.Simulation, seconds: float) -> float:
    """Simulated t0 per wall second of `Simulation.advance` at ``level`` from ``start``'s state.

    The first 2 t0 (the step size grows from its initial 0.01) are not timed; then spans of growing length
    continue the same run until one takes at least ``seconds``/4."""
    m = start.model
    sim = fs.Simulation(fs.FiberModel(N=m.N, A=m.A, z0=m.z0, hydrodynamics=level), start.positions, start.time)
    sim.advance(sim.time + 2.0, 2.0)
    span = 1.0
    while True:
        t = time.perf_counter()
        sim.advance(sim.time + span, span)
        elapsed = time.perf_counter() - t
        if elapsed >= seconds / 4:
            return span / elapsed
        span *= 4 if elapsed < seconds / 16 else 2


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--levels", nargs="+", default=["none", "rpy", "fts", "sd", "mbsd"])
    p.add_argument("--N", nargs="+", type=int, default=[5, 10, 20, 40])
    p.add_argument("--seconds", type=float, default=2.0, help="computing seconds per advance measurement")
    args = p.parse_args()
    fs.compile_levels(args.levels)
    out = {}
    for n in args.N:
        start = common_state(n)
        evals = per_evaluation(args.levels, start)
        out[n] = {lv: {"ms_per_evaluation": 1e3 * evals[lv], "t0_per_s": per_time(lv, start, args.seconds)}
                  for lv in args.levels}  # fmt: skip
        row = ", ".join(f"{lv} {v['ms_per_evaluation']:.3g} ms {v['t0_per_s']:.3g} t0/s" for lv, v in out[n].items())
        print(f"N = {n}: {row}", flush=True)
    print(json.dumps({"load": load(), "cost": out}))


if __name__ == "__main__":
    main()
