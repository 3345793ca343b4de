"""Levels ``mbsd`` and ``mbsd42``: the ``sd`` level plus the many-body hydrodynamics of rigid 12-blob (42-blob)
beads (docs/model.md §3, the ``mbsd`` row, added by fibersim).

Each bead of radius a is also a rigid shell of 12 blobs (an icosahedron; `icosphere`) whose pairwise RPY /
Rotne–Prager–Blake blob mobility (`fibersim.hydro.rpy`, rescaled to the blob radius) resolves the beads' higher
multipoles and their many-body reflections, walls included (Usabiaga et al., CAMCoS 11, 217, 2016). The
shell's two radii are fitted so a lone shell has a sphere's exact translational and stresslet resistances
(6πηa, 20πηa³/3), and then its rotational one to 0.1 % (`fit_sphere_shell`; blobs overlap). The level adds
the shells' *irreducible many-body part* to ``sd``'s resistance, on the (U, Ω) rows:

    R_MBSD = R_SD + (R_mb − R_ff) − Σ_i [R_1,mb(z_i) − R_1,ff(z_i)]
                  − Σ_pairs [(R_2,mb − R_1,mb ⊕ R_1,mb) − (R_2,ff − R_1,exact ⊕ R_1,exact)]

with R_mb the shells' resistance Kᵀ M_blob⁻¹ [K P] (K: rigid motion, P: the basis strains' blob velocities),
R_ff = J G⁻¹ J the FTS far field of `fibersim.hydro.stokesian`, R_1 a lone bead with the walls, R_2 a free pair.
Since R_SD = R_ff + L (L: `stokesian.sd_lubrication`), the whole-fiber far field cancels and
``R_MBSD = L + R_mb − Σ_i (…) − Σ_pairs (…)``. Every one-body (bead and walls) and free two-body term stays
``sd``'s (exact near contact, FTS far field beyond); what changes is the part of three beads and more, and
of a pair with a wall. For one bead, or beads whose many-body part vanishes, this is ``sd`` exactly.

Resolution: the sphere-fitted shell resolves the many-body change better than the touching shell `shell(12)`
(translation exact, rotation −7 %, stresslet −4 %), which over-resolves it; the resolution study is in the docs
(`scripts/multiblob_reference.py --blobs 12s`, `scripts/chain_tumbling.py`). Cost (``mbsd``): one dense solve of
the 36N blob mobility per evaluation (docs/performance.md); the beads are force-given, torque-free and rigid as in
``sd``.

``mbsd42`` is the same level with sphere-fitted 42-blob shells (`SHELL_42S`; translation and stresslet exact,
rotation 0.982), for a dense solve of the 126N blob mobility: the check of ``mbsd``'s resolution for long runs,
too slow for the app. The kernels take the shell as an
argument (`shell_constants`); each level's entry points freeze theirs in.
"""

from __future__ import annotations

from functools import cache

import numba as nb
import numpy as np

from ..flow import bead_ambient_strain, bead_free_stream
from ..units import BEAD_RADIUS, MU0, VISCOSITY
from .lubrication import STRAIN_BASIS
from .rpy import translational_mobility
from .stokesian import (
    _flip_strain,
    bead_mobility_from_rows,
    grand_mobility,
    pair_far_field_resistance,
    sd_lubrication,
    uo_rows,
)

_A = BEAD_RADIUS
_PE = np.pi * VISCOSITY

# ----------------------------------------------------------------------------- the shell (numpy, at import)


def icosphere(n_blobs: int) -> np.ndarray:
    """Unit vectors (n_blobs, 3) of an icosahedron subdivided to 12, 42, 162 or 642 vertices."""
    p = (1 + 5**0.5) / 2
    v = [(-1, p, 0), (1, p, 0), (-1, -p, 0), (1, -p, 0), (0, -1, p), (0, 1, p),
         (0, -1, -p), (0, 1, -p), (p, 0, -1), (p, 0, 1), (-p, 0, -1), (-p, 0, 1)]  # fmt: skip
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
         (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5),
         (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]  # fmt: skip
    verts = [np.array(x, float) / np.linalg.norm(x) for x in v]
    while len(verts) < n_blobs:
        mid: dict = {}
        nf = []
        for a, b, c in f:
            ids = []
            for i, j in ((a, b), (b, c), (c, a)):
                key = (min(i, j), max(i, j))
                if key not in mid:
                    m = verts[i] + verts[j]
                    verts.append(m / np.linalg.norm(m))
                    mid[key] = len(verts) - 1
                ids.append(mid[key])
            nf += [(a, ids[0], ids[2]), (b, ids[1], ids[0]), (c, ids[2], ids[1]), tuple(ids)]
        f = nf
    if len(verts) != n_blobs:
        raise ValueError(f"n_blobs must be one of 12, 42, 162, 642 (got {n_blobs})")
    return np.array(verts)


def _free_rpy(points: np.ndarray, a_blob: float) -> np.ndarray:
    """Free-space RPY mobility (3B, 3B) of blobs of radius a_blob, overlapping ones by Zuk et al.'s form (numpy;
    for the shells' constants, which import-time code builds without compiling)."""
    b = points.shape[0]
    d = points[:, None, :] - points[None, :, :]
    r = np.linalg.norm(d, axis=-1) + np.eye(b)
    e = d / r[..., None]
    far = r >= 2.0 * a_blob
    self_ = 6.0 * _PE * a_blob
    c1 = np.where(
        far, (1.0 + 2.0 * a_blob**2 / (3.0 * r**2)) / (8.0 * _PE * r), (1.0 - 9.0 * r / (32.0 * a_blob)) / self_
    )
    c2 = np.where(far, (1.0 - 2.0 * a_blob**2 / r**2) / (8.0 * _PE * r), (3.0 * r / (32.0 * a_blob)) / self_)
    m = c1[..., None, None] * np.eye(3) + c2[..., None, None] * e[..., :, None] * e[..., None, :]
    m[np.arange(b), np.arange(b)] = np.eye(3) / (6.0 * _PE * a_blob)
    return m.transpose(0, 2, 1, 3).reshape(3 * b, 3 * b)


@cache
def shell(n_blobs: int) -> tuple[np.ndarray, float]:
    """Blob offsets (n_blobs, 3) and blob radius of a shell whose lone-bead mobility is exactly μ0 (free space).

    The blob radius is half the nearest-neighbour spacing on the shell (blobs touch, none overlap); the shell
    radius is solved for.
    """
    u = icosphere(n_blobs)
    d = np.linalg.norm(u[:, None] - u[None], axis=-1)
    nn = d[d > 1e-12].min()
    k = np.tile(np.eye(3), (n_blobs, 1))

    def mobility_error(rs: float) -> float:
        r = k.T @ np.linalg.solve(_free_rpy(rs * u, 0.5 * nn * rs), k)
        return 1.0 / r[0, 0] - MU0

    lo, hi = 0.2 * _A, 1.5 * _A  # bisection: a larger shell is less mobile
    if not mobility_error(lo) > 0.0 > mobility_error(hi):
        raise ValueError(f"no shell radius in [{lo}, {hi}] gives a lone shell the mobility μ0")
    while hi - lo > 1e-15:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if mobility_error(mid) > 0.0 else (lo, mid)
    rs = 0.5 * (lo + hi)
    return rs * u, 0.5 * nn * rs


def rigid_maps(offsets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For one shell: K (3B, 6) mapping (U, Ω) to blob velocities, P (3B, 5) the blob velocities E_m q of the
    five basis strains (`fibersim.hydro.lubrication.STRAIN_BASIS`)."""
    b = offsets.shape[0]
    k = np.zeros((3 * b, 6))
    for i in range(b):
        x, y, z = offsets[i]
        k[3 * i : 3 * i + 3, :3] = np.eye(3)
        k[3 * i : 3 * i + 3, 3:] = -np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])  # Ω × q = −[q]× Ω
    p = np.einsum("mij,bj->bim", STRAIN_BASIS, offsets).reshape(3 * b, 5)
    return k, p


def lone_shell_drags(offsets: np.ndarray, a_blob: float) -> tuple[float, float, float]:
    """A lone free shell's translational, rotational and stresslet resistances over the exact sphere's
    (6πηa, 8πηa³, 20πηa³/3); offsets (B, 3) and a_blob in diameters. Each is isotropic by the icosahedron's
    symmetry, so one number per kind (the mean of the diagonal; the strain's in the Gram metric of the basis)."""
    k, p = rigid_maps(offsets)
    kp = np.hstack([k, p])
    r = kp.T @ np.linalg.solve(_free_rpy(offsets, a_blob), kp)
    gram = np.einsum("mij,nij->mn", STRAIN_BASIS, STRAIN_BASIS)
    stresslet = np.trace(r[6:, 6:] @ np.linalg.inv(gram)) / 5.0
    return (
        float(np.trace(r[:3, :3]) / 3.0 / (6.0 * _PE * _A)),
        float(np.trace(r[3:6, 3:6]) / 3.0 / (8.0 * _PE * _A**3)),
        float(stresslet / (20.0 / 3.0 * _PE * _A**3)),
    )


#: per shell, the blob radii (diameters) that bracket the stresslet root `fit_sphere_shell` takes by default: for
#: 12 blobs the only root between the touching shell's 0.42 a and 0.85 a (blobs overlap); for 42 the one of three
#: with the best rotation (0.982; blobs nearly touching; the others give about 1.2 and 0.77)
STRESSLET_ROOT_BRACKET = {12: (0.5 * _A, 0.6 * _A), 42: (0.16 * _A, 0.2 * _A)}


def fit_sphere_shell(n_blobs: int = 12, blob_radius_range: tuple[float, float] | None = None) -> tuple[float, float]:
    """Shell radius and blob radius (diameters) of the icosahedral shell whose lone translational and stresslet
    resistances are the exact sphere's (`lone_shell_drags` = (1, ·, 1)).

    For each blob radius the shell radius is solved for the translation; the blob radius is then the root of
    the stresslet's error in ``blob_radius_range`` (diameters; default `STRESSLET_ROOT_BRACKET` [n_blobs]). For 12
    blobs the rotational drag is then within 0.1 % of the sphere's as well, for 42 blobs at 0.982. The level's
    constants `SHELL_RADIUS`, `BLOB_RADIUS` are ``fit_sphere_shell(12)`` (tests hold them).
    """
    from scipy.optimize import brentq

    if blob_radius_range is None and n_blobs not in STRESSLET_ROOT_BRACKET:
        raise ValueError(f"n_blobs = {n_blobs} has no default bracket: give blob_radius_range (diameters)")
    u = icosphere(n_blobs)
    lo, hi = blob_radius_range if blob_radius_range is not None else STRESSLET_ROOT_BRACKET[n_blobs]

    def radius_for(ab: float) -> float:
        return brentq(lambda rs: lone_shell_drags(rs * u, ab)[0] - 1.0, 0.3 * _A, 1.5 * _A, xtol=1e-16, rtol=1e-15)

    ab = brentq(lambda x: lone_shell_drags(radius_for(x) * u, x)[2] - 1.0, lo, hi, xtol=1e-16, rtol=1e-15)
    return radius_for(ab), ab


#: the level's shell: 12 blobs fitted to the sphere (`fit_sphere_shell(12)`): a lone shell has the exact
#: translational and stresslet resistances and the rotational one to 1.0010 (the touching shell `shell(12)`:
#: 1 / 0.928 / 0.962)
SHELL_BLOBS = 12
SHELL_RADIUS, BLOB_RADIUS = 0.3280249277425668, 0.28136451430794557
SHELL_OFFSETS = SHELL_RADIUS * icosphere(SHELL_BLOBS)
#: level ``mbsd42``'s shell: 42 blobs fitted to the sphere (`fit_sphere_shell(42)`): translation and stresslet
#: exact, rotation 0.982; it resolves the many-body change as 162 touching blobs do (docs/validation.md §3c)
SHELL42_BLOBS = 42
SHELL42_RADIUS, BLOB42_RADIUS = 0.46871221540003133, 0.09178169859211867


def shell_constants(offsets: np.ndarray, a_blob: float) -> tuple:
    """What the compiled kernels need of a shell with blob offsets (B, 3) and blob radius a_blob (diameters).

    ``(s, offsets, KP, L0⁻¹, Y0, G0, lone_free)``: s = a / a_b, the rescaling M(r; a_b) = s M(r s; a) (the
    mobility is of degree −1 in lengths); KP = [K P] (3B, 11) the rigid motions' and basis strains' blob
    velocities; L0⁻¹ (3B, 3B) the inverse Cholesky factor of a lone free shell's blob mobility M0; Y0 = L0⁻¹ KP;
    G0 = Y0ᵀY0 (11, 11) the lone free shell's resistance; lone_free (6, 11) its (U, Ω) rows minus the exact
    sphere's. M0 is a free pair's constant diagonal block, so `free_pair_shells_resistance` factors only the
    Schur complement.
    """
    k1, p1 = rigid_maps(offsets)
    kp = np.ascontiguousarray(np.hstack([k1, p1]))
    l0inv = np.ascontiguousarray(np.linalg.inv(np.linalg.cholesky(_free_rpy(offsets, a_blob))))
    y0 = np.ascontiguousarray(l0inv @ kp)
    g0 = np.ascontiguousarray(y0.T @ y0)
    lone_free = g0[:6].copy()
    lone_free[:3, :3] -= 6.0 * _PE * _A * np.eye(3)
    lone_free[3:6, 3:6] -= 8.0 * _PE * _A**3 * np.eye(3)
    return (_A / a_blob, np.ascontiguousarray(offsets), kp, l0inv, y0, g0, lone_free)


#: the shells of the levels ``mbsd`` and ``mbsd42``, as the kernels take them (`shell_constants`)
SHELL_12S = shell_constants(SHELL_OFFSETS, BLOB_RADIUS)
SHELL_42S = shell_constants(SHELL42_RADIUS * icosphere(SHELL42_BLOBS), BLOB42_RADIUS)

# ----------------------------------------------------------------------------- compiled kernels


@nb.njit(cache=True, nogil=True, error_model="numpy")
def blob_mobility(pos: np.ndarray, walls: bool, h: float, shell: tuple) -> np.ndarray:
    """Blob mobility (3BN, 3BN) of the beads' B-blob shells (`shell_constants`) at bead centres pos (N, 3), walls'
    images included."""
    scale, offsets = shell[0], shell[1]
    n = pos.shape[0]
    nb_ = offsets.shape[0]
    blobs = np.empty((n * nb_, 3))
    for i in range(n):
        for b in range(nb_):
            for k in range(3):
                blobs[nb_ * i + b, k] = (pos[i, k] + offsets[b, k]) * scale
    return scale * translational_mobility(blobs, walls, h * scale)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def shells_resistance(pos: np.ndarray, walls: bool, h: float, shell: tuple) -> np.ndarray:
    """The shells' resistance on the (U, Ω) rows, (6N, 11N): columns (U, Ω) bead-major, then E bead-major.

    ``Kᵀ M_blob⁻¹ [K P]``: the (U, Ω)–(U, Ω) block R_VV in columns 0 … 6N − 1, the (U, Ω)–E∞ block R_VE after.
    """
    return _block_gram_rows(blob_mobility(pos, walls, h, shell), shell[2], pos.shape[0])


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _block_gram_rows(m: np.ndarray, kp: np.ndarray, n: int) -> np.ndarray:
    """The (U, Ω) rows (6n, 11n) of KPᵀ m⁻¹ KP for SPD m (nb, nb), KP block-diagonal with n copies of kp (b, 11).

    Columns as `shells_resistance`'s. Cholesky m = L Lᵀ and Y = L⁻¹ KP by right-looking block forward
    substitution: bead c's columns of Y vanish above block row c, so block row b carries only the columns
    of beads ≤ b, and the rows of YᵀY add up block row by block row. A third of the dense substitution.
    """
    b3 = kp.shape[0]
    low = np.linalg.cholesky(m)
    acc = np.zeros((n * b3, 11 * n))  # KP minus the updates so far, columns bead-major (11 per bead)
    for c in range(n):
        acc[c * b3 : (c + 1) * b3, 11 * c : 11 * c + 11] = kp
    gram = np.zeros((6 * n, 11 * n))  # rows: bead-major (U, Ω); columns bead-major, 11 per bead
    eye = np.eye(b3)
    for b in range(n):
        r0, r1, nc = b * b3, (b + 1) * b3, 11 * (b + 1)
        yb = np.linalg.solve(np.ascontiguousarray(low[r0:r1, r0:r1]), eye) @ np.ascontiguousarray(acc[r0:r1, :nc])
        if b < n - 1:
            upd = np.ascontiguousarray(low[r1:, r0:r1]) @ yb
            for r in range(upd.shape[0]):
                for q in range(nc):
                    acc[r1 + r, q] -= upd[r, q]
        yuo = np.empty((b3, 6 * (b + 1)))
        for c in range(b + 1):
            yuo[:, 6 * c : 6 * c + 6] = yb[:, 11 * c : 11 * c + 6]
        g = yuo.T @ yb
        for r in range(6 * (b + 1)):
            for q in range(nc):
                gram[r, q] += g[r, q]
    out = np.empty((6 * n, 11 * n))
    for c in range(n):
        for k in range(6):
            out[:, 6 * c + k] = gram[:, 11 * c + k]
        for k in range(5):
            out[:, 6 * n + 5 * c + k] = gram[:, 11 * c + 6 + k]
    return out


@nb.njit(cache=True, nogil=True, error_model="numpy")
def free_pair_shells_resistance(rvec: np.ndarray, shell: tuple) -> np.ndarray:
    """`shells_resistance` (12, 22) of a free pair of shells at separation rvec (3,) (bead 0 → bead 1).

    The pair's blob mobility is [[M0, C], [Cᵀ, M0]] with M0 the constant lone shell's: with W = L0⁻¹ C,
    the Schur complement S = M0 − WᵀW = Ls Lsᵀ and V = Ls⁻¹ [−Wᵀ Y0, K P], the resistance is
    diag(Y0ᵀY0, 0) + VᵀV: one 3B × 3B Cholesky per pair instead of a 6B × 6B one (B = 12: 36 against 72).
    """
    kp, l0inv, y0, g0 = shell[2], shell[3], shell[4], shell[5]
    nb3 = kp.shape[0]
    two = np.zeros((2, 3))
    for k in range(3):
        two[1, k] = rvec[k]
    m = blob_mobility(two, False, 1.0, shell)
    w = l0inv @ np.ascontiguousarray(m[:nb3, nb3:])
    s = np.ascontiguousarray(m[nb3:, nb3:]) - w.T @ w
    ls = np.linalg.cholesky(s)
    rhs = np.empty((nb3, 22))
    rhs[:, :11] = -(w.T @ y0)
    rhs[:, 11:] = kp
    for r in range(nb3):  # forward substitution: rhs ← Ls⁻¹ rhs
        for c in range(22):
            acc = rhs[r, c]
            for q in range(r):
                acc -= ls[r, q] * rhs[q, c]
            rhs[r, c] = acc / ls[r, r]
    loc = rhs.T @ rhs  # (22, 22) in shell-major order: shell p's [U Ω E] at 11 p … 11 p + 10
    for a in range(11):
        for b in range(11):
            loc[a, b] += g0[a, b]
    out = np.empty((12, 22))
    for p in range(2):
        for a in range(6):
            for q in range(2):
                for c in range(6):
                    out[6 * p + a, 6 * q + c] = loc[11 * p + a, 11 * q + c]
                for c in range(5):
                    out[6 * p + a, 12 + 5 * q + c] = loc[11 * p + a, 11 * q + 6 + c]
    return out


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _far_field_rows(pos: np.ndarray, walls: bool, h: float) -> np.ndarray:
    """The FTS far-field resistance J G⁻¹ J on the (U, Ω) rows, (6N, 11N), in `shells_resistance`'s columns."""
    n = pos.shape[0]
    r = np.linalg.inv(grand_mobility(pos, walls, h))
    _flip_strain(r)
    return uo_rows(r, n)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _add_block(dst: np.ndarray, src: np.ndarray, beads: np.ndarray, n_dst: int, sign: float) -> None:
    """dst (6N, 11N) += sign · src (6m, 11m) of the beads ``beads`` (m,), both in `shells_resistance`'s columns."""
    m = beads.shape[0]
    for p in range(m):
        for a in range(6):
            ro = 6 * beads[p] + a
            for q in range(m):
                for c in range(6):
                    dst[ro, 6 * beads[q] + c] += sign * src[6 * p + a, 6 * q + c]
                for c in range(5):
                    dst[ro, 6 * n_dst + 5 * beads[q] + c] += sign * src[6 * p + a, 6 * m + 5 * q + c]


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _shells_beyond_pairs(pos: np.ndarray, walls: bool, h: float, shell: tuple) -> np.ndarray:
    """R_mb − Σ_i [R_1,mb(z_i) − R_1,ff(z_i)] − Σ_pairs [two-body part, mb − ff], (U, Ω) rows (6N, 11N)."""
    n = pos.shape[0]
    d = shells_resistance(pos, walls, h, shell)
    one = np.zeros((1, 3))
    lone_free = shell[6]
    idx = np.empty(1, dtype=np.int64)
    for i in range(n):
        idx[0] = i
        if walls:
            one[0, 2] = pos[i, 2]
            lone = shells_resistance(one, True, h, shell) - _far_field_rows(one, True, h)
            _add_block(d, lone, idx, n, -1.0)
        else:
            _add_block(d, lone_free, idx, n, -1.0)
    two = np.zeros((2, 3))
    pair = np.empty(2, dtype=np.int64)
    r22 = np.empty((22, 22))
    for i in range(n):
        for j in range(i + 1, n):
            for k in range(3):
                two[1, k] = pos[j, k] - pos[i, k]
            pair_far_field_resistance(two[1], r22)
            part = free_pair_shells_resistance(two[1], shell) - uo_rows(r22, 2)
            for p in range(2):
                idx[0] = p
                _add_block(part, lone_free, idx, 2, -1.0)
            pair[0], pair[1] = i, j
            _add_block(d, part, pair, n, -1.0)
    return d


@nb.njit(cache=True, nogil=True, error_model="numpy")
def many_body_part(pos: np.ndarray, walls: bool, h: float, shell: tuple) -> np.ndarray:
    """ΔR (6N, 11N): the shells' irreducible many-body part minus the FTS far field's, (U, Ω) rows.

    ``(R_mb − R_ff) − Σ_i [R_1,mb(z_i) − R_1,ff(z_i)] − Σ_pairs [two-body part, mb − ff]`` (module docstring).
    """
    return _shells_beyond_pairs(pos, walls, h, shell) - _far_field_rows(pos, walls, h)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def mbsd_rows(pos: np.ndarray, walls: bool, h: float, shell: tuple) -> tuple:
    """R_MBSD on the (U, Ω) rows with the beads resolved as ``shell``: R_VV (6N, 6N) and R_VE (6N, 5N),
    Jeffrey–Onishi convention (as `sd`)."""
    n = pos.shape[0]
    lmat = sd_lubrication(pos, walls, h)
    r = _shells_beyond_pairs(pos, walls, h, shell) + uo_rows(lmat, n)  # R_SD − R_ff = L
    rvv = np.empty((6 * n, 6 * n))
    for a in range(6 * n):
        for b in range(a, 6 * n):
            s = 0.5 * (r[a, b] + r[b, a])
            rvv[a, b] = s
            rvv[b, a] = s
    return rvv, np.ascontiguousarray(r[:, 6 * n :])


@nb.njit(cache=True, nogil=True, error_model="numpy")
def shells_mobility_and_ambient(pos: np.ndarray, walls: bool, h: float, flow: np.ndarray, shell: tuple) -> tuple:
    """Bead mobility (3N, 3N) and ambient bead velocity (3N,) of R_MBSD with the beads resolved as ``shell``."""
    rvv, rve = mbsd_rows(pos, walls, h, shell)
    return bead_mobility_from_rows(rvv, rve, pos, flow)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def shells_velocity(
    pos: np.ndarray, force: np.ndarray, walls: bool, h: float, flow: np.ndarray, shell: tuple
) -> np.ndarray:
    """Bead velocities (N, 3) of R_MBSD with the beads resolved as ``shell``: V = R_VV⁻¹ ([F; 0] + R_VE E∞)."""
    n = pos.shape[0]
    rvv, rve = mbsd_rows(pos, walls, h, shell)
    b = rve @ bead_ambient_strain(pos, flow)
    for i in range(n):
        for k in range(3):
            b[6 * i + k] += force[i, k]
    v = np.linalg.solve(rvv, b)
    u = bead_free_stream(pos, flow, True).reshape((n, 3))
    for i in range(n):
        for k in range(3):
            u[i, k] = v[6 * i + k] + u[i, k]
    return u


# The two levels: the same kernels (one compiled specialisation: both shells have the same types), each with
# its shell frozen in as a constant.


@nb.njit(cache=True, nogil=True, error_model="numpy")
def mbsd_mobility_and_ambient(pos: np.ndarray, walls: bool, h: float, flow: np.ndarray) -> tuple:
    """Bead mobility (3N, 3N) and ambient bead velocity (3N,) at the ``mbsd`` level (fitted 12-blob shells)."""
    return shells_mobility_and_ambient(pos, walls, h, flow, SHELL_12S)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def mbsd_velocity(pos: np.ndarray, force: np.ndarray, walls: bool, h: float, flow: np.ndarray) -> np.ndarray:
    """Bead velocities (N, 3) at the ``mbsd`` level under forces (N, 3)."""
    return shells_velocity(pos, force, walls, h, flow, SHELL_12S)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def mbsd42_mobility_and_ambient(pos: np.ndarray, walls: bool, h: float, flow: np.ndarray) -> tuple:
    """Bead mobility (3N, 3N) and ambient bead velocity (3N,) at the ``mbsd42`` level (fitted 42-blob shells)."""
    return shells_mobility_and_ambient(pos, walls, h, flow, SHELL_42S)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def mbsd42_velocity(pos: np.ndarray, force: np.ndarray, walls: bool, h: float, flow: np.ndarray) -> np.ndarray:
    """Bead velocities (N, 3) at the ``mbsd42`` level under forces (N, 3)."""
    return shells_velocity(pos, force, walls, h, flow, SHELL_42S)
