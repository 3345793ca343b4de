"""Drift per flip of an N = 10 fiber with walls at a given height (issue 8: how a model change moves a plane).

Usage: python scripts/sd_drift.py A z0 [--flips 16] [--hydro sd] [--out docs/data/sd_drift.jsonl] [--tag TAG]

Runs from a straight fiber at z0 until ``--flips`` flips, then fits z_f against the flip number over
flips 3 … end (the first two are the relaxation from the straight start). Two heights on both sides of a
plane give the plane by linear interpolation of the drift, at a fraction of a full migration's cost.
Appends one JSON line: A, z0, tag, the flips (t, z_f), the fitted drift per flip and the wall time.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

import fibersim as fs


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("A", type=float)
    p.add_argument("z0", type=float)
    p.add_argument("--N", type=int, default=10)
    p.add_argument("--flips", type=int, default=16)
    p.add_argument("--hydro", default="sd")
    p.add_argument("--tag", default="")
    p.add_argument("--out", default="docs/data/sd_drift.jsonl")
    args = p.parse_args()
    sim = fs.Simulation(fs.FiberModel(N=args.N, A=args.A, z0=args.z0, hydrodynamics=args.hydro))
    t0 = time.perf_counter()
    while len(sim.flips) < args.flips and not sim.stopped and sim.time < 2e5:
        sim.advance(sim.time + 2000.0, 2000.0)
    z = np.array([f.z_f for f in sim.flips])
    k = np.arange(len(z))
    drift = float(np.polyfit(k[2:], z[2:], 1)[0]) if len(z) >= 5 else float("nan")
    rec = {
        "tag": args.tag, "hydro": args.hydro, "N": args.N, "A": args.A, "z0": args.z0, "t": sim.time,
        "event": str(sim.event) if sim.event else None, "drift_per_flip": drift,
        "z_mean": float(z[2:].mean()) if len(z) > 2 else float("nan"), "wall_s": time.perf_counter() - t0,
        "t_f": [f.time for f in sim.flips], "z_f": z.tolist(),
    }  # fmt: skip
    with open(args.out, "a") as fh:
        fh.write(json.dumps(rec) + "\n")
    print(f"A={args.A} z0={args.z0} {args.tag}: drift {drift:+.5f}/flip over {len(z)} flips, {rec['wall_s']:.0f} s")


if __name__ == "__main__":
    main()
