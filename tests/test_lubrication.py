"""Tests of fibersim.hydro.lubrication: two-sphere resistance functions and sphere-wall lubrication.

Reference values, and where they come from:

* Stimson & Jeffery (1926) and Brenner (1961) / Maude (1961) bispherical exact series
  for two equal spheres moving along their line of centres (X^A_11 +- X^A_12),
  re-summed here independently in mpmath-free float64;
* Jeffery (1915) rotation about the line of centres (X^C): contact values zeta(3) and
  3/4 zeta(3);
* Wilson (2013) Lamb's-method values for lambda = 1 (table
  ``find_resistance_scalars/scalars_general_resistance_text_midfield.txt`` of
  Pecnut/stokesian-dynamics, normalised there by 6 pi mu a^n; converted below);
* Batchelor & Green (1972) far-field expansions of the relative velocity of two
  force- and torque-free spheres in a pure straining flow (A(r), B(r)); A -> 1 at contact;
* Brenner (1961) lambda values at h/a = 1.5431 (3.036) and 10.068 (1.1255), the
  method-of-reflections expansion of the perpendicular wall mobility, and the near-wall
  asymptotes of Cox & Brenner (1967) and Goldman, Cox & Brenner (1967);
* O'Neill (1964) exact parallel-translation values, as tabulated in haloless/StupidCFD.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fibersim.hydro import lubrication as L
from fibersim.hydro import pair_lubrication as PL

A = L.A_DEFAULT
ETA = L.ETA_DEFAULT
NAMES = L.SCALAR_NAMES


def scal(xi, name, model="exact"):
    return L.resistance_scalar(name, xi, model)


# ----------------------------------------------------------------------------------------
# independent exact two-sphere solutions (bispherical coordinates)
# ----------------------------------------------------------------------------------------


def _stimson_jeffery(s):
    """X11A + X12A: equal spheres, same velocity along the line of centres (1926)."""
    al = math.acosh(s / 2.0)
    n = np.arange(1, int(80.0 / al) + 20, dtype=float)
    k = 2.0 * n + 1.0
    x = k * al
    e = np.exp(-x)
    sh, s2 = math.sinh(al), math.sinh(2.0 * al)
    # 1 - (4 sinh^2((n+1/2)al) - k^2 sinh^2 al) / (2 sinh(k al) + k sinh 2al), overflow-free
    num = (1.0 - e) ** 2 - k * k * sh * sh * e
    den = 1.0 - e * e + k * s2 * e
    term = n * (n + 1.0) / ((2.0 * n - 1.0) * (2.0 * n + 3.0)) * (1.0 - num / den)
    return 4.0 / 3.0 * sh * term.sum()


def _free_surface(s):
    """X11A - X12A: equal spheres approaching each other (Brenner 1961, Maude 1961)."""
    al = math.acosh(s / 2.0)
    n = np.arange(1, int(80.0 / al) + 20, dtype=float)
    k = 2.0 * n + 1.0
    e = np.exp(-k * al)
    sh, s2 = math.sinh(al), math.sinh(2.0 * al)
    # (4 cosh^2((n+1/2)al) + k^2 sinh^2 al) / (2 sinh(k al) - k sinh 2al) - 1
    num = (1.0 + e) ** 2 + k * k * sh * sh * e
    den = 1.0 - e * e - k * s2 * e
    term = n * (n + 1.0) / ((2.0 * n - 1.0) * (2.0 * n + 3.0)) * (num / den - 1.0)
    return 4.0 / 3.0 * sh * term.sum()


@pytest.mark.parametrize("s", [2.0001, 2.001, 2.01, 2.1, 2.5, 4.0, 8.0])
def test_XA_against_bispherical_exact_solutions(s):
    f = L.resistance_scalars(s - 2.0)
    x11, x12 = f[NAMES.index("X11A")], f[NAMES.index("X12A")]
    sj, fs = _stimson_jeffery(s), _free_surface(s)
    tol = 1e-5 if s < 2.02 else 1e-8
    assert abs((x11 + x12) - sj) < tol * max(1.0, sj)
    assert abs((x11 - x12) - fs) < tol * fs


def test_stimson_jeffery_contact_value():
    # touching spheres translating along their line of centres: lambda = 0.645
    xi = 1e-6
    f = L.resistance_scalars(xi)
    assert abs(f[0] + f[1] - 0.6451) < 2e-4
    c = L.NEAR_FIELD
    assert abs(c["X11A"][2] + c["X12A"][2] - 0.6451) < 2e-4


def test_XC_contact_values_and_far_field():
    z3 = 1.2020569031595942
    f = L.resistance_scalars(1e-8)
    x11, x12 = f[NAMES.index("X11C")], f[NAMES.index("X12C")]
    assert abs((x11 - x12) - z3) < 1e-6  # counter-rotation = sphere at a wall
    assert abs((x11 + x12) - 0.75 * z3) < 1e-6  # co-rotation: sum (-1)^(n+1)/n^3
    for s in (10.0, 30.0):
        f = L.resistance_scalars(s - 2.0)
        assert abs(f[NAMES.index("X12C")] + s**-3) < 2 * s**-6
        assert abs(f[NAMES.index("X11C")] - 1.0) < 2 * s**-6
    # continuity where the exact sum hands over to its near-contact form
    lo = L.resistance_scalars(L._XC_SERIES_MIN_XI * (1 - 1e-9))
    hi = L.resistance_scalars(L._XC_SERIES_MIN_XI * (1 + 1e-9))
    assert np.allclose(lo[6:8], hi[6:8], atol=1e-8)


# Wilson (2013) Lamb's-method values (lambda = 1) as tabulated by Pecnut/stokesian-dynamics,
# normalised by 6 pi mu a, a^2 or a^3; order X,Y A; Y B; X,Y C; X,Y G; Y H; X,Y,Z M.
_WILSON = {
    2.1: (
        [
            4.03197351,
            1.39300576,
            -0.263002023,
            1.37107616,
            1.64403380,
            2.76150851,
            0.117881501,
            0.00502584085,
            2.85858553,
            1.31236321,
            1.12461790,
        ],
        [
            -3.38107320,
            -0.659874410,
            0.411429630,
            -0.155772482,
            0.135654690,
            -2.93948842,
            -0.140958552,
            0.290690825,
            1.90412774,
            -0.113621240,
            -0.0567276218,
        ],
    ),
    2.5: (
        [
            1.72266492,
            1.16486474,
            -0.0827660438,
            1.34268751,
            1.40365025,
            0.522723233,
            0.0304763286,
            -0.00433705849,
            1.38953869,
            1.16156629,
            1.11373712,
        ],
        [
            -1.04974951,
            -0.401078941,
            0.198020641,
            -0.0864623805,
            0.0556205916,
            -0.682049709,
            -0.0451905225,
            0.120137623,
            0.417824160,
            -0.0955135477,
            -0.0227824529,
        ],
    ),
    3.0: (
        [
            1.36847902,
            1.09210175,
            -0.0378309879,
            1.33594554,
            1.35731422,
            0.217291663,
            0.0108029518,
            -0.00208308736,
            1.20594364,
            1.12726645,
            1.11168893,
        ],
        [
            -0.670174540,
            -0.297175857,
            0.123592085,
            -0.0495271369,
            0.0288862269,
            -0.353518375,
            -0.0193321752,
            0.0642077874,
            0.202516469,
            -0.0679884966,
            -0.00914283310,
        ],
    ),
}
_W_KINDS = ["XA", "YA", "YB", "XC", "YC", "XG", "YG", "YH", "XM", "YM", "ZM"]
_TO_JO = {"A": 1.0, "B": 6 / 4, "C": 6 / 8, "G": 6 / 4, "H": 6 / 8, "M": 6 / (20 / 3)}


@pytest.mark.parametrize("s", sorted(_WILSON))
def test_all_22_against_lamb_method(s):
    f = L.resistance_scalars(s - 2.0)
    tol = 1e-4 if s < 2.2 else 5e-6
    v11, v12 = _WILSON[s]
    for kind, w11, w12 in zip(_W_KINDS, v11, v12, strict=True):
        conv = _TO_JO[kind[1]]
        for name, w in ((kind[0] + "11" + kind[1], w11), (kind[0] + "12" + kind[1], w12)):
            got = f[NAMES.index(name)]
            assert abs(got - w * conv) < tol * max(1.0, abs(w * conv)), (name, s, got, w * conv)


def test_far_field_leading_terms():
    s = 40.0
    f = L.resistance_scalars(s - 2.0)
    g = dict(zip(NAMES, f, strict=True))
    assert abs(g["X12A"] + 1.5 / s) < 3 / s**3  # -3a/2r
    assert abs(g["Y12A"] + 0.75 / s) < 3 / s**3  # -3a/4r
    assert abs(g["Y12B"] - 1.5 / s**2) < 10 / s**4  # rotlet of the moving sphere
    assert abs(g["X11A"] - 1 - 2.25 / s**2) < 10 / s**4
    for name in ("X11C", "Y11C", "X11M", "Y11M", "Z11M"):
        assert abs(g[name] - 1.0) < 1e-3


def test_near_field_forms_and_constants():
    c = L.NEAR_FIELD
    # the published singular coefficients (Jeffrey & Onishi 1984, equal spheres)
    assert c["X11A"][:2] == pytest.approx((0.25, 0.225))
    assert c["X12A"][:2] == pytest.approx((-0.25, -0.225))
    assert c["Y11A"][1] == pytest.approx(1 / 6) and c["Y11B"][1] == pytest.approx(-0.25)
    assert c["Y11C"][1] == pytest.approx(0.2) and c["Y12C"][1] == pytest.approx(0.05)
    assert c["X11G"][0] == pytest.approx(0.375) and c["X11M"][0] == pytest.approx(0.15)
    # constants as quoted for equal spheres (Jeffrey & Onishi 1984)
    quoted = {
        "X11A": 0.9954,
        "X12A": -0.3502,
        "Y11A": 0.9983,
        "Y12A": -0.2737,
        "Y11B": 0.2390,
        "Y11C": 0.7029,
        "Y12C": -0.0274,
    }
    for name, v in quoted.items():
        assert abs(c[name][2] - v) < 1.5e-4, name
    # the near-contact forms approach the exact functions like O(xi)
    for xi in (1e-2, 1e-3):
        ex = L.resistance_scalars(xi)
        nf = L.resistance_scalars_nearfield(xi)
        assert np.max(np.abs(ex - nf)) < 8 * xi
    # singular part: exact - singular stays bounded as xi -> 0
    d1 = L.resistance_scalars(1e-3) - L.resistance_scalars_singular(1e-3)
    d2 = L.resistance_scalars(1e-6) - L.resistance_scalars_singular(1e-6)
    assert np.max(np.abs(d1 - d2)) < 0.01


def test_series_continuity_at_switch():
    u = L._U_DIRECT
    xi = 2.0 / u - 2.0
    lo = L.resistance_scalars(xi * (1 - 1e-12))
    hi = L.resistance_scalars(xi * (1 + 1e-12))
    assert np.allclose(lo, hi, rtol=0, atol=1e-10)


def test_series_low_order_coefficients():
    """Method-of-reflections leading coefficients of the tabulated families."""
    t = np.loadtxt(L._DATA)
    fam = dict(zip(L._FAMILIES, t[:, 1:].T, strict=True))
    assert t.shape[0] == 301 and np.all(np.isfinite(t))
    assert fam["XA"][:3] == pytest.approx([1.0, 0.75, 0.5625])  # X12A = -3/(2s) ...
    assert fam["YA"][:3] == pytest.approx([1.0, 0.375, 0.140625])
    assert fam["YB"][2] == pytest.approx(-0.375)


# ----------------------------------------------------------------------------------------
# pair matrices
# ----------------------------------------------------------------------------------------


def _unit(rng):
    d = rng.normal(size=3)
    return d / np.linalg.norm(d)


def test_pair_matrix_symmetric_positive_definite():
    rng = np.random.default_rng(1)
    for xi in np.geomspace(1e-5, 30.0, 25):
        d = _unit(rng)
        R = PL.pair_resistance_matrix(d * (2 + xi) * A, "FTS")
        assert np.array_equal(R, R.T)
        ev = np.linalg.eigvalsh(R)
        assert ev.min() > 0.5, (xi, ev.min())
        Rft = PL.pair_resistance_matrix(d * (2 + xi) * A, "FT")
        keep = list(range(6)) + list(range(11, 17))
        assert np.allclose(Rft, R[np.ix_(keep, keep)])
        if xi < 0.99:  # the singular part alone is positive semidefinite below xi = 1
            Rs = PL.pair_resistance_matrix(d * (2 + xi) * A, "FTS", "singular")
            evs = np.linalg.eigvalsh(Rs)
            assert evs.min() > -1e-9 * evs.max()


def test_isolated_sphere_limit():
    R = PL.pair_resistance_matrix([0.0, 0.0, 2000.0 * A], "FTS")
    single = np.diag([6 * math.pi * ETA * A] * 3 + [8 * math.pi * ETA * A**3] * 3 + [20 / 3 * math.pi * ETA * A**3] * 5)
    assert np.allclose(R[:11, :11], single, atol=1e-5)
    assert np.allclose(R[11:, 11:], single, atol=1e-5)
    assert np.abs(R[:11, 11:]).max() < 1e-2
    # units of the model: 6 pi eta a = 3, 8 pi eta a^3 = 1, 20/3 pi eta a^3 = 5/6
    assert single[0, 0] == pytest.approx(3.0) and single[3, 3] == pytest.approx(1.0)


def test_matrix_matches_cartesian_tensors():
    r = np.array([0.3, -0.7, 0.5])
    r *= 2.05 * A / np.linalg.norm(r)
    R = PL.pair_resistance_matrix(r, "FTS")
    T = PL.pair_resistance_tensors(r)
    B5 = L.STRAIN_BASIS
    for al in range(2):
        for be in range(2):
            blk = R[11 * al : 11 * al + 11, 11 * be : 11 * be + 11]
            assert np.allclose(blk[:3, :3], T["A"][al, be])
            assert np.allclose(blk[3:6, :3], T["B"][al, be])
            assert np.allclose(blk[:3, 3:6], T["B"][be, al].T)
            assert np.allclose(blk[3:6, 3:6], T["C"][al, be])
            assert np.allclose(blk[6:, :3], np.einsum("mij,ijk->mk", B5, T["G"][al, be]))
            assert np.allclose(blk[6:, 3:6], np.einsum("mij,ijk->mk", B5, T["H"][al, be]))
            assert np.allclose(blk[6:, 6:], np.einsum("mij,ijkl,nkl->mn", B5, T["M"][al, be], B5))


def _rotation(rng):
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


def test_rotation_covariance():
    rng = np.random.default_rng(7)
    B5 = L.STRAIN_BASIS
    r = _unit(rng) * 2.3 * A
    Q = _rotation(rng)
    D = np.einsum("mij,ik,jl,nkl->mn", B5, Q, Q, B5)  # strain basis representation
    P1 = np.zeros((11, 11))
    P1[:3, :3] = Q
    P1[3:6, 3:6] = Q
    P1[6:, 6:] = D
    P = np.kron(np.eye(2), P1)
    assert np.allclose(PL.pair_resistance_matrix(Q @ r), P @ PL.pair_resistance_matrix(r) @ P.T)


def _free_pair_relative_velocity(s, E):
    """Force- and torque-free pair in the linear flow u = E.x: U2 - U1 and E.(x2 - x1)."""
    r = np.array([s * A, 0.0, 0.0])
    R = PL.pair_resistance_matrix(r, "FTS")
    e = np.einsum("mij,ij->m", L.STRAIN_BASIS, E)
    ft = list(range(6)) + list(range(11, 17))
    ee = list(range(6, 11)) + list(range(17, 22))
    w = np.linalg.solve(R[np.ix_(ft, ft)], R[np.ix_(ft, ee)] @ np.concatenate([e, e]))
    return E @ r + w[6:9] - w[0:3], E @ r


def test_batchelor_green_straining_flow():
    """A(r), B(r) of Batchelor & Green (1972): checks the X/Y G, H, M blocks and signs."""
    Eext = np.diag([2 / 3, -1 / 3, -1 / 3])
    Esh = np.zeros((3, 3))
    Esh[0, 1] = Esh[1, 0] = 0.5
    du, aff = _free_pair_relative_velocity(2.0001, Eext)
    assert 1 - du[0] / aff[0] > 0.999  # A -> 1: touching spheres do not separate
    for s in (8.0, 12.0):
        du, aff = _free_pair_relative_velocity(s, Eext)
        a_bg = 5 / s**3 - 8 / s**5 + 25 / s**6 - 35 / s**8 + 125 / s**9
        assert abs((1 - du[0] / aff[0]) - a_bg) < 1e-4 * a_bg
        du, aff = _free_pair_relative_velocity(s, Esh)
        b_bg = 16 / (3 * s**5) + 10 / (3 * s**8) - 36 / s**10
        assert abs((1 - du[1] / aff[1]) - b_bg) < 1e-3 * b_bg


def _rpy_ft_pair_mobility(rvec):
    """Two-sphere RPY mobility (translation, rotation), sphere-major [U1, W1, U2, W2]."""
    r = np.linalg.norm(rvec)
    e = rvec / r
    I3 = np.eye(3)
    ee = np.outer(e, e)
    M = np.zeros((12, 12))

    def cross(v):
        return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])

    x = [np.zeros(3), np.asarray(rvec, float)]
    for i in range(2):
        for j in range(2):
            oi, oj = 6 * i, 6 * j
            if i == j:
                M[oi : oi + 3, oj : oj + 3] = I3 / (6 * math.pi * ETA * A)
                M[oi + 3 : oi + 6, oj + 3 : oj + 6] = I3 / (8 * math.pi * ETA * A**3)
            else:
                rij = x[i] - x[j]
                M[oi : oi + 3, oj : oj + 3] = ((1 + 2 * A * A / (3 * r * r)) * I3 + (1 - 2 * A * A / (r * r)) * ee) / (
                    8 * math.pi * ETA * r
                )
                M[oi + 3 : oi + 6, oj + 3 : oj + 6] = -(I3 - 3 * ee) / (16 * math.pi * ETA * r**3)
                rot = -cross(rij) / (8 * math.pi * ETA * r**3)
                M[oi + 3 : oi + 6, oj : oj + 3] = rot
                M[oi : oi + 3, oj + 3 : oj + 6] = rot
    return M


def test_sd_correction_against_rpy_far_field():
    """R_exact - inv(M_RPY) (FT): positive semidefinite, decays beyond the default cutoff."""
    d = np.array([0.6, 0.0, 0.8])
    for xi in (1e-3, 0.02, 0.3, 1.0, 2.04, PL.PAIR_XI_OFF):
        rv = d * (2 + xi) * A
        Rf = np.linalg.inv(_rpy_ft_pair_mobility(rv))
        D = PL.pair_resistance_matrix(rv, "FT") - Rf
        assert np.linalg.eigvalsh(D).min() > -1e-9
        lub = PL.pair_lubrication_resistance(rv, "FT", far_field=Rf)
        w = L.smooth_cutoff(xi, PL.PAIR_XI_ON, PL.PAIR_XI_OFF)
        assert np.allclose(lub, w * D)
    assert np.abs(D).max() < 0.004 * 6 * math.pi * ETA * A  # what the cutoff drops at xi = 4


def test_pair_lubrication_cutoff_and_singular_mode():
    d = np.array([0.0, 1.0, 0.0])
    n = PL.pair_lubrication_resistance(d * (2 + 0.1) * A, "FTS")
    assert np.allclose(n, PL.pair_resistance_matrix(d * (2 + 0.1) * A, "FTS", "singular"))
    assert not np.any(PL.pair_lubrication_resistance(d * (2 + 1.001 * PL.SINGULAR_XI_OFF) * A))
    assert not np.any(PL.pair_lubrication_resistance(d * 5.0, "FT", far_field=np.eye(12)))
    # overlapping spheres are evaluated at the minimal gap, not rejected
    over = PL.pair_lubrication_resistance(d * 1.9 * A, "FT")
    assert np.all(np.isfinite(over)) and over[1, 1] > 1e3
    with pytest.raises(ValueError):
        PL.pair_lubrication_resistance(d, "FT", far_field=np.eye(5))


def test_assemble_pair_lubrication():
    pos = np.array([[0.0, 0.0, 3.0], [1.01, 0.0, 3.0], [1.8, 0.6, 3.0], [9.0, 0.0, 3.0]])
    for kind, nb_ in (("FTS", 11), ("FT", 6)):
        tot = PL.assemble_pair_lubrication(pos, kind)
        ref = np.zeros_like(tot)
        for i in range(4):
            for j in range(i + 1, 4):
                blk = PL.pair_lubrication_resistance(pos[j] - pos[i], kind)
                idx = np.r_[i * nb_ : (i + 1) * nb_, j * nb_ : (j + 1) * nb_]
                ref[np.ix_(idx, idx)] += blk
        assert np.allclose(tot, ref)
        assert np.array_equal(tot, tot.T)

    def far(rv):
        return 0.5 * PL.pair_resistance_matrix(rv, "FT")

    tot = PL.assemble_pair_lubrication(pos, "FT", "exact", far_field=far)
    ref = np.zeros_like(tot)
    for i in range(4):
        for j in range(i + 1, 4):
            rv = pos[j] - pos[i]
            w = L.smooth_cutoff(np.linalg.norm(rv) / A - 2, PL.PAIR_XI_ON, PL.PAIR_XI_OFF)
            idx = np.r_[6 * i : 6 * i + 6, 6 * j : 6 * j + 6]
            ref[np.ix_(idx, idx)] += 0.5 * w * PL.pair_resistance_matrix(rv, "FT")
    assert np.allclose(tot, ref)


def test_smooth_cutoff():
    assert L.smooth_cutoff(0.1, 0.2, 0.8) == 1.0 and L.smooth_cutoff(0.9, 0.2, 0.8) == 0.0
    assert L.smooth_cutoff(0.5, 0.2, 0.8) == pytest.approx(0.5)
    h = 1e-6
    for x in (0.2, 0.8):  # C1 at both ends
        slope = (L.smooth_cutoff(x + h, 0.2, 0.8) - L.smooth_cutoff(x - h, 0.2, 0.8)) / (2 * h)
        assert abs(slope) < 1e-4


def test_conventions_match_the_fts_far_field():
    """Far apart, the exact pair mobility equals fibersim's RPY-level FS grand mobility
    after the sign change J of docs/derivations/lubrication.md §6 (checks basis and stresslet signs)."""
    ref = pytest.importorskip("references.fts_pair")
    if not hasattr(ref, "grand_matrix"):
        pytest.skip("no grand_matrix in references.fts_pair")
    d = np.array([0.3, -0.5, 0.8])
    d /= np.linalg.norm(d)
    x = np.array([np.zeros(3), d * 12.0 * A])
    g, _ = ref.grand_matrix(x, A, ETA)  # [F1 F2 S1 S2] -> [U1 U2 Einf1 Einf2]
    mob = np.linalg.inv(PL.pair_resistance_matrix(x[1] - x[0], "FTS"))  # torque-free columns
    idx = [0, 1, 2, 11, 12, 13] + list(range(6, 11)) + list(range(17, 22))
    J = np.diag([1.0] * 6 + [-1.0] * 10)
    m = J @ mob[np.ix_(idx, idx)] @ J
    assert np.abs(m[:6, 6:]).max() > 1e-3  # the F-S couplings are there ...
    assert np.abs(m - g).max() < 1e-5  # ... with the same signs
