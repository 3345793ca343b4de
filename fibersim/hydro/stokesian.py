"""Near-field level ``sd``: Stokesian dynamics of force-given, torque-free, rigid beads
(model.md §3, the ``sd`` row).

Following Durlofsky, Brady & Bossis (1987), the resistance matrix is

    R_SD = R∞ + Σ_pairs w(ξ) (R_2B,exact − R_2B,∞) + Σ_beads R_wall,lub(z_i)

* ``R∞ = J G⁻¹ J`` is the inverse of the far-field grand mobility ``G`` of all
  beads (RPY level, force–torque–stresslet, with the monopole wall images of
  the ``fts`` level), ``[U − u∞; Ω − ω∞; E∞] = G [F; T; S]``, rewritten in
  Jeffrey–Onishi's sign convention by ``J`` (strain components negated);
* ``R_2B,exact`` the exact two-sphere resistance (`fibersim.hydro.pair_lubrication`) and
  ``R_2B,∞`` the inverse of the same pair's free-space far-field grand
  mobility (from its 22 scalar functions of r, `fibersim.hydro.pair_far_field`),
  switched off smoothly with the gap ``ξ = r/a − 2``;
* ``R_wall,lub`` the sphere–wall near-field correction on the translational
  block (Brenner / Goldman–Cox–Brenner minus what the far field gives a lone
  bead there, `wall_lubrication`).

With walls, every block of G carries both walls' images (`fibersim.hydro.wall_images`:
the monopole's of `fibersim.hydro.rpy` and those of the torque, rotation, stresslet
and strain couplings), so far from contact this level is the far-field FTS
level with all wall images; `fts` has the monopole's only.

With per-bead unknowns ``V = (U − u∞, Ω − ω∞)`` and ``R_SD [V; −E∞] = [F; 0; −S]``,
the beads move with ``V = R_VV⁻¹ ([F; 0] + R_VE E∞)``: the bead mobility is the
translational block of ``R_VV⁻¹`` (`sd_mobility_from_resistance`). The kernels the
integrator calls solve the same problem without forming ``G⁻¹``: one linear solve
for velocities (`sd_velocity`, the stage evaluations), one LU with 3N + 1
right-hand sides for the mobility (`sd_mobility_and_ambient`, the Jacobian). Far
apart (every pair beyond the cut-off, beads away from the walls) and without walls
this is exactly the ``fts`` level.

Ordering inside this module is bead-major: bead i owns rows 11 i … 11 i + 10 =
(U 3, Ω 3, E 5), the strain in the 5-basis of `fibersim.hydro.stresslets`.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..flow import bead_ambient_strain, bead_free_stream
from ..units import BEAD_RADIUS, MU0, VISCOSITY
from . import lubrication as lub
from . import pair_far_field as pff
from . import pair_lubrication as plub
from . import wall_lubrication as wlub
from .rpy import translational_mobility
from .stresslets import _basis_projections, stresslet_pair
from .wall_images import add_wall_images, wall_image_block

_A = BEAD_RADIUS
_PE = np.pi * VISCOSITY
OT_SELF = 1.0 / (8.0 * _PE * _A**3)
ES_SELF_POS = 3.0 / (20.0 * _PE * _A**3)  # −M^ES_ii


@nb.njit(cache=True, nogil=True, error_model="numpy")
def rotation_coefficients(r: float) -> tuple:
    """Scalars of the rotational RPY couplings at distance r (docs/rotation_couplings.md).

    ``M^ΩF: Ω_i = c_of F_j × e``, ``M^ΩT: Ω_i = t1 T_j + t2 (e·T_j) e``,
    ``M^ΩS: Ω_i = c_os e × (S_j·e)``, e = (r_i − r_j)/r. For r ≥ 2a:
    ``c_of = 1/(8πηr²)``, ``t1 = −1/(16πηr³)``, ``t2 = 3/(16πηr³)``,
    ``c_os = 3/(8πηr³)``. For r < 2a (overlap) the surface-averaged forms, ρ = r/a:
    ``c_of = ρ(8 − 3ρ)/(128πηa²)``, ``t1 = (1 − 27ρ/32 + 5ρ³/64)/(8πηa³)``,
    ``t2 = (9ρ/32 − 3ρ³/64)/(8πηa³)``, ``c_os = 3ρ(6 − ρ²)/(256πηa³)``
    (scripts/derive_rotation_couplings.py): C¹ at r = 2a, self terms at r → 0.
    """
    if r >= 2.0 * _A:
        return (
            1.0 / (8.0 * _PE * r * r),
            -1.0 / (16.0 * _PE * r**3),
            3.0 / (16.0 * _PE * r**3),
            3.0 / (8.0 * _PE * r**3),
        )
    rho = r / _A
    a2, a3 = _A * _A, _A**3
    return (
        rho * (1.0 - 3.0 * rho / 8.0) / (16.0 * _PE * a2),
        (1.0 - 27.0 * rho / 32.0 + 5.0 * rho**3 / 64.0) / (8.0 * _PE * a3),
        (9.0 * rho / 32.0 - 3.0 * rho**3 / 64.0) / (8.0 * _PE * a3),
        3.0 * rho * (6.0 - rho * rho) / (256.0 * _PE * a3),
    )


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _rotation_blocks(rx: float, ry: float, rz: float, of: np.ndarray, ot: np.ndarray, os_: np.ndarray) -> None:
    r = np.sqrt(rx * rx + ry * ry + rz * rz)
    e = np.array([rx / r, ry / r, rz / r])
    c_of, t1, t2, c_os = rotation_coefficients(r)
    # Ω = c_of F × e: (F × e)_p = ε_pqk F_q e_k  → matrix [p, q] = ε_pqk e_k
    of[0, 0], of[0, 1], of[0, 2] = 0.0, c_of * e[2], -c_of * e[1]
    of[1, 0], of[1, 1], of[1, 2] = -c_of * e[2], 0.0, c_of * e[0]
    of[2, 0], of[2, 1], of[2, 2] = c_of * e[1], -c_of * e[0], 0.0
    for p in range(3):
        for q in range(3):
            ot[p, q] = t2 * e[p] * e[q] + (t1 if p == q else 0.0)
    # Ω = c_os e × (B_m·e) for S = B_m
    q = np.empty(5)
    v = np.empty((5, 3))
    _basis_projections(e[0], e[1], e[2], q, v)
    for m in range(5):
        os_[0, m] = c_os * (e[1] * v[m, 2] - e[2] * v[m, 1])
        os_[1, m] = c_os * (e[2] * v[m, 0] - e[0] * v[m, 2])
        os_[2, m] = c_os * (e[0] * v[m, 1] - e[1] * v[m, 0])


@nb.njit(cache=True, nogil=True, error_model="numpy")
def grand_mobility(pos: np.ndarray, walls: bool, h: float) -> np.ndarray:
    """Far-field grand mobility G (11N, 11N), bead-major, ``[U−u∞; Ω−ω∞; E∞] = G [F; T; S]``.

    Symmetric positive definite. With ``walls`` every block carries both walls' images (`fibersim.hydro.rpy` for
    U ← F, `fibersim.hydro.wall_images` for the rest).
    """
    n = pos.shape[0]
    g = np.zeros((11 * n, 11 * n))
    muf = translational_mobility(pos, walls, h)
    for i in range(n):
        for j in range(n):
            for p in range(3):
                for q in range(3):
                    g[11 * i + p, 11 * j + q] = muf[3 * i + p, 3 * j + q]
        for p in range(3):
            g[11 * i + 3 + p, 11 * i + 3 + p] = OT_SELF
        for m in range(5):
            g[11 * i + 6 + m, 11 * i + 6 + m] = ES_SELF_POS
    us = np.zeros((3, 5))
    es = np.zeros((5, 5))
    of = np.zeros((3, 3))
    ot = np.zeros((3, 3))
    os_ = np.zeros((3, 5))
    for i in range(n):
        for j in range(n):
            if i == j:
                continue
            rx, ry, rz = pos[i, 0] - pos[j, 0], pos[i, 1] - pos[j, 1], pos[i, 2] - pos[j, 2]
            stresslet_pair(rx, ry, rz, us, es)
            _rotation_blocks(rx, ry, rz, of, ot, os_)
            bi, bj = 11 * i, 11 * j
            for p in range(3):
                for m in range(5):
                    g[bi + p, bj + 6 + m] = us[p, m]  # U_i ← S_j
                    g[bj + 6 + m, bi + p] = us[p, m]  # E∞_j ← F_i: −M^EF_ji = (M^US_ij)ᵀ
                    g[bi + 3 + p, bj + 6 + m] = os_[p, m]  # Ω_i ← S_j
                    g[bj + 6 + m, bi + 3 + p] = os_[p, m]
                for q in range(3):
                    g[bi + 3 + p, bj + q] = of[p, q]  # Ω_i ← F_j
                    g[bj + q, bi + 3 + p] = of[p, q]  # U_j ← T_i (reciprocity)
                    g[bi + 3 + p, bj + 3 + q] = ot[p, q]
            for m in range(5):
                for k in range(5):
                    g[bi + 6 + m, bj + 6 + k] = -es[m, k]
    if walls:
        add_wall_images(pos, h, g, True)
    return g


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _flip_strain(r: np.ndarray) -> None:
    """R → J R J with J negating the strain rows/columns (bead-major, in place)."""
    n = r.shape[0]
    for i in range(n):
        si = -1.0 if i % 11 >= 6 else 1.0
        for j in range(n):
            sj = -1.0 if j % 11 >= 6 else 1.0
            r[i, j] *= si * sj


@nb.njit(cache=True, nogil=True, error_model="numpy")
def pair_far_field_resistance(rvec: np.ndarray, out: np.ndarray) -> None:
    """R_2B,∞ (22, 22) of two beads at separation ``rvec`` (1 → 2): the inverse of their free-space grand
    mobility, Jeffrey–Onishi convention, into ``out`` (what `fibersim.hydro.pair_far_field` tabulates)."""
    two = np.zeros((2, 3))
    for k in range(3):
        two[1, k] = rvec[k]
    out[:, :] = np.linalg.inv(grand_mobility(two, False, 1.0))
    _flip_strain(out)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def sd_lubrication(pos: np.ndarray, walls: bool, h: float) -> np.ndarray:
    """The near-field part L (11N, 11N) of R_SD = R∞ + L, Jeffrey–Onishi convention: the pairs' switched-off
    ``w (R_2B,exact − R_2B,∞)`` and, with ``walls``, each bead's sphere–wall lubrication."""
    n = pos.shape[0]
    res = np.zeros((11 * n, 11 * n))
    f = np.empty(22)
    f_far = np.empty(22)
    r2 = np.empty((22, 22))
    for i in range(n):
        for j in range(i + 1, n):
            rv = pos[j] - pos[i]
            r = np.sqrt(rv[0] ** 2 + rv[1] ** 2 + rv[2] ** 2)
            xi = max(r / _A - 2.0, lub.XI_MIN)
            w = lub.smooth_cutoff(xi, plub.PAIR_XI_ON, plub.PAIR_XI_OFF)
            if w == 0.0:
                continue
            lub._scalars_exact(xi, lub._RAW_T, lub._REM_T, lub._GTAB, lub._PAR, lub._C0, lub._IDX, f)
            tabled = pff.HAVE_TABLE and pff.R_MIN <= r <= pff.R_MAX
            if tabled:  # R_2B,∞ from its 22 scalars: the pair matrix is linear in them, so one matrix of the difference
                pff.far_field_pair_scalars(r, pff.COEFFICIENTS, f_far)
                for k in range(22):
                    f[k] -= f_far[k]
            plub._pair_matrix(rv, f, _A, VISCOSITY, True, r2)
            plub.add_pair_block(res, r2, i, j, w)
            if not tabled:  # overlapping pair: the exact matrix, minus the inverse of its grand mobility
                pair_far_field_resistance(rv, r2)
                plub.add_pair_block(res, r2, i, j, -w)
    if walls:
        wl = np.zeros(3)
        for i in range(n):
            wall_lubrication(pos[i, 2], h, wl)
            for p in range(3):
                res[11 * i + p, 11 * i + p] += wl[p]
    return res


@nb.njit(cache=True, nogil=True, error_model="numpy")
def sd_resistance(pos: np.ndarray, walls: bool, h: float) -> np.ndarray:
    """Stokesian-dynamics resistance R_SD = R∞ + L (11N, 11N) in Jeffrey–Onishi's convention."""
    res = np.linalg.inv(grand_mobility(pos, walls, h))
    _flip_strain(res)
    res += sd_lubrication(pos, walls, h)
    return res


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _far_field_wall_resistance(z: float, out: np.ndarray) -> None:
    """Diagonal of the translational block of a lone bead's far-field resistance at height z above one wall.

    The inverse of its 11 × 11 grand mobility with the wall's self images (`fibersim.hydro.wall_images`): what the
    far-field part of R_SD already holds for that bead, and what the exact sphere–wall resistance replaces.
    """
    g = np.zeros((11, 11))
    wall_image_block(0.0, 0.0, z, z, g)
    for p in range(3):
        g[p, p] += MU0
        g[3 + p, 3 + p] += OT_SELF
    for m in range(5):
        g[6 + m, 6 + m] += ES_SELF_POS
    r = np.linalg.inv(g)
    for p in range(3):
        out[p] = r[p, p]


@nb.njit(cache=True, nogil=True, error_model="numpy")
def wall_lubrication(z: float, h: float, out: np.ndarray) -> None:
    """Sphere–wall lubrication (3,) for the translational diagonal of R_SD: both walls, exact − far field.

    For each wall within ``wlub.WALL_EPS_OFF`` radii of gap: ``w(ε) [6πηa λ_exact(ε) − R_far(z)]`` with
    Brenner's perpendicular and the Goldman–Cox–Brenner parallel factors (`fibersim.hydro.wall_lubrication`), ``R_far``
    the lone bead's far-field resistance with all its self images, ``w`` the smooth switch-off.
    """
    out[:] = 0.0
    far = np.zeros(3)
    c = 6.0 * _PE * _A
    for d in (z, h - z):
        w, perp, par = wlub.wall_exact_factors_nb(d / _A - 1.0, wlub.WALL_EPS_ON, wlub.WALL_EPS_OFF, lub.XI_MIN)
        if w == 0.0:
            continue
        _far_field_wall_resistance(max(d, _A * (1.0 + lub.XI_MIN)), far)
        out[0] += w * (c * par - far[0])
        out[1] += w * (c * par - far[1])
        out[2] += w * (c * perp - far[2])


@nb.njit(cache=True, nogil=True, error_model="numpy")
def sd_mobility_and_ambient(pos: np.ndarray, walls: bool, h: float, flow: np.ndarray) -> tuple:
    """Bead mobility (3N, 3N) and ambient bead velocity (3N,) at the ``sd`` level.

    The mixed problem of `sd_velocity` solved for 3N + 1 right-hand sides at once (a unit force on each bead
    component, and the ambient strain): one LU of the 11N system instead of the inverses of G (11N) and R_VV
    (6N) that `sd_mobility_from_resistance` takes; the same to round-off, and cheaper.
    """
    a, g, einf = _sd_system(pos, walls, h, flow)
    return mixed_mobility_and_ambient(a, g, einf, pos, flow)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def mixed_mobility_and_ambient(
    a: np.ndarray, g: np.ndarray, einf: np.ndarray, pos: np.ndarray, flow: np.ndarray
) -> tuple:
    """Bead mobility (3N, 3N) and ambient velocity (3N,) from the mixed problem (matrix ``a``, G, E∞): solved for
    3N + 1 right-hand sides (`sd_mobility_and_ambient`)."""
    n = pos.shape[0]
    rhs = np.zeros((11 * n, 3 * n + 1))
    for i in range(n):
        for k in range(3):
            rhs[11 * i + k, 3 * i + k] = 1.0
    rhs[:, 3 * n] = _rigid_strain_rhs(einf, n)
    y = np.linalg.solve(a, rhs)
    g_u = np.empty((3 * n, 11 * n))
    for i in range(n):
        for k in range(3):
            g_u[3 * i + k] = g[11 * i + k]
    v = g_u @ y  # V = (G y)_U for each right-hand side
    m = np.ascontiguousarray(v[:, : 3 * n])
    u = bead_free_stream(pos, flow, True) + v[:, 3 * n]
    _symmetrise(m)
    return m, u


@nb.njit(cache=True, nogil=True, error_model="numpy")
def sd_mobility_from_resistance(pos: np.ndarray, walls: bool, h: float, flow: np.ndarray) -> tuple:
    """`sd_mobility_and_ambient` the direct way: R_SD formed (`sd_resistance`), R_VV inverted; the reference
    the tests hold the one-solve kernels to."""
    n = pos.shape[0]
    r = uo_rows(sd_resistance(pos, walls, h), n)
    return bead_mobility_from_rows(np.ascontiguousarray(r[:, : 6 * n]), np.ascontiguousarray(r[:, 6 * n :]), pos, flow)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _symmetrise(m: np.ndarray) -> None:
    """Symmetrise a mobility in place against round-off (the exact one is symmetric)."""
    for a_ in range(m.shape[0]):
        for b_ in range(a_ + 1, m.shape[0]):
            s = 0.5 * (m[a_, b_] + m[b_, a_])
            m[a_, b_] = s
            m[b_, a_] = s


@nb.njit(cache=True, nogil=True, error_model="numpy")
def uo_rows(res11: np.ndarray, n: int) -> np.ndarray:
    """The (U, Ω) rows (6N, 11N) of a bead-major 11N matrix, columns reordered: (U, Ω) bead-major, then E."""
    out = np.empty((6 * n, 11 * n))
    for i in range(n):
        for a in range(6):
            for j in range(n):
                for c in range(6):
                    out[6 * i + a, 6 * j + c] = res11[11 * i + a, 11 * j + c]
                for c in range(5):
                    out[6 * i + a, 6 * n + 5 * j + c] = res11[11 * i + a, 11 * j + 6 + c]
    return out


@nb.njit(cache=True, nogil=True, error_model="numpy")
def bead_mobility_from_rows(rvv: np.ndarray, rve: np.ndarray, pos: np.ndarray, flow: np.ndarray) -> tuple:
    """Bead mobility (3N, 3N) and ambient velocity (3N,) of force-given, torque-free, rigid beads from the
    (U, Ω) rows of a resistance: R_VV (6N, 6N), R_VE (6N, 5N) (Jeffrey–Onishi convention)."""
    n = pos.shape[0]
    mvv = np.ascontiguousarray(np.linalg.inv(rvv))  # numba returns F order; @ wants C
    dv = mvv @ (rve @ bead_ambient_strain(pos, flow))
    m = np.empty((3 * n, 3 * n))
    u = bead_free_stream(pos, flow, True)
    for i in range(n):
        for p in range(3):
            u[3 * i + p] = dv[6 * i + p] + u[3 * i + p]
            for j in range(n):
                for q in range(3):
                    m[3 * i + p, 3 * j + q] = mvv[6 * i + p, 6 * j + q]
    _symmetrise(m)  # R_VV is symmetric
    return m, u


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _sd_system(pos: np.ndarray, walls: bool, h: float, flow: np.ndarray) -> tuple:
    """The mixed problem's matrix (11N, 11N), the grand mobility G (11N, 11N) and E∞ (5N,) (`sd_velocity`)."""
    n = pos.shape[0]
    g = grand_mobility(pos, walls, h)
    lmat = sd_lubrication(pos, walls, h)
    einf = bead_ambient_strain(pos, flow)
    nt = 11 * n
    lv = np.empty((6 * n, nt))
    for i in range(n):
        for k in range(6):
            row = lmat[11 * i + k]
            for c in range(n):
                for m in range(6):
                    lv[6 * i + k, 11 * c + m] = row[11 * c + m]
                for m in range(6, 11):
                    lv[6 * i + k, 11 * c + m] = -row[11 * c + m]  # L J: strain columns negated
    return mixed_matrix(lv, g), g, einf


@nb.njit(cache=True, nogil=True, error_model="numpy")
def mixed_matrix(lv: np.ndarray, g: np.ndarray) -> np.ndarray:
    """The mixed problem's matrix (11N, 11N) from the lubrication's (U, Ω) rows L J (6N, 11N, strain columns
    negated) and the grand mobility G (11N, 11N): rows ``y_V + (L J G y)_V`` and ``(G y)_E`` (`sd_velocity`)."""
    n = g.shape[0] // 11
    p = lv @ g
    a = np.empty((11 * n, 11 * n))
    for i in range(n):
        for k in range(6):
            a[11 * i + k] = p[6 * i + k]
            a[11 * i + k, 11 * i + k] += 1.0
        for k in range(6, 11):
            a[11 * i + k] = g[11 * i + k]
    return a


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _rigid_strain_rhs(einf: np.ndarray, n: int) -> np.ndarray:
    """The mixed problem's right-hand side (11N,) with no force: E∞ (5N,) in each bead's strain rows (rigid
    beads), zeros in its (U, Ω) rows (`sd_velocity`)."""
    b = np.zeros(11 * n)
    for i in range(n):
        for k in range(5):
            b[11 * i + 6 + k] = einf[5 * i + k]
    return b


@nb.njit(cache=True, nogil=True, error_model="numpy")
def sd_velocity(pos: np.ndarray, force: np.ndarray, walls: bool, h: float, flow: np.ndarray) -> np.ndarray:
    """Bead velocities (N, 3) at the ``sd`` level under forces (N, 3), without forming the mobility.

    With ``R_SD = J G⁻¹ J + L`` (J negates strain components) and ``v = [V; −E∞] = J G y``, the mixed
    problem ``R_SD v = [F; 0; −S]`` becomes one linear solve for the far-field strengths y (11N):
    ``y_V + (L J G y)_V = [F; 0]`` (force given, torque free) and ``(G y)_E = E∞`` (rigid beads), and
    ``V = (G y)_V``. One 11N solve instead of the 11N and 6N inverses of `sd_mobility_from_resistance`, with
    the same result to round-off: what the integrator's stage evaluations use.
    """
    a, g, einf = _sd_system(pos, walls, h, flow)
    return mixed_velocity(a, g, einf, pos, force, flow)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def mixed_velocity(
    a: np.ndarray, g: np.ndarray, einf: np.ndarray, pos: np.ndarray, force: np.ndarray, flow: np.ndarray
) -> np.ndarray:
    """Bead velocities (N, 3) under forces (N, 3) from the mixed problem (matrix ``a``, G, E∞: `sd_velocity`)."""
    n = pos.shape[0]
    b = _rigid_strain_rhs(einf, n)
    for i in range(n):
        for k in range(3):
            b[11 * i + k] = force[i, k]
    y = np.linalg.solve(a, b)
    v = g @ y
    u = bead_free_stream(pos, flow, True).reshape((n, 3))
    for i in range(n):
        for k in range(3):
            u[i, k] = v[11 * i + k] + u[i, k]
    return u
