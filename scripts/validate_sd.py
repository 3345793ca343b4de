"""Near-field (`sd`) validation runs for docs/validation.md (issue 8), saved as they go.

Usage: python scripts/validate_sd.py A z0 [--t-end 100000] [--hydro sd] [--rtol 1e-6] [--out docs/data/sd_runs.jsonl]
Appends one JSON line per chunk of simulated time: the flips so far, so an interrupted run keeps its data.
"""

from __future__ import annotations

import argparse
import json
import time

import fibersim as fs


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("A", type=float)
    p.add_argument("z0", type=float)
    p.add_argument("--N", type=int, default=10)
    p.add_argument("--t-end", type=float, default=100000.0)
    p.add_argument("--chunk", type=float, default=5000.0)
    p.add_argument("--hydro", default="sd")
    p.add_argument("--out", default="docs/data/sd_runs.jsonl")
    p.add_argument("--rtol", type=float, default=None, help="integrator rtol = atol (default: the model's)")
    args = p.parse_args()
    tol = {} if args.rtol is None else {"rtol": args.rtol, "atol": args.rtol}
    sim = fs.Simulation(fs.FiberModel(N=args.N, A=args.A, z0=args.z0, hydrodynamics=args.hydro, **tol))
    t0 = time.perf_counter()
    while sim.time < args.t_end and not sim.stopped:
        sim.advance(min(args.t_end, sim.time + args.chunk), args.chunk)
        rec = {
            "hydro": args.hydro, "N": args.N, "A": args.A, "z0": args.z0, "rtol": sim.model.rtol, "t": sim.time,
            "wall_s": time.perf_counter() - t0, "event": str(sim.event) if sim.event else None,
            "t_f": [f.time for f in sim.flips], "z_f": [f.z_f for f in sim.flips],
        }  # fmt: skip
        with open(args.out, "a") as fh:
            fh.write(json.dumps(rec) + "\n")


if __name__ == "__main__":
    main()
