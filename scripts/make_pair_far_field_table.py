#!/usr/bin/env python
"""Generate fibersim/data/pair_far_field_chebyshev.txt: the two-sphere far-field resistance as 22 scalars.

The `sd` level subtracts, for every close pair, the inverse of the pair's own free-space far-field grand
mobility, R_2B,∞ (`fibersim.hydro.stokesian.sd_resistance`). By rotation invariance that 22 × 22 matrix is the
same tensor form as the exact two-sphere resistance, fixed by the 22 scalar functions of Jeffrey & Onishi
(X^A_11, X^A_12, Y^A_11, …, Z^M_12, in the order and normalisation of `fibersim.hydro.lubrication`) of the
distance alone. This script

1. computes R_2B,∞ at Chebyshev nodes of r ∈ [2a, 6a] (contact to the end of the lubrication switch-off),
   by inverting the pair's grand mobility (`stokesian.pair_far_field_resistance`), and reads the 22 scalars off it by least squares
   on the tensor forms `plub._pair_matrix` builds (checking that the matrix lies in their span);
2. fits a Chebyshev series of degree ``--degree`` to each scalar;
3. checks the series against direct inverses at random distances and orientations (max error printed,
   relative to the largest entry) and writes the coefficients (one row per scalar).

Usage:  python scripts/make_pair_far_field_table.py [--degree 40]   (a few seconds after compiling)
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from numpy.polynomial import chebyshev as cheb

from fibersim.hydro import pair_lubrication as plub
from fibersim.hydro import stokesian
from fibersim.units import BEAD_RADIUS, VISCOSITY

OUT = Path(__file__).resolve().parents[1] / "fibersim" / "data" / "pair_far_field_chebyshev.txt"
A = BEAD_RADIUS


def far_field_pair_resistance(rvec: np.ndarray) -> np.ndarray:
    """R_2B,∞ (22, 22) of two beads at separation ``rvec`` (1 → 2), Jeffrey–Onishi strain convention."""
    out = np.empty((22, 22))
    stokesian.pair_far_field_resistance(np.asarray(rvec, dtype=float), out)
    return out


def tensor_forms(rvec: np.ndarray) -> np.ndarray:
    """(22·22, 22): column k is `_pair_matrix` with scalar k set to 1, flattened."""
    cols = np.empty((22 * 22, 22))
    out = np.empty((22, 22))
    for k in range(22):
        f = np.zeros(22)
        f[k] = 1.0
        plub._pair_matrix(rvec, f, A, VISCOSITY, True, out)
        cols[:, k] = out.ravel()
    return cols


def scalars_at(r: float, direction: np.ndarray) -> tuple[np.ndarray, float]:
    """The 22 scalars of R_2B,∞ at distance r, and the relative residual of the least-squares fit."""
    rvec = r * direction / np.linalg.norm(direction)
    mat = far_field_pair_resistance(rvec).ravel()
    basis = tensor_forms(rvec)
    f, *_ = np.linalg.lstsq(basis, mat, rcond=None)
    return f, float(np.abs(basis @ f - mat).max() / np.abs(mat).max())


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--degree", type=int, default=40)
    args = p.parse_args()
    lo, hi = 2.0 * A, 6.0 * A
    nodes = np.cos(np.pi * (np.arange(args.degree + 1) + 0.5) / (args.degree + 1))  # Chebyshev points in [-1, 1]
    rs = lo + (hi - lo) * (nodes + 1.0) / 2.0
    ez = np.array([0.3, -0.5, 0.8])
    vals = np.empty((len(rs), 22))
    worst_span = 0.0
    for i, r in enumerate(rs):
        vals[i], res = scalars_at(r, ez)
        worst_span = max(worst_span, res)
    coef = np.array([cheb.chebfit(nodes, vals[:, k], args.degree) for k in range(22)])
    # check: random distances and orientations, series against direct inverses
    rng = np.random.default_rng(1)
    worst = 0.0
    out = np.empty((22, 22))
    for _ in range(200):
        r = rng.uniform(lo, hi)
        d = rng.normal(size=3)
        rvec = r * d / np.linalg.norm(d)
        f = np.array([cheb.chebval(2.0 * (r - lo) / (hi - lo) - 1.0, coef[k]) for k in range(22)])
        plub._pair_matrix(rvec, f, A, VISCOSITY, True, out)
        direct = far_field_pair_resistance(rvec)
        worst = max(worst, float(np.abs(out - direct).max() / np.abs(direct).max()))
    print(f"tensor-form residual at the nodes {worst_span:.1e}; series vs direct inverse (200 random) {worst:.1e}")
    if worst_span > 1e-12 or worst > 1e-11:
        raise SystemExit("the table is not accurate enough: raise --degree")
    header = (
        "Chebyshev coefficients of the 22 two-sphere far-field resistance scalars (rows, order of "
        f"fibersim.hydro.lubrication) on r in [{lo}, {hi}] (x = 2 (r - {lo}) / {hi - lo} - 1); "
        f"scripts/make_pair_far_field_table.py --degree {args.degree}; max error {worst:.1e}"
    )
    np.savetxt(OUT, coef, header=header)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
