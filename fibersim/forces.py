"""Internal elastic forces of the bead fiber (model.md §2).

* Stretching: ``U_e = (k/2) Σ_b (l_b - l0)²`` over the N-1 bonds.
* Bending:    ``U_b = (A / (2 l0)) Σ_joints |t̂_{b+1} - t̂_b|²``
  ``= (A / l0) Σ_joints (1 - t̂_b · t̂_{b+1})``.

Forces are ``F_i = -∇_i (U_e + U_b)``; positions have shape (N, 3), forces the
same, in units f0 = π η d v_m. Bond ``b`` joins beads ``b`` and ``b+1``
(0-based), ``t_b = r_{b+1} - r_b``.
"""

from __future__ import annotations

import numba as nb
import numpy as np


@nb.njit(cache=True, nogil=True, error_model="numpy")
def elastic_energy(pos: np.ndarray, k: float, l0: float, A: float) -> float:
    """Total elastic energy U_e + U_b (units f0·d) of positions (N, 3)."""
    n = pos.shape[0]
    u = 0.0
    prev = np.zeros(3)
    for b in range(n - 1):
        t = pos[b + 1] - pos[b]
        lb = np.sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2])
        u += 0.5 * k * (lb - l0) ** 2
        th = t / lb
        if b > 0:
            c = th[0] * prev[0] + th[1] * prev[1] + th[2] * prev[2]
            u += A / l0 * (1.0 - c)
        prev = th
    return u


@nb.njit(cache=True, nogil=True, error_model="numpy")
def stretching_force(pos: np.ndarray, k: float, l0: float, out: np.ndarray) -> None:
    """Add the Hookean spring forces (N, 3) of positions (N, 3) to ``out``."""
    n = pos.shape[0]
    for b in range(n - 1):
        tx = pos[b + 1, 0] - pos[b, 0]
        ty = pos[b + 1, 1] - pos[b, 1]
        tz = pos[b + 1, 2] - pos[b, 2]
        lb = np.sqrt(tx * tx + ty * ty + tz * tz)
        s = k * (lb - l0) / lb
        out[b + 1, 0] -= s * tx
        out[b + 1, 1] -= s * ty
        out[b + 1, 2] -= s * tz
        out[b, 0] += s * tx
        out[b, 1] += s * ty
        out[b, 2] += s * tz


@nb.njit(cache=True, nogil=True, error_model="numpy")
def bending_force(pos: np.ndarray, A: float, l0: float, out: np.ndarray) -> None:
    """Add the bending forces (N, 3) of positions (N, 3) to ``out``."""
    n = pos.shape[0]
    if n < 3:
        return
    w = A / l0
    for b in range(n - 2):
        t1 = pos[b + 1] - pos[b]
        t2 = pos[b + 2] - pos[b + 1]
        l1 = np.sqrt(t1[0] * t1[0] + t1[1] * t1[1] + t1[2] * t1[2])
        l2 = np.sqrt(t2[0] * t2[0] + t2[1] * t2[1] + t2[2] * t2[2])
        u1 = t1 / l1
        u2 = t2 / l2
        c = u1[0] * u2[0] + u1[1] * u2[1] + u1[2] * u2[2]
        # dU/dt1 and dU/dt2 for U = w (1 - u1·u2)
        g1 = -w * (u2 - c * u1) / l1
        g2 = -w * (u1 - c * u2) / l2
        # t1 = r_{b+1} - r_b, t2 = r_{b+2} - r_{b+1}; F = -dU/dr
        for d in range(3):
            out[b, d] += g1[d]
            out[b + 1, d] += -g1[d] + g2[d]
            out[b + 2, d] += -g2[d]


@nb.njit(cache=True, nogil=True, error_model="numpy")
def elastic_force(pos: np.ndarray, k: float, l0: float, A: float) -> np.ndarray:
    """Total internal force (N, 3) on each bead: stretching plus bending."""
    out = np.zeros_like(pos)
    stretching_force(pos, k, l0, out)
    bending_force(pos, A, l0, out)
    return out


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _add_block(kmat: np.ndarray, i: int, j: int, blk: np.ndarray, sign: float) -> None:
    for p in range(3):
        for q in range(3):
            kmat[3 * i + p, 3 * j + q] += sign * blk[p, q]


@nb.njit(cache=True, nogil=True, error_model="numpy")
def elastic_stiffness(pos: np.ndarray, k: float, l0: float, A: float) -> np.ndarray:
    """Force Jacobian ``K = ∂F/∂r = −∇∇(U_e + U_b)`` in closed form (3N, 3N), banded (|i − j| ≤ 2).

    Per bond: ``∂²U_e/∂t² = k [(1 − l0/l) I + (l0/l) t̂t̂]``. Per joint, with
    ``U = w (1 − c)``, ``w = A/l0``, ``c = û1·û2``, ``v1 = û2 − c û1``,
    ``v2 = û1 − c û2``, ``P_k = I − û_k û_k``: ``H11 = w (û1 v1ᵀ + v1 û1ᵀ + c P1)/l1²``,
    ``H22`` likewise, ``H12 = −w (P2 − û1 v2ᵀ)/(l1 l2)``; the bond vectors are
    ``t1 = r_{b+1} − r_b``, ``t2 = r_{b+2} − r_{b+1}``.
    """
    n = pos.shape[0]
    kmat = np.zeros((3 * n, 3 * n))
    eye = np.eye(3)
    hb = np.empty((3, 3))
    for b in range(n - 1):
        t = pos[b + 1] - pos[b]
        lb = np.sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2])
        u = t / lb
        for p in range(3):
            for q in range(3):
                hb[p, q] = k * ((1.0 - l0 / lb) * eye[p, q] + l0 / lb * u[p] * u[q])
        _add_block(kmat, b, b, hb, -1.0)
        _add_block(kmat, b + 1, b + 1, hb, -1.0)
        _add_block(kmat, b, b + 1, hb, 1.0)
        _add_block(kmat, b + 1, b, hb, 1.0)
    w = A / l0
    h11, h12, h22, tmp = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3))
    for b in range(n - 2):
        t1 = pos[b + 1] - pos[b]
        t2 = pos[b + 2] - pos[b + 1]
        l1 = np.sqrt(t1[0] * t1[0] + t1[1] * t1[1] + t1[2] * t1[2])
        l2 = np.sqrt(t2[0] * t2[0] + t2[1] * t2[1] + t2[2] * t2[2])
        u1, u2 = t1 / l1, t2 / l2
        c = u1[0] * u2[0] + u1[1] * u2[1] + u1[2] * u2[2]
        v1, v2 = u2 - c * u1, u1 - c * u2
        for p in range(3):
            for q in range(3):
                h11[p, q] = w * (u1[p] * v1[q] + v1[p] * u1[q] + c * (eye[p, q] - u1[p] * u1[q])) / (l1 * l1)
                h22[p, q] = w * (u2[p] * v2[q] + v2[p] * u2[q] + c * (eye[p, q] - u2[p] * u2[q])) / (l2 * l2)
                h12[p, q] = -w * (eye[p, q] - u2[p] * u2[q] - u1[p] * v2[q]) / (l1 * l2)
        # K = −Dᵀ H D with D = [[−I, I, 0], [0, −I, I]] mapping beads (b, b+1, b+2) to (t1, t2)
        _add_block(kmat, b, b, h11, -1.0)
        tmp[:, :] = h12 - h11
        _add_block(kmat, b, b + 1, tmp, -1.0)
        _add_block(kmat, b + 1, b, tmp.T.copy(), -1.0)
        _add_block(kmat, b, b + 2, h12, 1.0)
        _add_block(kmat, b + 2, b, h12.T.copy(), 1.0)
        tmp[:, :] = h11 - h12 - h12.T + h22
        _add_block(kmat, b + 1, b + 1, tmp, -1.0)
        tmp[:, :] = h12 - h22
        _add_block(kmat, b + 1, b + 2, tmp, -1.0)
        _add_block(kmat, b + 2, b + 1, tmp.T.copy(), -1.0)
        _add_block(kmat, b + 2, b + 2, h22, -1.0)
    return kmat


@nb.njit(cache=True, nogil=True, error_model="numpy")
def elastic_stiffness_fd(pos: np.ndarray, k: float, l0: float, A: float) -> np.ndarray:
    """Force Jacobian ``K = ∂F/∂r`` (3N, 3N) by central differences of the analytic force (reference)."""
    n = pos.shape[0]
    m = 3 * n
    kmat = np.zeros((m, m))
    eps = 1e-6
    work = pos.copy()
    for j in range(n):
        lo = max(0, j - 2)
        hi = min(n, j + 3)
        for d in range(3):
            work[j, d] = pos[j, d] + eps
            fp = elastic_force(work, k, l0, A)
            work[j, d] = pos[j, d] - eps
            fm = elastic_force(work, k, l0, A)
            work[j, d] = pos[j, d]
            col = 3 * j + d
            for i in range(lo, hi):
                for e in range(3):
                    kmat[3 * i + e, col] = (fp[i, e] - fm[i, e]) / (2.0 * eps)
    return kmat


#: range δ (gap, d) of the contact repulsion between non-bonded beads at the near-field levels (model.md §2)
CONTACT_RANGE = 0.002
#: strength F0 (f0) of the contact repulsion: its force at touching (gap 0)
CONTACT_STRENGTH = 10.0


@nb.njit(cache=True, nogil=True, error_model="numpy")
def contact_energy(pos: np.ndarray, delta: float, f0: float) -> float:
    """Contact energy (f0·d) ``U_c = Σ_{|i−j|≥2, g<δ} (F0 δ/3)(1 − g/δ)³``, g = |r_j − r_i| − d, of positions (N, 3)."""
    n = pos.shape[0]
    reach2 = (1.0 + delta) ** 2
    u = 0.0
    for i in range(n):
        for j in range(i + 2, n):
            dx, dy, dz = pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1], pos[j, 2] - pos[i, 2]
            r2 = dx * dx + dy * dy + dz * dz
            if r2 < reach2:
                s = 1.0 - (np.sqrt(r2) - 1.0) / delta
                u += f0 * delta / 3.0 * s * s * s
    return u


@nb.njit(cache=True, nogil=True, error_model="numpy")
def contact_force(pos: np.ndarray, delta: float, f0: float, out: np.ndarray) -> None:
    """Add ``F = −∇U_c`` (f0, (N, 3)) to ``out``: each pair within δ repelled by ``F0 (1 − g/δ)²`` along r̂_ij."""
    n = pos.shape[0]
    reach2 = (1.0 + delta) ** 2
    for i in range(n):
        for j in range(i + 2, n):
            dx, dy, dz = pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1], pos[j, 2] - pos[i, 2]
            r2 = dx * dx + dy * dy + dz * dz
            if r2 < reach2:
                r = np.sqrt(r2)
                s = 1.0 - (r - 1.0) / delta
                c = f0 * s * s / r
                out[j, 0] += c * dx
                out[j, 1] += c * dy
                out[j, 2] += c * dz
                out[i, 0] -= c * dx
                out[i, 1] -= c * dy
                out[i, 2] -= c * dz


@nb.njit(cache=True, nogil=True, error_model="numpy")
def contact_stiffness(pos: np.ndarray, delta: float, f0: float, kmat: np.ndarray) -> None:
    """Add ``∂F_c/∂r = −∇∇U_c`` (3N, 3N) to ``kmat``; per pair ``∇∇U = U'' r̂r̂ + (U'/r)(I − r̂r̂)``,
    ``U' = −F0 (1 − g/δ)²``, ``U'' = (2F0/δ)(1 − g/δ)``."""
    n = pos.shape[0]
    reach2 = (1.0 + delta) ** 2
    hb = np.empty((3, 3))
    d = np.empty(3)
    for i in range(n):
        for j in range(i + 2, n):
            d[0], d[1], d[2] = pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1], pos[j, 2] - pos[i, 2]
            r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
            if r2 < reach2:
                r = np.sqrt(r2)
                s = 1.0 - (r - 1.0) / delta
                du, ddu = -f0 * s * s, 2.0 * f0 / delta * s
                for p in range(3):
                    for q in range(3):
                        rr = d[p] * d[q] / r2
                        hb[p, q] = ddu * rr + du / r * ((1.0 if p == q else 0.0) - rr)
                _add_block(kmat, i, i, hb, -1.0)
                _add_block(kmat, j, j, hb, -1.0)
                _add_block(kmat, i, j, hb, 1.0)
                _add_block(kmat, j, i, hb, 1.0)
