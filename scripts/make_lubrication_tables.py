#!/usr/bin/env python
"""Generate fibersim/data/lubrication_series.txt: far-field series coefficients of the
22 two-sphere resistance functions for EQUAL spheres (size ratio lambda = 1).

Method (Jeffrey & Onishi 1984, J. Fluid Mech. 139, 261; Jeffrey 1992, Phys. Fluids A 4,
16; recurrences as corrected by Townsend 2018, arXiv:1802.08226):
every resistance function is a power series in u = 2/s (s = r/a, so u = 1 at contact),

    F(s) = sign * sum_{m in parity} c_m u^m,

whose coefficients c_m = 2^-m (1+lambda)^-m f_m(lambda) come from the twin-multipole
recurrence relations for the pure numbers P_npq, V_npq, Q_npq below. Three recurrence
families exist (axisymmetric "X", transverse "Y", and the stresslet-only "Z" family);
each function extracts one moment (n = 1: force/torque, n = 2: stresslet) of one
family started from one initial condition. This script evaluates the recurrences in
float64 (checked against 40-digit mpmath arithmetic with `--check`), writes c_m for
m = 0..M, and verifies that c_m approaches the published near-contact behaviour
c_m -> g1 + 2 g2/m - 4 g3/(m (m+2)), i.e. that the series reproduces Jeffrey & Onishi's
1/xi, ln(1/xi) and xi ln(1/xi) terms.

Usage:  python scripts/make_lubrication_tables.py [--M 300] [--check]
Takes about a minute for M = 300 (numba); memory about 1 GB.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numba as nb
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "fibersim" / "data" / "lubrication_series.txt"

# column order of the table (family names); see fibersim/hydro/lubrication.py for how each
# family maps onto X^A_11, X^A_12, ... (parity and sign)
FAMILIES = ("XA", "YA", "YB", "YC", "XG", "YG", "YH", "XM", "YM", "ZM")


@nb.njit(cache=True)
def _binomial_table(nmax):
    c = np.zeros((nmax + 1, nmax + 1))
    for n in range(nmax + 1):
        c[n, 0] = 1.0
        for k in range(1, n + 1):
            c[n, k] = c[n - 1, k - 1] + (c[n - 1, k] if k <= n - 1 else 0.0)
    return c


@nb.njit(cache=True)
def _x_recurrence(K, n0):
    """Axisymmetric family (JO 1984 eqs 3.9-3.11): returns P[n, p, q]."""
    N = K + 3
    B = _binomial_table(2 * N + 2)
    P = np.zeros((N, K + 1, K + 1))
    V = np.zeros((N, K + 1, K + 1))
    P[n0, 0, 0] = 1.0
    V[n0, 0, 0] = 1.0
    for t in range(1, K + 1):
        for p in range(t + 1):
            q = t - p
            # every term needs p - n + 1 >= 0 or p - n - 1 >= 0, so n <= p + 1
            for n in range(1, min(p + 1, N - 1) + 1):
                a_pp = 0.0
                a_v = 0.0
                for s in range(1, q + 1):
                    c = B[n + s, n]
                    term = 0.0
                    i = p - n + 1
                    if i >= 0:
                        term += (
                            n * (2 * n + 1) * (2 * n * s - n - s + 2) / (2.0 * (n + 1) * (2 * s - 1) * (n + s))
                        ) * P[s, q - s, i]
                        if q - s - 2 >= 0:
                            term -= n * (4.0 * n * n - 1.0) / (2.0 * (n + 1) * (2 * s + 1)) * V[s, q - s - 2, i]
                    i = p - n - 1
                    if i >= 0:
                        term -= n * (2 * n - 1) / (2.0 * (n + 1)) * P[s, q - s, i]
                        a_v += c * P[s, q - s, i]
                    a_pp += c * term
                P[n, p, q] = a_pp
                V[n, p, q] = a_pp - 2.0 * n / ((n + 1) * (2.0 * n + 3.0)) * a_v
    return P


@nb.njit(cache=True)
def _y_recurrence(K, n0, p0, q0):
    """Transverse family (JO 1984 eqs 4.6-4.11): returns P[n, p, q], Q[n, p, q]."""
    N = K + 3
    B = _binomial_table(2 * N + 2)
    P = np.zeros((N, K + 1, K + 1))
    V = np.zeros((N, K + 1, K + 1))
    Q = np.zeros((N, K + 1, K + 1))
    P[n0, 0, 0] = p0
    V[n0, 0, 0] = p0
    Q[n0, 0, 0] = q0
    for t in range(1, K + 1):
        for p in range(t + 1):
            q = t - p
            for n in range(1, min(p + 1, N - 1) + 1):
                a_pp = 0.0
                a_v = 0.0
                a_q = 0.0
                for s in range(1, q + 1):
                    c = B[n + s, n + 1]
                    term = 0.0
                    i = p - n + 1
                    if i >= 0:
                        term += (
                            (2 * n + 1)
                            / (2.0 * (n + 1))
                            * (3.0 * (n + s) - (n * s + 1.0) * (2 * n * s - s - n + 2))
                            / (s * (n + s) * (2.0 * s - 1.0))
                        ) * P[s, q - s, i]
                        if q - s - 2 >= 0:
                            term += n * (4.0 * n * n - 1.0) / (2.0 * (n + 1) * (2 * s + 1)) * V[s, q - s - 2, i]
                        if q - s - 1 >= 0:
                            term -= 2.0 * (4.0 * n * n - 1.0) / (3.0 * (n + 1)) * Q[s, q - s - 1, i]
                    i = p - n - 1
                    if i >= 0:
                        term += n * (2 * n - 1) / (2.0 * (n + 1)) * P[s, q - s, i]
                        a_v += c * P[s, q - s, i]
                    a_pp += c * term
                    i = p - n
                    if i >= 0:
                        tq = -3.0 / (2.0 * n * s * (n + 1)) * P[s, q - s, i]
                        if q - s - 1 >= 0:
                            tq += s / (n + 1.0) * Q[s, q - s - 1, i]
                        a_q += c * tq
                P[n, p, q] = a_pp
                Q[n, p, q] = a_q
                V[n, p, q] = a_pp + 2.0 * n / ((n + 1) * (2.0 * n + 3.0)) * a_v
    return P, Q


@nb.njit(cache=True)
def _z_recurrence(K):
    """Z^M family (Jeffrey 1992 eqs 73-76), n >= 2: returns P[n, p, q]."""
    N = K + 3
    B = _binomial_table(2 * N + 2)
    P = np.zeros((N, K + 1, K + 1))
    V = np.zeros((N, K + 1, K + 1))
    Q = np.zeros((N, K + 1, K + 1))
    P[2, 0, 0] = 1.0
    V[2, 0, 0] = 1.0
    for t in range(1, K + 1):
        for p in range(t + 1):
            q = t - p
            for n in range(2, min(p + 1, N - 1) + 1):
                a_pp = 0.0
                a_v = 0.0
                a_q = 0.0
                for s in range(2, q + 1):
                    c = B[n + s, n + 2]
                    term = 0.0
                    i = p - n + 1
                    if i >= 0:
                        term += (
                            (2 * n + 1)
                            / (n + 1.0)
                            * (n * s * (n + s - 2.0 * n * s - 2.0) - 4.0 * (2 * n * s - 4 * s - 4 * n + 2))
                            / (2.0 * s * (n + s) * (2.0 * s - 1.0))
                        ) * P[s, q - s, i]
                        if q - s - 2 >= 0:
                            term += (
                                n * (2 * n + 1.0) * (2 * n - 1.0) / (2.0 * (n + 1) * (2 * s + 1)) * V[s, q - s - 2, i]
                            )
                        if q - s - 1 >= 0:
                            term -= 2.0 * (2 * n + 1.0) * (2 * n - 1.0) / (n + 1.0) * Q[s, q - s - 1, i]
                    i = p - n - 1
                    if i >= 0:
                        term += n * (2 * n - 1) / (2.0 * (n + 1)) * P[s, q - s, i]
                        a_v += c * P[s, q - s, i]
                    a_pp += c * term
                    i = p - n
                    if i >= 0:
                        tq = -2.0 / (n * s * (n + 1.0)) * P[s, q - s, i]
                        if q - s - 1 >= 0:
                            tq += s / (n + 1.0) * Q[s, q - s - 1, i]
                        a_q += c * tq
                P[n, p, q] = a_pp
                Q[n, p, q] = a_q
                V[n, p, q] = a_pp + 2.0 * n / ((n + 1) * (2.0 * n + 3.0)) * a_v
    return P


def _extract(X, n, K, factor):
    """c_k = factor * 2^-k * sum_q X[n, k-q, q]   (lambda = 1)."""
    return np.array([factor * math.ldexp(sum(X[n, k - q, q] for q in range(k + 1)), -k) for k in range(K + 1)])


def series_coefficients(K):
    """c_m, m = 0..K, of the ten families for lambda = 1."""
    t0 = time.time()
    out = {}
    P = _x_recurrence(K, 1)
    out["XA"] = _extract(P, 1, K, 1.0)  # JO (3.15)
    out["XG"] = _extract(P, 2, K, 0.75)  # Jeffrey 1992 / Ichiki et al.
    del P
    P = _x_recurrence(K, 2)
    out["XM"] = _extract(P, 2, K, 1.0)
    del P
    P, Q = _y_recurrence(K, 1, 1.0, 0.0)
    out["YA"] = _extract(P, 1, K, 1.0)
    out["YB"] = _extract(Q, 1, K, 2.0)
    out["YG"] = _extract(P, 2, K, 0.75)
    del P, Q
    P, Q = _y_recurrence(K, 1, 0.0, 1.0)
    out["YC"] = _extract(Q, 1, K, 1.0)
    out["YH"] = _extract(P, 2, K, -0.375)
    del P, Q
    P, _ = _y_recurrence(K, 2, 1.0, 0.0)
    out["YM"] = _extract(P, 2, K, 1.0)
    del P
    P = _z_recurrence(K)
    out["ZM"] = _extract(P, 2, K, 1.0)
    del P
    print(f"recurrences to m = {K}: {time.time() - t0:.1f} s", file=sys.stderr)
    return out


# Published near-contact coefficients for lambda = 1 (Jeffrey & Onishi 1984; Jeffrey
# 1992; Townsend 2018), per (family, parity): (g1, g2, g3) such that the parity-part of
# the series behaves like g1/xi + g2 ln(1/xi) + const + g3 xi ln(1/xi).
PUBLISHED_G = {
    ("XA", 0): (1 / 4, 9 / 40, 3 / 112),
    ("XA", 1): (1 / 4, 9 / 40, 3 / 112),
    ("YA", 0): (0.0, 1 / 6, 0.0),
    ("YA", 1): (0.0, 1 / 6, 0.0),
    ("YB", 1): (0.0, -1 / 4, -1 / 8),
    ("YB", 0): (0.0, -1 / 4, -1 / 8),
    ("YC", 0): (0.0, 1 / 5, 47 / 250),
    ("YC", 1): (0.0, 1 / 20, 31 / 500),
    ("XG", 1): (3 / 8, 27 / 80, 117 / 560),
    ("XG", 0): (3 / 8, 27 / 80, 117 / 560),
    ("YG", 1): (0.0, 1 / 8, 1 / 16),
    ("YG", 0): (0.0, 1 / 8, 1 / 16),
    ("YH", 0): (0.0, 1 / 40, 137 / 2000),
    ("YH", 1): (0.0, 1 / 10, 113 / 2000),
    ("XM", 0): (3 / 20, 27 / 200, 353 / 2800),
    ("XM", 1): (3 / 20, 27 / 200, 493 / 2800),
    ("YM", 0): (0.0, 3 / 25, 57 / 2500),
    ("YM", 1): (0.0, 3 / 100, 333 / 2500),
    ("ZM", 0): (0.0, 0.0, -3 / 40),
    ("ZM", 1): (0.0, 0.0, -3 / 40),
}


def check_asymptotics(C):
    """Check the published (g1, g2, g3) against the tail of the series.

    The residual r_m = c_m - g1 - 2 g2/m + 4 g3/(m (m+2)) is O(m^-3) with a slowly
    decaying oscillation (log-periodic in m), so its mean of m^2 r_m over the last 40 %
    of the terms must be small next to 4 g3: a wrong g1 or g2 would make it grow like
    m^2 or m, a wrong g3 would shift it by 4 dg3.
    """
    ok = True
    for (fam, par), (g1, g2, g3) in PUBLISHED_G.items():
        c = C[fam]
        m = np.arange(len(c), dtype=float)
        sel = (m >= 0.6 * m[-1]) & (m % 2 == par)
        r = c[sel] - g1 - 2 * g2 / m[sel] + 4 * g3 / (m[sel] * (m[sel] + 2))
        mean = float(np.mean(r * m[sel] ** 2))
        tol = 0.15 * max(abs(4 * g3), 0.5)
        flag = "ok" if abs(mean) < tol else "MISMATCH"
        ok &= flag == "ok"
        print(
            f"{fam} {'even' if par == 0 else 'odd '}: mean m^2 (c_m - asymptote) = {mean:+.4f}"
            f" (4 g3 = {4 * g3:+.4f}, tol {tol:.3f})  {flag}",
            file=sys.stderr,
        )
    return ok


def _mp_check(K=40, dps=40):
    """Recompute the X^A family with mpmath (dps digits) and compare with float64."""
    import mpmath as mp

    mp.mp.dps = dps
    P, V = {}, {}

    def g(D, n, p, q):
        return D.get((n, p, q), 0) if (p >= 0 and q >= 0) else 0

    P[(1, 0, 0)] = mp.mpf(1)
    V[(1, 0, 0)] = mp.mpf(1)
    for t in range(1, K + 1):
        for p in range(t + 1):
            q = t - p
            for n in range(1, p + 2):
                acc = mp.mpf(0)
                accv = mp.mpf(0)
                for s in range(1, q + 1):
                    c = mp.binomial(n + s, n)
                    term = mp.mpf(0)
                    if p - n + 1 >= 0:
                        i = p - n + 1
                        term += (
                            mp.mpf(n * (2 * n + 1) * (2 * n * s - n - s + 2))
                            / (2 * (n + 1) * (2 * s - 1) * (n + s))
                            * g(P, s, q - s, i)
                        )
                        term -= mp.mpf(n * (4 * n * n - 1)) / (2 * (n + 1) * (2 * s + 1)) * g(V, s, q - s - 2, i)
                    if p - n - 1 >= 0:
                        i = p - n - 1
                        term -= mp.mpf(n * (2 * n - 1)) / (2 * (n + 1)) * g(P, s, q - s, i)
                        accv += c * g(P, s, q - s, i)
                    acc += c * term
                P[(n, p, q)] = acc
                V[(n, p, q)] = acc - mp.mpf(2 * n) / ((n + 1) * (2 * n + 3)) * accv
    exact = np.array([float(mp.mpf(2) ** -k * sum(g(P, 1, k - q, q) for q in range(k + 1))) for k in range(K + 1)])
    fast = _extract(_x_recurrence(K, 1), 1, K, 1.0)
    err = float(np.max(np.abs(fast - exact)))
    print(f"float64 vs mpmath ({dps} digits), X^A c_0..c_{K}: max |diff| = {err:.1e}", file=sys.stderr)
    return err < 1e-13


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--M", type=int, default=300, help="highest power of u = 2/s (default 300)")
    ap.add_argument("--check", action="store_true", help="also compare float64 with mpmath")
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)

    if args.check and not _mp_check():
        raise SystemExit("float64 recurrence disagrees with mpmath")
    C = series_coefficients(args.M)
    for fam, c in C.items():
        if not np.all(np.isfinite(c)):
            raise SystemExit(f"non-finite coefficients in family {fam}")
    if not check_asymptotics(C):
        raise SystemExit("series coefficients do not approach the published near-contact forms")

    args.out.parent.mkdir(parents=True, exist_ok=True)
    header = (
        "Far-field series coefficients c_m of the two-sphere resistance functions, equal spheres\n"
        "(lambda = 1), generated by scripts/make_lubrication_tables.py from the Jeffrey & Onishi (1984)\n"
        "/ Jeffrey (1992) twin-multipole recurrences (as corrected by Townsend 2018).\n"
        "F(s) = sign * sum over m of one parity of c_m (2/s)^m, s = r/a; see fibersim/hydro/lubrication.py.\n"
        "columns: m " + " ".join(FAMILIES)
    )
    table = np.column_stack([np.arange(args.M + 1)] + [C[f] for f in FAMILIES])
    np.savetxt(args.out, table, fmt=["%d"] + ["%.17e"] * len(FAMILIES), header=header)
    print(f"wrote {args.out} ({args.M + 1} rows)", file=sys.stderr)


if __name__ == "__main__":
    main()
