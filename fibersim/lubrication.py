"""Near-field (lubrication) hydrodynamics of equal spheres, for a Stokesian-dynamics level.

Everything here is for equal spheres of radius ``a`` in a fluid of viscosity ``eta``
(defaults: the model's ``a = 1/2``, ``eta = 1/pi``); ``docs/lubrication.md`` explains
the formulas, conventions, sources and accuracy. Contents:

1. The 22 two-sphere resistance scalars X^A_11 ... Z^M_12 (Jeffrey & Onishi 1984;
   Jeffrey 1992; Kim & Karrila 1991 ch. 11) as functions of the gap
   ``xi = r/a - 2``, in Jeffrey–Onishi's normalisation (see `NORMALISATION`):

   * `resistance_scalars(xi)`: exact values at any ``xi > 0`` -- the far-field series
     in ``u = 2/s`` (coefficients tabulated by ``scripts/make_lubrication_tables.py``
     in ``fibersim/data/lubrication_series.txt``) with its 1/xi, ln(1/xi) and
     xi ln(1/xi) parts summed in closed form, so it converges up to contact; X^C from
     Jeffery's (1915) exact bispherical sums;
   * `resistance_scalars_nearfield(xi)`: the published near-contact forms
     ``c_inv/xi + c_log ln(1/xi) + c_0 + c_xlog xi ln(1/xi)`` (`NEAR_FIELD`), valid
     for ``xi << 1`` (error O(xi));
   * `resistance_scalars_singular(xi)`: only the 1/xi and ln(1/xi) terms -- the part
     of the near field a far-field (RPY-level) resistance cannot represent.


2. Matrices to add to a far-field resistance (the inverse of the grand mobility):

   * `pair_resistance_matrix(r_vec, kind, model)`: the two-sphere resistance matrix
     (``model="exact" | "nearfield" | "singular"``), 12x12 (FT) or 22x22 (FTS);
   * `pair_lubrication_resistance(r_vec, kind, far_field=None)`: the lubrication
     correction of one close pair, smoothly switched off between ``xi_on`` and
     ``xi_off``: ``w (R_exact - far_field)`` when the caller gives the two-body
     far-field resistance (Durlofsky, Brady & Bossis 1987), else ``w R_singular``;
   * `assemble_pair_lubrication(positions, kind)`: the sum over all close pairs.

The sphere–wall corrections are in `fibersim.wall_lubrication`.

Matrix ordering (per sphere, sphere-major): generalized velocity
``(U - u_inf, Omega - omega_inf, E_p - E_inf)`` = 3 + 3 + 5 components, the last five
being the symmetric traceless strain on the orthonormal basis `STRAIN_BASIS` (the one
used by ``fibersim.stresslets``; for rigid spheres ``E_p = 0``). The resistance maps it
onto ``-(F, T, S)``: F, T are the hydrodynamic force and torque on the sphere and S
its stresslet (Jeffrey & Onishi's sign), so for an isolated sphere
``R = diag(6 pi eta a I3, 8 pi eta a^3 I3, 20/3 pi eta a^3 I5)``. A pair matrix is
ordered ``[sphere 1 (11), sphere 2 (11)]`` (FTS) or ``[U1, W1, U2, W2]`` (FT); it is
symmetric and positive (semi)definite.
"""

from __future__ import annotations

import math
from pathlib import Path

import numba as nb
import numpy as np

from .stresslets import _basis_projections

try:  # the model's units (docs/model.md §1); fall back to the same values
    from .units import BEAD_RADIUS as _A_DEFAULT
    from .units import VISCOSITY as _ETA_DEFAULT
except ImportError:  # pragma: no cover
    _A_DEFAULT = 0.5
    _ETA_DEFAULT = 1.0 / math.pi

__all__ = [
    "A_DEFAULT",
    "ETA_DEFAULT",
    "SCALAR_NAMES",
    "NORMALISATION",
    "NEAR_FIELD",
    "STRAIN_BASIS",
    "XI_MIN",
    "PAIR_XI_ON",
    "PAIR_XI_OFF",
    "SINGULAR_XI_ON",
    "SINGULAR_XI_OFF",
    "resistance_scalars",
    "resistance_scalars_nearfield",
    "resistance_scalars_singular",
    "resistance_scalar",
    "smooth_cutoff",
    "pair_resistance_tensors",
    "pair_resistance_matrix",
    "pair_lubrication_resistance",
    "assemble_pair_lubrication",
]

A_DEFAULT = float(_A_DEFAULT)
ETA_DEFAULT = float(_ETA_DEFAULT)

#: the 22 scalar functions, in the order returned by `resistance_scalars`
SCALAR_NAMES = (
    "X11A",
    "X12A",
    "Y11A",
    "Y12A",
    "Y11B",
    "Y12B",
    "X11C",
    "X12C",
    "Y11C",
    "Y12C",
    "X11G",
    "X12G",
    "Y11G",
    "Y12G",
    "Y11H",
    "Y12H",
    "X11M",
    "X12M",
    "Y11M",
    "Y12M",
    "Z11M",
    "Z12M",
)
_INDEX = {name: i for i, name in enumerate(SCALAR_NAMES)}

#: Jeffrey–Onishi normalisation, equal spheres: the dimensional function is the
#: tabulated one times ``coef * pi * eta * a**power``.
NORMALISATION = {
    "A": (6.0, 1),
    "B": (4.0, 2),
    "C": (8.0, 3),
    "G": (4.0, 2),
    "H": (8.0, 3),
    "M": (20.0 / 3.0, 3),
}

#: smallest gap used (closer or overlapping pairs are evaluated at this gap)
XI_MIN = 1e-6
#: default switch-off of the SD correction ``R_exact - R_far`` (gap xi = r/a - 2): it
#: keeps a fiber's bonded (xi ~ 0.02) and next-nearest (xi ~ 2.04) neighbours in full;
#: what is dropped beyond xi = 4 is below 0.4 % of a single sphere's resistance
PAIR_XI_ON, PAIR_XI_OFF = 2.5, 4.0
#: default switch-off of the singular-only correction (ln(1/xi) changes sign at xi = 1)
SINGULAR_XI_ON, SINGULAR_XI_OFF = 0.2, 0.8


def _make_strain_basis():
    s2, s6 = math.sqrt(2.0), math.sqrt(6.0)
    b = np.zeros((5, 3, 3))
    b[0, 0, 0], b[0, 1, 1] = 1 / s2, -1 / s2
    b[1, 0, 0], b[1, 1, 1], b[1, 2, 2] = -1 / s6, -1 / s6, 2 / s6
    b[2, 0, 1] = b[2, 1, 0] = 1 / s2
    b[3, 0, 2] = b[3, 2, 0] = 1 / s2
    b[4, 1, 2] = b[4, 2, 1] = 1 / s2
    return b


#: orthonormal basis (under A:B) of symmetric traceless 3x3 tensors:
#: (xx-yy)/√2, (2zz-xx-yy)/√6, (xy+yx)/√2, (xz+zx)/√2, (yz+zy)/√2
STRAIN_BASIS = _make_strain_basis()

# --------------------------------------------------------------------------------------
# series data
# --------------------------------------------------------------------------------------

_DATA = Path(__file__).with_name("data") / "lubrication_series.txt"
_FAMILIES = ("XA", "YA", "YB", "YC", "XG", "YG", "YH", "XM", "YM", "ZM")

# (family, parity, sign) of each series function: F = sign * sum_{m = parity mod 2} c_m u^m
_SERIES_SPEC = {
    "X11A": ("XA", 0, +1),
    "X12A": ("XA", 1, -1),
    "Y11A": ("YA", 0, +1),
    "Y12A": ("YA", 1, -1),
    "Y11B": ("YB", 1, +1),
    "Y12B": ("YB", 0, -1),
    "Y11C": ("YC", 0, +1),
    "Y12C": ("YC", 1, +1),
    "X11G": ("XG", 1, +1),
    "X12G": ("XG", 0, -1),
    "Y11G": ("YG", 1, +1),
    "Y12G": ("YG", 0, -1),
    "Y11H": ("YH", 0, +1),
    "Y12H": ("YH", 1, +1),
    "X11M": ("XM", 0, +1),
    "X12M": ("XM", 1, +1),
    "Y11M": ("YM", 0, +1),
    "Y12M": ("YM", 1, +1),
    "Z11M": ("ZM", 0, +1),
    "Z12M": ("ZM", 1, -1),
}

# Published near-contact coefficients (g1, g2, g3) of sum_{parity} c_m u^m, lambda = 1
# (Jeffrey & Onishi 1984 for A, B, C; Jeffrey 1992 for G, H, M; corrected by Townsend
# 2018): the parity-sum behaves like g1/xi + g2 ln(1/xi) + const + g3 xi ln(1/xi).
_G = {
    "X11A": (1 / 4, 9 / 40, 3 / 112),
    "X12A": (1 / 4, 9 / 40, 3 / 112),
    "Y11A": (0.0, 1 / 6, 0.0),
    "Y12A": (0.0, 1 / 6, 0.0),
    "Y11B": (0.0, -1 / 4, -1 / 8),
    "Y12B": (0.0, -1 / 4, -1 / 8),
    "Y11C": (0.0, 1 / 5, 47 / 250),
    "Y12C": (0.0, 1 / 20, 31 / 500),
    "X11G": (3 / 8, 27 / 80, 117 / 560),
    "X12G": (3 / 8, 27 / 80, 117 / 560),
    "Y11G": (0.0, 1 / 8, 1 / 16),
    "Y12G": (0.0, 1 / 8, 1 / 16),
    "Y11H": (0.0, 1 / 40, 137 / 2000),
    "Y12H": (0.0, 1 / 10, 113 / 2000),
    "X11M": (3 / 20, 27 / 200, 353 / 2800),
    "X12M": (3 / 20, 27 / 200, 493 / 2800),
    "Y11M": (0.0, 3 / 25, 57 / 2500),
    "Y12M": (0.0, 3 / 100, 333 / 2500),
    "Z11M": (0.0, 0.0, -3 / 40),
    "Z12M": (0.0, 0.0, -3 / 40),
}

_ZETA3 = 1.2020569031595942
# X^C (Jeffery 1915), near contact: X11C = 7/8 zeta(3) - xi ln(1/xi)/8 + _XC11_LIN xi,
# X12C = -zeta(3)/8 + xi ln(1/xi)/8 + _XC12_LIN xi (linear terms fitted to the exact sums)
_XC11_LIN = 0.07668
_XC12_LIN = 0.02752
_XC_SERIES_MIN_XI = 1e-4

# switch from the direct power series to the singular-subtracted form at u > _U_DIRECT
_U_DIRECT = 0.75


def _load_series():
    table = np.loadtxt(_DATA)
    m = table[:, 0]
    coef = {fam: table[:, i + 1] for i, fam in enumerate(_FAMILIES)}
    n_series = len(_SERIES_SPEC)
    M = len(m) - 1
    raw = np.zeros((n_series, M + 1))  # sign * c_m on the function's parity, else 0
    rem = np.zeros((n_series, M + 1))  # sign * (c_m - asymptote), m >= 1, parity only
    gtab = np.zeros((n_series, 3))  # sign * (g1, g2, g3)
    par = np.zeros(n_series, dtype=np.int64)
    c0 = np.zeros(n_series)  # sign * c_0 (even functions only)
    idx = np.zeros(n_series, dtype=np.int64)
    for k, (name, (fam, parity, sign)) in enumerate(_SERIES_SPEC.items()):
        g1, g2, g3 = _G[name]
        c = coef[fam]
        sel = (m % 2) == parity
        raw[k, sel] = sign * c[sel]
        mm = m[sel & (m >= 1)]
        rem[k, sel & (m >= 1)] = sign * (c[sel & (m >= 1)] - g1 - 2 * g2 / mm + 4 * g3 / (mm * (mm + 2)))
        gtab[k] = sign * np.array([g1, g2, g3])
        par[k] = parity
        c0[k] = sign * c[0] if parity == 0 else 0.0
        idx[k] = _INDEX[name]
    return raw, rem, gtab, par, c0, idx


_RAW, _REM, _GTAB, _PAR, _C0, _IDX = _load_series()
_N_TERMS = _RAW.shape[1] - 1
_RAW_T = np.ascontiguousarray(_RAW.T)
_REM_T = np.ascontiguousarray(_REM.T)

# --------------------------------------------------------------------------------------
# scalar kernels (numba)
# --------------------------------------------------------------------------------------


@nb.njit(cache=True)
def _xc_exact(xi):
    """X11C, X12C from Jeffery's (1915) sums (counter-rotation = sphere-wall problem)."""
    if xi < _XC_SERIES_MIN_XI:
        xl = xi * math.log(1.0 / xi)
        return (0.875 * _ZETA3 - 0.125 * xl + _XC11_LIN * xi, -0.125 * _ZETA3 + 0.125 * xl + _XC12_LIN * xi)
    al = 2.0 * math.asinh(0.5 * math.sqrt(xi))  # cosh(alpha) = s/2 = 1 + xi/2
    sh = math.sinh(al)
    diff = 0.0  # X11C - X12C = sinh^3 a sum csch^3(n a)
    summ = 0.0  # X11C + X12C = sinh^3 a sum (-1)^(n+1) csch^3(n a)
    n = 1
    while True:
        t = sh / math.sinh(n * al)
        t = t * t * t
        diff += t
        summ += t if n % 2 == 1 else -t
        if t < 1e-17 * diff:
            break
        n += 1
    return 0.5 * (diff + summ), 0.5 * (summ - diff)


@nb.njit(cache=True)
def _scalars_exact(xi, raw_t, rem_t, gtab, par, c0, idx, out):
    """Fill out[22] with the exact scalars at gap xi (> 0).

    raw_t, rem_t: (M+1, 20) coefficient tables (transposed so that the 20 functions
    are summed side by side, which vectorises).
    """
    u = 2.0 / (2.0 + xi)
    ncoef, n_series = raw_t.shape
    acc = np.zeros(n_series)
    if u <= _U_DIRECT:
        # plain power series, converging geometrically: stop once u^m < 1e-17
        m_top = min(ncoef - 1, int(math.log(1e-17) / math.log(u)) + 1)
        for m in range(m_top, -1, -1):
            for k in range(n_series):
                acc[k] = acc[k] * u + raw_t[m, k]
        for k in range(n_series):
            out[idx[k]] = acc[k]
    else:
        v = xi * (4.0 + xi) / ((2.0 + xi) * (2.0 + xi))  # 1 - u^2
        lnv = math.log(v)
        u2 = u * u
        e1 = u2 / v  # sum_{m even >= 2} u^m
        e2 = -lnv  # sum 2 u^m / m
        e3 = 1.0 + v * lnv / u2  # sum 4 u^m / (m (m+2))
        o1 = u / v  # odd m >= 1
        o2 = math.log((4.0 + xi) / xi)
        o3 = 2.0 / u - o2 * v / u2
        for m in range(ncoef - 1, 0, -1):
            for k in range(n_series):
                acc[k] = acc[k] * u + rem_t[m, k]
        for k in range(n_series):
            val = acc[k] * u
            if par[k] == 0:
                val += c0[k] + gtab[k, 0] * e1 + gtab[k, 1] * e2 - gtab[k, 2] * e3
            else:
                val += gtab[k, 0] * o1 + gtab[k, 1] * o2 - gtab[k, 2] * o3
            out[idx[k]] = val
    x11c, x12c = _xc_exact(xi)
    out[6] = x11c
    out[7] = x12c


def _near_field_table():
    """Coefficients (c_inv, c_log, c_0, c_xlog) of the published near-contact forms."""
    tab = {}
    ln2 = math.log(2.0)
    for k, name in enumerate(_SERIES_SPEC):
        g1, g2, g3 = _GTAB[k]
        r1 = float(_REM[k].sum())  # remainder series at contact (u = 1)
        if _PAR[k] == 0:
            const = _C0[k] - g1 / 4.0 - g3 + r1
        else:
            const = g1 / 4.0 + 2.0 * g2 * ln2 - 2.0 * g3 + r1
        tab[name] = (float(g1), float(g2), float(const), float(g3))
    tab["X11C"] = (0.0, 0.0, 0.875 * _ZETA3, -0.125)
    tab["X12C"] = (0.0, 0.0, -0.125 * _ZETA3, 0.125)
    return {name: tab[name] for name in SCALAR_NAMES}


#: Published near-contact forms F ~ c_inv/xi + c_log ln(1/xi) + c_0 + c_xlog xi ln(1/xi),
#: name -> (c_inv, c_log, c_0, c_xlog); the constants c_0 are evaluated from the series
#: (they agree with the values quoted from Jeffrey & Onishi, see docs/lubrication.md).
NEAR_FIELD = _near_field_table()
_NF = np.array([NEAR_FIELD[n] for n in SCALAR_NAMES])


@nb.njit(cache=True)
def _scalars_asymptotic(xi, nf, keep_const, out):
    lg = math.log(1.0 / xi)
    for k in range(nf.shape[0]):
        if keep_const:
            out[k] = nf[k, 0] / xi + nf[k, 1] * lg + nf[k, 2] + nf[k, 3] * xi * lg
        else:
            out[k] = nf[k, 0] / xi + nf[k, 1] * lg


def _check_xi(xi):
    xi = float(xi)
    if not xi > 0.0:
        raise ValueError(f"gap xi = r/a - 2 must be positive, got {xi}")
    return xi


def resistance_scalars(xi):
    """The 22 exact resistance scalars (order `SCALAR_NAMES`) at gap ``xi = r/a - 2 > 0``.

    Jeffrey–Onishi normalisation (multiply by `NORMALISATION`). The singular terms are
    exact; the series truncation (m = 300) leaves about 3e-5 absolute near contact and
    < 1e-6 for s = r/a >= 2.1.
    """
    out = np.empty(22)
    _scalars_exact(_check_xi(xi), _RAW_T, _REM_T, _GTAB, _PAR, _C0, _IDX, out)
    return out


def resistance_scalars_nearfield(xi):
    """Published near-contact forms ``c_inv/xi + c_log ln(1/xi) + c_0 + c_xlog xi ln(1/xi)``."""
    out = np.empty(22)
    _scalars_asymptotic(_check_xi(xi), _NF, True, out)
    return out


def resistance_scalars_singular(xi):
    """Only the singular terms ``c_inv/xi + c_log ln(1/xi)`` of the near-contact forms."""
    out = np.empty(22)
    _scalars_asymptotic(_check_xi(xi), _NF, False, out)
    return out


def resistance_scalar(name, xi, model="exact"):
    """One scalar by name (e.g. ``"X11A"``); ``model`` as in `pair_resistance_matrix`."""
    f = {
        "exact": resistance_scalars,
        "nearfield": resistance_scalars_nearfield,
        "singular": resistance_scalars_singular,
    }[model]
    return float(f(xi)[_INDEX[name]])


# --------------------------------------------------------------------------------------
# smooth switch
# --------------------------------------------------------------------------------------


@nb.njit(cache=True)
def smooth_cutoff(x, x_on, x_off):
    """1 for x <= x_on, 0 for x >= x_off, C2-smooth quintic step in between."""
    if x <= x_on:
        return 1.0
    if x >= x_off:
        return 0.0
    t = (x - x_on) / (x_off - x_on)
    return 1.0 - t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)


# --------------------------------------------------------------------------------------
# pair matrices
# --------------------------------------------------------------------------------------


@nb.njit(cache=True)
def _strain_projections(d, q, v):
    """q_m = d.B_m.d and v_m = B_m.d for the orthonormal strain basis (that of `fibersim.stresslets`)."""
    _basis_projections(d[0], d[1], d[2], q, v)


@nb.njit(cache=True)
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


@nb.njit(cache=True)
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


@nb.njit(cache=True)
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


@nb.njit(cache=True)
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
