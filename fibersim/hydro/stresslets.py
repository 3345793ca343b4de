"""Stresslet couplings of rigid beads at RPY level (model.md §3, `fts-couplings.md`).

Symmetric traceless tensors are stored in the orthonormal basis (under A:B)
``B1 = (xx - yy)/√2, B2 = (2zz - xx - yy)/√6, B3 = (xy + yx)/√2,
B4 = (xz + zx)/√2, B5 = (yz + zy)/√2``. With ``e = r/|r|`` (r = r_i - r_j),
``q_m = e·B_m·e``, ``v_m = B_m·e`` and ``ε = a²/r²``, the pair couplings are

* ``M^US_ij[:, m] = c_u1(r) q_m e + c_u2(r) v_m``  (velocity at i from S_j = B_m),
* ``M^EF_ij = (M^US_ij)ᵀ``                          (strain at i from F_j),
* ``M^ES_ij[m, n] = c_e1(r) q_m q_n + c_e2(r) v_m·v_n + c_e3(r) δ_mn``,

with, for r ≥ 2a,
``c_u1 = -3/(8πηr²) (1 - 8ε/3)``, ``c_u2 = -3/(8πηr²) (16ε/15)``,
``c_e1 = 3/(8πηr³) (5 - 14ε)``, ``c_e2 = -3/(8πηr³) 2(1 - 4ε)``,
``c_e3 = -3/(8πηr³) (4ε/5)``, and self terms ``M^ES_ii = -3/(20πηa³) I₅``,
``M^US_ii = 0``. For overlapping beads (r < 2a) see `stresslet_coefficients`
(the generalised RPY forms of Wajnryb et al. 2013, rederived in docs/fts_overlap.md).

The rigid, torque-free beads' stresslets solve
``E∞(r_i) + Σ_j M^EF_ij F_j + Σ_j M^ES_ij S_j = 0`` (model.md §3).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..units import BEAD_RADIUS, VISCOSITY

_A = BEAD_RADIUS
_C = 3.0 / (8.0 * np.pi * VISCOSITY)
#: self coupling -3/(20 π η a³) of the stresslet to the strain
ES_SELF = -3.0 / (20.0 * np.pi * VISCOSITY * BEAD_RADIUS**3)
_S2 = np.sqrt(2.0)
_S6 = np.sqrt(6.0)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _far_coefficients(r: float) -> tuple:
    eps = _A * _A / (r * r)
    cu = -_C / (r * r)
    ce = _C / (r * r * r)
    return (
        cu * (1.0 - 8.0 * eps / 3.0),
        cu * (16.0 * eps / 15.0),
        ce * (5.0 - 14.0 * eps),
        -ce * 2.0 * (1.0 - 4.0 * eps),
        -ce * (4.0 * eps / 5.0),
    )


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _overlap_coefficients(r: float) -> tuple:
    rho = r / _A
    pe = np.pi * VISCOSITY
    a2, a3 = _A * _A, _A * _A * _A
    return (
        -(rho * rho) / (128.0 * pe * a2),
        -rho * (12.0 - 5.0 * rho) / (160.0 * pe * a2),
        3.0 * rho * (8.0 + rho * rho) / (1024.0 * pe * a3),
        2.0 * 3.0 * rho * (4.0 - rho * rho) / (512.0 * pe * a3),
        -3.0 / (20.0 * pe * a3) * (1.0 - 5.0 * rho / 8.0 + 5.0 * rho**3 / 128.0),
    )


@nb.njit(cache=True, nogil=True, error_model="numpy")
def stresslet_coefficients(r: float) -> tuple:
    """Scalar functions (c_u1, c_u2, c_e1, c_e2, c_e3) of the pair couplings at distance r.

    For overlapping beads (r < 2a) these are the RPY-level surface averages
    of the Green's function (docs/fts_overlap.md, derived by
    scripts/derive_fts_overlap.py), with ρ = r/a:
    ``c_u1 = -ρ²/(128πηa²)``, ``c_u2 = -ρ(12 - 5ρ)/(160πηa²)``,
    ``c_e1 = 3ρ(8 + ρ²)/(1024πηa³)``, ``c_e2 = 6ρ(4 - ρ²)/(512πηa³)``,
    ``c_e3 = -3/(20πηa³) (1 - 5ρ/8 + 5ρ³/128)``: continuous with first
    derivatives at r = 2a, and M^ES → the self term as r → 0.
    """
    if r >= 2.0 * _A:
        return _far_coefficients(r)
    return _overlap_coefficients(r)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _basis_projections(e0: float, e1: float, e2: float, q: np.ndarray, v: np.ndarray) -> None:
    q[0] = (e0 * e0 - e1 * e1) / _S2
    v[0, 0], v[0, 1], v[0, 2] = e0 / _S2, -e1 / _S2, 0.0
    q[1] = (2.0 * e2 * e2 - e0 * e0 - e1 * e1) / _S6
    v[1, 0], v[1, 1], v[1, 2] = -e0 / _S6, -e1 / _S6, 2.0 * e2 / _S6
    q[2] = _S2 * e0 * e1
    v[2, 0], v[2, 1], v[2, 2] = e1 / _S2, e0 / _S2, 0.0
    q[3] = _S2 * e0 * e2
    v[3, 0], v[3, 1], v[3, 2] = e2 / _S2, 0.0, e0 / _S2
    q[4] = _S2 * e1 * e2
    v[4, 0], v[4, 1], v[4, 2] = 0.0, e2 / _S2, e1 / _S2


@nb.njit(cache=True, nogil=True, error_model="numpy")
def stresslet_pair(rx: float, ry: float, rz: float, us: np.ndarray, es: np.ndarray) -> None:
    """Pair blocks M^US_ij (3, 5) and M^ES_ij (5, 5) for r = r_i - r_j, into ``us``, ``es``."""
    r = np.sqrt(rx * rx + ry * ry + rz * rz)
    e0, e1, e2 = rx / r, ry / r, rz / r
    q = np.empty(5)
    v = np.empty((5, 3))
    _basis_projections(e0, e1, e2, q, v)
    cu1, cu2, ce1, ce2, ce3 = stresslet_coefficients(r)
    for m in range(5):
        us[0, m] = cu1 * q[m] * e0 + cu2 * v[m, 0]
        us[1, m] = cu1 * q[m] * e1 + cu2 * v[m, 1]
        us[2, m] = cu1 * q[m] * e2 + cu2 * v[m, 2]
        for n in range(m, 5):
            val = ce1 * q[m] * q[n] + ce2 * (v[m, 0] * v[n, 0] + v[m, 1] * v[n, 1] + v[m, 2] * v[n, 2])
            if m == n:
                val += ce3
            es[m, n] = val
            es[n, m] = val


@nb.njit(cache=True, nogil=True, error_model="numpy")
def stresslet_matrices(pos: np.ndarray) -> tuple:
    """Global couplings: M^US (3N, 5N) and M^ES (5N, 5N) of positions (N, 3).

    The strain-from-force coupling is ``M^EF = -(M^US)ᵀ`` globally (odd blocks).
    """
    n = pos.shape[0]
    mus = np.zeros((3 * n, 5 * n))
    mes = np.zeros((5 * n, 5 * n))
    us = np.zeros((3, 5))
    es = np.zeros((5, 5))
    for i in range(n):
        for m in range(5):
            mes[5 * i + m, 5 * i + m] = ES_SELF
        for j in range(i + 1, n):
            stresslet_pair(pos[i, 0] - pos[j, 0], pos[i, 1] - pos[j, 1], pos[i, 2] - pos[j, 2], us, es)
            for p in range(3):
                for m in range(5):
                    mus[3 * i + p, 5 * j + m] = us[p, m]
                    mus[3 * j + p, 5 * i + m] = -us[p, m]
            for m in range(5):
                for k in range(5):
                    mes[5 * i + m, 5 * j + k] = es[m, k]
                    mes[5 * j + m, 5 * i + k] = es[m, k]
    return mus, mes


@nb.njit(cache=True, nogil=True, error_model="numpy")
def cholesky_solve(lower: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve (L Lᵀ) X = B for a lower-triangular Cholesky factor L (n, n); B of shape (n, k)."""
    n = lower.shape[0]
    x = b.copy()
    for c in range(x.shape[1]):
        for i in range(n):
            s = x[i, c]
            for j in range(i):
                s -= lower[i, j] * x[j, c]
            x[i, c] = s / lower[i, i]
        for i in range(n - 1, -1, -1):
            s = x[i, c]
            for j in range(i + 1, n):
                s -= lower[j, i] * x[j, c]
            x[i, c] = s / lower[i, i]
    return x


@nb.njit(cache=True, nogil=True, error_model="numpy")
def forward_substitute(lower: np.ndarray, b: np.ndarray) -> None:
    """In place ``B ← L⁻¹ B`` for a lower-triangular L (n, n) and B (n, k), row by row (contiguous)."""
    n, k = b.shape
    for i in range(n):
        for j in range(i):
            lij = lower[i, j]
            for c in range(k):
                b[i, c] -= lij * b[j, c]
        inv = 1.0 / lower[i, i]
        for c in range(k):
            b[i, c] *= inv
