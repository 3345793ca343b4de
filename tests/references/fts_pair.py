"""Plain-NumPy reference for the RPY-level FTS pair couplings of equal spheres.

This module is a slow, readable reference used by the tests to check the fast
(numba) hydrodynamic kernels. It is not used by the simulations themselves.

Conventions (those of ``docs/derivations/fts_overlap.md`` and the reference sheet
``fts-couplings.md``): two spheres of radius ``a`` in fluid of viscosity
``eta``, ``r_vec = r_i - r_j``, ``r = |r_vec|``, ``e = r_vec / r``.
``S`` is the stresslet of a bead, ``E`` the (Faxen-averaged) rate of strain;
both are symmetric and traceless and are stored as 5 components on the
orthonormal basis ``BASIS`` (``S = sum_m s_m BASIS[m]``, ``s_m = S : BASIS[m]``):

    B1 = (xx - yy)/sqrt2, B2 = (2zz - xx - yy)/sqrt6, B3 = (xy + yx)/sqrt2,
    B4 = (xz + zx)/sqrt2, B5 = (yz + zy)/sqrt2.

The pair couplings (i != j) are

    U_i = M_UF F_j + M_US S_j,        E_i = M_EF F_j + M_ES S_j,

with, for the scalar coefficient functions returned by ``pair_coefficients``,

    M_UF F = f1 F + f2 (e.F) e
    M_US S = c1 (e.S.e) e + c2 S.e
    M_EF F = g1 (e.F) e e + g2 (F e + e F) + g3 (e.F) I
    M_ES S = d1 (e.S.e) e e + d2 (S.e e + e e.S) + d3 S + d4 (e.S.e) I

For ``r >= 2a`` these are the far-field (Faxen-corrected) RPY-level forms;
for ``0 < r < 2a`` they are the overlap forms obtained by averaging the Stokes
Green's function over the two sphere surfaces (see docs/derivations/fts_overlap.md and
scripts/derive_fts_overlap.py, which derives and checks them). Both branches
and their first derivatives are continuous at ``r = 2a``.

Self blocks: ``M_UF_ii = I/(6 pi eta a)``, ``M_ES_ii = -(3/(20 pi eta a^3)) I_5``,
``M_US_ii = M_EF_ii = 0``. The symmetric grand matrix is

    [U; -E] = [[M_UF, M_US], [-M_EF, -M_ES]] [F; S].
"""

import numpy as np

__all__ = [
    "BASIS",
    "pair_coefficients",
    "pair_blocks",
    "self_blocks",
    "grand_matrix",
    "to_basis",
    "from_basis",
    "rotation_blocks",
    "grand_matrix_11",
]


def _make_basis():
    s2 = np.sqrt(2.0)
    s6 = np.sqrt(6.0)
    b = np.zeros((5, 3, 3))
    b[0, 0, 0], b[0, 1, 1] = 1.0 / s2, -1.0 / s2
    b[1, 0, 0], b[1, 1, 1], b[1, 2, 2] = -1.0 / s6, -1.0 / s6, 2.0 / s6
    b[2, 0, 1] = b[2, 1, 0] = 1.0 / s2
    b[3, 0, 2] = b[3, 2, 0] = 1.0 / s2
    b[4, 1, 2] = b[4, 2, 1] = 1.0 / s2
    b.setflags(write=False)
    return b


#: The orthonormal basis of symmetric traceless 3x3 tensors, shape (5, 3, 3).
BASIS = _make_basis()


def to_basis(T):
    """5 components ``T : BASIS[m]`` of a symmetric traceless 3x3 tensor."""
    return np.einsum("mab,ab->m", BASIS, np.asarray(T, dtype=float))


def from_basis(v):
    """Symmetric traceless 3x3 tensor ``sum_m v_m BASIS[m]``."""
    return np.einsum("m,mab->ab", np.asarray(v, dtype=float), BASIS)


def pair_coefficients(r, a, eta):
    """Scalar coefficient functions of the pair couplings at distance ``r > 0``.

    Returns a dict with keys f1, f2 (M_UF), c1, c2 (M_US), g1, g2, g3 (M_EF)
    and d1, d2, d3, d4 (M_ES); see the module docstring for the tensor forms.
    """
    r = float(r)
    if not r > 0.0:
        raise ValueError("pair couplings need r > 0 (r = 0 is the self term)")
    pi = np.pi
    if r >= 2.0 * a:
        eps = a * a / (r * r)
        k1 = 1.0 / (8.0 * pi * eta * r)
        k2 = 1.0 / (8.0 * pi * eta * r * r)
        k3 = 3.0 / (8.0 * pi * eta * r**3)
        return {
            "f1": k1 * (1.0 + 2.0 * eps / 3.0),
            "f2": k1 * (1.0 - 2.0 * eps),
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
    rho = r / a
    mu = 1.0 / (6.0 * pi * eta * a)
    q2 = 1.0 / (pi * eta * a * a)
    q3 = 1.0 / (pi * eta * a**3)
    return {
        "f1": mu * (1.0 - 9.0 * rho / 32.0),
        "f2": mu * (3.0 * rho / 32.0),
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


def pair_blocks(r_vec, a, eta):
    """Pair coupling blocks for ``r_vec = r_i - r_j`` (``|r_vec| > 0``).

    Returns ``(M_UF, M_US, M_EF, M_ES)`` of shapes (3,3), (3,5), (5,3), (5,5)
    in the basis ``BASIS``: ``U_i = M_UF @ F_j + M_US @ s_j`` and
    ``e_i = M_EF @ F_j + M_ES @ s_j`` with ``s``, ``e`` the 5-component
    stresslet and rate of strain.
    """
    r_vec = np.asarray(r_vec, dtype=float).reshape(3)
    r = float(np.sqrt(r_vec @ r_vec))
    return _blocks_from_coefficients(r_vec / r, pair_coefficients(r, a, eta))


def _blocks_from_coefficients(e, c):
    """The four blocks for unit vector ``e`` and coefficient dict ``c``."""
    eye = np.eye(3)
    ee = np.outer(e, e)
    v = np.einsum("a,mab,b->m", e, BASIS, e)  # e.B_m.e
    w = np.einsum("mab,b->ma", BASIS, e)  # B_m.e, shape (5, 3)

    m_uf = c["f1"] * eye + c["f2"] * ee
    # column m: velocity due to S = B_m
    m_us = c["c1"] * np.outer(e, v) + c["c2"] * w.T
    # row m: B_m : E(F = unit vector k)
    m_ef = np.empty((5, 3))
    for k in range(3):
        E = (c["g1"] * e[k]) * ee + c["g2"] * (np.outer(eye[k], e) + np.outer(e, eye[k])) + (c["g3"] * e[k]) * eye
        m_ef[:, k] = np.einsum("mab,ab->m", BASIS, E)
    # [m, n]: B_m : E(S = B_n)
    m_es = np.empty((5, 5))
    for n in range(5):
        S = BASIS[n]
        Se = S @ e
        E = (c["d1"] * v[n]) * ee + c["d2"] * (np.outer(Se, e) + np.outer(e, Se)) + c["d3"] * S + (c["d4"] * v[n]) * eye
        m_es[:, n] = np.einsum("mab,ab->m", BASIS, E)
    return m_uf, m_us, m_ef, m_es


def self_blocks(a, eta):
    """Self blocks ``(M_UF_ii, M_US_ii, M_EF_ii, M_ES_ii)``."""
    return (
        np.eye(3) / (6.0 * np.pi * eta * a),
        np.zeros((3, 5)),
        np.zeros((5, 3)),
        -3.0 / (20.0 * np.pi * eta * a**3) * np.eye(5),
    )


def grand_matrix(positions, a, eta):
    """Free-space grand matrix ``[[M_UF, M_US], [-M_EF, -M_ES]]``.

    ``positions`` has shape (N, 3); coincident beads are not allowed. The
    result has shape (8N, 8N), ordered ``[F_1..F_N (3N); s_1..s_N (5N)]``.
    Returns the four assembled blocks as well:
    ``G, (M_UF, M_US, M_EF, M_ES)`` of shapes (3N,3N), (3N,5N), (5N,3N), (5N,5N).
    """
    x = np.asarray(positions, dtype=float).reshape(-1, 3)
    n = len(x)
    uf = np.zeros((3 * n, 3 * n))
    us = np.zeros((3 * n, 5 * n))
    ef = np.zeros((5 * n, 3 * n))
    es = np.zeros((5 * n, 5 * n))
    s_uf, _, _, s_es = self_blocks(a, eta)
    for i in range(n):
        uf[3 * i : 3 * i + 3, 3 * i : 3 * i + 3] = s_uf
        es[5 * i : 5 * i + 5, 5 * i : 5 * i + 5] = s_es
        for j in range(n):
            if i == j:
                continue
            b_uf, b_us, b_ef, b_es = pair_blocks(x[i] - x[j], a, eta)
            uf[3 * i : 3 * i + 3, 3 * j : 3 * j + 3] = b_uf
            us[3 * i : 3 * i + 3, 5 * j : 5 * j + 5] = b_us
            ef[5 * i : 5 * i + 5, 3 * j : 3 * j + 3] = b_ef
            es[5 * i : 5 * i + 5, 5 * j : 5 * j + 5] = b_es
    g = np.block([[uf, us], [-ef, -es]])
    return g, (uf, us, ef, es)


# ---------------------------------------------------------------------------
# rotational couplings (torque T, angular velocity Omega); docs/derivations/rotation_couplings.md
# ---------------------------------------------------------------------------


def _rotation_coefficients(r, a, eta):
    """Scalar functions of the rotational pair couplings at distance ``r > 0``.

    ``c`` (Omega-F and U-T), ``t1, t2`` (Omega-T) and ``s`` (Omega-S and E-T):

        Omega_i = c F_j x e,              U_i = c T_j x e,
        Omega_i = t1 T_j + t2 (e.T_j) e,
        Omega_i = s e x (S_j.e),          E_i = (s/2) [e (e x T_j) + (e x T_j) e].
    """
    r = float(r)
    if not r > 0.0:
        raise ValueError("pair couplings need r > 0 (r = 0 is the self term)")
    pi = np.pi
    if r >= 2.0 * a:
        return {
            "c": 1.0 / (8.0 * pi * eta * r * r),
            "t1": -1.0 / (16.0 * pi * eta * r**3),
            "t2": 3.0 / (16.0 * pi * eta * r**3),
            "s": 3.0 / (8.0 * pi * eta * r**3),
        }
    rho = r / a
    q3 = 1.0 / (8.0 * pi * eta * a**3)
    return {
        "c": rho * (8.0 - 3.0 * rho) / (128.0 * pi * eta * a * a),
        "t1": q3 * (1.0 - 27.0 * rho / 32.0 + 5.0 * rho**3 / 64.0),
        "t2": q3 * (9.0 * rho / 32.0 - 3.0 * rho**3 / 64.0),
        "s": 3.0 * rho * (6.0 - rho * rho) / (256.0 * pi * eta * a**3),
    }


def _cross_matrix(e):
    """X with X @ v = e x v."""
    return np.array([[0.0, -e[2], e[1]], [e[2], 0.0, -e[0]], [-e[1], e[0], 0.0]])


def rotation_blocks(r_vec, a, eta):
    """Rotational pair blocks for ``r_vec = r_i - r_j`` (``|r_vec| > 0``).

    Returns ``(M_OF, M_OT, M_OS)`` of shapes (3,3), (3,3), (3,5):
    ``Omega_i = M_OF @ F_j + M_OT @ T_j + M_OS @ s_j`` (``s`` the 5-component
    stresslet on ``BASIS``). For r >= 2a:
    ``Omega_i = F_j x e / (8 pi eta r^2) + (3 e e - I) T_j / (16 pi eta r^3)
    + 3 e x (S_j.e) / (8 pi eta r^3)``; for r < 2a the overlap forms of
    docs/derivations/rotation_couplings.md. The reciprocal blocks are
    ``M_UT_ij = M_OF_ji^T`` (= ``M_OF_ij``) and ``M_ET_ij = -M_OS_ji^T``.
    """
    r_vec = np.asarray(r_vec, dtype=float).reshape(3)
    r = float(np.sqrt(r_vec @ r_vec))
    e = r_vec / r
    c = _rotation_coefficients(r, a, eta)
    x = _cross_matrix(e)
    w = np.einsum("mab,b->ma", BASIS, e)  # B_m.e, shape (5, 3)
    m_of = -c["c"] * x  # c F x e = -c e x F
    m_ot = c["t1"] * np.eye(3) + c["t2"] * np.outer(e, e)
    m_os = c["s"] * (x @ w.T)  # column m: s e x (B_m.e)
    return m_of, m_ot, m_os


def _torque_blocks(r_vec, a, eta):
    """``(M_UT, M_ET)`` (3x3, 5x3) computed directly from the tensor forms
    ``U_i = c T_j x e`` and ``E_i = (s/2)[e (e x T_j) + (e x T_j) e]``."""
    r_vec = np.asarray(r_vec, dtype=float).reshape(3)
    r = float(np.sqrt(r_vec @ r_vec))
    e = r_vec / r
    c = _rotation_coefficients(r, a, eta)
    m_ut = np.empty((3, 3))
    m_et = np.empty((5, 3))
    for k in range(3):
        tk = np.eye(3)[k]
        m_ut[:, k] = c["c"] * np.cross(tk, e)
        ext = np.cross(e, tk)
        E = 0.5 * c["s"] * (np.outer(e, ext) + np.outer(ext, e))
        m_et[:, k] = np.einsum("mab,ab->m", BASIS, E)
    return m_ut, m_et


def grand_matrix_11(positions, a, eta):
    """Free-space FTS grand matrix, shape (11N, 11N), ordered [F; T; s]:

        [U; Omega; -E] = [[M_UF, M_UT, M_US], [M_OF, M_OT, M_OS],
                          [-M_EF, -M_ET, -M_ES]] [F; T; s]

    (F, T, s each stacked over beads: 3N, 3N, 5N). Self blocks: I/(6 pi eta a),
    I/(8 pi eta a^3), +3/(20 pi eta a^3) I_5 (for -M_ES), cross self blocks 0.
    Every block is computed from its own tensor form (the torque columns are not
    obtained by transposition), so symmetry of the result is a check.
    """
    x = np.asarray(positions, dtype=float).reshape(-1, 3)
    n = len(x)
    _, (uf, us, ef, es) = grand_matrix(x, a, eta)
    ut = np.zeros((3 * n, 3 * n))
    et = np.zeros((5 * n, 3 * n))
    of = np.zeros((3 * n, 3 * n))
    ot = np.zeros((3 * n, 3 * n))
    os_ = np.zeros((3 * n, 5 * n))
    for i in range(n):
        ot[3 * i : 3 * i + 3, 3 * i : 3 * i + 3] = np.eye(3) / (8.0 * np.pi * eta * a**3)
        for j in range(n):
            if i == j:
                continue
            b_of, b_ot, b_os = rotation_blocks(x[i] - x[j], a, eta)
            b_ut, b_et = _torque_blocks(x[i] - x[j], a, eta)
            of[3 * i : 3 * i + 3, 3 * j : 3 * j + 3] = b_of
            ot[3 * i : 3 * i + 3, 3 * j : 3 * j + 3] = b_ot
            os_[3 * i : 3 * i + 3, 5 * j : 5 * j + 5] = b_os
            ut[3 * i : 3 * i + 3, 3 * j : 3 * j + 3] = b_ut
            et[5 * i : 5 * i + 5, 3 * j : 3 * j + 3] = b_et
    return np.block([[uf, ut, us], [of, ot, os_], [-ef, -et, -es]])
