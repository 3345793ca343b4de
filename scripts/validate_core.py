"""Core validation runs for docs/results.md §3.1: z_f sequences of N = 10 with walls.

Usage: python scripts/validate_core.py [--t-end 60000] [--hydro fts rpy] [--out docs/data/validation_core.json]
Each run starts straight and aligned (rpy: tilted by -5°, into the compressional quadrant, since it
cannot flip from the aligned start).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import fibersim as fs

CASES = [(2.0, 3.0), (2.0, 6.0), (2.0, 12.0), (0.2, 8.0), (0.2, 20.0)]
PAPER = {2.0: 6.4, 0.2: 14.45}


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--t-end", type=float, default=300000.0)
    p.add_argument("--hydro", nargs="+", default=["fts"])
    p.add_argument("--out", default="docs/data/validation_core.json")
    args = p.parse_args()
    results = []
    for hydro in args.hydro:
        for A, z0 in CASES:
            tilt = -5.0 if hydro == "rpy" else 0.0
            m = fs.FiberModel(N=10, A=A, z0=z0, hydrodynamics=hydro, tilt=tilt)
            t = time.perf_counter()
            traj = fs.run(m, args.t_end, dt_out=10.0)
            wall = time.perf_counter() - t
            rec = {
                "hydro": hydro, "A": A, "z0": z0, "event": traj.attrs["event"],
                "t_final": float(traj.attrs["t_final"]), "wall_s": wall,
                "t_f": traj.t_f.values.tolist(), "z_f": traj.z_f.values.tolist(),
                "tau": [None if x != x else x for x in traj.tau.values.tolist()],
                "paper_zc": PAPER[A],
            }  # fmt: skip
            if traj.attrs["event"] == "wall_contact":
                rec.update(event_time=float(traj.attrs["event_time"]), event_bead=int(traj.attrs["event_bead"]))
            results.append(rec)
            last = rec["z_f"][-1] if rec["z_f"] else None
            print(f"{hydro} A={A} z0={z0}: {len(rec['z_f'])} flips, last z_f={last}, event={rec['event']}, "
                  f"{wall:.1f} s for {rec['t_final']:.0f} t0", flush=True)  # fmt: skip
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
