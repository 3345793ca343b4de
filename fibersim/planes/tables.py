"""Table layout: the shipped CSV (one row per plane) and the paper's Tables 1–2 layout (N rows, A columns).

CSV columns (`COLUMNS`): ``N, A, walls (0/1), hydrodynamics, z_c, error,
stability ('stable'/'unstable'/''), mode (1/2/3 or empty), gamma, status``
with status 'ok' for a plane, 'out' for "no plane: fibers leave the channel
range" and 'none' if nothing was found; then what each row was computed
with (`SETTINGS_COLUMNS`): ``h, k, l0, rtol, atol, budget, fibersim_version``.
"""

from __future__ import annotations

import math

import pandas as pd

RESULT_COLUMNS = ["N", "A", "walls", "hydrodynamics", "z_c", "error", "stability", "mode", "gamma", "status"]
SETTINGS_COLUMNS = ["h", "k", "l0", "rtol", "atol", "budget", "fibersim_version"]
COLUMNS = RESULT_COLUMNS + SETTINGS_COLUMNS


def results_to_frame(results) -> pd.DataFrame:
    """The table rows of several `PlanesResult`, sorted by walls (walls first), N, A, z_c (descending)."""
    rows = [row for r in results for row in r.rows()]
    df = pd.DataFrame(rows, columns=COLUMNS)
    if len(df):
        df = df.sort_values(["walls", "N", "A", "z_c"], ascending=[False, True, True, False], na_position="last")
    return df.reset_index(drop=True)


def to_csv(df: pd.DataFrame) -> str:
    """CSV text with fixed columns and rounding (z_c, error to 4 decimals, Γ to 2)."""
    df = df.copy()
    for col, nd in (("z_c", 4), ("error", 4), ("gamma", 2)):
        df[col] = pd.to_numeric(df[col], errors="coerce").round(nd)
    df["mode"] = pd.to_numeric(df["mode"], errors="coerce").astype("Int64")
    df["walls"] = df["walls"].astype(int)
    return df[COLUMNS].to_csv(index=False, lineterminator="\n")


def read_csv(path) -> pd.DataFrame:
    """Read a table CSV written by `to_csv`."""
    df = pd.read_csv(path, keep_default_na=True)
    df["stability"] = df["stability"].fillna("")
    df["mode"] = pd.to_numeric(df["mode"], errors="coerce").astype("Int64")
    return df


def format_value(z: float, err: float) -> str:
    """``z ± err``: the error rounded up to one significant digit (at least 0.001), z to the same decimals."""
    if err is None or (isinstance(err, float) and math.isnan(err)):
        return f"{z:.2f}"
    err = max(float(err), 0.001)
    nd = max(0, min(3, -math.floor(math.log10(err))))
    shown = math.ceil(err * 10**nd - 1e-9) / 10**nd
    if nd > 0 and round(shown * 10 ** (nd - 1), 9) == 1.0:  # 0.0094 -> 0.01: one digit fewer
        nd -= 1
    return f"{z:.{nd}f} ± {shown:.{nd}f}"


def format_cell(rows: pd.DataFrame, unstable: bool = False) -> str:
    """One cell of the paper's layout: stable planes (highest first) 'z ± e', 'out', '–' (none) or ''."""
    if rows.empty:
        return ""
    status = set(rows["status"])
    if "ok" not in status:
        return "out" if "out" in status else "–"
    parts = []
    for _, r in rows.sort_values("z_c", ascending=False).iterrows():
        if r["stability"] == "stable":
            s = format_value(r["z_c"], r["error"])
            if pd.notna(r["mode"]):
                s += f" ({int(r['mode'])})"
            parts.append(s)
        elif unstable and r["stability"] == "unstable":
            parts.append(f"[{r['z_c']:.1f}]")
    return ", ".join(parts) if parts else "–"


def paper_layout(df: pd.DataFrame, walls: bool, hydrodynamics: str = "fts", unstable: bool = False) -> pd.DataFrame:
    """The layout of the paper's Table 1 (walls) or 2 (no walls): rows N, columns A, cells 'z_c ± err (mode)'."""
    sub = df[(df["walls"].astype(int) == int(walls)) & (df["hydrodynamics"] == hydrodynamics)]
    Ns = sorted(sub["N"].unique())
    As = sorted(sub["A"].unique())
    table = pd.DataFrame(index=pd.Index(Ns, name="N"), columns=[f"{a:g}" for a in As], dtype=object)
    for n in Ns:
        for a in As:
            rows = sub[(sub["N"] == n) & (sub["A"] == a)]
            table.loc[n, f"{a:g}"] = format_cell(rows, unstable)
    return table.fillna("")


def to_markdown(table: pd.DataFrame, first: str = "N \\ A") -> str:
    """A Markdown table of a layout DataFrame (no extra dependency)."""
    head = "| " + first + " | " + " | ".join(str(c) for c in table.columns) + " |"
    sep = "|---|" + "---|" * len(table.columns)
    lines = [head, sep]
    for idx, row in table.iterrows():
        lines.append("| " + str(idx) + " | " + " | ".join(str(v) for v in row.values) + " |")
    return "\n".join(lines)


def compare_with_paper(df: pd.DataFrame, hydrodynamics: str = "fts") -> pd.DataFrame:
    """Our stable N = 10 planes with walls against the paper's (model.md §6): relative error per plane.

    For each published plane the nearest stable plane of ours in the same A
    is matched. ``within`` is True when |ours - paper| ≤ max(paper's error,
    our error, 3 % of the paper's value).
    """
    from .reference import PAPER_ZC_N10_WALLS

    sub = df[(df["N"] == 10) & (df["walls"].astype(int) == 1) & (df["hydrodynamics"] == hydrodynamics)]
    out = []
    for a, planes in PAPER_ZC_N10_WALLS.items():
        cell = sub[(sub["A"] - a).abs() < 1e-9]
        ours = cell[cell["stability"] == "stable"]
        status = ",".join(sorted(set(cell["status"]))) if len(cell) else "not computed"
        # one-to-one matching, closest pairs first
        pairs = sorted(((abs(r["z_c"] - zp), k, j) for k, (zp, _) in enumerate(planes) for j, r in ours.iterrows()))
        match, used = {}, set()
        for _, k, j in pairs:
            if k not in match and j not in used:
                match[k] = j
                used.add(j)
        for k, (zp, ep) in enumerate(planes):
            row = {"A": a, "paper": zp, "paper_error": ep, "ours": math.nan, "error": math.nan, "mode": pd.NA}
            row.update(
                gamma=math.nan,
                rel_error=math.nan,
                within=False,
                status=status if k in match or not len(ours) else "no matching plane",
            )
            if k in match:
                r = ours.loc[match[k]]
                rel = (r["z_c"] - zp) / zp
                tol = max(ep or 0.0, r["error"] if pd.notna(r["error"]) else 0.0, 0.03 * zp)
                row.update(ours=r["z_c"], error=r["error"], mode=r["mode"], gamma=r["gamma"], rel_error=rel)
                row.update(within=bool(abs(r["z_c"] - zp) <= tol))
            out.append(row)
    return pd.DataFrame(out)


def assign_modes(df: pd.DataFrame) -> pd.DataFrame:
    """Cross-check modes of wall planes against the no-wall table where both were computed.

    A stable wall plane that is not mode 3 becomes mode 2 if the no-wall cell
    of the same (N, A, hydrodynamics) has a stable plane within
    max(2, 0.2 z_c) of it, and mode 1 if the no-wall cell has none there
    (including 'out'). Cells without a no-wall partner keep the finder's own
    mode (from its short no-wall runs).
    """
    df = df.copy()
    df["mode"] = pd.to_numeric(df["mode"], errors="coerce").astype("Int64")
    nw = df[(df["walls"].astype(int) == 0) & (df["stability"] == "stable")]
    done = df[df["walls"].astype(int) == 0][["N", "A", "hydrodynamics"]].drop_duplicates()
    done_keys = {(int(r.N), float(r.A), r.hydrodynamics) for r in done.itertuples()}
    for i, r in df.iterrows():
        if int(r["walls"]) != 1 or r["stability"] != "stable" or (pd.notna(r["mode"]) and r["mode"] == 3):
            continue
        key = (int(r["N"]), float(r["A"]), r["hydrodynamics"])
        if key not in done_keys:
            continue
        partner = nw[(nw["N"] == key[0]) & ((nw["A"] - key[1]).abs() < 1e-12) & (nw["hydrodynamics"] == key[2])]
        w = max(2.0, 0.2 * r["z_c"])
        df.loc[i, "mode"] = 2 if ((partner["z_c"] - r["z_c"]).abs() <= w).any() else 1
    return df
