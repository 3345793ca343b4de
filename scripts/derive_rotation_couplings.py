#!/usr/bin/env python
"""Derive and check the RPY-level ROTATIONAL pair couplings, incl. overlap (r < 2a).

Run:  .venv/bin/python scripts/derive_rotation_couplings.py      (well under 2 min)

Extends scripts/derive_fts_overlap.py (docs/derivations/fts_overlap.md) from F, S / U, E to
the torque T and angular velocity Omega. Write-up: docs/derivations/rotation_couplings.md;
reference implementation: tests/references/fts_pair.py (rotation_blocks,
grand_matrix_11).

Definitions (equal spheres, radius a, viscosity eta, r_vec = r_i - r_j, e = r_vec/r):
  * force F on sphere j:     surface density F/(4 pi a^2)
  * torque T on sphere j:    surface density (3/(8 pi a^3)) T x n
  * stresslet S on sphere j: surface density -(3/(4 pi a^3)) S.n   (sheet sign)
  * U_i = surface average of u;  Omega_i = (3/(8 pi a^3)) int n x u dS
    (= ball average of curl(u)/2);  E_i = (3/(4 pi a^3)) int sym(u n) dS.
In Fourier space the force/velocity weight is the shell form factor j0(ka) and
the torque/rotation and stresslet/strain weights are the ball form factor
W(ka) = 3 j1(ka)/(ka): the torque density transforms as (i/2) W k x T, i.e. it
is curl(T rho_ball)/2, and the stresslet density as i W S.k = div(S rho_ball).
With G_ab = phi delta_ab + d_a d_b psi (phi_w = FT[w/k^2], psi_w = FT[w/k^4],
w the product of the two weights; real space: the two-sphere averages of
1/(4 pi r) and -r/(8 pi)) the couplings are

  U_a   = G_ab F_b / eta                          Omega_p = eps_pqa d_q G_ab F_b / (2 eta)
  U_a   = eps_bcd d_c G_ab T_d / (2 eta)          Omega_p = eps_pqa eps_bcd d_q d_c G_ab T_d / (4 eta)
  Omega_p = eps_pqa d_q d_c G_ab S_bc / (2 eta)   E_ab = sym_ab d_a [eps_ecd d_c G_be T_d] / (2 eta)

(w = j0 W for U-T and Omega-F, w = W^2 for the rest). The radial functions are
exact 1D convolutions (see the FTS script); the tensors are differentiated in
Cartesian coordinates by sympy, separately for r > 2a and 0 < r < 2a.

Checks: far forms vs the expected ones and vs curl/2 of the point fields;
r -> 0 limits; continuity (value, 1st derivative) at 2a; Cartesian tensors vs
the tensor structure and the reference module; reciprocity; an independent
numerical Fourier-Bessel evaluation (all r) and a brute-force real-space
double-surface quadrature of the Stokeslet (r > 2a, no Faxen theorem used);
symmetry / positive definiteness of the 11N grand matrix; two-sphere checks.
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
t, s_, u_ = sp.symbols("t s u", real=True)
x, y, z = sp.symbols("x y z", real=True)
k, q = sp.symbols("k q", positive=True)
X = (x, y, z)
R = sp.sqrt(x**2 + y**2 + z**2)
PI = sp.pi
rho = sp.symbols("rho", positive=True)
RNG3 = range(3)
SHELL = 1 / (2 * a) + 0 * u_  # 1D profile of a shell average acting on r f(r)
BALL = sp.Rational(3, 4) / a**3 * (a**2 - u_**2)  # ... of a uniform-ball average
GREEN = {"phi": (1 / (4 * PI) + 0 * t, -1 / (4 * PI) + 0 * t), "psi": (-(t**2) / (8 * PI), t**2 / (8 * PI))}
A_NUM, ETA_NUM = 0.5, 1.0 / np.pi


# ---------------------------------------------------------------------------
# 1. exact derivation
# ---------------------------------------------------------------------------
def check_torque_density(checks: Checks) -> None:
    """1a. the torque density really is (i/2) W k x T: int n e^{-i k.x} dS = -4 pi i a^2 j1(ka) khat."""
    th = sp.symbols("theta", real=True)
    mom = sp.integrate(sp.cos(th) * sp.exp(-sp.I * k * a * sp.cos(th)) * sp.sin(th), (th, 0, PI)) * 2 * PI * a**2
    j1ka = sp.sin(k * a) / (k * a) ** 2 - sp.cos(k * a) / (k * a)
    print("== 1. exact derivation (sympy) ==")
    checks.check(
        "int n e^{-ik.x} dS = -4 pi i a^2 j1(ka) khat (so torque density -> (i/2) W k x T)",
        sp.simplify(sp.expand_complex(mom + 4 * PI * sp.I * a**2 * j1ka)) == 0,
    )
    checks.check(
        "torque density (3/(8 pi a^3)) T x n has torque T",
        sp.simplify(sp.Rational(3, 8) / (PI * a**3) * a * (4 * PI * a**2 - 4 * PI * a**2 / 3)) == 1,
        "(int n x (T x n) a dS = (8 pi a^3/3) T)",
    )


def pair_kernel(p1, p2):
    """1D convolution (p1 * p2)(t), 0 <= t <= 2a (both even, supported on [-a, a])."""
    return sp.expand(sp.integrate(p1 * p2.subs(u_, t - u_), (u_, t - a, a)))


def radial(ker: dict, kname: str, gname: str, branch: str):
    """phi or psi (two-sphere average of 1/(4 pi r) or -r/(8 pi)) on one branch."""
    K = ker[kname]
    Kp, Km = K.subs(t, s_), K.subs(t, -s_)
    gp, gm = (g.subs(t, r - s_) for g in GREEN[gname])
    val = sp.integrate(Km * gp, (s_, -2 * a, 0))
    if branch == "far":
        val += sp.integrate(Kp * gp, (s_, 0, 2 * a))
    else:
        val += sp.integrate(Kp * gp, (s_, 0, r)) + sp.integrate(Kp * gm, (s_, r, 2 * a))
    return sp.expand(val / r)


def lc(i, j, l):
    return sp.LeviCivita(i, j, l)


def tensors(ker: dict, branch: str) -> tuple[dict, dict]:
    """The radial functions and the Cartesian coupling tensors OF, UT, OT, OS, ET (sympy, of x, y, z) on one branch."""
    f = {kk + g: radial(ker, kk, g, branch) for kk in ker for g in GREEN}
    fR = {kk: v.subs(r, R) for kk, v in f.items()}
    cache = {}

    def D(name, *ix):
        """cached Cartesian derivative of a radial function (indices commute)."""
        key = (name, tuple(sorted(ix)))
        if key not in cache:
            cache[key] = sp.diff(fR[name], *[X[i] for i in key[1]]) if ix else fR[name]
        return cache[key]

    def dG(kk, A, B, *ix):
        """d_ix G_AB with G_AB = phi delta_AB + d_A d_B psi."""
        return (D(kk + "phi", *ix) if A == B else 0) + D(kk + "psi", A, B, *ix)

    OF = {
        (P, B): sum(lc(P, Q, A) * dG("sb", A, B, Q) for Q in RNG3 for A in RNG3) / (2 * eta) for P in RNG3 for B in RNG3
    }
    UT = {
        (A, D_): sum(lc(B, C, D_) * dG("sb", A, B, C) for B in RNG3 for C in RNG3) / (2 * eta)
        for A in RNG3
        for D_ in RNG3
    }
    OT = {
        (P, D_): sum(
            lc(P, Q, A) * lc(B, C, D_) * dG("bb", A, B, Q, C)
            for Q in RNG3
            for A in RNG3
            for B in RNG3
            for C in RNG3
            if lc(P, Q, A) != 0 and lc(B, C, D_) != 0
        )
        / (4 * eta)
        for P in RNG3
        for D_ in RNG3
    }
    OS = {
        (P, B, C): sum(lc(P, Q, A) * dG("bb", A, B, Q, C) for Q in RNG3 for A in RNG3) / (2 * eta)
        for P in RNG3
        for B in RNG3
        for C in RNG3
    }
    ET = {}
    for A in RNG3:
        for B in RNG3:
            for D_ in RNG3:
                t1 = sum(lc(E, C, D_) * dG("bb", B, E, A, C) for E in RNG3 for C in RNG3)
                t2 = sum(lc(E, C, D_) * dG("bb", A, E, B, C) for E in RNG3 for C in RNG3)
                ET[(A, B, D_)] = (t1 + t2) / (4 * eta)
    return f, {"OF": OF, "UT": UT, "OT": OT, "OS": OS, "ET": ET}


def on_axis(e):
    return sp.simplify(e.subs({x: 0, y: 0}).subs(z, r))


def coefficients(T: dict) -> dict:
    """Read the scalar functions off on the z axis (e = z)."""
    c = {}
    c["c"] = on_axis(-T["OF"][(1, 0)])  # Omega = c F x e: F = x -> -c y
    c["cUT"] = on_axis(-T["UT"][(1, 0)])  # U = c T x e
    c["t1"] = on_axis(T["OT"][(0, 0)])
    c["t2"] = sp.simplify(on_axis(T["OT"][(2, 2)]) - c["t1"])
    c["s"] = on_axis(T["OS"][(1, 0, 2)] + T["OS"][(1, 2, 0)])  # S = xz + zx: e x S.e = y
    c["sET"] = on_axis(2 * T["ET"][(1, 2, 0)])  # E = (s/2)[e (e x T) + (e x T) e]: T = x -> E_yz = s/2
    return {kk: sp.factor(sp.simplify(v)) for kk, v in c.items()}


def derive(t0: float) -> tuple[dict, dict]:
    """Both branches' tensors and coefficients, with the radial functions and coefficients printed."""
    ker = {"sb": pair_kernel(SHELL, BALL), "bb": pair_kernel(BALL, BALL)}
    TENS, COEF, RAD = {}, {}, {}
    for br in ("far", "near"):
        RAD[br], TENS[br] = tensors(ker, br)
        COEF[br] = coefficients(TENS[br])
    for br, label in (("far", "r > 2a"), ("near", "0 < r < 2a")):
        print(f"radial functions, {label}:")
        for kk, v in RAD[br].items():
            print(f"  {kk:6s} = {sp.factor(v)}")
        print(f"coefficients, {label}   (rho = r/a in the second column):")
        for kk, v in COEF[br].items():
            print(f"  {kk:4s} = {str(v):55s} = {sp.factor(sp.simplify(v.subs(r, rho * a)))}")
    print(f"  (derivation took {time.time() - t0:.1f} s)")
    return TENS, COEF


# ---------------------------------------------------------------------------
# 2. exact checks
# ---------------------------------------------------------------------------
def check_far_forms(checks: Checks, COEF: dict) -> None:
    """The far coefficients as expected; the coefficients the couplings share."""
    print("\n== 2. exact checks ==")
    EXPECT_FAR = {
        "c": 1 / (8 * PI * eta * r**2),
        "t1": -1 / (16 * PI * eta * r**3),
        "t2": 3 / (16 * PI * eta * r**3),
        "s": 3 / (8 * PI * eta * r**3),
    }
    for kk, v in EXPECT_FAR.items():
        checks.check(f"far {kk} = {v}  (no a^2 terms)", sp.simplify(COEF["far"][kk] - v) == 0)
    checks.check(
        "U-T and Omega-F share c(r) (far and near)", all(sp.simplify(COEF[b]["cUT"] - COEF[b]["c"]) == 0 for b in COEF)
    )
    checks.check(
        "E-T coefficient = Omega-S coefficient s (far and near)",
        all(sp.simplify(COEF[b]["sET"] - COEF[b]["s"]) == 0 for b in COEF),
    )
    checks.check("s = 2 t2 (far and near)", all(sp.simplify(COEF[b]["s"] - 2 * COEF[b]["t2"]) == 0 for b in COEF))


def curl(v):
    return sp.Matrix(
        [
            sp.diff(v[2], y) - sp.diff(v[1], z),
            sp.diff(v[0], z) - sp.diff(v[2], x),
            sp.diff(v[1], x) - sp.diff(v[0], y),
        ]
    )


def check_point_fields(checks: Checks) -> None:
    """curl/2 of the point fields (independent of the averaging machinery), and their Laplacians."""
    Xv = sp.Matrix(X)
    Fv = sp.Matrix(sp.symbols("F1:4"))
    Tv = sp.Matrix(sp.symbols("T1:4"))
    S11, S12, S13, S22, S23 = sp.symbols("S11 S12 S13 S22 S23")
    Sm = sp.Matrix([[S11, S12, S13], [S12, S22, S23], [S13, S23, -S11 - S22]])
    u_stokeslet = ((sp.eye(3) / R + Xv * Xv.T / R**3) * Fv) / (8 * PI * eta)
    u_rotlet = Tv.cross(Xv) / (8 * PI * eta * R**3)
    u_stresslet = -3 / (8 * PI * eta) * (Xv.T * Sm * Xv)[0] * Xv / R**5
    ev = Xv / R
    cases = [
        (
            "Omega = curl/2 of Stokeslet = F x e/(8 pi eta r^2)",
            curl(u_stokeslet) / 2,
            Fv.cross(ev) / (8 * PI * eta * R**2),
        ),
        (
            "Omega = curl/2 of rotlet = (3ee - I)T/(16 pi eta r^3)",
            curl(u_rotlet) / 2,
            (3 * ev * ev.T - sp.eye(3)) * Tv / (16 * PI * eta * R**3),
        ),
        (
            "Omega = curl/2 of point stresslet = 3 e x (S.e)/(8 pi eta r^3)",
            curl(u_stresslet) / 2,
            3 * ev.cross(Sm * ev) / (8 * PI * eta * R**3),
        ),
    ]
    for name, lhs, rhs in cases:
        checks.check(name, all(sp.simplify(v) == 0 for v in (lhs - rhs)))
    # finite-size (Faxen) terms vanish: the rotation fields are harmonic
    checks.check(
        "Laplacian of those Omega fields = 0 (so no a^2 corrections at either sphere)",
        all(
            sp.simplify(sp.diff(v, x, 2) + sp.diff(v, y, 2) + sp.diff(v, z, 2)) == 0 for _, lhs, _ in cases for v in lhs
        ),
    )


def check_near_forms(checks: Checks, COEF: dict) -> None:
    """The known overlap forms, the r -> 0 limits and the continuity at r = 2a."""
    # known RPY overlap forms (Wajnryb et al. 2013) for Omega-T and Omega-F
    rr = rho * a
    cn = {kk: sp.simplify(v.subs(r, rr)) for kk, v in COEF["near"].items()}
    checks.check(
        "near Omega-T = (1/(8 pi eta a^3)) [(1 - 27rho/32 + 5rho^3/64) I + (9rho/32 - 3rho^3/64) ee]",
        sp.simplify(cn["t1"] - (1 - 27 * rho / 32 + 5 * rho**3 / 64) / (8 * PI * eta * a**3)) == 0
        and sp.simplify(cn["t2"] - (9 * rho / 32 - 3 * rho**3 / 64) / (8 * PI * eta * a**3)) == 0,
    )
    checks.check(
        "near Omega-F: c = (rho/(16 pi eta a^2)) (1 - 3 rho/8)",
        sp.simplify(cn["c"] - rho * (1 - 3 * rho / 8) / (16 * PI * eta * a**2)) == 0,
    )
    print("  r -> 0 limits:")
    for kk in ("c", "t1", "t2", "s"):
        lim = sp.limit(COEF["near"][kk], r, 0)
        print(f"    {kk}(0) = {lim}")
    checks.check(
        "r -> 0: Omega-T -> I/(8 pi eta a^3) (self), Omega-F, U-T, Omega-S, E-T -> 0",
        sp.simplify(sp.limit(COEF["near"]["t1"], r, 0) - 1 / (8 * PI * eta * a**3)) == 0
        and all(sp.limit(COEF["near"][kk], r, 0) == 0 for kk in ("c", "t2", "s")),
    )
    print("  continuity at r = 2a:")
    for kk in ("c", "t1", "t2", "s"):
        fa, ne = COEF["far"][kk], COEF["near"][kk]
        jumps = [sp.simplify((ne.diff(r, m) - fa.diff(r, m)).subs(r, 2 * a)) for m in range(3)]
        checks.check(
            f"{kk}: value and 1st derivative continuous",
            jumps[0] == 0 and jumps[1] == 0,
            f"2nd-derivative jump (near - far) = {jumps[2]}",
        )


def lambdified(TENS: dict) -> dict:
    """Per branch, the tensors as NumPy functions of (x, y, z, a, eta)."""
    return {
        br: {kk: sp.lambdify((x, y, z, a, eta), sp.Array([v for v in T.values()]), "numpy") for kk, T in tb.items()}
        for br, tb in TENS.items()
    }


def check_tensors_vs_reference(checks: Checks, ref, lam: dict, rng: np.random.Generator) -> None:
    """The full Cartesian tensors at random directions against the reference module."""
    worst = 0.0
    for rr_a in (0.1, 0.7, 1.3, 1.9, 1.99, 2.0, 2.01, 2.6, 4.0, 11.0):
        d = rng.normal(size=3)
        rv = rr_a * A_NUM * d / np.linalg.norm(d)
        br = "far" if rr_a >= 2 else "near"
        vals = {kk: np.array(f(*rv, A_NUM, ETA_NUM), dtype=float) for kk, f in lam[br].items()}
        of = vals["OF"].reshape(3, 3)
        ut = vals["UT"].reshape(3, 3)
        ot = vals["OT"].reshape(3, 3)
        os3 = vals["OS"].reshape(3, 3, 3)
        et3 = vals["ET"].reshape(3, 3, 3)
        m_os = np.einsum("pbc,mbc->pm", os3, ref.BASIS)
        m_et = np.einsum("abd,mab->md", et3, ref.BASIS)
        r_of, r_ot, r_os = ref.rotation_blocks(rv, A_NUM, ETA_NUM)
        g2 = ref.grand_matrix_11(np.array([rv, np.zeros(3)]), A_NUM, ETA_NUM)  # bead 0 at rv, bead 1 at 0
        r_ut = g2[0:3, 9:12]
        r_et = -g2[12:17, 9:12]
        for mine, theirs in ((of, r_of), (ot, r_ot), (m_os, r_os), (ut, r_ut), (m_et, r_et)):
            worst = max(worst, np.max(np.abs(mine - theirs)) / np.max(np.abs(theirs)))
    checks.check(
        "sympy Cartesian tensors == reference module (rotation_blocks, grand_matrix_11)",
        worst < 1e-12,
        f"max rel. dev. {worst:.1e}",
    )


def check_reciprocity(checks: Checks, ref, lam: dict, rng: np.random.Generator) -> None:
    """Reciprocity at tensor level: UT_ij(x) = OF_ji(-x)^T ; -ET_ij(x) : S = T . OS_ji(-x) S."""
    rec = 0.0
    for br in lam:
        for _ in range(3):
            d = rng.normal(size=3)
            rv = (3.0 if br == "far" else 1.4) * A_NUM * d / np.linalg.norm(d)
            v = {kk: np.array(f(*rv, A_NUM, ETA_NUM), dtype=float) for kk, f in lam[br].items()}
            w = {kk: np.array(f(*(-rv), A_NUM, ETA_NUM), dtype=float) for kk, f in lam[br].items()}
            rec = max(rec, np.max(np.abs(v["UT"].reshape(3, 3) - w["OF"].reshape(3, 3).T)))
            # both sides contracted with the symmetric traceless basis (S, E live there)
            m_et = np.einsum("abd,mab->md", v["ET"].reshape(3, 3, 3), ref.BASIS)
            m_os = np.einsum("pbc,mbc->pm", w["OS"].reshape(3, 3, 3), ref.BASIS)
            rec = max(rec, np.max(np.abs(-m_et - m_os.T)))
    checks.check(
        "reciprocity M^UT_ij = (M^OF_ji)^T and -M^ET_ij = (M^OS_ji)^T (sympy tensors, 5-basis)",
        rec < 1e-12,
        f"max dev. {rec:.1e}",
    )


# ---------------------------------------------------------------------------
# 3. independent numerical routes
# ---------------------------------------------------------------------------
GX, GW = np.polynomial.legendre.leggauss(24)


def fourier(rr, a_=A_NUM, eta_=ETA_NUM, kmax_a=4.0e4):
    """c, t1, t2, s at distance ``rr`` as Fourier-Bessel integrals, by Gauss-Legendre panels."""
    h = np.pi / (2 * a_ + rr)
    npan = int(np.ceil(kmax_a / a_ / h))
    edges = np.arange(npan + 1) * h
    kk = (0.5 * (edges[:-1] + edges[1:])[:, None] + 0.5 * h * GX[None, :]).ravel()
    wq = np.tile(0.5 * h * GW, npan)
    W = ball_form_factor(kk * a_)
    j0a = np.sinc(kk * a_ / np.pi)
    x_ = kk * rr
    J0, J1, J2 = (spherical_jn(n, x_) for n in range(3))
    return {
        "c": np.sum(wq * kk * j0a * W * J1) / (4 * np.pi**2 * eta_),
        "t1": np.sum(wq * kk**2 * W**2 * (J0 - J1 / x_)) / (8 * np.pi**2 * eta_),
        "t2": np.sum(wq * kk**2 * W**2 * J2) / (8 * np.pi**2 * eta_),
        "s": np.sum(wq * kk**2 * W**2 * J2) / (4 * np.pi**2 * eta_),
    }


def check_fourier(checks: Checks, ref) -> None:
    """3a. the closed forms against numerical Fourier-Bessel integrals, all r."""
    print("\n== 3a. numerical Fourier-Bessel integrals (all r) ==")
    print("  c = int k j0 W j1(kr) dk/(4 pi^2 eta), t1 = int k^2 W^2 [j0 - j1/(kr)] dk/(8 pi^2 eta),")
    print("  t2 = int k^2 W^2 j2 dk/(8 pi^2 eta), s = int k^2 W^2 j2 dk/(4 pi^2 eta)")
    UNIT = {"c": 1 / (np.pi * ETA_NUM * A_NUM**2), "t1": 1 / (np.pi * ETA_NUM * A_NUM**3)}
    UNIT["t2"] = UNIT["s"] = UNIT["t1"]
    wn = wf = 0.0
    for rr_a in (0.1, 0.5, 1.0, 1.5, 1.9, 1.97, 2.0, 2.05, 2.5, 3.0, 5.0):
        num = fourier(rr_a * A_NUM)
        cref = ref._rotation_coefficients(rr_a * A_NUM, A_NUM, ETA_NUM)
        dev = max(abs(num[kk] - cref[kk]) / UNIT[kk] for kk in num)
        if rr_a < 2:
            wn = max(wn, dev)
        else:
            wf = max(wf, dev)
        print(
            f"    r/a = {rr_a:5.2f}: "
            + "  ".join(f"{kk} = {cref[kk] / UNIT[kk]: .6f}" for kk in num)
            + f"   |dev| = {dev:.1e}"
        )
    print("  (c in 1/(pi eta a^2), t1, t2, s in 1/(pi eta a^3))")
    checks.check("Fourier integrals == closed forms, r >= 2a", wf < 1e-9, f"max dev {wf:.1e}")
    checks.check("Fourier integrals == closed forms, r < 2a", wn < 1e-9, f"max dev {wn:.1e}")


def sphere_rule(nt, nphi):
    """Gauss-Legendre in cos(theta) times the trapezoid in phi: unit normals and weights summing to 4 pi."""
    ct, wt = np.polynomial.legendre.leggauss(nt)
    ph = 2 * np.pi * np.arange(nphi) / nphi
    st = np.sqrt(1 - ct**2)
    n = np.stack([np.outer(st, np.cos(ph)), np.outer(st, np.sin(ph)), np.outer(ct, np.ones(nphi))], -1).reshape(-1, 3)
    w = np.outer(wt, np.full(nphi, 2 * np.pi / nphi)).ravel()  # sums to 4 pi
    return n, w


def pair_block_quadrature(ref, rv, a_=A_NUM, eta_=ETA_NUM, nt=30, nphi=60):
    """11x11 block [U; Omega; -E]_i = B [F; T; s]_j from the raw Stokeslet."""
    n, w = sphere_rule(nt, nphi)
    dS = a_**2 * w
    # source densities per unit generalised force, shape (11, Np, 3)
    dens = np.zeros((11, len(n), 3))
    for kk in range(3):
        dens[kk, :, kk] = 1 / (4 * np.pi * a_**2)
        dens[3 + kk] = 3 / (8 * np.pi * a_**3) * np.cross(np.eye(3)[kk], n)
    for m in range(5):
        dens[6 + m] = -3 / (4 * np.pi * a_**3) * n @ ref.BASIS[m].T
    src = a_ * n  # relative to r_j
    tgt = rv + a_ * n
    out = np.zeros((11, 11))
    for c0 in range(0, len(n), 400):
        dvec = tgt[c0 : c0 + 400, None, :] - src[None, :, :]
        dist = np.linalg.norm(dvec, axis=-1)
        # u(target) for each of the 11 sources: (Nt, 11, 3)
        proj = np.einsum("tsa,ksa->tks", dvec, dens * dS[None, :, None])
        u = (
            np.einsum("ksa,ts->tka", dens * dS[None, :, None], 1 / dist)
            + np.einsum("tks,tsa,ts->tka", proj, dvec, 1 / dist**3)
        ) / (8 * np.pi * eta_)
        nn = n[c0 : c0 + 400]
        ww = dS[c0 : c0 + 400]
        out[0:3] += np.einsum("tka,t->ak", u, ww) / (4 * np.pi * a_**2)
        out[3:6] += 3 / (8 * np.pi * a_**3) * np.einsum("tka,t->ak", np.cross(nn[:, None, :], u), ww)
        Esym = 0.5 * (np.einsum("tka,tb->tkab", u, nn) + np.einsum("tkb,ta->tkab", u, nn))
        out[6:11] -= 3 / (4 * np.pi * a_**3) * np.einsum("tkab,mab,t->mk", Esym, ref.BASIS, ww)
    return out


def check_quadrature(checks: Checks, ref, rng: np.random.Generator) -> None:
    """3b. all nine 11x11 pair blocks against a brute-force double-surface quadrature of the Stokeslet (r > 2a)."""
    print("\n== 3b. brute-force double-surface quadrature of the Stokeslet (r > 2a) ==")
    labels = ["U", "Omega", "-E"]
    sl = [slice(0, 3), slice(3, 6), slice(6, 11)]
    tq = time.time()
    wq_ = np.zeros((3, 3))
    for rr_a in (2.5, 3.0, 4.0, 7.0):
        d = rng.normal(size=3)
        rv = rr_a * A_NUM * d / np.linalg.norm(d)
        bq = pair_block_quadrature(ref, rv)
        g2 = ref.grand_matrix_11(np.array([rv, np.zeros(3)]), A_NUM, ETA_NUM)
        bref = g2[np.r_[0:3, 6:9, 12:17]][:, np.r_[3:6, 9:12, 17:22]]
        for I in range(3):
            for J in range(3):
                blk = bref[sl[I], sl[J]]
                wq_[I, J] = max(wq_[I, J], np.max(np.abs(bq[sl[I], sl[J]] - blk)) / np.max(np.abs(blk)))
    print("  max relative deviation per block (rows U, Omega, -E; columns F, T, S), r/a = 2.5, 3, 4, 7:")
    for I in range(3):
        print(f"    {labels[I]:6s}" + "  ".join(f"{wq_[I, J]:.1e}" for J in range(3)))
    print(f"  ({time.time() - tq:.1f} s)")
    checks.check(
        "raw-Stokeslet double-surface quadrature == all nine 11x11 pair blocks (r > 2a)",
        wq_.max() < 1e-7,
        f"max rel. dev. {wq_.max():.1e}",
    )


# ---------------------------------------------------------------------------
# 4. the 11N grand matrix
# ---------------------------------------------------------------------------
def normalized(g, n):
    """D^-1/2 G D^-1/2 with D the self terms (so self blocks become identity)."""
    dsc = np.concatenate(
        [
            np.full(3 * n, 6 * np.pi * ETA_NUM * A_NUM),
            np.full(3 * n, 8 * np.pi * ETA_NUM * A_NUM**3),
            np.full(5 * n, 20 * np.pi * ETA_NUM * A_NUM**3 / 3),
        ]
    )
    sq = np.sqrt(dsc)
    return g * sq[:, None] * sq[None, :]


def far_rotation_at_overlap(ref, pos, g):
    """Same matrix but with the r > 2a rotational forms used unregularised at overlap."""
    g = g.copy()
    n = len(pos)
    pi = np.pi
    for i in range(n):
        for j in range(n):
            if i == j:
                continue
            rv = pos[i] - pos[j]
            rr_ = np.linalg.norm(rv)
            if rr_ >= 2 * A_NUM:
                continue
            e = rv / rr_
            xm = ref._cross_matrix(e)
            wv = np.einsum("mab,b->ma", ref.BASIS, e)
            c = 1 / (8 * pi * ETA_NUM * rr_**2)
            t1, t2, s = (
                -1 / (16 * pi * ETA_NUM * rr_**3),
                3 / (16 * pi * ETA_NUM * rr_**3),
                3 / (8 * pi * ETA_NUM * rr_**3),
            )
            F, T, S = (
                slice(3 * i, 3 * i + 3),
                slice(3 * n + 3 * i, 3 * n + 3 * i + 3),
                slice(6 * n + 5 * i, 6 * n + 5 * i + 5),
            )
            Fj, Tj, Sj = (
                slice(3 * j, 3 * j + 3),
                slice(3 * n + 3 * j, 3 * n + 3 * j + 3),
                slice(6 * n + 5 * j, 6 * n + 5 * j + 5),
            )
            g[T, Fj] = -c * xm
            g[F, Tj] = -c * xm
            g[T, Tj] = t1 * np.eye(3) + t2 * np.outer(e, e)
            g[T, Sj] = s * xm @ wv.T
            g[S, Tj] = -s * wv @ xm
    return g


def grand_matrix_stats(ref, rng: np.random.Generator, lo: float) -> dict:
    """Symmetry and smallest eigenvalues of G over random chains and clusters with pairs at r >= lo*a."""
    st = {"sym": 0.0, "g": np.inf, "far": np.inf, "meff": np.inf, "pairs": 0, "cfg": 0, "rmin": np.inf, "gmin_n": {}}
    for n in range(2, 11):
        for kind in ("chain", "cluster"):
            for _ in range(12 if lo > 1 else 6):
                pos = random_beads(rng, n, kind, lo, A_NUM)
                dist = np.linalg.norm(pos[:, None] - pos[None], axis=-1)[np.triu_indices(n, 1)]
                st["rmin"] = min(st["rmin"], dist.min() / A_NUM)
                st["pairs"] += int(np.sum(dist < 2 * A_NUM))
                st["cfg"] += 1
                g = ref.grand_matrix_11(pos, A_NUM, ETA_NUM)
                st["sym"] = max(st["sym"], np.max(np.abs(g - g.T)) / np.max(np.abs(g)))
                ev_ = np.linalg.eigvalsh(normalized(0.5 * (g + g.T), n))[0]
                st["g"] = min(st["g"], ev_)
                st["gmin_n"][n] = min(st["gmin_n"].get(n, np.inf), ev_)
                gf = far_rotation_at_overlap(ref, pos, g)
                st["far"] = min(st["far"], np.linalg.eigvalsh(normalized(0.5 * (gf + gf.T), n))[0])
                # torque-free, rigid (E = 0) effective translational mobility: Schur complement
                ia = np.r_[0 : 3 * n]
                ib = np.r_[6 * n : 11 * n]
                me = g[np.ix_(ia, ia)] - g[np.ix_(ia, ib)] @ np.linalg.solve(g[np.ix_(ib, ib)], g[np.ix_(ib, ia)])
                st["meff"] = min(st["meff"], np.linalg.eigvalsh(0.5 * (me + me.T))[0] * 6 * np.pi * ETA_NUM * A_NUM)
    return st


def check_grand_matrix(checks: Checks, ref, rng: np.random.Generator) -> None:
    """4. the 11N grand matrix is symmetric and positive definite, with overlaps down to 0.05a."""
    print("\n== 4. grand matrix [U; Omega; -E] = G [F; T; S], 11N x 11N ==")
    tp = time.time()
    for lo, label in ((1.5, "r in [1.5a, 2a]"), (0.05, "r in [0.05a, 2a]")):
        st = grand_matrix_stats(ref, rng, lo)
        print(
            f"  {label}: {st['cfg']} configurations (2..10 beads, chains + clusters), {st['pairs']} overlapping pairs, min r/a = {st['rmin']:.3f}"
        )
        print(f"    max |G - G^T|/max|G| = {st['sym']:.1e};  min eig of D^-1/2 G D^-1/2 = {st['g']:.4f}")
        print("    per N: " + ", ".join(f"{nn}: {v:.3f}" for nn, v in st["gmin_n"].items()))
        print(f"    torque-free rigid M_eff (F -> U): min eig = {st['meff']:.4f} / (6 pi eta a)")
        print(f"    (rotational blocks unregularised (far forms) at overlap: min eig = {st['far']:.3g})")
        checks.check(f"G symmetric ({label})", st["sym"] < 1e-14)
        checks.check(f"G positive definite ({label})", st["g"] > 0)
    print(f"  ({time.time() - tp:.1f} s)")


# ---------------------------------------------------------------------------
# 5. two-sphere checks
# ---------------------------------------------------------------------------
def print_two_sphere_functions(ref) -> None:
    """The rotational two-sphere functions y^b_12, x^c_12, y^c_12 in Kim & Karrila's normalisation."""
    print("\n== 5. two-sphere checks ==")
    print("  (K&K normalisation Omega_1 = y^b_12 (F_2 x e)/(4 pi eta a^2) + c_12.T_2/(8 pi eta a^3), e from 2 to 1)")
    for rr_a in (2.0, 3.0, 5.0, 10.0):
        rv = np.array([0.0, 0.0, rr_a * A_NUM])
        of, ot, os5 = ref.rotation_blocks(rv, A_NUM, ETA_NUM)
        yb = -of[1, 0] * 4 * np.pi * ETA_NUM * A_NUM**2
        xc = ot[2, 2] * 8 * np.pi * ETA_NUM * A_NUM**3
        yc = ot[0, 0] * 8 * np.pi * ETA_NUM * A_NUM**3
        print(
            f"    rho = {rr_a:4.1f}: y^b_12 rho^2 = {yb * rr_a**2:.12f} (1/2),  x^c_12 rho^3 = {xc * rr_a**3:.12f} (1),  y^c_12 rho^3 = {yc * rr_a**3:.12f} (-1/2)"
        )


def check_pushed_pair(checks: Checks, ref) -> None:
    """Sphere 2 pushed perpendicular to e, sphere 1 free: its rotation against the leading reflection."""
    print("  sphere 2 pushed by F perpendicular to e, sphere 1 free; both torque-free and rigid (FTS solve):")
    print(
        "  Omega_1 / [F x e/(8 pi eta r^2)]  (= 1/2 vorticity of the translating sphere at 1, + stresslet reflections):"
    )
    TWO = {}
    for rr_a in (2.0, 2.5, 3.0, 5.0, 10.0, 20.0):
        pos = np.array([[0.0, 0.0, rr_a * A_NUM], [0.0, 0.0, 0.0]])
        g = ref.grand_matrix_11(pos, A_NUM, ETA_NUM)
        F = np.array([0, 0, 0, 1.0, 0, 0])  # F_2 = x
        ia, it, ib = np.r_[0:6], np.r_[6:12], np.r_[12:22]
        S = -np.linalg.solve(g[np.ix_(ib, ib)], g[np.ix_(ib, ia)] @ F)  # -E = 0
        Om = g[np.ix_(it, ia)] @ F + g[np.ix_(it, ib)] @ S
        lead = 1 / (8 * np.pi * ETA_NUM * (rr_a * A_NUM) ** 2)
        ratio = -Om[1] / lead  # F x e = x x z = -y
        print(
            f"    rho = {rr_a:5.1f}: ratio = {ratio:.12f}   (ratio - 1) rho^8 = {(ratio - 1) * rr_a**8:9.4f}"
            f"   |Omega_1 x, z| = {max(abs(Om[0]), abs(Om[2])):.0e}"
        )
        TWO[rr_a] = ratio
    print("  leading correction from the reflection S_1 -> S_2 -> Omega_1 (far forms):")
    print("    S_1 = -(4/3)(a^5/r^4)(F e + e F), S_2 = (10/3)(a^8/r^7)(1 - 16/(5 rho^2))(F e + e F)")
    print("    => ratio = 1 - 10 rho^-8 + 32 rho^-10 + ...")
    dev2 = max(abs((TWO[p_] - 1) * p_**8 - (-10 + 32 / p_**2)) for p_ in (10.0, 20.0))
    checks.check(
        "two-sphere: Omega_1 = F x e/(8 pi eta r^2) (1 - 10 rho^-8 + 32 rho^-10 + ...)",
        dev2 < 2e-3,
        f"max |(ratio-1) rho^8 - (-10 + 32/rho^2)| at rho = 10, 20: {dev2:.1e}",
    )


def main() -> int:
    """Run every derivation and check in turn; 1 if any check failed."""
    T0 = time.time()
    ref = load_fts_pair()
    checks = Checks()
    check_torque_density(checks)
    TENS, COEF = derive(T0)
    check_far_forms(checks, COEF)
    check_point_fields(checks)
    check_near_forms(checks, COEF)
    rng = np.random.default_rng(7)
    lam = lambdified(TENS)
    check_tensors_vs_reference(checks, ref, lam, rng)
    check_reciprocity(checks, ref, lam, rng)
    check_fourier(checks, ref)
    check_quadrature(checks, ref, rng)
    check_grand_matrix(checks, ref, rng)
    print_two_sphere_functions(ref)
    check_pushed_pair(checks, ref)
    print(f"\n{checks.summary()}   ({time.time() - T0:.1f} s)")
    return checks.exit_code()


if __name__ == "__main__":
    raise SystemExit(main())
