"""Regular or irregular tumbling: the flip-to-flip fluctuations that tell mode 3 apart (model.md §5).

The paper's mode 3 is "irregular (not periodic)" tumbling: flip-to-flip fluctuations of the
tumbling time τ, of z_f and of the curvature pattern. `irregularity` measures them over a run's last
flips as one index (`IRREGULARITY_THRESHOLD` separates regular from irregular); a periodic orbit
(`tumbling_period`) is measured from one period to the next, so it counts as regular.
`oscillation_amplitude` is the z_f oscillation that enters the paper's error bar.
"""

from __future__ import annotations

import numpy as np

#: mode 3 when max(CV of τ, CV of κ_f) over the last flips of a confirmation run exceeds this,
#: or the scatter of the drift per flip about a smooth function of z_f exceeds `IRREGULARITY_DZ`
#: (in bead diameters). Regular (mode 1/2) tumbling gives < 0.01; irregular 0.2 to 0.8.
IRREGULARITY_THRESHOLD = 0.05
IRREGULARITY_DZ = 0.02
#: κ_f fluctuations are relative to max(mean κ_f, this) (1/d): nearly straight fibers have κ_f → 0
KAPPA_FLOOR = 0.05
#: tumbling that repeats after p = 2 … MAX_PERIOD flips is periodic, not irregular, when the lag-p
#: differences of both τ and κ_f are below PERIOD_TOL of what uncorrelated flips give (√2 × their spread)
MAX_PERIOD = 6
PERIOD_TOL = 0.1


def irregularity(t_f: np.ndarray, z_f: np.ndarray, kappa_f: np.ndarray, last: int = 12) -> dict:
    """Flip-to-flip fluctuations over the last flips: CV of τ and κ_f (detrended), scatter of Δz_f about D(z_f).

    ``period`` > 1 marks a periodic orbit (`tumbling_period`); its parts and index are then the fluctuations
    from one period to the next.
    """
    out = {"cv_tau": float("nan"), "cv_kappa": float("nan"), "dz_scatter": float("nan"), "index": float("nan")}
    out["period"] = 1
    if len(t_f) < 5:
        return out
    t_f, z_f, kappa_f = t_f[-last - 1 :], z_f[-last:], kappa_f[-last:]

    def cv(y, floor=0.0):
        y = np.asarray(y, dtype=float)
        n = np.arange(len(y))
        res = y - np.polyval(np.polyfit(n, y, 1), n)
        return float(res.std() / max(abs(y.mean()), floor))

    tau = np.diff(t_f)
    out["cv_tau"] = cv(tau)
    out["cv_kappa"] = cv(kappa_f, KAPPA_FLOOR)
    # scatter of the drift per flip about a smooth (quadratic) function of z_f: a regular 1D map has none,
    # however fast it converges; irregular tumbling kicks z_f up and down from flip to flip
    dz = np.diff(z_f)
    zz = z_f[:-1]
    if len(dz) >= 4 and np.ptp(zz) > 0:
        deg = 2 if len(dz) >= 6 else 1
        x = (zz - zz.mean()) / np.ptp(zz)
        out["dz_scatter"] = float((dz - np.polyval(np.polyfit(x, dz, deg), x)).std())
    else:
        out["dz_scatter"] = 0.0 if len(dz) >= 4 else float("nan")
    out["index"] = _index(out)
    if out["index"] > IRREGULARITY_THRESHOLD:
        period = tumbling_period(tau, kappa_f)
        if period > 1:  # a periodic orbit: its fluctuations are those from one period to the next
            out["period"] = period
            lag = [np.std(y[period:] - y[:-period]) / np.sqrt(2) for y in (tau, kappa_f, z_f)]
            out["cv_tau"] = float(lag[0] / tau.mean())
            out["cv_kappa"] = float(lag[1] / max(abs(kappa_f.mean()), KAPPA_FLOOR))
            out["dz_scatter"] = float(lag[2])
            out["index"] = _index(out)
    return out


def _index(parts: dict) -> float:
    """The irregularity index: the largest of CV(τ), CV(κ_f) and the Δz_f scatter scaled to count like a CV."""
    return float(
        np.nanmax([parts["cv_tau"], parts["cv_kappa"], parts["dz_scatter"] * IRREGULARITY_THRESHOLD / IRREGULARITY_DZ])
    )


def tumbling_period(tau: np.ndarray, kappa_f: np.ndarray) -> int:
    """The number of flips p (2 … `MAX_PERIOD`) after which τ and κ_f repeat (`PERIOD_TOL`), else 1.

    Lag-p differences of uncorrelated flips spread √2 × as much as the flips themselves; a periodic
    orbit's vanish. At least three periods (and four lag differences) are needed to call one.
    """
    tau, kappa_f = np.asarray(tau, dtype=float), np.asarray(kappa_f, dtype=float)
    n = min(len(tau), len(kappa_f))
    tau, kappa_f = tau[-n:], kappa_f[-n:]
    spread = [np.std(y) for y in (tau, kappa_f)]
    if n < 6 or min(spread) <= 0:
        return 1
    for p in range(2, MAX_PERIOD + 1):
        if n < max(3 * p, p + 4):
            break
        ratios = [np.std(y[p:] - y[:-p]) / (np.sqrt(2) * s) for y, s in zip((tau, kappa_f), spread, strict=True)]
        if max(ratios) < PERIOD_TOL:
            return p
    return 1


def oscillation_amplitude(z: np.ndarray, last: int = 10) -> float:
    """Half the peak-to-peak of z_f about its linear trend over the last flips."""
    z = np.asarray(z, dtype=float)[-last:]
    if len(z) < 3:
        return 0.0
    n = np.arange(len(z))
    res = z - np.polyval(np.polyfit(n, z, 1), n)
    return float((res.max() - res.min()) / 2)
