"""Symbolic check of the wall term of the reference (about 20 s; not part of the test suite).

``python -m benchmarks.check_blake_sympy`` builds the Blake (1971) image system
of a Stokeslet above a no-slip wall at z = 0 with sympy,
``W_ij = -S_ij(R) + 2h P_jj ∂_{R_j} [h R_i/R³ - S_i3(R)]``, ``R = x - y*``,
applies both Faxén operators ``(1 + a²∇x²/6)(1 + a²∇y²/6)`` symbolically
(with ``h = y_3`` varying under ∇y), and compares the result at random pairs
with ``reference_numpy.blake_correction`` (closed form derived by hand) and
with the kernel ``fibersim.hydro.rpy.wall_pair_correction``.
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from fibersim.hydro.rpy import wall_pair_correction

from . import reference_numpy as ref


def faxen_blake():
    x = sp.symbols("x1:4", real=True)
    y = sp.symbols("y1:4", real=True)
    a = sp.Symbol("a", positive=True)
    big_r = [x[0] - y[0], x[1] - y[1], x[2] + y[2]]
    h = y[2]
    rn = sp.sqrt(sum(c**2 for c in big_r))
    mirror = [1, 1, -1]

    def stokes(i, j):
        return sp.KroneckerDelta(i, j) / rn + big_r[i] * big_r[j] / rn**3

    def lap(f, v):
        return sum(sp.diff(f, s, 2) for s in v)

    out = sp.zeros(3, 3)
    for i in range(3):
        for j in range(3):
            # ∂/∂R_j at fixed h is ∂/∂x_j
            w = -stokes(i, j) + 2 * h * mirror[j] * sp.diff(h * big_r[i] / rn**3 - stokes(i, 2), x[j])
            wx = lap(w, x)
            out[i, j] = w + a**2 / 6 * (wx + lap(w, y)) + a**4 / 36 * lap(wx, y)
    return sp.lambdify((*x, *y, a), out, "numpy", cse=True)


def main() -> int:
    fn = faxen_blake()
    rng = np.random.default_rng(7)
    worst_ref = worst_core = 0.0
    for _ in range(20):
        p = rng.uniform([-3, -3, 0.55], [3, 3, 6.0])
        q = rng.uniform([-3, -3, 0.55], [3, 3, 6.0])
        sym = np.array(fn(*p, *q, ref.A), dtype=float) / (8 * np.pi * ref.ETA)
        mine = ref.blake_correction(np.array([p, q]))[0:3, 3:6]
        core = np.zeros((3, 3))
        wall_pair_correction(*p, *q, 1.0, core)
        worst_ref = max(worst_ref, np.abs(mine - sym).max() / np.abs(sym).max())
        worst_core = max(worst_core, np.abs(core - sym).max() / np.abs(sym).max())
    print(f"20 random pairs: reference vs sympy {worst_ref:.1e}, kernel vs sympy {worst_core:.1e} (relative)")
    return 0 if max(worst_ref, worst_core) < 1e-12 else 1


if __name__ == "__main__":
    raise SystemExit(main())
