"""Measure the designer's log-A interpolation error of the shipped plane tables (docs/designer.md).

Two measures, both against `fibersim.designer.lookup.table_planes`'s rule (interpolate z_c linearly in log A
only between neighbouring cells with the same status, number of planes and modes):

1. leave one out: each interior shipped cell whose two neighbours share a signature is dropped and predicted
   from them (twice the real spacing, so an upper estimate), per (N, walls);
2. held out: the plane finder run directly at A values between shipped cells (default: N = 10 with walls at
   the geometric midpoints of six intervals, the tables' 'full' budget) against the interpolant there.

Writes docs/data/designer_interpolation_error.json (cells cached in --work, so a rerun resumes).

    python scripts/designer_interpolation.py [--held-out-A 0.0612 ...] [--budget full] [--work DIR]
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

from fibersim.designer import lookup
from fibersim.planes.shipped import load_planes

OUT = Path(__file__).resolve().parents[1] / "docs" / "data" / "designer_interpolation_error.json"
HELD_OUT_A = (0.0612, 0.1732, 0.2236, 0.6708, 1.2247, 2.4495)  # geometric midpoints of shipped N = 10 intervals


def leave_one_out(level: str) -> dict:
    """Per (N, walls): the cells predicted from their neighbours and the errors |Δz_c|."""
    out = {}
    df = load_planes()
    for (N, walls), _ in df.groupby(["N", "walls"]):
        cells = lookup.table_cells(int(N), bool(walls), level)
        As = sorted(cells)
        rows = []
        for i in range(1, len(As) - 1):
            lo, mid, hi = cells[As[i - 1]], cells[As[i]], cells[As[i + 1]]
            if lookup.signature(lo) != lookup.signature(hi) or not lo["planes"]:
                continue
            w = (math.log(As[i]) - math.log(As[i - 1])) / (math.log(As[i + 1]) - math.log(As[i - 1]))
            pred = [(1 - w) * p["z_c"] + w * q["z_c"] for p, q in zip(lo["planes"], hi["planes"], strict=True)]
            same = lookup.signature(mid) == lookup.signature(lo)
            rows.append({
                "A": As[i], "neighbours": [As[i - 1], As[i + 1]], "same_signature": same,
                "predicted": [round(z, 4) for z in pred], "table": [p["z_c"] for p in mid["planes"]],
                "abs_error": [round(abs(a - p["z_c"]), 4) for a, p in zip(pred, mid["planes"], strict=True)]
                if same else None,
            })  # fmt: skip
        errs = [e for r in rows if r["abs_error"] for e in r["abs_error"]]
        out[f"N{int(N)}_{'walls' if walls else 'nowalls'}"] = {
            "N": int(N), "walls": bool(walls), "cells": rows, "n": len(errs),
            "max_abs_error": max(errs) if errs else None,
            "rms_error": float(np.sqrt(np.mean(np.square(errs)))) if errs else None,
            "hidden_changes": sum(1 for r in rows if not r["same_signature"]),
        }  # fmt: skip
    return out


def held_out(As, N: int, walls: bool, level: str, budget: str, work: Path) -> dict:
    """The finder at each A against the interpolant: z_c, its error bar, |Δz_c|, wall seconds."""
    rows = []
    for A in As:
        interp = lookup.table_planes(N, A, 50.0, walls, level)
        if interp is None or interp[1] != "interpolated":
            rows.append({"A": A, "skipped": "not between two cells with the same planes and modes"})
            continue
        t = time.perf_counter()
        found, _, status = lookup.finder_planes(N, A, 50.0, walls, level, cache=work, budget=budget)
        wall = time.perf_counter() - t
        pred = [p["z_c"] for p in interp[0]]
        got = [p["z_c"] for p in found]
        row = {"A": A, "interpolated": [round(z, 4) for z in pred], "finder": [round(z, 4) for z in got],
               "finder_error": [round(p["error"], 4) for p in found], "status": status,
               "wall_s_this_call": round(wall, 1)}  # fmt: skip
        if len(got) == len(pred):
            row["abs_error"] = [round(abs(a - b), 4) for a, b in zip(pred, got, strict=True)]
        else:
            row["abs_error"] = None
            row["note"] = "the finder found another number of planes"
        rows.append(row)
        print(json.dumps(row), flush=True)
    errs = [e for r in rows if r.get("abs_error") for e in r["abs_error"]]
    return {"N": N, "walls": walls, "budget": budget, "cells": rows,
            "max_abs_error": max(errs) if errs else None,
            "rms_error": float(np.sqrt(np.mean(np.square(errs)))) if errs else None}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    """Measure and write docs/data/designer_interpolation_error.json."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--held-out-A", type=float, nargs="*", default=list(HELD_OUT_A))
    ap.add_argument("--N", type=int, default=10)
    ap.add_argument("--no-walls", action="store_true")
    ap.add_argument("--budget", default="full", help="finder budget of the held-out cells (the tables' N = 10: full)")
    ap.add_argument("--work", default=str(Path.home() / ".cache" / "fibersim" / "design-interpolation"))
    ap.add_argument("--out", default=str(OUT))
    args = ap.parse_args(argv)
    level = lookup.default_level()
    result = {
        "level": level,
        "h": lookup.TABLE_H,
        "leave_one_out": leave_one_out(level),
        "held_out": held_out(args.held_out_A, args.N, not args.no_walls, level, args.budget, Path(args.work)),
        "command": "python scripts/designer_interpolation.py",
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(result, indent=1) + "\n")
    for key, v in result["leave_one_out"].items():
        print(f"leave one out {key}: n = {v['n']}, max {v['max_abs_error']}, rms {v['rms_error']}")
    h = result["held_out"]
    print(f"held out N = {h['N']}: max {h['max_abs_error']}, rms {h['rms_error']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
