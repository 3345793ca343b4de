"""Plain vectorised NumPy reference for the bead velocities (docs/model.md §3, docs/derivations/fts-couplings.md).

Written independently of the numba kernels in ``fibersim/``, from the formulas
of the documents, to check them (``tests/test_reference_kernels.py``) and to
time them against (``benchmarks/run_all.py``). Every quantity is built for all
bead pairs at once by broadcasting over arrays of shape (N, N, ...); there is
no Python loop over beads. Reduced units of model.md §1: a = 1/2, η = 1/π.

Contents
--------
* ``rpy_free``: Rotne–Prager–Yamakawa tensor with the overlap form for r < 2a
  (Zuk et al. 2014).
* ``blake_correction``: the single-wall (z = 0) correction, obtained here as
  the Faxén-corrected Blake image system
  ``ΔM = (1/8πη) (1 + a²∇x²/6)(1 + a²∇y²/6) W`` with
  ``W = -S(R) + 2h² D(R)·P - 2h T(R)·P``, ``R = x - y*`` (image of the
  source y at height h), ``P = diag(1, 1, -1)``, ``S`` the Stokeslet,
  ``D_ij = ∂_j(R_i/R³)`` the source doublet and ``T_ij = ∂_j S_i3`` the
  Stokeslet doublet. Carrying out the Laplacians (∇x² = ∇R² at fixed h;
  ∇y² = ∇R² + 2∂_R3 ∂_h + ∂_h²; ∇²S = 2D, ∇²D = 0, ∇²T = 2∂_3 D) gives the
  closed form used here:
  ``8πη ΔM = -S + 2h² D P - 2h T P - (2a²/3) D + (2a²/3)(D - ∂_3T) P - (2a⁴/9) ∂_3²D P``.
  The same expression with x = y is the self correction (the image is never
  at zero distance); the tests check it against model.md's series.
* ``two_wall_mobility``: superposition of the bottom wall and the top wall
  mirrored by ``z → h - z`` (model.md "Walls").
* ``stresslet_couplings``: M^US, M^EF, M^ES of docs/derivations/fts-couplings.md, assembled as
  Cartesian tensors and projected on the orthonormal 5-basis; for r < 2a either
  the consistent overlap forms (docs/derivations/fts_overlap.md, ``overlap="consistent"``)
  or the continuation from contact used by ``fibersim/hydro/stresslets.py`` today
  (``overlap="contact"``: even M^ES coefficients held at contact, odd M^US
  and M^EF ones scaled by r/2a).
* ``velocity``: ``U = v0 + (a²/6)∇²v0 + M^UF F (+ M^US S)`` with the stresslets
  from the coupled solve ``E∞ + M^EF F + M^ES S = 0`` (a dense LU solve here,
  not a Cholesky factorisation as in the kernels).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

A = 0.5
ETA = 1.0 / np.pi
MU0 = 1.0 / (6.0 * np.pi * ETA * A)
ES_SELF = -3.0 / (20.0 * np.pi * ETA * A**3)
EYE3 = np.eye(3)
Z3 = np.array([0.0, 0.0, 1.0])
MIRROR = np.array([1.0, 1.0, -1.0])


def _fts_pair():
    """The tests' plain-NumPy FTS pair reference (tests/references/fts_pair.py), loaded by path."""
    spec = importlib.util.spec_from_file_location("fts_pair", ROOT / "tests" / "references" / "fts_pair.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


#: orthonormal basis of symmetric traceless tensors (5, 3, 3), as in docs/derivations/fts-couplings.md (read-only)
BASIS = _fts_pair().BASIS


def _assemble(blocks: np.ndarray) -> np.ndarray:
    """(N, N, p, q) pair blocks → dense (N p, N q) matrix."""
    n, _, p, q = blocks.shape
    return blocks.transpose(0, 2, 1, 3).reshape(n * p, n * q)


def _separations(pos: np.ndarray) -> tuple:
    """r_ij = r_i - r_j (N, N, 3), |r_ij| (N, N) with 1 on the diagonal, unit vectors (0 on the diagonal)."""
    d = pos[:, None, :] - pos[None, :, :]
    r = np.sqrt(np.einsum("ija,ija->ij", d, d))
    np.fill_diagonal(r, 1.0)
    e = d / r[..., None]
    return d, r, e


# ---------------------------------------------------------------- RPY, free space
def rpy_free(pos: np.ndarray) -> np.ndarray:
    """Free-space RPY mobility (3N, 3N) with the overlap regularisation for r < 2a."""
    n = pos.shape[0]
    _, r, e = _separations(pos)
    eps = A * A / (r * r)
    far1 = (1.0 + 2.0 * eps / 3.0) / (8.0 * np.pi * ETA * r)
    far2 = (1.0 - 2.0 * eps) / (8.0 * np.pi * ETA * r)
    near1 = MU0 * (1.0 - 9.0 * r / (32.0 * A))
    near2 = MU0 * 3.0 * r / (32.0 * A)
    far = r >= 2.0 * A
    c1 = np.where(far, far1, near1)
    c2 = np.where(far, far2, near2)
    idx = np.arange(n)
    c1[idx, idx] = MU0
    c2[idx, idx] = 0.0
    blocks = c1[..., None, None] * EYE3 + c2[..., None, None] * e[..., :, None] * e[..., None, :]
    return _assemble(blocks)


# ---------------------------------------------------------------- Blake images
def blake_correction(pos: np.ndarray) -> np.ndarray:
    """Correction (3N, 3N) to the mobility from one no-slip wall at z = 0 (Faxén-corrected Blake images)."""
    x = pos[:, None, :]  # receiver i
    y = pos[None, :, :]  # source j
    big_r = x - y * MIRROR  # x - y*, y* = (y1, y2, -y3)
    h = np.broadcast_to(pos[None, :, 2], big_r.shape[:2])[..., None, None]
    rr = np.sqrt(np.einsum("ija,ija->ij", big_r, big_r))[..., None, None]
    ri = big_r[..., :, None]  # R_i (row index)
    rj = big_r[..., None, :]  # R_j (column index)
    r3 = big_r[..., 2][..., None, None]
    d_i3 = Z3[:, None]  # δ_i3 as a column
    d_3j = Z3[None, :]  # δ_3j as a row
    ij = EYE3
    stokes = ij / rr + ri * rj / rr**3
    dbl = ij / rr**3 - 3.0 * ri * rj / rr**5  # D_ij = ∂_j (R_i / R³)
    tsd = (ij * r3 + d_3j * ri - d_i3 * rj) / rr**3 - 3.0 * ri * rj * r3 / rr**5  # T_ij = ∂_j S_i3
    d3_tsd = (  # ∂_3 T_ij
        ij * (1.0 / rr**3 - 3.0 * r3**2 / rr**5)
        - 6.0 * d_3j * ri * r3 / rr**5
        - 3.0 * ri * rj / rr**5
        + 15.0 * ri * rj * r3**2 / rr**7
    )
    d33_dbl = (  # ∂_3² D_ij
        ij * (-3.0 / rr**5 + 15.0 * r3**2 / rr**7)
        - 6.0 * d_i3 * d_3j / rr**5
        + 30.0 * (d_i3 * rj + d_3j * ri) * r3 / rr**7
        + 15.0 * ri * rj / rr**7
        - 105.0 * ri * rj * r3**2 / rr**9
    )
    a2 = A * A
    w = (
        -stokes
        + (2.0 * h * h * dbl - 2.0 * h * tsd + 2.0 * a2 / 3.0 * (dbl - d3_tsd) - 2.0 * a2 * a2 / 9.0 * d33_dbl) * MIRROR
        - 2.0 * a2 / 3.0 * dbl
    )
    return _assemble(w / (8.0 * np.pi * ETA))


def two_wall_mobility(pos: np.ndarray, h: float) -> np.ndarray:
    """RPY mobility (3N, 3N) between walls at z = 0 and z = h: M_free + ΔM(bottom) + ΔM(top, mirrored)."""
    n = pos.shape[0]
    mirrored = pos * MIRROR + np.array([0.0, 0.0, h])
    flip = np.tile(MIRROR, n)
    top = flip[:, None] * blake_correction(mirrored) * flip[None, :]
    return rpy_free(pos) + blake_correction(pos) + top


# ---------------------------------------------------------------- stresslet couplings
def _coupling_coefficients(r: np.ndarray, overlap: str) -> dict:
    """The scalar functions c1, c2 (M^US), g1..g3 (M^EF), d1..d4 (M^ES) at distances r (any shape)."""
    eps = A * A / (r * r)
    k2 = 1.0 / (8.0 * np.pi * ETA * r * r)
    k3 = 3.0 / (8.0 * np.pi * ETA * r**3)
    far = {
        "c1": -3.0 * k2 * (1.0 - 8.0 * eps / 3.0),
        "c2": -3.0 * k2 * (16.0 * eps / 15.0),
        "g1": -k2 * (3.0 - 8.0 * eps),
        "g2": -k2 * (8.0 * eps / 5.0),
        "g3": k2 * (1.0 - 8.0 * eps / 5.0),
        "d1": k3 * (5.0 - 14.0 * eps),
        "d2": -k3 * (1.0 - 4.0 * eps),
        "d3": -k3 * (4.0 * eps / 5.0),
        "d4": -k3 * (1.0 - 2.0 * eps),
    }
    if overlap == "consistent":  # docs/derivations/fts_overlap.md, 0 < r < 2a
        rho = r / A
        q2 = 1.0 / (np.pi * ETA * A * A)
        q3 = 1.0 / (np.pi * ETA * A**3)
        near = {
            "c1": -q2 * rho * rho / 128.0,
            "c2": -q2 * rho * (12.0 - 5.0 * rho) / 160.0,
            "g1": -q2 * rho * rho / 128.0,
            "g2": -q2 * rho * (12.0 - 5.0 * rho) / 320.0,
            "g3": q2 * rho * (16.0 - 5.0 * rho) / 640.0,
            "d1": 3.0 * q3 * rho * (8.0 + rho * rho) / 1024.0,
            "d2": 3.0 * q3 * rho * (4.0 - rho * rho) / 512.0,
            "d3": -3.0 * q3 * (128.0 - 80.0 * rho + 5.0 * rho**3) / 2560.0,
            "d4": -3.0 * q3 * rho * (8.0 - rho * rho) / 1024.0,
        }
    elif overlap == "contact":  # fibersim/hydro/stresslets.py as of commit 59385b1
        contact = _coupling_coefficients(np.full_like(r, 2.0 * A), "consistent")
        s = r / (2.0 * A)
        near = {k: v * s if k[0] in "cg" else v for k, v in contact.items()}
    else:
        raise ValueError(f"overlap must be 'consistent' or 'contact', not {overlap!r}")
    inside = r < 2.0 * A
    return {k: np.where(inside, near[k], far[k]) for k in far}


def stresslet_couplings(pos: np.ndarray, overlap: str = "consistent") -> tuple:
    """Free-space M^US (3N, 5N), M^EF (5N, 3N) and M^ES (5N, 5N) in the 5-basis, self terms included."""
    n = pos.shape[0]
    _, r, e = _separations(pos)
    c = _coupling_coefficients(r, overlap)
    off = 1.0 - np.eye(n)
    c = {k: v * off for k, v in c.items()}  # no pair term on the diagonal (e = 0 there anyway)
    cc = {k: v[..., None, None, None] for k, v in c.items()}
    ea = e[..., :, None, None]
    eb = e[..., None, :, None]
    ec = e[..., None, None, :]
    i3 = EYE3
    # U_a = T_abc S_bc:  c1 (e·S·e) e + c2 S·e
    t_us = cc["c1"] * ea * eb * ec + cc["c2"] * i3[:, :, None] * ec
    # E_ab = K_abc F_c:  g1 (e·F) ee + g2 (F e + e F) + g3 (e·F) I
    k_ef = (
        cc["g1"] * ea * eb * ec
        + cc["g2"] * (i3[:, None, :] * eb + ea * i3[None, :, :])
        + cc["g3"] * i3[:, :, None] * ec
    )
    mus = np.einsum("ijabc,mbc->ijam", t_us, BASIS)
    mef = np.einsum("mab,ijabc->ijmc", BASIS, k_ef)
    # E_ab = L_abcd S_cd: d1 (e·S·e) ee + d2 (S·e e + e e·S) + d3 S + d4 (e·S·e) I
    d = {k: v[..., None, None, None, None] for k, v in c.items()}
    e4a = e[..., :, None, None, None]
    e4b = e[..., None, :, None, None]
    e4c = e[..., None, None, :, None]
    e4d = e[..., None, None, None, :]
    dac = i3[:, None, :, None]
    dbd = i3[None, :, None, :]
    dab = i3[:, :, None, None]
    l_es = (
        d["d1"] * e4a * e4b * e4c * e4d
        + d["d2"] * (dac * e4d * e4b + e4a * e4c * dbd)
        + d["d3"] * dac * dbd
        + d["d4"] * dab * e4c * e4d
    )
    mes = np.einsum("mab,ijabcd,ncd->ijmn", BASIS, l_es, BASIS)
    idx = np.arange(n)
    mes[idx, idx] = ES_SELF * np.eye(5)
    return _assemble(mus), _assemble(mef), _assemble(mes)


# ---------------------------------------------------------------- ambient flow
def ambient(pos: np.ndarray, flow: np.ndarray) -> tuple:
    """v0 at the beads (N, 3), the Faxén term (3,), and E∞ at the beads in the 5-basis (N, 5)."""
    c0, c1, c2 = flow
    z = pos[:, 2]
    v0 = np.zeros_like(pos)
    v0[:, 0] = c0 + c1 * z + c2 * z * z
    faxen = A * A / 6.0 * np.array([2.0 * c2, 0.0, 0.0])
    gdot = c1 + 2.0 * c2 * z
    strain = 0.5 * gdot[:, None, None] * (np.outer([1.0, 0, 0], [0, 0, 1.0]) + np.outer([0, 0, 1.0], [1.0, 0, 0]))
    return v0, faxen, np.einsum("mab,iab->im", BASIS, strain)


def velocity(
    pos: np.ndarray,
    force: np.ndarray,
    level: int,
    walls: bool,
    h: float,
    flow: np.ndarray,
    overlap: str = "consistent",
) -> np.ndarray:
    """Bead velocities (N, 3) at hydrodynamic level 0 (none), 1 (rpy) or 2 (fts)."""
    pos = np.asarray(pos, dtype=float)
    force = np.asarray(force, dtype=float)
    n = pos.shape[0]
    v0, faxen, e_inf = ambient(pos, flow)
    if level == 0:
        return v0 + MU0 * force
    m = two_wall_mobility(pos, h) if walls else rpy_free(pos)
    u = v0 + faxen + (m @ force.reshape(3 * n)).reshape(n, 3)
    if level == 2:
        mus, mef, mes = stresslet_couplings(pos, overlap)
        s = np.linalg.solve(mes, -(e_inf.reshape(5 * n) + mef @ force.reshape(3 * n)))
        u = u + (mus @ s).reshape(n, 3)
    return u


def effective_mobility(pos: np.ndarray, level: int, walls: bool, h: float, overlap: str = "consistent") -> np.ndarray:
    """The mobility (3N, 3N) of ``U = U_amb + M F`` with the stresslets eliminated."""
    if level == 0:
        return MU0 * np.eye(3 * pos.shape[0])
    m = two_wall_mobility(pos, h) if walls else rpy_free(pos)
    if level == 2:
        mus, mef, mes = stresslet_couplings(pos, overlap)
        m = m - mus @ np.linalg.solve(mes, mef)
    return m
