"""How the integrator's tolerance moves a plane, and what it costs (model.md §4; docs/performance.md).

For each cell (A, plane height z_p) and each ``rtol`` (``atol = rtol``), two runs of an N = 10 fiber with
walls start straight at ``z_p ∓ dz`` and run ``--flips`` flips; the drift per flip is the slope of z_f over
flips 3 … end (`scripts/sd_drift.py`'s fit) and the plane the zero of the drift interpolated between the two
heights. Printed per rtol: the plane, its shift from the tightest rtol's, the largest |Δz_f| of the flips
against the tightest rtol's runs, steps, rejected steps and the simulated time per wall second. An rtol above
1e-5 is refused at ``sd`` and ``mbsd`` (`fibersim.model.NEAR_FIELD_MAX_TOL`, set from this benchmark). Usage::

    OPENBLAS_NUM_THREADS=1 python -m benchmarks.tolerance [--hydro sd] [--cells 0.5:8.0 0.2:14.5]
        [--rtols 1e-8 1e-6 1e-5] [--flips 12] [--dz 0.15] [--out FILE.jsonl]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

import fibersim as fs
from benchmarks.timing import load
from fibersim.observables import drift_per_flip


def flips_from(A: float, z0: float, hydro: str, rtol: float, flips: int) -> dict:
    """One straight start at z0 run to ``flips`` flips: its z_f (flips,), drift per flip, steps and wall time."""
    sim = fs.Simulation(fs.FiberModel(N=10, A=A, z0=z0, hydrodynamics=hydro, rtol=rtol, atol=rtol))
    t0 = time.perf_counter()
    while len(sim.flips) < flips and not sim.stopped and sim.time < 2e5:
        sim.advance(sim.time + 1000.0, 1000.0)
    wall = time.perf_counter() - t0
    z = np.array([f.z_f for f in sim.flips[:flips]])
    drift = drift_per_flip(z)
    return {"z_f": z, "drift": drift, "steps": sim.n_steps, "rejected": sim.n_rejected, "wall_s": wall, "t": sim.time}


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--hydro", default="sd")
    p.add_argument("--cells", nargs="+", default=["0.5:8.0", "0.2:14.5"], help="A:z_p pairs")
    p.add_argument("--rtols", nargs="+", type=float, default=[1e-8, 1e-6, 1e-5])
    p.add_argument("--flips", type=int, default=12)
    p.add_argument("--dz", type=float, default=0.15)
    p.add_argument("--out", default="")
    args = p.parse_args()
    fs.compile_levels([args.hydro])
    rtols = sorted(args.rtols)
    print(f"{args.hydro}, N = 10, walls; load {load()}")
    for cell in args.cells:
        A, zp = (float(x) for x in cell.split(":"))
        print(f"A = {A:g}, z0 = {zp - args.dz:g} and {zp + args.dz:g}, {args.flips} flips")
        print("| rtol | plane | shift | max abs dz_f | steps | rejected | t0/s |")
        print("|---|---|---|---|---|---|---|")
        ref = None
        for rtol in rtols:
            runs = [flips_from(A, z0, args.hydro, rtol, args.flips) for z0 in (zp - args.dz, zp + args.dz)]
            (z1, r1), (z2, r2) = ((zp - args.dz, runs[0]), (zp + args.dz, runs[1]))
            plane = z1 + (z2 - z1) * r1["drift"] / (r1["drift"] - r2["drift"])
            if ref is None:
                ref = (plane, runs)
            n = [min(len(a["z_f"]), len(b["z_f"])) for a, b in zip(runs, ref[1], strict=True)]
            pairs = zip(runs, ref[1], n, strict=True)
            dzf = max(float(np.max(np.abs(a["z_f"][:m] - b["z_f"][:m]))) for a, b, m in pairs)
            steps = sum(r["steps"] for r in runs)
            rej = sum(r["rejected"] for r in runs)
            rate = sum(r["t"] for r in runs) / sum(r["wall_s"] for r in runs)
            print(f"| {rtol:.0e} | {plane:.4f} | {plane - ref[0]:+.4f} | {dzf:.1e} | {steps} | {rej} | {rate:.0f} |")
            if args.out:
                rec = {"hydro": args.hydro, "A": A, "z_p": zp, "dz": args.dz, "rtol": rtol, "plane": plane,
                       "shift": plane - ref[0], "max_dzf": dzf, "steps": steps, "rejected": rej, "t0_per_s": rate,
                       "drifts": [r["drift"] for r in runs], "z_f": [r["z_f"].tolist() for r in runs]}  # fmt: skip
                with open(args.out, "a") as fh:
                    fh.write(json.dumps(rec) + "\n")


if __name__ == "__main__":
    main()
