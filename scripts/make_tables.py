"""Regenerate the shipped plane tables: fibersim/data/planes.csv (+ planes_cells/, tumbling.csv, thresholds.json).

Usage (resumable: finished cells in fibersim/data/planes_cells/ are never recomputed)::

    OMP_NUM_THREADS=1 .venv/bin/python scripts/make_tables.py --workers 2
    .venv/bin/python scripts/make_tables.py --only-post     # rebuild CSV / tumbling / thresholds from cell files

Cells run in priority order: (1) N = 10 with walls over the paper's A grid,
(2) N = 10 without walls, (3) N = 5 and 20 both ways over the paper's A grid,
(4) a denser A grid for N = 10 both ways (run before N = 20 without walls, which is
cheap but least important). Budgets per N are in `budget_for`; N = 20 (5x the cost
per flip) gets a reduced budget.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fibersim.files import atomic_write_text  # noqa: E402
from fibersim.planes.results import estimate_thresholds  # noqa: E402
from fibersim.planes.runs import BUDGETS  # noqa: E402
from fibersim.planes.sweeps import Cell, TableStore, run_table  # noqa: E402
from fibersim.planes.tables import assign_modes, read_csv, results_to_frame, to_csv  # noqa: E402

DATA = ROOT / "fibersim" / "data"
OUT = DATA / "planes.csv"
CELLS = DATA / "planes_cells"

PAPER_A = [0.05, 0.125, 0.2, 0.25, 0.38, 0.46, 0.5, 1.0, 2.0]
#: the paper's A with 0.025 added (the two-plane cell), for every (N, walls) of Tables 1 and 2
TABLE_A = [0.025, 0.05, 0.125, 0.2, 0.25, 0.38, 0.46, 0.5, 1.0, 2.0]
DENSE_A = [0.01, 0.015, 0.035, 0.075, 0.1, 0.15, 0.3, 0.42, 0.6, 0.75, 1.5, 3.0]


def priority_cells() -> list[Cell]:
    cells: list[Cell] = []

    def add(N, As, walls):
        for a in As:
            c = Cell(N, a, walls)
            if c not in cells:
                cells.append(c)

    add(10, PAPER_A, True)
    add(10, TABLE_A, False)
    add(10, [0.025], True)
    for walls in (True, False):
        add(5, TABLE_A, walls)
    add(20, TABLE_A, True)
    # the denser N = 10 grid before N = 20 without walls: cheap, and it brackets Γ0 and Γ1
    for walls in (True, False):
        add(10, DENSE_A, walls)
    add(20, TABLE_A, False)
    return cells


def budget_for(cell: Cell):
    """Per-cell budget: 'full' for N = 10; N = 5 migrates slowly (longer rounds); N = 20 is costly per flip."""
    if cell.N == 10:
        return BUDGETS["full"] if cell.walls else BUDGETS["standard"].scaled(name="standard+", max_rounds=6)
    if cell.N == 5 and cell.A >= 1.0 and cell.walls:  # stiff N = 5 fibers creep to their plane: longer rounds
        return BUDGETS["standard"].scaled(name="standard-N5-stiff", round_flips=300, max_rounds=20, tol=0.05)
    if cell.N == 5:
        return BUDGETS["standard"].scaled(name="standard-N5", round_flips=50, max_rounds=10, tol=0.05)
    if cell.A == 0.025 and cell.walls:  # computed first, with this budget, before the reduced one below
        return BUDGETS["standard"].scaled(name="standard-N20", map_flips=5, round_flips=15, max_rounds=4, tol=0.05)
    return BUDGETS["standard"].scaled(
        name="reduced-N20", n_grid=6, map_flips=4, n_refine=1, round_flips=10, max_rounds=3, tol=0.1, time_factor=1.6
    )


def post_process() -> None:
    """Cross-check modes against the no-wall cells, write the CSV, tumbling.csv and thresholds.json."""
    store = TableStore(OUT, CELLS)
    for r in store.results():  # cells computed before a fault-ended confirmation counted as unconverged
        bad = [p for p in r.planes if p.converged and "confirmation ended" in p.note]
        if bad:
            for p in bad:
                p.converged = False
            store.write(Cell(r.N, r.A, r.walls, r.hydrodynamics), r)
    results = store.results()
    df = assign_modes(results_to_frame(results))
    atomic_write_text(OUT, to_csv(df))
    lines = ["N,A,walls,z_f,inv_tau,jeffery"]
    for r in sorted(results, key=lambda r: (not r.walls, r.N, r.A)):
        for z, f, j in r.tumbling:
            lines.append(f"{r.N},{r.A:g},{int(r.walls)},{z:.4f},{f:.6g},{j:.6g}")
    atomic_write_text(DATA / "tumbling.csv", "\n".join(lines) + "\n")
    thr = {}
    df = read_csv(OUT)
    for n in sorted(df["N"].unique()):
        sub = df[(df["N"] == n) & (df["walls"] == 1)]
        thr[str(n)] = estimate_thresholds(sub)
    timing = {
        "cells": len(results),
        "cpu_s": round(sum(r.wall_s for r in results), 1),
        "sim_time": round(sum(r.sim_time for r in results), 1),
        "per_cell_cpu_s": {f"N{r.N}_A{r.A:g}_{'walls' if r.walls else 'nowalls'}": r.wall_s for r in results},
    }
    atomic_write_text(DATA / "thresholds.json", json.dumps({"thresholds": thr, "timing": timing}, indent=1) + "\n")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2, help="local Dask worker processes (default 2)")
    ap.add_argument("--scheduler", default=None, help="an existing Dask scheduler, tcp://host:8786")
    ap.add_argument("--limit", type=int, default=None, help="compute at most this many cells of the priority list")
    ap.add_argument("--only-post", action="store_true", help="only rebuild the derived files from the cell files")
    ap.add_argument(
        "--docs",
        nargs="+",
        default=[str(ROOT / "docs" / "planes.md")],
        help="Markdown files whose generated section is updated",
    )
    args = ap.parse_args()
    if not args.only_post:
        cells = priority_cells()[: args.limit]
        t0 = time.time()
        run_table(
            cells, OUT, scheduler=args.scheduler, workers=args.workers, cells_dir=CELLS, budget_for=budget_for,
            budget="standard", on_cell=lambda c, r: print(f"[{time.time() - t0:8.1f} s] {c.label()}: "
                                                         f"{r.status} {[round(p.z_c, 3) for p in r.stable]}",
                                                         flush=True),
        )  # fmt: skip
    post_process()
    for doc in args.docs:
        update_docs(Path(doc))
    return 0


BEGIN, END = "<!-- generated by scripts/make_tables.py: begin -->", "<!-- generated by scripts/make_tables.py: end -->"


def report() -> str:
    """Markdown: the N = 10 row against the paper, our Tables 1-2, Γ0/Γ1, tumbling vs Jeffery, timing."""
    import pandas as pd

    df = read_csv(OUT)
    results = TableStore(OUT, CELLS).results()
    thr = json.loads((DATA / "thresholds.json").read_text())
    lines = _paper_section(df) + _layout_sections(df) + _unstable_section(df) + _threshold_section(thr)
    lines += _tumbling_section(pd.read_csv(DATA / "tumbling.csv"))
    lines += _cost_section(thr["timing"], results)
    return "\n".join(lines) + "\n"


def _paper_section(df) -> list[str]:
    """The N = 10 rows with walls against the paper's z_c."""
    import math

    import pandas as pd

    from fibersim.planes.tables import compare_with_paper

    lines = ["### N = 10 with walls against the paper (model.md §6), the shipped `fts` table", ""]
    lines += [
        "| A | paper z_c | ours z_c | rel. error | within max(bar, 3 %) | Γ (ours) | mode |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in compare_with_paper(df).itertuples():
        pe = (
            ""
            if r.paper_error is None or (isinstance(r.paper_error, float) and math.isnan(r.paper_error))
            else f" ± {r.paper_error:g}"
        )
        if math.isnan(r.ours):
            lines.append(f"| {r.A:g} | {r.paper:g}{pe} | {r.status} | | no | | |")
            continue
        mode = "" if pd.isna(r.mode) else int(r.mode)
        lines.append(
            f"| {r.A:g} | {r.paper:g}{pe} | {r.ours:.3f} ± {r.error:.3f} | {100 * r.rel_error:+.1f} % | "
            f"{'yes' if r.within else '**no**'} | {r.gamma:.1f} | {mode} |"
        )
    return lines


def _layout_sections(df) -> list[str]:
    """Our Tables 1 and 2 (with and without walls) in the paper's layout."""
    from fibersim.planes.tables import paper_layout, to_markdown

    lines = []
    for walls, name in ((True, "Table 1 layout: with walls"), (False, "Table 2 layout: without walls")):
        sub = df[df["walls"] == int(walls)]
        if len(sub):
            lines += [
                "",
                f"### {name}",
                "",
                "z_c ± error (mode); several stable planes per cell; 'out' = no plane, "
                "fibers leave the channel range; '–' = none found.",
                "",
            ]
            lines.append(to_markdown(paper_layout(df, walls)))
    return lines


def _unstable_section(df) -> list[str]:
    """The unstable fixed points of the map, if any."""
    unst = df[df["stability"] == "unstable"]
    if not len(unst):
        return []
    lines = [
        "",
        "### Unstable fixed points (separatrices) of the map",
        "",
        "| N | A | walls | z |",
        "|---|---|---|---|",
    ]
    for r in unst.itertuples():
        lines.append(f"| {r.N} | {r.A:g} | {r.walls} | {r.z_c:.2f} ± {r.error:.2f} |")
    return lines


def _threshold_section(thr: dict) -> list[str]:
    """The Γ0 and Γ1 brackets per N (thresholds.json)."""
    lines = [
        "",
        "### Mode thresholds Γ0, Γ1 (stable planes with walls)",
        "",
        "| N | Γ0 bracket (mode 1 below, mode 2 above) | Γ1 bracket (regular below, mode 3 above) |",
        "|---|---|---|",
    ]
    for key, t in thr["thresholds"].items():
        g0, g1 = t["gamma0"], t["gamma1"]
        lines.append(
            f"| {key} | {g0['lo']:.1f} – {g0['hi']:.1f} (overlaps {g0['overlaps']}) | "
            f"{g1['lo']:.1f} – {g1['hi']:.1f} (overlaps {g1['overlaps']}) |"
        )
    return lines


def _tumbling_section(tum) -> list[str]:
    """The tumbling frequency against Jeffery's, by N, walls and A range (tumbling.csv), if any."""
    import pandas as pd

    if not len(tum):
        return []
    tum["ratio"] = tum["inv_tau"] / tum["jeffery"]
    lines = [
        "",
        "### Tumbling frequency 1/τ against Jeffery's γ̇(z_f)/(π(N + 1/N))",
        "",
        "Ratio (1/τ)/(1/τ_J) over all flips kept (tumbling.csv), by N, walls and A range:",
        "",
        "| N | walls | A | points | median ratio | 10 % – 90 % |",
        "|---|---|---|---|---|---|",
    ]
    tum["Agroup"] = pd.cut(tum["A"], [0, 0.1, 0.3, 0.75, 100], labels=["≤ 0.1", "0.1–0.3", "0.3–0.75", "> 0.75"])
    for (n, w, ag), g in tum.groupby(["N", "walls", "Agroup"], observed=True):
        q = g["ratio"].quantile([0.1, 0.5, 0.9]).values
        lines.append(f"| {n} | {w} | {ag} | {len(g)} | {q[1]:.3f} | {q[0]:.3f} – {q[2]:.3f} |")
    return lines


def _cost_section(tm: dict, results: list) -> list[str]:
    """The table run's cost: totals, and CPU seconds per cell by N and walls."""
    lines = [
        "",
        "### Cost",
        "",
        f"{tm['cells']} cells, {tm['sim_time']:.3g} t0 simulated, {tm['cpu_s'] / 60:.1f} CPU-minutes of runs "
        "(sum over runs of their wall time on a worker; two worker processes on the shared 2-core machine).",
        "",
        "| N | walls | cells | CPU s per cell (median) | budget |",
        "|---|---|---|---|---|",
    ]
    by = {}
    for r in results:
        by.setdefault((r.N, r.walls), []).append(r)
    for (n, w), rs in sorted(by.items()):
        med = sorted(x.wall_s for x in rs)[len(rs) // 2]
        budgets = ", ".join(sorted({x.budget for x in rs}))
        lines.append(f"| {n} | {int(w)} | {len(rs)} | {med:.0f} | {budgets} |")
    return lines


def update_docs(path: Path) -> None:
    """Replace the generated section of ``path`` (between the markers) with `report`."""
    if not path.exists():
        return
    text = path.read_text()
    if BEGIN not in text or END not in text:
        return
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    atomic_write_text(path, head + BEGIN + "\n" + report() + END + tail)


if __name__ == "__main__":
    sys.exit(main())
