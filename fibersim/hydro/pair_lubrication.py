"""Two-sphere resistance matrices and the pair lubrication corrections of a Stokesian-dynamics level.

Built from the 22 resistance scalars of `fibersim.hydro.lubrication` (Jeffrey & Onishi 1984; Jeffrey 1992), for
equal spheres of radius ``a`` in a fluid of viscosity ``eta`` (the model's defaults); ``docs/lubrication.md``
§3 explains the conventions. Matrices to add to a far-field resistance (the inverse of the grand mobility):

* `pair_resistance_matrix(r_vec, kind, model)`: the two-sphere resistance matrix
  (``model="exact" | "nearfield" | "singular"``), 12x12 (FT) or 22x22 (FTS);
* `pair_lubrication_resistance(r_vec, kind, far_field=None)`: the lubrication
  correction of one close pair, smoothly switched off between ``xi_on`` and
  ``xi_off``: ``w (R_exact - far_field)`` when the caller gives the two-body
  far-field resistance (Durlofsky, Brady & Bossis 1987), else ``w R_singular``;
* `assemble_pair_lubrication(positions, kind)`: the sum over all close pairs.

Matrix ordering (per sphere, sphere-major): generalized velocity
``(U - u_inf, Omega - omega_inf, E_p - E_inf)`` = 3 + 3 + 5 components, the last five
being the symmetric traceless strain on the orthonormal basis `fibersim.hydro.lubrication.STRAIN_BASIS` (the one
used by ``fibersim.hydro.stresslets``; for rigid spheres ``E_p = 0``). The resistance maps it
onto ``-(F, T, S)``: F, T are the hydrodynamic force and torque on the sphere and S
its stresslet (Jeffrey & Onishi's sign), so for an isolated sphere
``R = diag(6 pi eta a I3, 8 pi eta a^3 I3, 20/3 pi eta a^3 I5)``. A pair matrix is
ordered ``[sphere 1 (11), sphere 2 (11)]`` (FTS) or ``[U1, W1, U2, W2]`` (FT); it is
symmetric and positive (semi)definite.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .lubrication import (
    _C0,
    _GTAB,
    _IDX,
    _INDEX,
    _NF,
    _PAR,
    _RAW_T,
    _REM_T,
    A_DEFAULT,
    ETA_DEFAULT,
    XI_MIN,
    _scalars_asymptotic,
    _scalars_exact,
    resistance_scalars,
    resistance_scalars_nearfield,
    resistance_scalars_singular,
    smooth_cutoff,
)
from .stresslets import _basis_projections

#: default switch-off of the SD correction ``R_exact - R_far`` (gap xi = r/a - 2): it
#: keeps a fiber's bonded (xi ~ 0.02) and next-nearest (xi ~ 2.04) neighbours in full;
#: what is dropped beyond xi = 4 is below 0.4 % of a single sphere's resistance
PAIR_XI_ON, PAIR_XI_OFF = 2.5, 4.0
#: default switch-off of the singular-only correction (ln(1/xi) changes sign at xi = 1)
SINGULAR_XI_ON, SINGULAR_XI_OFF = 0.2, 0.8


@nb.njit(cache=True, nogil=True)
def _strain_projections(d, q, v):
    """q_m = d.B_m.d and v_m = B_m.d for the orthonormal strain basis (that of `fibersim.hydro.stresslets`)."""
    _basis_projections(d[0], d[1], d[2], q, v)


@nb.njit(cache=True, nogil=True)
def _block(d, f, first, a, eta, fts, out):
    """Resistance block R^{alpha beta} (11x11 or 6x6) seen from sphere alpha.

    d: unit vector from alpha towards the other sphere; f: the 22 scalars;
    first = 0 for the self block (functions '11'), 1 for the pair block ('12').
    Rows/columns: U (0:3), Omega (3:6), E (6:11). Only the alpha-row blocks
    A, B, C, G, H, M are filled here; the transposed couplings are added by the caller.
    """
    pe = math.pi * eta
    cA = 6.0 * pe * a
    cB = 4.0 * pe * a * a
    cC = 8.0 * pe * a * a * a
    cG = 4.0 * pe * a * a
    cH = 8.0 * pe * a * a * a
    cM = 20.0 / 3.0 * pe * a * a * a
    XA, YA = f[0 + first], f[2 + first]
    YB = f[4 + first]
    XC, YC = f[6 + first], f[8 + first]
    XG, YG = f[10 + first], f[12 + first]
    YH = f[14 + first]
    XM, YM, ZM = f[16 + first], f[18 + first], f[20 + first]
    for i in range(3):
        for j in range(3):
            dd = d[i] * d[j]
            dl = 1.0 if i == j else 0.0
            out[i, j] = cA * (XA * dd + YA * (dl - dd))  # A: F <- U
            out[3 + i, 3 + j] = cC * (XC * dd + YC * (dl - dd))  # C: T <- Omega
    # B_ij = YB eps_ijk d_k  (T <- U):  B x = YB (x cross d)
    out[3 + 0, 1] = cB * YB * d[2]
    out[3 + 0, 2] = -cB * YB * d[1]
    out[3 + 1, 0] = -cB * YB * d[2]
    out[3 + 1, 2] = cB * YB * d[0]
    out[3 + 2, 0] = cB * YB * d[1]
    out[3 + 2, 1] = -cB * YB * d[0]
    out[3 + 0, 0] = 0.0
    out[3 + 1, 1] = 0.0
    out[3 + 2, 2] = 0.0
    if not fts:
        return
    q = np.empty(5)
    v = np.empty((5, 3))
    _strain_projections(d, q, v)
    for mm in range(5):
        # G (S <- U): XG q_m d_k + 2 YG (v_m,k - q_m d_k)
        for k in range(3):
            out[6 + mm, k] = cG * (XG * q[mm] * d[k] + 2.0 * YG * (v[mm, k] - q[mm] * d[k]))
        # H (S <- Omega): 2 YH (d x v_m)_k
        out[6 + mm, 3] = cH * 2.0 * YH * (d[1] * v[mm, 2] - d[2] * v[mm, 1])
        out[6 + mm, 4] = cH * 2.0 * YH * (d[2] * v[mm, 0] - d[0] * v[mm, 2])
        out[6 + mm, 5] = cH * 2.0 * YH * (d[0] * v[mm, 1] - d[1] * v[mm, 0])
        for nn in range(5):
            vv = v[mm, 0] * v[nn, 0] + v[mm, 1] * v[nn, 1] + v[mm, 2] * v[nn, 2]
            qq = q[mm] * q[nn]
            dl = 1.0 if mm == nn else 0.0
            out[6 + mm, 6 + nn] = cM * (1.5 * XM * qq + 2.0 * YM * (vv - qq) + ZM * (dl - 2.0 * vv + 0.5 * qq))


@nb.njit(cache=True, nogil=True)
def _pair_matrix(rvec, f, a, eta, fts, out):
    """Assemble the symmetric two-sphere matrix (22x22 or 12x12) from scalars f."""
    r = math.sqrt(rvec[0] ** 2 + rvec[1] ** 2 + rvec[2] ** 2)
    n = 11 if fts else 6
    d1 = rvec / r  # from sphere 1 towards sphere 2
    d2 = -d1
    blk = np.zeros((4, n, n))
    _block(d1, f, 0, a, eta, fts, blk[0])  # 11 (self, seen from 1)
    _block(d1, f, 1, a, eta, fts, blk[1])  # 12
    _block(d2, f, 1, a, eta, fts, blk[2])  # 21
    _block(d2, f, 0, a, eta, fts, blk[3])  # 22
    out[:, :] = 0.0
    for al in range(2):
        for be in range(2):
            b_ab = blk[2 * al + be]
            b_ba = blk[2 * be + al]
            o_a, o_b = al * n, be * n
            # rows of alpha's F/T/S from its own A, B, C, G, H, M ...
            for i in range(3):
                for j in range(3):
                    out[o_a + i, o_b + j] = b_ab[i, j]  # A
                    out[o_a + 3 + i, o_b + 3 + j] = b_ab[3 + i, 3 + j]  # C
                    out[o_a + 3 + i, o_b + j] = b_ab[3 + i, j]  # B
                    out[o_a + i, o_b + 3 + j] = b_ba[3 + j, i]  # B~ = B^{ba T}
            if fts:
                for mm in range(5):
                    for k in range(6):
                        out[o_a + 6 + mm, o_b + k] = b_ab[6 + mm, k]  # G, H
                        out[o_a + k, o_b + 6 + mm] = b_ba[6 + mm, k]  # G~, H~
                    for nn in range(5):
                        out[o_a + 6 + mm, o_b + 6 + nn] = b_ab[6 + mm, 6 + nn]  # M


def _scalars_for(model, xi):
    if model == "exact":
        return resistance_scalars(xi)
    if model == "nearfield":
        return resistance_scalars_nearfield(xi)
    if model == "singular":
        return resistance_scalars_singular(xi)
    raise ValueError(f"model must be 'exact', 'nearfield' or 'singular', not {model!r}")


def _fts_flag(kind):
    k = str(kind).upper()
    if k not in ("FT", "FTS"):
        raise ValueError(f"kind must be 'FT' or 'FTS', not {kind!r}")
    return k == "FTS"


def _gap(r_vec, a, xi_min):
    r_vec = np.asarray(r_vec, dtype=float).reshape(3)
    r = float(np.linalg.norm(r_vec))
    if r == 0.0:
        raise ValueError("coincident spheres")
    return r_vec, max(r / a - 2.0, xi_min)


def pair_resistance_matrix(r_vec, kind="FTS", model="exact", a=A_DEFAULT, eta=ETA_DEFAULT, xi_min=XI_MIN):
    """Two-sphere resistance matrix for ``r_vec = x2 - x1`` (22x22 FTS or 12x12 FT).

    ``model``: ``"exact"`` (the full two-sphere resistance, all separations),
    ``"nearfield"`` (published near-contact forms) or ``"singular"`` (1/xi and ln(1/xi)
    terms only). Gaps below ``xi_min`` (including overlaps) are evaluated at ``xi_min``.
    """
    fts = _fts_flag(kind)
    r_vec, xi = _gap(r_vec, a, xi_min)
    f = _scalars_for(model, xi)
    n = 22 if fts else 12
    out = np.empty((n, n))
    _pair_matrix(r_vec, f, float(a), float(eta), fts, out)
    return out


def pair_resistance_tensors(r_vec, model="exact", a=A_DEFAULT, eta=ETA_DEFAULT, xi_min=XI_MIN):
    """Dimensional Cartesian tensors of the pair, for integrators using another basis.

    Returns a dict with ``A, B, C`` of shape (2, 2, 3, 3), ``G, H`` (2, 2, 3, 3, 3) and
    ``M`` (2, 2, 3, 3, 3, 3); index [alpha, beta] is the block 'alpha beta' of Jeffrey &
    Onishi: ``F_a = -A_ab.(U_b - u) - B~_ab.(W_b - w) + G~_ab:E``, ``T_a = -B_ab.(U_b - u)
    - ...``, ``S_a = -G_ab.(U_b - u) - H_ab.(W_b - w) + M_ab:E`` with ``B~_ab,ij =
    B_ba,ji``, ``G~_ab,ijk = G_ba,kij`` (E the ambient strain, u, w ambient velocity and
    rotation at the sphere). ``r_vec = x2 - x1``.
    """
    r_vec, xi = _gap(r_vec, a, xi_min)
    f = _scalars_for(model, xi)
    d1 = r_vec / np.linalg.norm(r_vec)
    pe = math.pi * eta
    I = np.eye(3)
    eps = np.zeros((3, 3, 3))
    eps[0, 1, 2] = eps[1, 2, 0] = eps[2, 0, 1] = 1.0
    eps[0, 2, 1] = eps[2, 1, 0] = eps[1, 0, 2] = -1.0
    out = {
        "A": np.zeros((2, 2, 3, 3)),
        "B": np.zeros((2, 2, 3, 3)),
        "C": np.zeros((2, 2, 3, 3)),
        "G": np.zeros((2, 2, 3, 3, 3)),
        "H": np.zeros((2, 2, 3, 3, 3)),
        "M": np.zeros((2, 2, 3, 3, 3, 3)),
    }
    for al in range(2):
        for be in range(2):
            d = d1 if al == 0 else -d1
            tag = "11" if al == be else "12"

            def s(name, tag=tag):
                return f[_INDEX[name.replace("@", tag)]]

            dd = np.outer(d, d)
            out["A"][al, be] = 6 * pe * a * (s("X@A") * dd + s("Y@A") * (I - dd))
            out["B"][al, be] = 4 * pe * a**2 * s("Y@B") * np.einsum("ijk,k->ij", eps, d)
            out["C"][al, be] = 8 * pe * a**3 * (s("X@C") * dd + s("Y@C") * (I - dd))
            G = s("X@G") * np.einsum("ij,k->ijk", dd - I / 3, d) + s("Y@G") * (
                np.einsum("i,jk->ijk", d, I) + np.einsum("j,ik->ijk", d, I) - 2 * np.einsum("i,j,k->ijk", d, d, d)
            )
            out["G"][al, be] = 4 * pe * a**2 * G
            H = s("Y@H") * (np.einsum("ikl,l,j->ijk", eps, d, d) + np.einsum("jkl,l,i->ijk", eps, d, d))
            out["H"][al, be] = 8 * pe * a**3 * H
            d0 = 1.5 * np.einsum("ij,kl->ijkl", dd - I / 3, dd - I / 3)
            d1t = 0.5 * (
                np.einsum("i,jl,k->ijkl", d, I, d)
                + np.einsum("j,il,k->ijkl", d, I, d)
                + np.einsum("i,jk,l->ijkl", d, I, d)
                + np.einsum("j,ik,l->ijkl", d, I, d)
                - 4 * np.einsum("i,j,k,l->ijkl", d, d, d, d)
            )
            d2t = 0.5 * (
                np.einsum("ik,jl->ijkl", I, I)
                + np.einsum("jk,il->ijkl", I, I)
                - np.einsum("ij,kl->ijkl", I, I)
                + np.einsum("ij,kl->ijkl", dd, I)
                + np.einsum("ij,kl->ijkl", I, dd)
                - np.einsum("i,jl,k->ijkl", d, I, d)
                - np.einsum("j,il,k->ijkl", d, I, d)
                - np.einsum("i,jk,l->ijkl", d, I, d)
                - np.einsum("j,ik,l->ijkl", d, I, d)
                + np.einsum("i,j,k,l->ijkl", d, d, d, d)
            )
            out["M"][al, be] = 20 / 3 * pe * a**3 * (s("X@M") * d0 + s("Y@M") * d1t + s("Z@M") * d2t)
    return out


def pair_lubrication_resistance(
    r_vec, kind="FTS", far_field=None, xi_on=None, xi_off=None, a=A_DEFAULT, eta=ETA_DEFAULT, xi_min=XI_MIN
):
    """Lubrication correction of one pair, ``r_vec = x2 - x1`` (22x22 FTS or 12x12 FT).

    * ``far_field`` given (the two-body far-field resistance of this pair in the same
      ordering, i.e. the inverse of its 2-sphere grand mobility): returns
      ``w(xi) (R_exact - far_field)`` -- Stokesian dynamics proper (Durlofsky, Brady &
      Bossis 1987); default switch ``PAIR_XI_ON .. PAIR_XI_OFF``.
    * otherwise: ``w(xi) R_singular`` (1/xi and ln(1/xi) terms only; positive
      semidefinite for xi < 1); default switch ``SINGULAR_XI_ON .. SINGULAR_XI_OFF``.

    ``w`` is `smooth_cutoff` in the gap xi = r/a - 2. Returns zeros beyond ``xi_off``.
    """
    fts = _fts_flag(kind)
    n = 22 if fts else 12
    if far_field is None:
        xi_on = SINGULAR_XI_ON if xi_on is None else xi_on
        xi_off = SINGULAR_XI_OFF if xi_off is None else xi_off
    else:
        xi_on = PAIR_XI_ON if xi_on is None else xi_on
        xi_off = PAIR_XI_OFF if xi_off is None else xi_off
    r_vec, xi = _gap(r_vec, a, xi_min)
    w = smooth_cutoff(xi, xi_on, xi_off)
    if w == 0.0:
        return np.zeros((n, n))
    if far_field is None:
        return w * pair_resistance_matrix(r_vec, kind, "singular", a, eta, xi_min)
    far_field = np.asarray(far_field, dtype=float)
    if far_field.shape != (n, n):
        raise ValueError(f"far_field must be {n}x{n}, got {far_field.shape}")
    return w * (pair_resistance_matrix(r_vec, kind, "exact", a, eta, xi_min) - far_field)


@nb.njit(cache=True, nogil=True)
def add_pair_block(out, blk, i, j, w):
    """out (nN, nN) += w · blk (2n, 2n), the two-sphere matrix of spheres i and j, sphere-major (n = 11 or 6)."""
    n = blk.shape[0] // 2
    for p in range(2):
        op = (i if p == 0 else j) * n
        for q in range(2):
            oq = (i if q == 0 else j) * n
            for k in range(n):
                for m in range(n):
                    out[op + k, oq + m] += w * blk[p * n + k, q * n + m]


@nb.njit(cache=True, nogil=True)
def _assemble(pos, a, eta, fts, exact, xi_on, xi_off, xi_min, raw_t, rem_t, gtab, par, c0, idx, nf, out):
    n_b = pos.shape[0]
    n = 11 if fts else 6
    f = np.empty(22)
    blk = np.empty((2 * n, 2 * n))
    for i in range(n_b):
        for j in range(i + 1, n_b):
            rv = pos[j] - pos[i]
            r = math.sqrt(rv[0] ** 2 + rv[1] ** 2 + rv[2] ** 2)
            xi = max(r / a - 2.0, xi_min)
            w = smooth_cutoff(xi, xi_on, xi_off)
            if w == 0.0:
                continue
            if exact:
                _scalars_exact(xi, raw_t, rem_t, gtab, par, c0, idx, f)
            else:
                _scalars_asymptotic(xi, nf, False, f)
            _pair_matrix(rv, f, a, eta, fts, blk)
            add_pair_block(out, blk, i, j, w)


def assemble_pair_lubrication(
    positions,
    kind="FTS",
    model="singular",
    far_field=None,
    xi_on=None,
    xi_off=None,
    a=A_DEFAULT,
    eta=ETA_DEFAULT,
    xi_min=XI_MIN,
):
    """Sum of the pair corrections over all pairs closer than ``xi_off``.

    Returns a dense (11N x 11N FTS, 6N x 6N FT) matrix in sphere-major order (sphere i
    occupies rows ``11 i .. 11 i + 10``), to be added to the far-field resistance.

    * ``model="singular"``: ``sum w R_singular`` (numba; no far field needed).
    * ``model="exact"``: ``sum w (R_exact - far_field(x_j - x_i))``, where
      ``far_field(r_vec)`` returns the two-body far-field resistance of a pair (the
      inverse of its 2-sphere grand mobility, ordering of `pair_resistance_matrix`);
      with ``far_field=None`` only ``sum w R_exact`` is returned and the caller must
      subtract the far-field two-body terms itself.
    """
    fts = _fts_flag(kind)
    if model not in ("singular", "exact"):
        raise ValueError("model must be 'singular' or 'exact'")
    exact = model == "exact"
    if xi_on is None:
        xi_on = PAIR_XI_ON if exact else SINGULAR_XI_ON
    if xi_off is None:
        xi_off = PAIR_XI_OFF if exact else SINGULAR_XI_OFF
    pos = np.ascontiguousarray(positions, dtype=float).reshape(-1, 3)
    nb_ = 11 if fts else 6
    n = nb_ * pos.shape[0]
    out = np.zeros((n, n))
    _assemble(
        pos,
        float(a),
        float(eta),
        fts,
        exact,
        float(xi_on),
        float(xi_off),
        float(xi_min),
        _RAW_T,
        _REM_T,
        _GTAB,
        _PAR,
        _C0,
        _IDX,
        _NF,
        out,
    )
    if exact and far_field is not None:
        for i in range(pos.shape[0]):
            for j in range(i + 1, pos.shape[0]):
                rv = pos[j] - pos[i]
                xi = max(float(np.linalg.norm(rv)) / a - 2.0, xi_min)
                w = smooth_cutoff(xi, xi_on, xi_off)
                if w == 0.0:
                    continue
                rf = np.asarray(far_field(rv), dtype=float)
                if rf.shape != (2 * nb_, 2 * nb_):
                    raise ValueError(f"far_field must return {2 * nb_}x{2 * nb_}, got {rf.shape}")
                for p_, bi in enumerate((i, j)):
                    for q_, bj in enumerate((i, j)):
                        out[bi * nb_ : (bi + 1) * nb_, bj * nb_ : (bj + 1) * nb_] -= (
                            w * rf[p_ * nb_ : (p_ + 1) * nb_, q_ * nb_ : (q_ + 1) * nb_]
                        )
    return out
