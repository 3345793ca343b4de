"""Cost of each hydrodynamic level, measured in one process so the ratios mean something (docs/performance.md).

Per velocity evaluation (the level's kernel in `fibersim.hydro.velocity.VELOCITY_AT_LEVEL`; N = 10, walls, a
fiber after 100 t0 of A = 0.5 from z0 = 8) and per simulated time unit (`Simulation.advance` over
``--t0`` t0 from that state), the levels interleaved round by round. Usage::

    OPENBLAS_NUM_THREADS=1 python -m benchmarks.levels_cost [--levels fts sd mbsd] [--t0 400] [--rounds 2]
"""

from __future__ import annotations

import argparse
import json
import time

import fibersim as fs
from benchmarks.timing import bent_fiber_state, best_times, load
from fibersim.hydro import velocity
from fibersim.units import HYDRO_CODE


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--levels", nargs="+", default=["fts", "sd", "mbsd"])
    p.add_argument("--t0", type=float, default=400.0, help="simulated time per advance measurement")
    p.add_argument("--rounds", type=int, default=2)
    args = p.parse_args()
    fs.compile_levels(args.levels)
    start, pos, m, force, flow = bent_fiber_state()

    def evaluation(level: str):
        kernel = velocity.VELOCITY_AT_LEVEL[HYDRO_CODE[level]]  # the level's own compiled kernel

        def fn(reps: int) -> None:
            for _ in range(reps):
                kernel(pos, force, True, m.h, flow)

        return fn

    per_eval = best_times({lv: evaluation(lv) for lv in args.levels}, budget=0.2)
    rates: dict[str, list[float]] = {lv: [] for lv in args.levels}
    for _ in range(args.rounds):
        for lv in args.levels:
            model = fs.FiberModel(N=10, A=0.5, z0=8.0, hydrodynamics=lv)
            sim = fs.Simulation(model, positions=start.positions, time=start.time)
            t = time.perf_counter()
            sim.advance(sim.time + args.t0, args.t0)
            rates[lv].append(args.t0 / (time.perf_counter() - t))
    out = {lv: {"ms_per_evaluation": 1e3 * per_eval[lv], "t0_per_s": rates[lv]} for lv in args.levels}
    print(json.dumps({"load": load(), "levels": out}))
    ref = args.levels[0]
    for lv in args.levels:
        print(
            f"{lv:6s} {1e3 * per_eval[lv]:7.3f} ms/evaluation ({per_eval[lv] / per_eval[ref]:5.1f}× {ref}), "
            f"{max(rates[lv]):7.0f} t0/s ({max(rates[ref]) / max(rates[lv]):5.1f}× slower than {ref})"
        )


if __name__ == "__main__":
    main()
