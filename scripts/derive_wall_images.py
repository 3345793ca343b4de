#!/usr/bin/env python
"""Derive the wall images of the whole FTS grand mobility (force, torque, stresslet) and generate their kernel.

Run:  .venv/bin/python scripts/derive_wall_images.py      (writes fibersim/hydro/_wall_image_kernel.py, ~1 min)

One no-slip wall at z = 0 (Blake 1971). The velocity at x of a point force F at
y (y_3 > 0) is ``u = G_B(x, y) F / (8πη)`` with ``G_B = G_0(x - y) + G_im(x, y)``,

    G_im,ij = -(δ_ij/R + R_i R_j/R³)
              + 2 y_3 M_jj ∂/∂R_j [ y_3 R_i/R³ - (δ_i3/R + R_i R_3/R³) ],

``R = x - (y_1, y_2, -y_3)``, ``M = diag(1, 1, -1)``. The couplings of finite
beads follow from G_B by the operators of the RPY level (the Faxén forms of the
free-space kernels, scripts/derive_rotation_couplings.py):

* sources at y (on G's second index): force ``(1 + a²/6 ∇_y²) G_ic``; force
  dipole ``D^{jk}: -(1 + a²/10 ∇_y²) ∂_{y_k} G_ij``, whose antisymmetric part is
  the torque, ``T_c ↔ -½ ε_ckl D^{lk}``, and whose symmetric part the stresslet,
  ``s_m ↔ Σ_jk (B_m)_jk D^{jk}``;
* receivers at x: velocity ``(1 + a²/6 ∇_x²) u_i``; velocity gradient
  ``(1 + a²/10 ∇_x²) ∂_{x_q} u_i``, whose antisymmetric part gives the rotation
  ``Ω_p = ½ ε_pqi ∂_q u_i`` and whose symmetric part the strain ``E_m = B_m : sym ∇u``
  (entered negated: the grand mobility's rows are ``[U - u∞; Ω - ω∞; E∞]``).

Applied to G_im this is the single-wall correction of every block of the
11 × 11 pair (and, at x = y, self) mobility in the convention of
`fibersim.hydro.stokesian.grand_mobility`. Its translational block is Swan & Brady's
Rotne–Prager–Blake correction (`fibersim.hydro.rpy`); the rest are the stresslet and
rotation images of the `sd` level.

The derivatives are exact: every entry is a polynomial in a, y_3, R_1, R_2, R_3
and 1/R with rational coefficients (class `Poly`, R_3² eliminated with
R² = R_1² + R_2² + R_3²), differentiated term by term. The generated kernel
evaluates the 12 × 12 Cartesian couplings (sources F_c, D^{jk}; receivers u_i,
∂_q u_i); `fibersim.hydro.wall_images` projects them on U, Ω, E and F, T, S.

Checks before anything is written (the script stops on a failure): the Blake
tensor vanishes on the wall and is reciprocal (sympy); the same operators on
the free-space Oseen tensor give `grand_matrix_11` of tests/references/fts_pair.py
for r > 2a (pins every sign and the basis); the image translational block is
`fibersim.hydro.rpy.wall_pair_correction` and `wall_self_correction` to round-off.
"""

from __future__ import annotations

import sys
import time
from collections import defaultdict
from fractions import Fraction
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


sys.path.insert(0, str(ROOT))
from scripts.checks import load_fts_pair  # noqa: E402

OUT = ROOT / "fibersim" / "hydro" / "_wall_image_kernel.py"


class Poly:
    """Σ c a^pa h^ph R1^e1 R2^e2 R3^e3 R^-n, keys (pa, ph, e1, e2, e3, n), exact rational c."""

    __slots__ = ("t",)

    def __init__(self, t=None):
        self.t = {k: v for k, v in (t or {}).items() if v != 0}

    @staticmethod
    def mono(c=1, pa=0, ph=0, e=(0, 0, 0), n=0):
        return Poly({(pa, ph, e[0], e[1], e[2], n): Fraction(c)})

    def __add__(self, o):
        t = dict(self.t)
        for k, v in o.t.items():
            t[k] = t.get(k, 0) + v
        return Poly(t)

    def __sub__(self, o):
        return self + o * -1

    def __mul__(self, o):
        if isinstance(o, Poly):
            t = defaultdict(Fraction)
            for k1, v1 in self.t.items():
                for k2, v2 in o.t.items():
                    t[tuple(p + q for p, q in zip(k1, k2, strict=True))] += v1 * v2
            return Poly(t).reduce()
        return Poly({k: v * Fraction(o) for k, v in self.t.items()})

    __rmul__ = __mul__

    def dR(self, k):
        t = defaultdict(Fraction)
        for (pa, ph, e1, e2, e3, n), v in self.t.items():
            e = [e1, e2, e3]
            if e[k]:
                f = list(e)
                f[k] -= 1
                t[(pa, ph, *f, n)] += v * e[k]
            if n:
                f = list(e)
                f[k] += 1
                t[(pa, ph, *f, n + 2)] += -n * v
        return Poly(t).reduce()

    def dh(self):
        t = defaultdict(Fraction)
        for (pa, ph, e1, e2, e3, n), v in self.t.items():
            if ph:
                t[(pa, ph - 1, e1, e2, e3, n)] += v * ph
        return Poly(t)

    def reduce(self):
        """Canonical form: R3 to the power 0 or 1 (R3² = R² - R1² - R2²)."""
        t = defaultdict(Fraction)
        todo = list(self.t.items())
        while todo:
            (pa, ph, e1, e2, e3, n), v = todo.pop()
            if e3 < 2:
                t[(pa, ph, e1, e2, e3, n)] += v
                continue
            todo.append(((pa, ph, e1, e2, e3 - 2, n - 2), v))
            todo.append(((pa, ph, e1 + 2, e2, e3 - 2, n), -v))
            todo.append(((pa, ph, e1, e2 + 2, e3 - 2, n), -v))
        return Poly(t)

    def evaluate(self, a, h, R):
        r = np.sqrt(R @ R)
        return float(sum(float(v) * a**pa * h**ph * R[0] ** e1 * R[1] ** e2 * R[2] ** e3 * r ** (-n)
                         for (pa, ph, e1, e2, e3, n), v in self.t.items()))  # fmt: skip


ZERO = Poly()


def R_(k):
    e = [0, 0, 0]
    e[k] = 1
    return Poly.mono(e=tuple(e))


def inv_r(n):
    return Poly.mono(n=n)


def oseen():
    """δ_ij/R + R_i R_j/R³ as Polys of R."""
    return [[(inv_r(1) if i == j else ZERO) + R_(i) * R_(j) * inv_r(3) for j in range(3)] for i in range(3)]


def blake_image():
    h = Poly.mono(ph=1)
    g0 = oseen()
    g = [[g0[i][j] * -1 for j in range(3)] for i in range(3)]
    M = [1, 1, -1]
    for i in range(3):
        q = h * R_(i) * inv_r(3) - ((inv_r(1) if i == 2 else ZERO) + R_(i) * R_(2) * inv_r(3))
        for j in range(3):
            g[i][j] = g[i][j] + (h * q.dR(j)) * (2 * M[j])
    return g


def make_ops(image: bool):
    def dx(p, k):
        return p.dR(k)

    def dy(p, k):
        if not image:
            return p.dR(k) * -1
        return p.dR(k) + p.dh() if k == 2 else p.dR(k) * -1

    def lapx(p):
        return sum((dx(dx(p, k), k) for k in range(3)), ZERO)

    def lapy(p):
        return sum((dy(dy(p, k), k) for k in range(3)), ZERO)

    return dx, dy, lapx, lapy


def cartesian_block(g, image: bool):
    """12 x 12 Polys: rows (u_i, i<3; ∂_q u_i at 3 + 3q + i), columns (F_c; D^{jk} at 3 + 3j + k)."""
    dx, dy, lapx, lapy = make_ops(image)
    a2_6, a2_10 = Poly.mono(Fraction(1, 6), pa=2), Poly.mono(Fraction(1, 10), pa=2)
    fields = []
    for c in range(3):
        fields.append([g[i][c] + a2_6 * lapy(g[i][c]) for i in range(3)])
    for j in range(3):
        for k in range(3):
            d = [dy(g[i][j], k) * -1 for i in range(3)]
            fields.append([e + a2_10 * lapy(e) for e in d])
    out = [[None] * 12 for _ in range(12)]
    for col, v in enumerate(fields):
        for i in range(3):
            out[i][col] = v[i] + a2_6 * lapx(v[i])
        for q in range(3):
            for i in range(3):
                e = dx(v[i], q)
                out[3 + 3 * q + i][col] = e + a2_10 * lapx(e)
    return out


def projections():
    """P_row (11, 12), P_col (12, 11): the Cartesian couplings → [U; Ω; −E] × [F; T; s]."""
    BASIS = load_fts_pair().BASIS

    eps = np.zeros((3, 3, 3))
    for i, j, k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
        eps[i, j, k], eps[i, k, j] = 1.0, -1.0
    pr = np.zeros((11, 12))
    pc = np.zeros((12, 11))
    for i in range(3):
        pr[i, i] = 1.0
        pc[i, i] = 1.0
    for p in range(3):  # Ω_p = ½ ε_pqi ∂_q u_i
        for q in range(3):
            for i in range(3):
                pr[3 + p, 3 + 3 * q + i] = 0.5 * eps[p, q, i]
    for m in range(5):  # −E_m = −B_m : sym(∂u), with (∂u)_{qi} = ∂_q u_i
        for q in range(3):
            for i in range(3):
                pr[6 + m, 3 + 3 * q + i] = -BASIS[m][q, i]
    for c in range(3):  # T_c ↔ −½ ε_ckl D^{lk}
        for k in range(3):
            for l_ in range(3):
                pc[3 + 3 * l_ + k, 3 + c] = -0.5 * eps[c, k, l_]
    for m in range(5):  # s_m ↔ Σ (B_m)_jk D^{jk}
        for j in range(3):
            for k in range(3):
                pc[3 + 3 * j + k, 6 + m] = BASIS[m][j, k]
    return pr, pc


def check_blake_with_sympy(rng) -> None:
    import sympy as sp

    x = sp.symbols("x1:4", real=True)
    y = sp.symbols("y1:4", real=True)
    g = blake_image()
    R = [x[0] - y[0], x[1] - y[1], x[2] + y[2]]
    r = sp.sqrt(sum(c * c for c in R))

    def to_sp(p):
        return sum(sp.Rational(v.numerator, v.denominator) * y[2] ** ph * R[0] ** e1 * R[1] ** e2 * R[2] ** e3
                   * r ** (-n) for (pa, ph, e1, e2, e3, n), v in p.t.items())  # fmt: skip

    d = [x[k] - y[k] for k in range(3)]
    rd = sp.sqrt(sum(c * c for c in d))
    gb = sp.Matrix(3, 3, lambda i, j: (1 if i == j else 0) / rd + d[i] * d[j] / rd**3 + to_sp(g[i][j]))
    f = sp.lambdify((x, y), gb, "numpy")
    for _ in range(5):
        xs, ys = rng.uniform(-3, 3, 3), rng.uniform(0.5, 3, 3)
        wall = np.array(f((xs[0], xs[1], 0.0), ys), float)
        assert np.abs(wall).max() < 1e-12, wall
        xs[2] = abs(xs[2]) + 0.3
        assert np.allclose(np.array(f(xs, ys), float), np.array(f(ys, xs), float).T, atol=1e-12)


def numeric(block, a, h, R):
    return np.array([[p.evaluate(a, h, R) for p in row] for row in block])


def emit(block) -> list[str]:
    """Straight-line numba code for the 144 Polys (zero ones skipped)."""
    keys = {k for row in block for p in row for k in p.t}
    max_e1 = max(k[2] for k in keys)
    max_e2 = max(k[3] for k in keys)
    max_h = max(k[1] for k in keys)
    ns = sorted({k[5] for k in keys})
    pas = sorted({k[0] for k in keys})
    L = [
        "    r1 = dx",
        "    r2 = dy",
        "    r3 = zi + zj",
        "    hh = zj",
        "    rr = np.sqrt(r1 * r1 + r2 * r2 + r3 * r3)",
        "    ir = 1.0 / rr",
    ]
    for nm, var, top in (("x", "r1", max_e1), ("y", "r2", max_e2), ("h", "hh", max_h)):
        L.append(f"    {nm}1 = {var}")
        for k in range(2, top + 1):
            L.append(f"    {nm}{k} = {nm}{k - 1} * {var}")
    for pa in pas:
        if pa:
            L.append(f"    a{pa} = a ** {pa}")
    for n in ns:
        L.append(f"    q{'m' if n < 0 else ''}{abs(n)} = ir ** {n}" if n >= 0 else f"    qm{abs(n)} = rr ** {-n}")

    def mono(pa, ph, e1, e2, e3, n):
        f = []
        if pa:
            f.append(f"a{pa}")
        if ph:
            f.append(f"h{ph}")
        if e1:
            f.append(f"x{e1}")
        if e2:
            f.append(f"y{e2}")
        if e3:
            f.append("r3")
        f.append(f"q{'m' if n < 0 else ''}{abs(n)}")
        return " * ".join(f)

    for i, row in enumerate(block):
        for j, p in enumerate(row):
            if not p.t:
                continue
            terms = []
            for k, v in sorted(p.t.items()):
                c = float(v)
                terms.append(f"{c!r} * {mono(*k)}")
            L.append(f"    out[{i}, {j}] = " + " + ".join(terms))
    return L


def main() -> int:
    from fibersim.hydro import rpy

    grand_matrix_11 = load_fts_pair().grand_matrix_11
    from fibersim.units import BEAD_RADIUS, VISCOSITY

    t0 = time.time()
    rng = np.random.default_rng(7)
    check_blake_with_sympy(rng)
    print(f"[{time.time() - t0:5.1f} s] Blake tensor: zero on the wall, reciprocal")
    pr, pc = projections()
    eta, rad = VISCOSITY, BEAD_RADIUS
    c8 = 1.0 / (8 * np.pi * eta)

    free = cartesian_block(oseen(), image=False)
    order = [0, 1, 2, 6, 7, 8, 12, 13, 14, 15, 16]  # bead 0 rows (U, Ω, E) in [F; T; s] order
    cols = [3, 4, 5, 9, 10, 11, 17, 18, 19, 20, 21]  # bead 1 columns
    for _ in range(4):
        xi, yj = rng.uniform(-2, 2, 3), rng.uniform(-2, 2, 3)
        if np.linalg.norm(xi - yj) < 2.2 * rad:
            xi += 1.5
        ref = grand_matrix_11(np.array([xi, yj]), rad, eta)[np.ix_(order, cols)]
        mine = c8 * pr @ numeric(free, rad, 0.0, xi - yj) @ pc
        err = np.abs(mine - ref).max()
        assert err < 1e-12 * max(1.0, np.abs(ref).max()), (err, mine, ref)
    print(f"[{time.time() - t0:5.1f} s] operators on Oseen = the reference free-space grand matrix")

    img = cartesian_block(blake_image(), image=True)
    nterms = sum(len(p.t) for row in img for p in row)
    print(f"[{time.time() - t0:5.1f} s] image block: {nterms} monomials")
    blk = np.zeros((3, 3))
    for _ in range(4):
        xi, yj = rng.uniform(-2, 2, 3), rng.uniform(-2, 2, 3)
        xi[2], yj[2] = rng.uniform(0.6, 4), rng.uniform(0.6, 4)
        R = np.array([xi[0] - yj[0], xi[1] - yj[1], xi[2] + yj[2]])
        mine = c8 * pr @ numeric(img, rad, yj[2], R) @ pc
        blk[:] = 0.0
        rpy.wall_pair_correction(xi[0], xi[1], xi[2], yj[0], yj[1], yj[2], 1.0, blk)
        assert np.abs(mine[:3, :3] - blk).max() < 1e-12, (mine[:3, :3], blk)
        R2 = np.array([yj[0] - xi[0], yj[1] - xi[1], xi[2] + yj[2]])
        back = c8 * pr @ numeric(img, rad, xi[2], R2) @ pc
        assert np.abs(mine - back.T).max() < 1e-10 * np.abs(mine).max(), "image block not reciprocal"
        blk[:] = 0.0
        rpy.wall_self_correction(xi[2], blk)
        self_ = c8 * pr @ numeric(img, rad, xi[2], np.array([0.0, 0.0, 2 * xi[2]])) @ pc
        assert np.abs(self_[:3, :3] - blk).max() < 1e-12, (self_[:3, :3], blk)
    print(f"[{time.time() - t0:5.1f} s] translational image = rpy.wall_pair/self_correction; reciprocal")

    lines = [
        '"""Cartesian wall-image couplings, one wall at z = 0. GENERATED by scripts/derive_wall_images.py: do not edit.',
        "",
        "The derivation, conventions and checks are in that script's docstring; `fibersim.hydro.wall_images` uses it.",
        '"""',
        "",
        "import numba as nb",
        "import numpy as np",
        "",
        "",
        '@nb.njit(cache=True, nogil=True, error_model="numpy")',
        "def cartesian_images(dx: float, dy: float, zi: float, zj: float, a: float, out: np.ndarray) -> None:",
        '    """The 12 x 12 image couplings (units 1/(8πη)) of bead i at height zi from bead j at zj into ``out``.',
        "",
        "    Rows: u_0..2, then ∂_q u_i at 3 + 3q + i; columns: F_0..2, then the force dipole D^{jk} at",
        "    3 + 3j + k. ``dx, dy``: in-plane x_i - x_j; i = j (dx = dy = 0, zi = zj) is the self term.",
        '    """',
        "    out[:, :] = 0.0",
        *emit(img),
        "",
        "",
        f"PROJECT_ROWS = np.array({np.array2string(pr, separator=', ', threshold=10**6, precision=17)})",
        f"PROJECT_COLS = np.array({np.array2string(pc, separator=', ', threshold=10**6, precision=17)})",
        "",
    ]
    OUT.write_text("\n".join(lines))
    print(f"[{time.time() - t0:5.1f} s] wrote {OUT.relative_to(ROOT)} ({len(lines)} lines)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
