"""Drift per flip of an N = 10 fiber with walls at a given height (how a model change moves a plane).

Usage: python scripts/sd_drift.py A z0 [--flips 16] [--hydro sd] [--out docs/data/sd_drift.jsonl] [--tag TAG]
       python scripts/sd_drift.py --summary TAG [--out docs/data/sd_drift.jsonl]   (the planes, as Markdown)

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
from fibersim.observables import drift_per_flip


def summary(path: str, tag: str) -> str:
    """Markdown rows: per A (and plane), the two heights bracketing a sign change of the drift and its zero."""
    from fibersim.planes.reference import PAPER_ZC_N10_WALLS

    runs: dict[float, list[tuple[float, float]]] = {}
    for line in open(path):
        r = json.loads(line)
        if r["tag"] == tag and np.isfinite(r["drift_per_flip"]):
            runs.setdefault(r["A"], []).append((r["z0"], r["drift_per_flip"]))
    rows = ["| A | z0 below: drift/flip | z0 above: drift/flip | plane (zero of the drift) | paper | difference |",
            "|---|---|---|---|---|---|"]  # fmt: skip
    for a in sorted(runs):
        pts = sorted(runs[a])
        for (z1, d1), (z2, d2) in zip(pts, pts[1:], strict=False):
            if d1 > 0 > d2:  # a stable plane: drift up below it, down above it
                zc = z1 + (z2 - z1) * d1 / (d1 - d2)
                paper = min((zp for zp, _ in PAPER_ZC_N10_WALLS.get(a, [])), key=lambda zp: abs(zp - zc), default=None)
                diff = f"{100 * (zc - paper) / paper:+.1f} %" if paper else ""
                rows.append(f"| {a:g} | {z1:g}: {d1:+.5f} | {z2:g}: {d2:+.5f} | {zc:.3f} | {paper or ''} | {diff} |")
    return "\n".join(rows)


def main() -> None:
    import sys

    if "--summary" in sys.argv:
        ap = argparse.ArgumentParser()
        ap.add_argument("--summary", required=True)
        ap.add_argument("--out", default="docs/data/sd_drift.jsonl")
        a = ap.parse_args()
        print(summary(a.out, a.summary))
        return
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
    drift = drift_per_flip(z)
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
