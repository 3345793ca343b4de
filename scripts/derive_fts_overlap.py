#!/usr/bin/env python
"""Derive and check the RPY-level FTS pair couplings, including overlap (r < 2a).

Run:  .venv/bin/python scripts/derive_fts_overlap.py      (about 30 s)

What it does (see docs/derivations/fts_overlap.md for the write-up):

1. Derivation (sympy, exact). The couplings are the Stokes Green's function
   averaged over the two sphere surfaces. A force F on sphere j is the
   surface density F/(4 pi a^2); a stresslet S (sheet convention, see below)
   is the surface density -(3/(4 pi a^3)) S.n. The velocity of sphere i is
   the surface average of u, its rate of strain the average of
   (3/(4 pi a^3)) sym(u n) (= volume average of sym grad u). In Fourier
   space the weights are the shell form factor j0(ka) (force, velocity) and
   the solid-ball form factor W(ka) = 3 j1(ka)/(ka) (stresslet, strain), and
   every coupling is a derivative of the two scalar functions
       phi_w = FT[w/k^2],  psi_w = FT[w/k^4],  w in {j0^2, j0 W, W^2}:
       M_UF = (1/eta) [phi I + grad grad psi]                  (w = j0^2)
       U_a  = (1/eta) d_c [phi d_ab + d_a d_b psi] S_bc         (w = j0 W)
       E_ab = sym_ab (1/eta) d_a [phi d_bc + d_b d_c psi] F_c   (w = j0 W)
       E_ab = sym_ab (1/eta) d_a d_d [phi d_bc + d_b d_c psi] S_cd (w = W^2)
   In real space phi_w, psi_w are the averages of the Laplace Green's
   function 1/(4 pi r) and the biharmonic one -r/(8 pi) over the two
   spheres' weights. For a radial function f, r*f(r) transforms under a
   shell average (radius a) as a 1D convolution with the box 1/(2a) on
   [-a, a], and under a uniform-ball average as a convolution with
   3(a^2 - t^2)/(4 a^3) on [-a, a] (odd extension of r*f). So r*phi and
   r*psi are 1D convolutions of piecewise polynomials, done exactly for
   r > 2a and for 0 < r < 2a.
   Stresslet sign: the sheet's S is the stresslet exerted on the sphere by
   the fluid (Batchelor), S = (20/3) pi eta a^3 E_inf for a rigid sphere; the
   force density the sphere exerts on the fluid then has first moment -S.
2. Checks: r > 2a forms equal the sheet's (symbolically); the r < 2a M_UF is
   the known RPY overlap tensor; continuity of values and first derivatives
   at r = 2a (second derivatives jump); r -> 0 limits; the full Cartesian
   tensors at random directions against the tensor structure and against
   tests/references/fts_pair.py; an independent numerical evaluation of
   the Fourier integrals (spherical-Bessel quadrature) at several r; the
   sheet's two-sphere closed forms; positive definiteness of the grand
   matrix and of the effective translational mobility.
"""

import pathlib
import sys
import time

import numpy as np
import sympy as sp
from scipy.special import spherical_jn

ROOT = pathlib.Path(__file__).resolve().parents[1]
if not __package__:  # run as a file: the repository root makes `scripts` importable
    sys.path.insert(0, str(ROOT))
from scripts.checks import Checks, ball_form_factor, load_fts_pair, random_beads  # noqa: E402

a, eta, r = sp.symbols("a eta r", positive=True)
t, s, u = sp.symbols("t s u", real=True)
x, y, z = sp.symbols("x y z", real=True)
X = (x, y, z)
R = sp.sqrt(x**2 + y**2 + z**2)
PI = sp.pi
rho = sp.symbols("rho", positive=True)

SHELL = 1 / (2 * a) + 0 * u  # r f -> box convolution
BALL = sp.Rational(3, 4) / a**3 * (a**2 - u**2)
# t*g(|t|), odd extension: '+' branch for t > 0, '-' for t < 0
GREEN = {
    "phi": (1 / (4 * PI) + 0 * t, -1 / (4 * PI) + 0 * t),  # g = 1/(4 pi r)
    "psi": (-(t**2) / (8 * PI), t**2 / (8 * PI)),  # g = -r/(8 pi)
}
KEYS = ["f1", "f2", "c1", "c2", "g1", "g2", "g3", "d1", "d2", "d3", "d4"]
A_NUM, ETA_NUM = 0.5, 1.0 / np.pi  # the project units (keep the formulas general)
# the stresslets whose strain the M_ES coefficients are read off from
SXY = [[0, 1, 0], [1, 0, 0], [0, 0, 0]]
SXZ = [[0, 0, 1], [0, 0, 0], [1, 0, 0]]
SZZ = [[-1, 0, 0], [0, -1, 0], [0, 0, 2]]


# ---------------------------------------------------------------------------
# 1. exact derivation
# ---------------------------------------------------------------------------
def pair_kernel(p1, p2):
    """(p1 * p2)(t) for 0 <= t <= 2a (both supported on [-a, a], even)."""
    return sp.expand(sp.integrate(p1 * p2.subs(u, t - u), (u, t - a, a)))


def radial(kernels: dict, kname: str, gname: str, branch: str):
    """phi or psi for a pair of weights, as a function of r, on one branch."""
    K = kernels[kname]
    Kpos, Kneg = K.subs(t, s), K.subs(t, -s)  # K(|s|) for s > 0 and s < 0
    gp, gm = (g.subs(t, r - s) for g in GREEN[gname])
    val = sp.integrate(Kneg * gp, (s, -2 * a, 0))
    if branch == "far":  # r > 2a: r - s > 0 on the whole support
        val += sp.integrate(Kpos * gp, (s, 0, 2 * a))
    else:  # 0 < r < 2a
        val += sp.integrate(Kpos * gp, (s, 0, r)) + sp.integrate(Kpos * gm, (s, r, 2 * a))
    return sp.expand(val / r)


def cartesian_tensors(kernels: dict, branch: str) -> tuple:
    """Full Cartesian tensors (sympy, functions of x, y, z) on one branch."""
    f = {k + g: radial(kernels, k, g, branch).subs(r, R) for k in kernels for g in GREEN}
    d = lambda e, *ix: sp.diff(e, *[X[i] for i in ix]) if ix else e  # noqa: E731
    eye = sp.eye(3)
    rng = range(3)
    UF = {(A, C): (eye[A, C] * f["ssphi"] + d(f["sspsi"], A, C)) / eta for A in rng for C in rng}
    US = {
        (A, B, C): (eye[A, B] * d(f["sbphi"], C) + d(f["sbpsi"], A, B, C)) / eta for A in rng for B in rng for C in rng
    }
    EF = {}
    for A in rng:
        for B in rng:
            for C in rng:
                t1 = eye[B, C] * d(f["sbphi"], A) + d(f["sbpsi"], A, B, C)
                t2 = eye[A, C] * d(f["sbphi"], B) + d(f["sbpsi"], B, A, C)
                EF[(A, B, C)] = (t1 + t2) / (2 * eta)
    ES = {}
    for A in rng:
        for B in rng:
            for C in rng:
                for D in rng:
                    t1 = eye[B, C] * d(f["bbphi"], A, D) + d(f["bbpsi"], A, D, B, C)
                    t2 = eye[A, C] * d(f["bbphi"], B, D) + d(f["bbpsi"], B, D, A, C)
                    ES[(A, B, C, D)] = (t1 + t2) / (2 * eta)
    return f, UF, US, EF, ES


def coefficients(UF, US, EF, ES) -> dict:
    """Scalar coefficients, read off on the z axis (e = z, r = |r_vec|)."""
    at = lambda e: sp.simplify(e.subs({x: 0, y: 0}).subs(z, r))  # noqa: E731
    c = {}
    c["f1"] = at(UF[(0, 0)])
    c["f2"] = sp.simplify(at(UF[(2, 2)]) - c["f1"])
    # U = c1 (eSe) e + c2 S.e ; S = xz+zx -> U_x = c2 ; S = diag(-1,-1,2) -> U_z = 2 (c1 + c2)
    c["c2"] = at(US[(0, 0, 2)] + US[(0, 2, 0)])
    c["c1"] = sp.simplify(at(2 * US[(2, 2, 2)] - US[(2, 0, 0)] - US[(2, 1, 1)]) / 2 - c["c2"])
    # E = g1 (eF) ee + g2 (Fe + eF) + g3 (eF) I
    c["g3"] = at(EF[(0, 0, 2)])
    c["g2"] = at(EF[(0, 2, 0)])
    c["g1"] = sp.simplify(at(EF[(2, 2, 2)]) - 2 * c["g2"] - c["g3"])

    def E_of(Sm):
        return {
            (A, B): at(sum(ES[(A, B, C, D)] * Sm[C][D] for C in range(3) for D in range(3)))
            for A in range(3)
            for B in range(3)
        }

    c["d3"] = E_of(SXY)[(0, 1)]
    c["d2"] = sp.simplify(E_of(SXZ)[(0, 2)] - c["d3"])
    Ez = E_of(SZZ)
    c["d4"] = sp.simplify((Ez[(0, 0)] + c["d3"]) / 2)
    c["d1"] = sp.simplify((Ez[(2, 2)] - 4 * c["d2"] - 2 * c["d3"] - 2 * c["d4"]) / 2)
    return {k: sp.factor(sp.simplify(v)) for k, v in c.items()}


def derive(t0: float) -> tuple[dict, dict]:
    """Both branches' tensors and coefficients, with the kernels, radial functions and coefficients printed."""
    kernels = {"ss": pair_kernel(SHELL, SHELL), "sb": pair_kernel(SHELL, BALL), "bb": pair_kernel(BALL, BALL)}
    print("== 1. exact derivation (sympy) ==")
    print("pair kernels (1D, 0 <= t <= 2a):")
    for k, v in kernels.items():
        print(f"  K_{k}(t) = {sp.factor(v)}")
    TENS, COEF, RADIAL = {}, {}, {}
    for branch in ("far", "near"):
        f, UF, US, EF, ES = cartesian_tensors(kernels, branch)
        TENS[branch] = (UF, US, EF, ES)
        RADIAL[branch] = {k + g: sp.factor(radial(kernels, k, g, branch)) for k in kernels for g in GREEN}
        COEF[branch] = coefficients(UF, US, EF, ES)
    for branch, label in (("far", "r > 2a"), ("near", "0 < r < 2a")):
        print(f"radial functions, {label}:")
        for k, v in RADIAL[branch].items():
            print(f"  {k:6s} = {v}")
        print(f"coefficients, {label}:")
        for k in KEYS:
            print(f"  {k} = {COEF[branch][k]}")
    print(f"  (derivation took {time.time() - t0:.1f} s)")
    return TENS, COEF


# ---------------------------------------------------------------------------
# 2. checks of the exact forms
# ---------------------------------------------------------------------------
def sheet_forms() -> dict:
    """The r > 2a coefficients of the reference sheet (fts-couplings.md), sympy expressions in r, a, eta."""
    eps = a**2 / r**2
    return {
        "f1": (1 / (8 * PI * eta * r)) * (1 + 2 * eps / 3),
        "f2": (1 / (8 * PI * eta * r)) * (1 - 2 * eps),
        "c1": -(3 / (8 * PI * eta * r**2)) * (1 - 8 * eps / 3),
        "c2": -(3 / (8 * PI * eta * r**2)) * (16 * eps / 15),
        "g1": (1 / (8 * PI * eta * r**2)) * (-(3 - 8 * eps)),
        "g2": (1 / (8 * PI * eta * r**2)) * (-8 * eps / 5),
        "g3": (1 / (8 * PI * eta * r**2)) * (1 - 8 * eps / 5),
        "d1": (3 / (8 * PI * eta * r**3)) * (5 - 14 * eps),
        "d2": -(3 / (8 * PI * eta * r**3)) * (1 - 4 * eps),
        "d3": -(3 / (8 * PI * eta * r**3)) * (4 * eps / 5),
        "d4": -(3 / (8 * PI * eta * r**3)) * (1 - 2 * eps),
    }


def check_exact_forms(checks: Checks, COEF: dict) -> None:
    """The sheet's far forms, the known overlap M_UF, tracelessness and reciprocity."""
    print("\n== 2. exact checks ==")
    SHEET = sheet_forms()
    for k in KEYS:
        checks.check(f"r > 2a: {k} equals fts-couplings.md / RPY", sp.simplify(COEF["far"][k] - SHEET[k]) == 0)
    mu0 = 1 / (6 * PI * eta * a)
    checks.check(
        "r < 2a: M_UF = mu0 [(1 - 9r/32a) I + (3r/32a) ee] (Zuk et al. 2014)",
        sp.simplify(COEF["near"]["f1"] - mu0 * (1 - 9 * r / (32 * a))) == 0
        and sp.simplify(COEF["near"]["f2"] - mu0 * 3 * r / (32 * a)) == 0,
    )
    for branch in ("far", "near"):
        c = COEF[branch]
        checks.check(
            f"{branch}: M_EF traceless (g1 + 2 g2 + 3 g3 = 0)", sp.simplify(c["g1"] + 2 * c["g2"] + 3 * c["g3"]) == 0
        )
        checks.check(
            f"{branch}: M_ES traceless (d1 + 2 d2 + 3 d4 = 0)", sp.simplify(c["d1"] + 2 * c["d2"] + 3 * c["d4"]) == 0
        )
        checks.check(
            f"{branch}: reciprocity M_EF = M_US^T in the 5-basis (g1 = c1, 2 g2 = c2)",
            sp.simplify(c["g1"] - c["c1"]) == 0 and sp.simplify(2 * c["g2"] - c["c2"]) == 0,
        )


def check_continuity_and_limits(checks: Checks, COEF: dict) -> None:
    """Continuity at r = 2a, the r -> 0 limits, and the overlap forms printed in rho = r/a."""
    print("  continuity at r = 2a (near - far, value / 1st / 2nd derivative):")
    for k in KEYS:
        dv = [sp.simplify(sp.diff(COEF["near"][k] - COEF["far"][k], r, n).subs(r, 2 * a)) for n in range(3)]
        print(f"    {k}: {dv[0]}, {dv[1]}, {dv[2]}")
        checks.check(f"{k} and d{k}/dr continuous at r = 2a", dv[0] == 0 and dv[1] == 0)
    print("  r -> 0 limits of the overlap forms:")
    lim0 = {k: sp.limit(COEF["near"][k], r, 0) for k in KEYS}
    print("    " + ", ".join(f"{k} -> {v}" for k, v in lim0.items()))
    mu0 = 1 / (6 * PI * eta * a)
    checks.check("M_UF(0) = I/(6 pi eta a)", sp.simplify(lim0["f1"] - mu0) == 0 and lim0["f2"] == 0)
    checks.check("M_US(0) = M_EF(0) = 0", all(lim0[k] == 0 for k in ("c1", "c2", "g1", "g2", "g3")))
    checks.check(
        "M_ES(0) = -(3/(20 pi eta a^3)) S (the self term)",
        sp.simplify(lim0["d3"] + 3 / (20 * PI * eta * a**3)) == 0 and all(lim0[k] == 0 for k in ("d1", "d2", "d4")),
    )
    print("  overlap forms in rho = r/a:")
    for k in KEYS:
        print(f"    {k} = {sp.factor(sp.expand(COEF['near'][k].subs(r, rho * a)))}")


# ---------------------------------------------------------------------------
# 3. numerical checks of structure and of the reference module
# ---------------------------------------------------------------------------
def lambdified(TENS: dict) -> dict:
    """Per branch, the four tensors at the project's a, eta as NumPy functions of (x, y, z)."""
    LAMB = {}
    for branch in ("far", "near"):
        UF, US, EF, ES = TENS[branch]
        subs = {a: A_NUM, eta: ETA_NUM}
        LAMB[branch] = tuple(
            sp.lambdify(X, sp.Matrix([T[k].subs(subs) for k in sorted(T)]), "numpy") for T in (UF, US, EF, ES)
        )
    return LAMB


def sympy_blocks(ref, LAMB: dict, rv):
    """The four pair blocks at ``rv`` from the sympy tensors, in the reference's 5-basis."""
    br = "far" if np.linalg.norm(rv) >= 2 * A_NUM else "near"
    uf, us, ef, es = (np.array(fn(*rv), dtype=float).ravel() for fn in LAMB[br])
    uf = uf.reshape(3, 3)
    us = us.reshape(3, 3, 3)  # [a, b, c]
    ef = ef.reshape(3, 3, 3)  # [a, b, c]
    es = es.reshape(3, 3, 3, 3)  # [a, b, c, d]
    Bm = ref.BASIS
    return (
        uf,
        np.einsum("abc,nbc->an", us, Bm),
        np.einsum("mab,abc->mc", Bm, ef),
        np.einsum("mab,abcd,ncd->mn", Bm, es, Bm),
    )


def check_tensors_vs_reference(checks: Checks, ref, TENS: dict, rng: np.random.Generator) -> None:
    """3. the full tensors at random directions against tests/references/fts_pair.py."""
    print("\n== 3. full tensors at random directions vs tests/references/fts_pair.py ==")
    LAMB = lambdified(TENS)
    worst = 0.0
    for rr in [0.05, 0.3, 0.7, 0.9, 0.97, 0.999, 1.0, 1.001, 1.3, 2.5, 7.0]:
        for _ in range(3):
            n = rng.normal(size=3)
            rv = rr * n / np.linalg.norm(n)
            for bs, br in zip(sympy_blocks(ref, LAMB, rv), ref.pair_blocks(rv, A_NUM, ETA_NUM), strict=True):
                worst = max(worst, np.max(np.abs(bs - br)) / np.max(np.abs(bs)))
    checks.check(
        "sympy Cartesian tensors == pair_blocks (r/a in 0.1..14, random e)", worst < 1e-12, f"max rel diff {worst:.1e}"
    )


# ---------------------------------------------------------------------------
# 4. independent numerical Fourier integrals
# ---------------------------------------------------------------------------
n1, n2, n3 = sp.symbols("n1 n2 n3", real=True)  # k-hat components
mu_, ph = sp.symbols("mu phi", real=True)
NV = (n1, n2, n3)


def k_space_integrands() -> dict:
    """k-space integrands, common factor (1/eta) w(k) exp(i k.r); entries are (poly in n, power of k)."""
    I3 = sp.eye(3)
    KUF = {(A, C): (I3[A, C] - NV[A] * NV[C], -2) for A in range(3) for C in range(3)}
    KUS = {
        (A, B, C): ((I3[A, B] - NV[A] * NV[B]) * sp.I * NV[C], -1) for A in range(3) for B in range(3) for C in range(3)
    }
    KEF = {
        (A, B, C): (sp.I * (NV[A] * (I3[B, C] - NV[B] * NV[C]) + NV[B] * (I3[A, C] - NV[A] * NV[C])) / 2, -1)
        for A in range(3)
        for B in range(3)
        for C in range(3)
    }
    KES = {
        (A, B, C, D): (
            -(NV[A] * NV[D] * (I3[B, C] - NV[B] * NV[C]) + NV[B] * NV[D] * (I3[A, C] - NV[A] * NV[C])) / 2,
            0,
        )
        for A in range(3)
        for B in range(3)
        for C in range(3)
        for D in range(3)
    }
    return {"UF": KUF, "US": KUS, "EF": KEF, "ES": KES}


def legendre_bessel(poly):
    """(1/4pi) int dOmega poly(n) e^{i q mu} = sum_l coef_l j_l(q) (e = z)."""
    p = poly.subs({n1: sp.sqrt(1 - mu_**2) * sp.cos(ph), n2: sp.sqrt(1 - mu_**2) * sp.sin(ph), n3: mu_})
    p = sp.expand(sp.integrate(sp.expand(p), (ph, 0, 2 * sp.pi)) / (2 * sp.pi))
    out = {}
    deg = sp.degree(p, mu_) if p.has(mu_) else 0
    for ell in range(deg + 1):
        cl = sp.Rational(2 * ell + 1, 2) * sp.integrate(p * sp.legendre(ell, mu_), (mu_, -1, 1))
        val = sp.nsimplify(sp.simplify(cl * sp.I**ell))
        if val != 0:
            out[ell] = complex(val)
    return out


def es_terms(KES: dict, name: str) -> list:
    """The weighted M_ES integrands of d1..d4, the same read-off as in `coefficients`."""

    def Es(Sm, A, B):
        return [(KES[(A, B, C, D)], Sm[C][D]) for C in range(3) for D in range(3) if Sm[C][D] != 0]

    d3 = Es(SXY, 0, 1)
    d2 = Es(SXZ, 0, 2) + [(q, -w) for q, w in d3]
    d4 = [(q, w / 2) for q, w in Es(SZZ, 0, 0) + d3]
    return {
        "d3": d3,
        "d2": d2,
        "d4": d4,
        "d1": [
            (q, w / 2)
            for q, w in Es(SZZ, 2, 2)
            + [(q, -4 * w) for q, w in d2]
            + [(q, -2 * w) for q, w in d3]
            + [(q, -2 * w) for q, w in d4]
        ],
    }[name]


def coef_integrand(K: dict, name: str):
    """Angular parts of one coefficient, same read-off as in coefficients()."""
    KUF, KUS, KEF = K["UF"], K["US"], K["EF"]
    if name == "f1":
        terms = [(KUF[(0, 0)], 1)]
    elif name == "f2":
        terms = [(KUF[(2, 2)], 1), (KUF[(0, 0)], -1)]
    elif name == "c2":
        terms = [(KUS[(0, 0, 2)], 1), (KUS[(0, 2, 0)], 1)]
    elif name == "c1":
        terms = [
            (KUS[(2, 2, 2)], 1),
            (KUS[(2, 0, 0)], -sp.Rational(1, 2)),
            (KUS[(2, 1, 1)], -sp.Rational(1, 2)),
            (KUS[(0, 0, 2)], -1),
            (KUS[(0, 2, 0)], -1),
        ]
    elif name == "g3":
        terms = [(KEF[(0, 0, 2)], 1)]
    elif name == "g2":
        terms = [(KEF[(0, 2, 0)], 1)]
    elif name == "g1":
        terms = [(KEF[(2, 2, 2)], 1), (KEF[(0, 2, 0)], -2), (KEF[(0, 0, 2)], -1)]
    else:
        terms = es_terms(K["ES"], name)
    power = terms[0][0][1]
    poly = sp.expand(sum(w * q[0] for q, w in terms))
    return legendre_bessel(poly), power


def j0f(q):
    return np.sinc(q / np.pi)


FORM = {
    "f": lambda q: j0f(q) ** 2,
    "c": lambda q: j0f(q) * ball_form_factor(q),
    "g": lambda q: j0f(q) * ball_form_factor(q),
    "d": lambda q: ball_form_factor(q) ** 2,
}
GLX, GLW = np.polynomial.legendre.leggauss(24)


def fourier_coefficient(ANG: dict, name, rr, a_=A_NUM, eta_=ETA_NUM, kmax_a=4.0e4):
    """One coefficient at distance ``rr`` as its spherical-Bessel integral, by Gauss-Legendre panels."""
    ang, power = ANG[name]
    h = np.pi / (2 * a_ + rr)  # half the shortest oscillation period
    npan = int(np.ceil(kmax_a / a_ / h))
    edges = np.arange(npan + 1) * h
    k = (0.5 * (edges[:-1] + edges[1:])[:, None] + 0.5 * h * GLX[None, :]).ravel()
    wq = np.tile(0.5 * h * GLW, npan)
    ang_val = sum(cl * spherical_jn(ell, k * rr) for ell, cl in ang.items())
    integrand = k**2 * FORM[name[0]](k * a_) * k**power * ang_val
    val = np.sum(wq * integrand) / (2 * np.pi**2 * eta_)
    assert abs(val.imag) < 1e-12 * max(1.0, abs(val.real)), (name, val)
    return val.real


def check_fourier(checks: Checks, ref) -> None:
    """4. the closed forms against the Fourier integrals evaluated numerically."""
    print("\n== 4. Fourier integrals evaluated numerically (spherical-Bessel quadrature) ==")
    K = k_space_integrands()
    ANG = {k: coef_integrand(K, k) for k in KEYS}
    UNIT = {
        "f": 1 / (6 * np.pi * ETA_NUM * A_NUM),
        "c": 1 / (np.pi * ETA_NUM * A_NUM**2),
        "g": 1 / (np.pi * ETA_NUM * A_NUM**2),
        "d": 1 / (np.pi * ETA_NUM * A_NUM**3),
    }
    worst_near = worst_far = 0.0
    for rr_a in [0.1, 0.5, 1.0, 1.5, 1.9, 1.97, 2.0, 2.05, 2.5, 3.0, 5.0]:
        rr = rr_a * A_NUM
        cref = ref.pair_coefficients(rr, A_NUM, ETA_NUM)
        errs = {k: abs(fourier_coefficient(ANG, k, rr) - cref[k]) / UNIT[k[0]] for k in KEYS}
        e = max(errs.values())
        if rr_a < 2:
            worst_near = max(worst_near, e)
        else:
            worst_far = max(worst_far, e)
        print(f"  r/a = {rr_a:5.2f}: max |Fourier - closed form| / natural unit = {e:.1e}")
    checks.check("Fourier integrals reproduce the r > 2a forms", worst_far < 1e-10, f"{worst_far:.1e}")
    checks.check("Fourier integrals reproduce the r < 2a forms", worst_near < 1e-10, f"{worst_near:.1e}")


# ---------------------------------------------------------------------------
# 5. the sheet's two-sphere closed forms (pure strain, force-free)
# ---------------------------------------------------------------------------
def two_sphere_AB(ref, rho_, coupled=True):
    """The sheet's A and B of two force-free spheres in pure strain at r = rho_ a."""
    rv = np.array([0.0, 0.0, rho_ * A_NUM])
    _, m_us, _, m_es = ref.pair_blocks(rv, A_NUM, ETA_NUM)
    _, _, _, s_es = ref.self_blocks(A_NUM, ETA_NUM)
    out = []
    for comp in (1, 3):  # B2 (E.e along e) -> A ; B4 (E.e perpendicular) -> B
        einf = np.zeros(5)
        einf[comp] = 1.0
        Einf = ref.from_basis(einf)
        if coupled:
            big = np.block([[s_es, m_es], [m_es, s_es]])  # M_ES(r_j - r_i) = M_ES(r_i - r_j)
            sol = np.linalg.solve(big, -np.concatenate([einf, einf]))
            s1, s2 = sol[:5], sol[5:]
        else:
            s1 = s2 = -np.linalg.solve(s_es, einf)
        # U_1 - U_2 = Einf.r + M_US(r) s2 - M_US(-r) s1 = Einf.r + M_US(r)(s2 + s1)
        V = Einf @ rv + m_us @ (s1 + s2)
        Er = Einf @ rv
        out.append(((Er - V) @ Er) / (Er @ Er))
    return out


def check_two_spheres(checks: Checks, ref) -> None:
    """5. the sheet's two-sphere closed forms; the overlap values printed."""
    print("\n== 5. two force-free spheres in pure strain (sheet closed forms) ==")
    worst = 0.0
    for rho_ in [2.0, 2.01, 2.5, 3.0, 4.0, 8.0]:
        A0, B0 = two_sphere_AB(ref, rho_, coupled=False)
        A1, B1 = two_sphere_AB(ref, rho_, coupled=True)
        A0s, B0s = 5 / rho_**3 - 8 / rho_**5, 16 / (3 * rho_**5)
        A1s, B1s = (5 * rho_**2 - 8) / (rho_**5 - 5 * rho_**2 + 12), 32 / (3 * (2 * rho_**5 + 5 * rho_**2 - 16))
        worst = max(worst, abs(A0 - A0s), abs(B0 - B0s), abs(A1 - A1s), abs(B1 - B1s))
    checks.check(
        "own-strain and coupled A(rho), B(rho) of the sheet (rho = 2..8)", worst < 1e-12, f"max abs diff {worst:.1e}"
    )
    print("  overlap values (coupled solve, regularised forms):")
    for rho_ in [1.0, 1.5, 1.9, 1.98, 2.0]:
        A1, B1 = two_sphere_AB(ref, rho_)
        print(f"    rho = {rho_:4.2f}: A = {A1:.6f}, B = {B1:.6f}")


# ---------------------------------------------------------------------------
# 6. positive definiteness
# ---------------------------------------------------------------------------
def far_forms_numeric() -> dict:
    """The sheet's r > 2a coefficients at the project's a, eta, as NumPy functions of r."""
    SHEET = sheet_forms()
    return {k: sp.lambdify(r, SHEET[k].subs({a: A_NUM, eta: ETA_NUM}), "numpy") for k in KEYS}


def grand_far_only(ref, FAR_NUM: dict, pos):
    """Grand matrix with the r > 2a formulas used at all r (no regularisation)."""
    n = len(pos)
    g, (uf, us, ef, es) = ref.grand_matrix(pos, A_NUM, ETA_NUM)
    for i in range(n):
        for j in range(n):
            if i != j:
                rv = pos[i] - pos[j]
                rr = np.linalg.norm(rv)
                c = {k: float(FAR_NUM[k](rr)) for k in KEYS}
                b_uf, b_us, b_ef, b_es = ref._blocks_from_coefficients(rv / rr, c)
                uf[3 * i : 3 * i + 3, 3 * j : 3 * j + 3] = b_uf
                us[3 * i : 3 * i + 3, 5 * j : 5 * j + 5] = b_us
                ef[5 * i : 5 * i + 5, 3 * j : 3 * j + 3] = b_ef
                es[5 * i : 5 * i + 5, 5 * j : 5 * j + 5] = b_es
    return np.block([[uf, us], [-ef, -es]]), (uf, us, ef, es)


def normalized(g, n):
    """D^-1/2 G D^-1/2 with D the self terms (so self blocks become identity)."""
    dscale = np.concatenate(
        [np.full(3 * n, 6 * np.pi * ETA_NUM * A_NUM), np.full(5 * n, 20 * np.pi * ETA_NUM * A_NUM**3 / 3)]
    )
    sq = np.sqrt(dscale)
    return g * sq[:, None] * sq[None, :]


def m_eff(blocks):
    uf, us, ef, es = blocks
    return uf - us @ np.linalg.solve(es, ef)


def min_eig_meff(m) -> float:
    """Smallest eigenvalue of sym(M_eff) in units of mu0 = 1/(6 pi eta a)."""
    return np.linalg.eigvalsh(0.5 * (m + m.T))[0] * 6 * np.pi * ETA_NUM * A_NUM


def overlap_stats(ref, FAR_NUM: dict, rng: np.random.Generator, lo: float) -> dict:
    """Symmetry and smallest eigenvalues of G and M_eff over random chains and clusters with pairs at r >= lo*a."""
    stats = {"sym": 0.0, "g": np.inf, "meff": np.inf, "meff_sym": 0.0, "g_far": np.inf, "meff_far": np.inf}
    stats |= {"rmin": np.inf, "pairs": 0, "configs": 0}
    for n in range(2, 11):
        for kind in ("chain", "cluster"):
            for _ in range(30):
                pos = random_beads(rng, n, kind, lo, A_NUM)
                dist = np.linalg.norm(pos[:, None] - pos[None], axis=-1)[np.triu_indices(n, 1)]
                stats["rmin"] = min(stats["rmin"], dist.min() / A_NUM)
                stats["pairs"] += int(np.sum(dist < 2 * A_NUM))
                stats["configs"] += 1
                g, blocks = ref.grand_matrix(pos, A_NUM, ETA_NUM)
                stats["sym"] = max(stats["sym"], np.max(np.abs(g - g.T)) / np.max(np.abs(g)))
                stats["g"] = min(stats["g"], np.linalg.eigvalsh(normalized(0.5 * (g + g.T), n))[0])
                me = m_eff(blocks)
                stats["meff_sym"] = max(stats["meff_sym"], np.max(np.abs(me - me.T)) / np.max(np.abs(me)))
                stats["meff"] = min(stats["meff"], min_eig_meff(me))
                gf, bf = grand_far_only(ref, FAR_NUM, pos)
                stats["g_far"] = min(stats["g_far"], np.linalg.eigvalsh(normalized(0.5 * (gf + gf.T), n))[0])
                stats["meff_far"] = min(stats["meff_far"], min_eig_meff(m_eff(bf)))
    return stats


def check_positive_definite(checks: Checks, ref, FAR_NUM: dict, rng: np.random.Generator) -> None:
    """6. the grand matrix and M_eff symmetric positive definite with overlaps, and the far forms' failure."""
    print("\n== 6. positive definiteness of the grand matrix and of M_eff ==")
    for lo, label in ((1.5, "overlaps r in [1.5a, 2a]"), (0.05, "deep overlaps r in [0.05a, 2a]")):
        stats = overlap_stats(ref, FAR_NUM, rng, lo)
        print(
            f"  {label}: {stats['configs']} configurations of 2..10 beads, {stats['pairs']} overlapping pairs, "
            f"min r/a = {stats['rmin']:.3f}"
        )
        print(
            f"    regularised grand matrix: max asymmetry {stats['sym']:.1e}, "
            f"min eigenvalue (self-normalised) {stats['g']:.4f}"
        )
        print(f"    regularised M_eff: max asymmetry {stats['meff_sym']:.1e}, min eigenvalue / mu0 {stats['meff']:.4f}")
        print(
            f"    (far-field forms used unregularised: min eigenvalue {stats['g_far']:.4f}, "
            f"M_eff min eigenvalue / mu0 {stats['meff_far']:.4f})"
        )
        checks.check(f"{label}: grand matrix symmetric", stats["sym"] < 1e-13)
        checks.check(f"{label}: grand matrix positive definite", stats["g"] > 0)
        checks.check(f"{label}: M_eff symmetric positive definite", stats["meff_sym"] < 1e-10 and stats["meff"] > 0)


def print_straight_chains(ref, FAR_NUM: dict) -> None:
    """Smallest eigenvalues along straight chains of overlapping neighbours, regularised and far forms."""
    print("  straight chains, spacing r (all neighbours overlapping): min eigenvalues, regularised | far-field forms")
    print("     r/a     N   grand (self-normalised)      M_eff / mu0")
    for rho_ in (2.0, 1.98, 1.9, 1.8, 1.6, 1.5, 1.4, 1.2):
        for n in (2, 10):
            pos = np.zeros((n, 3))
            pos[:, 0] = np.arange(n) * rho_ * A_NUM
            g, b = ref.grand_matrix(pos, A_NUM, ETA_NUM)
            gf, bf = grand_far_only(ref, FAR_NUM, pos)
            vals = [np.linalg.eigvalsh(normalized(0.5 * (m + m.T), n))[0] for m in (g, gf)]
            vals += [min_eig_meff(m) for m in (m_eff(b), m_eff(bf))]
            print(f"    {rho_:5.2f}  {n:3d}   {vals[0]:8.4f} | {vals[1]:8.4f}       {vals[2]:8.4f} | {vals[3]:8.4f}")


def main() -> int:
    """Run every derivation and check in turn; 1 if any check failed."""
    T0 = time.time()
    ref = load_fts_pair()  # the reference module, loaded by path (does not import the fibersim package)
    checks = Checks()
    TENS, COEF = derive(T0)
    check_exact_forms(checks, COEF)
    check_continuity_and_limits(checks, COEF)
    rng = np.random.default_rng(20240611)
    check_tensors_vs_reference(checks, ref, TENS, rng)
    check_fourier(checks, ref)
    check_two_spheres(checks, ref)
    FAR_NUM = far_forms_numeric()
    check_positive_definite(checks, ref, FAR_NUM, rng)
    print_straight_chains(ref, FAR_NUM)
    print(f"\n{len(checks.failures)} failed checks; total time {time.time() - T0:.1f} s")
    return checks.exit_code()


if __name__ == "__main__":
    raise SystemExit(main())
