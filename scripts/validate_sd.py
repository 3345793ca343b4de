"""Validation runs at any level (`sd` and above for docs/results.md), saved as they go.

Usage: python scripts/validate_sd.py A z0 [--t-end 100000] [--hydro sd] [--rtol 1e-6] [--tilt DEG] [--bend KAPPA] [--out docs/data/sd_runs.jsonl]
Appends one JSON line per chunk of simulated time: the flips so far, so an interrupted run keeps its data.
``python scripts/validate_sd.py --summary FILE`` prints, per run (level, rtol, A, z0, tilt, bend; its last line), the
statistics of z_f after the first 20 flips: mean with a batch-means standard error (batches of 40 flips),
range, half peak-to-peak, and the CV of the flip interval τ (an irregular attractor's is ≳ 0.1).
``python scripts/validate_sd.py --planes FILE`` prints, per level and A with runs from two sides, each side's last
z_f and its fit z_n = z_c − B qⁿ (flips 5 …), the plane as the mean of the two fits and the bar as half the gap of
the last z_f.
``python scripts/validate_sd.py --fits FILE`` prints each run's own fit (flips 5 …): for one-sided runs started near
the plane, whose geometric approach the fit extrapolates.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

import fibersim as fs


def last_lines(path: str) -> dict:
    """Each run's last line in ``path``, keyed by (level, rtol, A, z0, tilt, bend)."""
    last: dict = {}
    for line in open(path):
        d = json.loads(line)
        last[(d["hydro"], d.get("rtol") or 1e-6, d["A"], d["z0"], d.get("tilt", 0.0), d.get("bend", 0.0))] = d
    return last


def summary(path: str, skip: int = 20, batch: int = 40) -> None:
    """Print the z_f statistics of each run in ``path`` (its last line per level, rtol, A, z0)."""
    last = last_lines(path)
    print("level  rtol   A      z0     tilt  bend   t       flips  mean ± se        min     max     half-pp  CV(τ)")
    for (hydro, rtol, a, z0, tilt, bend), d in sorted(last.items()):
        z, tau = np.array(d["z_f"][skip:]), np.diff(d["t_f"])[skip:]
        if z.size < 2:
            continue
        nb = z.size // batch
        se = np.std(z[: nb * batch].reshape(nb, batch).mean(1), ddof=1) / np.sqrt(nb) if nb > 1 else float("nan")
        print(
            f"{hydro:6s} {rtol:<6g} {a:<6g} {z0:<6g} {tilt:<5g} {bend:<6g} {d['t']:<7.0f} {len(d['z_f']):<6d} {z.mean():7.3f} ± {se:5.3f}"
            f"   {z.min():7.3f} {z.max():7.3f} {np.ptp(z) / 2:7.3f}  {tau.std() / tau.mean():6.3f}"
        )


def planes(path: str, skip: int = 5) -> None:
    """Print, per (level, A) with two or more runs, the two-sided plane: each side's last z_f and fitted z_c."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from multiblob_reference import fit_plane

    last: dict = {}
    for line in open(path):
        d = json.loads(line)
        last.setdefault((d["hydro"], d["A"]), {})[d["z0"]] = d
    print("level  A       z0 → last z_f (fit)                                    flips    plane ± bar")
    for (hydro, a), runs in sorted(last.items()):
        if len(runs) < 2:
            continue
        sides = [runs[z0] for z0 in sorted(runs)]
        ends = [d["z_f"][-1] for d in sides]
        fits = [fit_plane(d["z_f"], skip)[0] if len(d["z_f"]) > skip + 3 else float("nan") for d in sides]
        text = "; ".join(f"{d['z0']:g} → {e:.4f} ({f:.4f})" for d, e, f in zip(sides, ends, fits, strict=True))
        print(
            f"{hydro:6s} {a:<7g} {text:54s} {','.join(str(len(d['z_f'])) for d in sides):8s} "
            f"{np.mean(fits):.4f} ± {0.5 * (max(ends) - min(ends)):.4f}"
        )


def fits(path: str, skip: int = 5) -> None:
    """Print each run's (its last line per level, rtol, A, z0) last z_f and fit z_n = z_c − B qⁿ (flips 5 …)."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from multiblob_reference import fit_plane

    print("level  rtol   A      z0      t       flips  last z_f   fit z_c ± error      q")
    for (hydro, rtol, a, z0, _tilt, _bend), d in sorted(last_lines(path).items()):
        z = d["z_f"]
        zc, err, q = fit_plane(z, skip) if len(z) > skip + 3 else (float("nan"),) * 3
        print(
            f"{hydro:6s} {rtol:<6g} {a:<6g} {z0:<7g} {d['t']:<7.0f} {len(z):<6d} {z[-1]:.5f}    {zc:.5f} ± {err:.5f}"
            f"  {q:.4f}"
        )


def bent_start(model: fs.FiberModel, curvature: float) -> np.ndarray:
    """Bead centres (N, 3) on a circular arc of the given curvature (1/d, sign: bulge up) in the xz plane."""
    s = (np.arange(model.N) - (model.N - 1) / 2) * model.l0  # arc length from the middle bead
    phi = s * curvature
    x, z = np.sin(phi) / curvature, (1 - np.cos(phi)) / curvature
    pos = np.zeros((model.N, 3))
    pos[:, 0], pos[:, 2] = x, model.z0 - z + z.mean()
    return pos


def main() -> None:
    if len(sys.argv) == 3 and sys.argv[1] in ("--summary", "--planes", "--fits"):
        {"--summary": summary, "--planes": planes, "--fits": fits}[sys.argv[1]](sys.argv[2])
        return
    p = argparse.ArgumentParser()
    p.add_argument("A", type=float)
    p.add_argument("z0", type=float)
    p.add_argument("--N", type=int, default=10)
    p.add_argument("--t-end", type=float, default=100000.0)
    p.add_argument("--chunk", type=float, default=5000.0)
    p.add_argument("--hydro", default="sd")
    p.add_argument("--out", default="docs/data/sd_runs.jsonl")
    p.add_argument("--rtol", type=float, default=None, help="integrator rtol = atol (default: the model's)")
    start = p.add_mutually_exclusive_group()  # a bent start is flow-aligned: bent_start does not tilt
    start.add_argument("--tilt", type=float, default=0.0, help="initial angle to the flow in the xz plane (degrees)")
    start.add_argument("--bend", type=float, default=0.0, help="initial curvature of a C-shaped start (1/diameters)")
    args = p.parse_args()
    tol = {} if args.rtol is None else {"rtol": args.rtol, "atol": args.rtol}
    model = fs.FiberModel(N=args.N, A=args.A, z0=args.z0, tilt=args.tilt, hydrodynamics=args.hydro, **tol)
    sim = fs.Simulation(model, positions=bent_start(model, args.bend) if args.bend else None)
    t0 = time.perf_counter()
    while sim.time < args.t_end and not sim.stopped:
        sim.advance(min(args.t_end, sim.time + args.chunk), args.chunk)
        rec = {
            "hydro": args.hydro, "N": args.N, "A": args.A, "z0": args.z0, "rtol": sim.model.rtol, "tilt": args.tilt,
            "bend": args.bend, "t": sim.time,
            "wall_s": time.perf_counter() - t0, "event": str(sim.event) if sim.event else None,
            "t_f": [f.time for f in sim.flips], "z_f": [f.z_f for f in sim.flips],
        }  # fmt: skip
        with open(args.out, "a") as fh:
            fh.write(json.dumps(rec) + "\n")


if __name__ == "__main__":
    main()
