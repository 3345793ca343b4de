"""Sphere–wall lubrication (fibersim.hydro.wall_lubrication) against Brenner's exact series, the near-wall
asymptotes of Cox–Brenner and Goldman–Cox–Brenner, and O'Neill's exact parallel drag."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fibersim.hydro import lubrication as L
from fibersim.hydro import wall_lubrication as W

A = L.A_DEFAULT
ETA = L.ETA_DEFAULT


def test_brenner_published_values():
    assert W.brenner_perpendicular(1.5431) == pytest.approx(3.036, abs=1e-3)
    lam = W.brenner_perpendicular(10.068)
    assert lam == pytest.approx(1.1255, abs=4e-4)
    # method of reflections, (1 - 9/8 x + 1/2 x^3 - 57/100 x^4 + 1/5 x^5 + 7/200 x^11 - 1/25 x^12)^-1
    x = 1 / 10.068
    mob = 1 - 9 / 8 * x + 0.5 * x**3 - 0.57 * x**4 + 0.2 * x**5 + 0.035 * x**11 - 0.04 * x**12
    assert lam == pytest.approx(1 / mob, rel=1e-5)


def test_brenner_near_wall_asymptote():
    prev = None
    for eps in (1e-1, 1e-2, 1e-3):
        lam = W.brenner_perpendicular(1 + eps)
        err = abs(lam - W.wall_perpendicular_nearfield(eps))
        assert err < 0.03 if eps == 1e-1 else err < 0.006
        if prev is not None:
            assert err < prev
        prev = err
    # the exact function hands over to its extended asymptote continuously at 1e-3
    e = W._BRENNER_MIN_EPS
    assert W.wall_perpendicular_exact(e * (1 - 1e-9)) == pytest.approx(
        W.wall_perpendicular_exact(e * (1 + 1e-9)), rel=1e-8
    )
    assert W.wall_perpendicular_exact(1e-5) * 1e-5 == pytest.approx(1.0, rel=2e-4)


def test_wall_lubrication_resistance():
    h = 50.0
    c = 6 * math.pi * ETA * A
    # diverges like 6 pi eta a (a / delta) perpendicular, like (8/15) ln parallel
    for delta in (1e-3, 1e-4):
        R = W.wall_lubrication_resistance(A + delta, h)
        assert R[2, 2] * delta / (c * A) == pytest.approx(1.0, rel=5e-3)
        assert R[0, 0] == pytest.approx(R[1, 1])
        assert R[0, 0] == pytest.approx(c * (W.wall_parallel_nearfield(delta / A) - W.wall_rpy_parallel(delta / A)))
        assert np.count_nonzero(R - np.diag(np.diag(R))) == 0
    # RPY far field + correction = Brenner's exact resistance near the wall
    for eps in (0.01, 0.3, 1.5):
        perp, _ = W.wall_lubrication_coefficients(eps)
        assert W.wall_rpy_perpendicular(eps) + perp == pytest.approx(W.brenner_perpendicular(1 + eps), rel=1e-9)
    # both walls, mirror symmetric, nothing in the middle of the channel
    z = 0.8
    assert np.allclose(W.wall_lubrication_resistance(z, h), W.wall_lubrication_resistance(h - z, h))
    assert not np.any(W.wall_lubrication_resistance(h / 2, h))
    assert not np.any(W.wall_lubrication_resistance(A * (2 + W.WALL_EPS_OFF), h))
    # continuous, nonnegative, decreasing away from the wall
    zs = A * (1 + np.geomspace(1e-4, 5.0, 400))
    rz = np.array([W.wall_lubrication_resistance(zz, h)[2, 2] for zz in zs])
    rx = np.array([W.wall_lubrication_resistance(zz, h)[0, 0] for zz in zs])
    assert np.all(np.diff(rz) <= 0) and np.all(np.diff(rx) <= 1e-12) and rx.min() >= 0.0
    # a sphere touching or crossing a wall still gets a finite, huge resistance
    R = W.wall_lubrication_resistance(0.3, h)
    assert np.isfinite(R).all() and R[2, 2] > 1e5


# O'Neill's (1964) exact parallel-translation drag factor (non-rotating sphere), as tabulated
# from his bispherical solution in haloless/StupidCFD (StokesianDynBox/WallBody/WallSphereResTab.csv)
_ONEILL_PARALLEL = {0.01: 3.422533, 0.05: 2.5989633, 0.1: 2.264303, 0.2: 1.9527071, 0.5: 1.5957066}


def test_wall_parallel_against_oneill():
    for eps, exact in _ONEILL_PARALLEL.items():
        total = W.wall_rpy_parallel(eps) + W.wall_lubrication_coefficients(eps)[1]
        assert total == pytest.approx(exact, rel=0.025), eps
        assert W.wall_rpy_parallel(eps) < 0.9 * exact or eps > 0.3  # what the far field misses
    # the blend is the Goldman-Cox-Brenner asymptote near the wall and Faxen far from it
    assert W.wall_parallel_approx(0.01) == W.wall_parallel_nearfield(0.01)
    assert W.wall_parallel_approx(0.6) == W.wall_faxen_parallel(0.6)
