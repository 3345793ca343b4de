"""The ``mbsd-mr`` level against ``mbsd``: speed and accuracy measured in one process (docs/performance.md).

Speed: simulated time per wall second of ``fts``, ``sd``, ``mbsd`` and ``mbsd-mr`` from the same states, the
levels interleaved round by round: N = 10 (`benchmarks.timing.bent_fiber_state`) and N = 20 (after 100 t0 of
A = 0.5 from z0 = 12 at ``fts``), walls. Accuracy: one run of N = 10, A = 0.5, z0 = 8, walls at ``mbsd`` and at
``mbsd-mr`` from the same start; their flip times and heights z_f, flip by flip. Usage::

    OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 python -m benchmarks.mbsd_mr [--t0 60] [--rounds 1] [--t-run 3000]

``--t-run 0`` skips the accuracy run; ``--skip-speed`` the speed part. Prints one JSON line, then a summary.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

import fibersim as fs
from benchmarks.timing import bent_fiber_state, best_times, load
from fibersim import integrate as ig
from fibersim.hydro import multiblob as mb
from fibersim.hydro import multirate as mr
from fibersim.hydro import stokesian as st

LEVELS = ("fts", "sd", "mbsd", "mbsd-mr")


def n20_state() -> tuple[np.ndarray, float]:
    """N = 20 after 100 t0 of A = 0.5 from z0 = 12 at ``fts``: positions (20, 3) and time."""
    sim = fs.Simulation(fs.FiberModel(N=20, A=0.5, z0=12.0, hydrodynamics="fts"))
    sim.advance(100.0, 100.0)
    return sim.positions, sim.time


def speed(levels, t0: float, rounds: int) -> dict:
    """t0 per wall second (one per round) of each level, N = 10 and N = 20, from common states."""
    start10 = bent_fiber_state()[0]
    states = {10: (start10.positions, start10.time, 8.0), 20: (*n20_state(), 12.0)}
    rates: dict = {n: {lv: [] for lv in levels} for n in states}
    for _ in range(rounds):
        for n, (pos, t_start, z0) in states.items():
            for lv in levels:
                sim = fs.Simulation(fs.FiberModel(N=n, A=0.5, z0=z0, hydrodynamics=lv), positions=pos, time=t_start)
                t = time.perf_counter()
                sim.advance(sim.time + t0, t0)
                rates[n][lv].append(t0 / (time.perf_counter() - t))
    return rates


def parts() -> dict:
    """ms per call on the N = 10 state: a stage evaluation of sd, of mbsd-mr with a held correction, the
    extrapolation of the held correction (`integrate.held_correction`), the Jacobian's mobility of mbsd-mr, a
    refresh (`multirate.mbsd_correction`) and a stage evaluation of mbsd."""
    _, pos, m, force, flow = bent_fiber_state()
    y = pos.reshape(-1).copy()
    corr = mr.mbsd_correction(pos, True, m.h)
    held = (corr, 0.01 * corr, y + 0.01, np.full_like(y, 0.02))
    code = fs.units.HYDRO_CODE["mbsd-mr"]

    def calls(fn, *a):
        def run(reps: int) -> None:
            for _ in range(reps):
                fn(*a)

        return run

    t = best_times(
        {
            "sd_velocity": calls(st.sd_velocity, pos, force, True, m.h, flow),
            "mr_velocity": calls(mr.mbsd_mr_velocity_with, pos, force, True, m.h, flow, corr),
            "extrapolation": calls(ig.held_correction, y, code, held),
            "mr_mobility": calls(mr.mbsd_mr_mobility_and_ambient_with, pos, True, m.h, flow, corr),
            "refresh": calls(mr.mbsd_correction, pos, True, m.h),
            "mbsd_velocity": calls(mb.mbsd_velocity, pos, force, True, m.h, flow),
        },
        budget=0.1,
        repeats=5,
    )
    return {k: 1e3 * v for k, v in t.items()}


def accuracy(t_run: float) -> dict:
    """Flip times and z_f of one N = 10, A = 0.5, z0 = 8 run at ``mbsd`` and ``mbsd-mr``, and their wall times."""
    out = {}
    for lv in ("mbsd", "mbsd-mr"):
        sim = fs.Simulation(fs.FiberModel(N=10, A=0.5, z0=8.0, hydrodynamics=lv))
        t = time.perf_counter()
        sim.advance(t_run, t_run)
        out[lv] = {
            "wall_s": time.perf_counter() - t,
            "flip_times": [f.time for f in sim.flips],
            "z_f": [f.z_f for f in sim.flips],
            "final_positions": sim.positions.tolist(),
            "steps": sim.n_steps,
        }
    return out


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--levels", nargs="+", default=list(LEVELS))
    p.add_argument("--t0", type=float, default=60.0, help="simulated time per speed measurement")
    p.add_argument("--rounds", type=int, default=1)
    p.add_argument("--t-run", type=float, default=3000.0, help="length of the accuracy run (0: none)")
    p.add_argument("--skip-speed", action="store_true")
    args = p.parse_args()
    levels = args.levels if not args.skip_speed else []
    fs.compile_levels(sorted(set(levels) | ({"mbsd", "mbsd-mr"} if args.t_run > 0 else set())))
    result: dict = {"load_before": load()}
    if levels:
        result["t0_per_s"] = speed(levels, args.t0, args.rounds)
        result["ms_per_call"] = parts()
    if args.t_run > 0:
        result["accuracy"] = accuracy(args.t_run)
    result["load_after"] = load()
    print(json.dumps(result))
    for n, per in result.get("t0_per_s", {}).items():
        best = {lv: max(r) for lv, r in per.items()}
        line = ", ".join(f"{lv} {v:.0f}" for lv, v in best.items())
        print(f"N = {n}: t0/s {line}")
        if "fts" in best:
            print("  over fts: " + ", ".join(f"{lv} {v / best['fts']:.3f}" for lv, v in best.items()))
        if "mbsd" in best and "mbsd-mr" in best:
            print(f"  mbsd-mr / mbsd: {best['mbsd-mr'] / best['mbsd']:.1f}")
    if "ms_per_call" in result:
        print("ms per call, N = 10: " + ", ".join(f"{k} {v:.3f}" for k, v in result["ms_per_call"].items()))
    acc = result.get("accuracy")
    if acc:
        a, b = acc["mbsd"], acc["mbsd-mr"]
        print(f"accuracy run: mbsd {a['wall_s']:.1f} s, mbsd-mr {b['wall_s']:.1f} s; flips {len(a['flip_times'])}"
              f" and {len(b['flip_times'])}")  # fmt: skip
        pairs = zip(a["flip_times"], b["flip_times"], a["z_f"], b["z_f"], strict=False)
        for k, (ta, tb, za, zb) in enumerate(pairs):
            rel = (tb - ta) / ta
            print(f"  flip {k}: t {ta:.3f} vs {tb:.3f} ({rel:+.2e}), z_f {za:.5f} vs {zb:.5f} ({zb - za:+.1e})")
        d = np.abs(np.array(a["final_positions"]) - np.array(b["final_positions"])).max()
        print(f"  final positions differ by at most {d:.2e} d; steps {a['steps']} and {b['steps']}")
        per = result.get("ms_per_call")
        if per:  # what the run's wall time implies, at the per-call costs measured above
            evals = 1e-3 * b["steps"] * (3 * per["mr_velocity"] + per["mr_mobility"] + 4 * per["extrapolation"])
            print(f"  mbsd-mr: {b['steps']} steps' evaluations ~{evals:.1f} s of {b['wall_s']:.1f}; the rest"
                  f" ~{(b['wall_s'] - evals) / (1e-3 * per['refresh']):.0f} refreshes' worth")  # fmt: skip


if __name__ == "__main__":
    main()
