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

The matrices built from them (two-sphere resistance, lubrication corrections) are in
`fibersim.hydro.pair_lubrication`, the sphere–wall corrections in `fibersim.hydro.wall_lubrication`.
"""

from __future__ import annotations

import math
from pathlib import Path

import numba as nb
import numpy as np

try:  # the model's units (docs/model.md §1); fall back to the same values
    from ..units import BEAD_RADIUS as _A_DEFAULT
    from ..units import VISCOSITY as _ETA_DEFAULT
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
    "resistance_scalars",
    "resistance_scalars_nearfield",
    "resistance_scalars_singular",
    "resistance_scalar",
    "smooth_cutoff",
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

_DATA = Path(__file__).resolve().parents[1] / "data" / "lubrication_series.txt"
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


@nb.njit(cache=True, nogil=True)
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


@nb.njit(cache=True, nogil=True)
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


@nb.njit(cache=True, nogil=True)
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


@nb.njit(cache=True, nogil=True)
def smooth_cutoff(x, x_on, x_off):
    """1 for x <= x_on, 0 for x >= x_off, C2-smooth quintic step in between."""
    if x <= x_on:
        return 1.0
    if x >= x_off:
        return 0.0
    t = (x - x_on) / (x_off - x_on)
    return 1.0 - t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)
