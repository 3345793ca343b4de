"""Smallest bead gaps along straight-start runs (docs/reliability.md §3, "Bead overlap").

For each ``N:A:z0`` cell: run from the straight start for ``--t-end`` t0 at ``--hydro`` and append one JSON line to
``--out`` with the event, the time reached, the smallest bonded and non-bonded (|i − j| ≥ 2) gaps (d) over the
samples and which pair, the smallest non-bonded gap per 2000 t0, the fraction of samples within the contact range,
the largest contact force (f0) on a sample, a hash of the final positions (exact equality of two code versions),
the wall time and t0/s.

    OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 python scripts/contact_gaps.py 10:0.01:12.5 20:0.05:12.5 \\
        --t-end 20000 --out docs/data/sd_contact_soft_runs.jsonl
"""

from __future__ import annotations

import argparse
import hashlib
import json
import time

import numpy as np

import fibersim as fs
from fibersim import forces

DT_OUT = 0.25  #: sample interval (t0)
WINDOW = 2000.0  #: window of the per-window minimum (t0)
#: the contact range (d) the fraction of time is counted against (the code's own; 0.002 for code without it)
RANGE = getattr(forces, "CONTACT_RANGE", 0.002)


def cell(text: str) -> tuple[int, float, float]:
    """``N:A:z0`` as (N, A, z0)."""
    n, a, z0 = text.split(":")
    return int(n), float(a), float(z0)


def pair_gaps(p: np.ndarray, min_sep: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Gaps (T, P) of the pairs i < j with j − i ≥ min_sep of positions (T, N, 3), and their (i, j)."""
    i, j = np.triu_indices(p.shape[1], min_sep)
    return np.linalg.norm(p[:, i] - p[:, j], axis=-1) - 1.0, i, j


def max_contact_force(p: np.ndarray) -> float | None:
    """Largest component of the contact force (f0) on any bead of any frame of positions (T, N, 3); None for
    code without it."""
    if not hasattr(forces, "contact_force"):
        return None
    best = 0.0
    for q in p:
        f = np.zeros_like(q)
        forces.contact_force(q, forces.CONTACT_RANGE, forces.CONTACT_STRENGTH, f)
        best = max(best, float(np.abs(f).max()))
    return best


def measure(n: int, a_bend: float, z0: float, t_end: float, hydro: str, tol: float) -> dict:
    """One run's gap record."""
    model = fs.FiberModel(N=n, A=a_bend, z0=z0, hydrodynamics=hydro, rtol=tol, atol=tol)
    start = time.perf_counter()
    rec = dict(N=n, A=a_bend, z0=z0, hydro=hydro, rtol=tol, atol=tol, t_end=t_end)
    try:
        ds = fs.run(model, t_end=t_end, dt_out=DT_OUT)
        p, rec["event"], rec["t_reached"] = ds.positions.values, ds.attrs["event"], float(ds.time.values[-1])
    except fs.BeadOverlap as err:
        p, rec["event"], rec["t_reached"] = err.trajectory.positions.values, "BeadOverlap", float(err.time)
    wall = time.perf_counter() - start
    all_gaps = pair_gaps(p, 1)[0]
    nb_gaps, i, j = pair_gaps(p, 2)
    per_frame = nb_gaps.min(axis=1)
    k = np.unravel_index(np.argmin(nb_gaps), nb_gaps.shape)
    i1, j1 = np.triu_indices(p.shape[1], 1)
    w = int(round(WINDOW / DT_OUT))
    rec.update(
        min_bonded_gap=float(all_gaps[:, (j1 - i1) == 1].min()),
        min_nonbonded_gap=float(nb_gaps.min()),
        nonbonded_pair=[int(i[k[1]]) + 1, int(j[k[1]]) + 1],
        t_of_min_nonbonded=float(k[0] * DT_OUT),
        window_min_nonbonded_2000t0=[round(float(per_frame[s : s + w].min()), 5) for s in range(0, len(per_frame), w)],
        fraction_of_time_within_range=round(float((per_frame < RANGE).mean()), 4),
        max_contact_force=max_contact_force(p),
        final_positions_sha1=hashlib.sha1(np.ascontiguousarray(p[-1]).tobytes()).hexdigest()[:16],
        wall_s=round(wall, 1),
        t0_per_s=round(rec["t_reached"] / wall, 1),
        fibersim_version=fs.__version__,
    )
    return rec


def main() -> None:
    """Command line: the cells, then the run options."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cells", nargs="+", type=cell, help="N:A:z0 (straight starts)")
    ap.add_argument("--t-end", type=float, default=6000.0)
    ap.add_argument("--hydro", default="sd")
    ap.add_argument("--tol", type=float, default=1e-5, help="rtol = atol")
    ap.add_argument("--label", default="", help="a tag stored in each line (e.g. before/after)")
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    for n, a_bend, z0 in args.cells:
        rec = measure(n, a_bend, z0, args.t_end, args.hydro, args.tol)
        if args.label:
            rec["label"] = args.label
        print(json.dumps(rec), flush=True)
        with open(args.out, "a") as fh:
            fh.write(json.dumps(rec) + "\n")


if __name__ == "__main__":
    main()
