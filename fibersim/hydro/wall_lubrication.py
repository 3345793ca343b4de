"""Sphere–plane-wall lubrication: drag factors and the near-wall correction to a far-field resistance.

For equal spheres of radius ``a`` in a fluid of viscosity ``eta`` (the model's defaults, as
`fibersim.hydro.lubrication`); ``docs/lubrication.md`` §4 "Sphere–wall" explains the formulas and their accuracy.
Drag factors lambda (``F = -6 pi eta a lambda U``) of the gap ``eps = delta/a``:

* `brenner_perpendicular` (Brenner 1961, exact series) and `wall_perpendicular_exact`,
  `wall_perpendicular_nearfield` (Cox & Brenner 1967);
* `wall_parallel_nearfield` (Goldman, Cox & Brenner 1967), `wall_faxen_parallel`, and
  `wall_parallel_approx` (the two blended, within 2.5 % of O'Neill 1964);
* the far-field (RPY / Rotne–Prager–Blake) self terms `wall_rpy_perpendicular`, `wall_rpy_parallel`
  that a far-field mobility already contains.

`wall_lubrication_resistance(z, h)`: the 3x3 translational correction for one sphere between walls at
``z = 0`` and ``z = h`` (both walls' corrections summed), to add to a far-field resistance.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .lubrication import A_DEFAULT, ETA_DEFAULT, XI_MIN, smooth_cutoff

#: wall corrections (perpendicular and parallel) switched off between these gaps eps = delta/a
WALL_EPS_ON, WALL_EPS_OFF = 2.0, 4.0
#: parallel drag factor: Goldman–Cox–Brenner asymptote below, Faxén's series above, blended
#: smoothly in ln(delta/a) between these gaps
WALL_PAR_BLEND = (0.02, 0.5)

# Cox & Brenner (1967): lambda_perp = 1/eps + (1/5) ln(1/eps) + 0.971 (+ O(eps ln eps));
# the constant and the next two terms fitted here to Brenner's series (eps <= 1e-3):
_PERP_C0, _PERP_C1, _PERP_C2 = 0.97128, 0.04766, 0.1667
# Goldman, Cox & Brenner (1967), translation parallel to the wall:
_PAR_C_LOG, _PAR_C0 = 8.0 / 15.0, 0.9588
_BRENNER_MIN_EPS = 1e-3


@nb.njit(cache=True, nogil=True)
def brenner_perpendicular(h_over_a):
    """Brenner's (1961) exact drag factor lambda for a sphere moving normal to a plane wall.

    ``F = -6 pi eta a U lambda``, ``h_over_a`` = centre-to-wall distance / radius > 1:
    lambda = (4/3) sinh(al) sum_n n(n+1)/((2n-1)(2n+3)) [(2 sinh((2n+1)al) + (2n+1)
    sinh(2al)) / (4 sinh^2((n+1/2)al) - (2n+1)^2 sinh^2(al)) - 1], cosh(al) = h/a.
    Summed in an overflow-free form; float64 accurate to ~1e-9 relative for gaps
    delta/a >= 1e-3 (about 370 terms there).
    """
    al = math.acosh(h_over_a)
    sh = math.sinh(al)
    sh2 = sh * sh
    s2a = math.sinh(2.0 * al)
    tot = 0.0
    n = 1
    while True:
        k = 2.0 * n + 1.0
        e1 = math.exp(-k * al)
        # (ratio - 1), numerator and denominator multiplied by exp(-(2n+1) al)
        num = 2.0 * e1 * (1.0 - e1) + k * s2a * e1 + k * k * sh2 * e1
        den = (1.0 - e1) * (1.0 - e1) - k * k * sh2 * e1
        term = n * (n + 1.0) / ((2.0 * n - 1.0) * (2.0 * n + 3.0)) * num / den
        tot += term
        if term < 1e-17 * tot and n > 3:
            break
        n += 1
    return 4.0 / 3.0 * sh * tot


@nb.njit(cache=True, nogil=True)
def wall_perpendicular_nearfield(eps):
    """Near-wall asymptote 1/eps + (1/5) ln(1/eps) + 0.971 (Cox & Brenner 1967), eps = gap/a."""
    return 1.0 / eps + 0.2 * math.log(1.0 / eps) + 0.971


@nb.njit(cache=True, nogil=True)
def wall_perpendicular_exact(eps):
    """Exact perpendicular drag factor at gap eps = delta/a: Brenner's series, or for
    eps < 1e-3 its asymptote with fitted O(eps ln eps) and O(eps) terms (error < 1e-6)."""
    if eps < _BRENNER_MIN_EPS:
        lg = math.log(1.0 / eps)
        return 1.0 / eps + 0.2 * lg + _PERP_C0 + _PERP_C1 * eps * lg + _PERP_C2 * eps
    return brenner_perpendicular(1.0 + eps)


@nb.njit(cache=True, nogil=True)
def wall_parallel_nearfield(eps):
    """Near-wall asymptote -(8/15) ln(eps) + 0.9588 (Goldman, Cox & Brenner 1967) of the
    drag factor of a non-rotating sphere translating parallel to the wall, eps = gap/a."""
    return _PAR_C_LOG * math.log(1.0 / eps) + _PAR_C0


@nb.njit(cache=True, nogil=True)
def wall_rpy_perpendicular(eps):
    """Far-field (RPY / Rotne–Prager–Blake, Swan & Brady 2007) perpendicular drag factor:
    1 / (1 - 9/8 x + 1/2 x^3 - 1/8 x^5), x = a/z = 1/(1 + eps) (docs/model.md)."""
    x = 1.0 / (1.0 + eps)
    return 1.0 / (1.0 - 1.125 * x + 0.5 * x**3 - 0.125 * x**5)


@nb.njit(cache=True, nogil=True)
def wall_rpy_parallel(eps):
    """Far-field (RPY-level) parallel drag factor 1 / (1 - 9/16 x + 1/8 x^3 - 1/16 x^5)."""
    x = 1.0 / (1.0 + eps)
    return 1.0 / (1.0 - 0.5625 * x + 0.125 * x**3 - 0.0625 * x**5)


@nb.njit(cache=True, nogil=True)
def wall_faxen_parallel(eps):
    """Faxén's method-of-reflections parallel drag factor
    1 / (1 - 9/16 x + 1/8 x^3 - 45/256 x^4 - 1/16 x^5), x = a/z = 1/(1 + eps)."""
    x = 1.0 / (1.0 + eps)
    return 1.0 / (1.0 - 0.5625 * x + 0.125 * x**3 - 45.0 / 256.0 * x**4 - 0.0625 * x**5)


@nb.njit(cache=True, nogil=True)
def wall_parallel_approx(eps):
    """Parallel drag factor of a non-rotating sphere at gap eps = delta/a, all gaps.

    Goldman–Cox–Brenner's asymptote for eps <= 0.02, Faxén's series for eps >= 0.5,
    blended with a C2 step in ln(eps) in between. Within about 2.5 % of O'Neill's (1964)
    exact solution at all gaps (docs/lubrication.md); exact limits at both ends.
    """
    lo, hi = WALL_PAR_BLEND
    if eps <= lo:
        return wall_parallel_nearfield(eps)
    if eps >= hi:
        return wall_faxen_parallel(eps)
    w = smooth_cutoff(math.log(eps), math.log(lo), math.log(hi))
    return w * wall_parallel_nearfield(eps) + (1.0 - w) * wall_faxen_parallel(eps)


@nb.njit(cache=True, nogil=True)
def wall_exact_factors_nb(eps, w_on, w_off, eps_min):
    """``(w, λ_perp, λ_par)`` at the gap ``eps`` (clamped at ``eps_min``): the smooth switch-off weight and the
    exact perpendicular (Brenner) and parallel (`wall_parallel_approx`) drag factors; (0, 0, 0) beyond ``w_off``.
    What a far-field model's own sphere–wall resistance is replaced by (`wall_lubrication_coefficients_nb`,
    `fibersim.hydro.stokesian.wall_lubrication`)."""
    if eps < eps_min:
        eps = eps_min
    w = smooth_cutoff(eps, w_on, w_off)
    if w == 0.0:
        return 0.0, 0.0, 0.0
    return w, wall_perpendicular_exact(eps), wall_parallel_approx(eps)


@nb.njit(cache=True, nogil=True)
def wall_lubrication_coefficients_nb(eps, w_on, w_off, eps_min):
    """numba kernel of `wall_lubrication_coefficients` (all arguments explicit)."""
    w, perp, par = wall_exact_factors_nb(eps, w_on, w_off, eps_min)
    if w == 0.0:
        return 0.0, 0.0
    eps = max(eps, eps_min)
    return w * (perp - wall_rpy_perpendicular(eps)), w * (par - wall_rpy_parallel(eps))


def wall_lubrication_coefficients(eps, w_on=WALL_EPS_ON, w_off=WALL_EPS_OFF, eps_min=XI_MIN):
    """Dimensionless lubrication corrections ``(perpendicular, parallel)`` for one wall.

    ``w (lambda_exact - lambda_RPY)`` for each direction: perpendicular with Brenner's
    exact series, parallel with `wall_parallel_approx`; ``lambda_RPY`` the far-field
    (Rotne–Prager–Blake) self terms the far-field mobility already contains; ``w`` a
    smooth switch-off between ``w_on`` and ``w_off``. Multiply by ``6 pi eta a``.
    ``eps`` = gap / radius, clamped at ``eps_min``. Both are >= 0.
    """
    return wall_lubrication_coefficients_nb(float(eps), float(w_on), float(w_off), float(eps_min))


@nb.njit(cache=True, nogil=True)
def wall_lubrication_resistance_nb(z, h, a, eta, out):
    """numba kernel of `wall_lubrication_resistance`: writes the 3x3 matrix into out."""
    c = 6.0 * math.pi * eta * a
    perp0, par0 = wall_lubrication_coefficients_nb(z / a - 1.0, WALL_EPS_ON, WALL_EPS_OFF, XI_MIN)
    perp1, par1 = wall_lubrication_coefficients_nb((h - z) / a - 1.0, WALL_EPS_ON, WALL_EPS_OFF, XI_MIN)
    out[:, :] = 0.0
    out[0, 0] = c * (par0 + par1)
    out[1, 1] = c * (par0 + par1)
    out[2, 2] = c * (perp0 + perp1)


def wall_lubrication_resistance(z, h, a=A_DEFAULT, eta=ETA_DEFAULT):
    """3x3 translational lubrication correction for a sphere at height z between walls
    at z = 0 and z = h: the sum of both walls' corrections,
    ``6 pi eta a diag(par, par, perp)`` (`wall_lubrication_coefficients` at the gaps
    ``z/a - 1`` and ``(h - z)/a - 1``), each vanishing smoothly beyond its cutoff.

    Add it to the far-field translational resistance (``F_hyd = -R (U - u)``). A sphere
    touching or crossing a wall is evaluated at the minimal gap ``XI_MIN``.
    """
    out = np.empty((3, 3))
    wall_lubrication_resistance_nb(float(z), float(h), float(a), float(eta), out)
    return out
