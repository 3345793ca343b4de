"""The multiblob many-body reference (`scripts/multiblob_reference.py`) and the levels built from it: what they
must get right before their migration figures (docs/results.md §6) can be trusted."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

from fibersim.hydro import pair_lubrication as plub
from fibersim.units import VISCOSITY

mb = pytest.importorskip("scripts.multiblob_reference")

PE = np.pi * VISCOSITY
H = 50.0


def bent_fiber() -> np.ndarray:
    """An N = 10 fiber near the lower wall: an arc of radius 8 with bonds of l0 = 1.01, tilted by 0.3 rad."""
    phi = 2 * np.arcsin(0.505 / 8.0) * (np.arange(10) - 4.5) + 0.3
    return np.column_stack([8 * np.sin(phi), np.zeros(10), 7.9 - 8 * np.cos(phi) + 8 * np.cos(0.3)])


@pytest.mark.parametrize("n_blobs", [12, 42, 162, "12s", "42s"])
def test_a_lone_shell_has_the_exact_translational_mobility_and_no_strain_coupling(n_blobs):
    vv, ve = mb.multiblob_resistance(np.zeros((1, 3)), n_blobs, False, 1.0)
    np.testing.assert_allclose(np.diag(vv)[:3], 6 * PE * 0.5, rtol=1e-12)
    np.testing.assert_allclose(vv[:3, :3], np.diag(np.diag(vv)[:3]), atol=1e-12)
    assert np.abs(ve).max() < 1e-12  # a centrosymmetric body: no force or torque from a pure strain


def test_the_levels_shell_is_fitted_to_the_spheres_translation_stresslet_and_rotation():
    """`mbsd`'s 12-blob shell: translational and stresslet drags exact, rotational within 0.2 %, its stored radii
    `fit_sphere_shell`'s; the touching 12-blob shell misses rotation by 7 %, the stresslet by 4 %."""
    from fibersim.hydro import multiblob as mbl

    np.testing.assert_allclose(mbl.fit_sphere_shell(12), (mbl.SHELL_RADIUS, mbl.BLOB_RADIUS), rtol=1e-12)
    t, r, s = mbl.lone_shell_drags(mbl.SHELL_OFFSETS, mbl.BLOB_RADIUS)
    assert t == pytest.approx(1.0, abs=1e-12) and s == pytest.approx(1.0, abs=1e-12) and abs(r - 1) < 2e-3
    # the reference's route (compiled RPY with overlaps, walls code path off) gives the same rotational drag
    vv, _ = mb.multiblob_resistance(np.zeros((1, 3)), mb.FITTED, False, 1.0)
    assert vv[3, 3] / (8 * PE * 0.125) == pytest.approx(r, rel=1e-12)
    t, r, s = mbl.lone_shell_drags(*mbl.shell(12))
    assert t == pytest.approx(1.0, abs=1e-12) and 0.05 < 1 - r < 0.1 and 0.02 < 1 - s < 0.06
    t, r, s = mbl.lone_shell_drags(*mb.blob_shell(mb.FITTED_42))  # the fitted 42 blobs: rotation 0.982
    np.testing.assert_allclose(mbl.fit_sphere_shell(42), (mbl.SHELL42_RADIUS, mbl.BLOB42_RADIUS), rtol=1e-12)
    assert t == pytest.approx(1.0, abs=1e-12) and s == pytest.approx(1.0, abs=1e-12) and 0.01 < 1 - r < 0.03


def test_shell_rotation_and_pair_interaction_converge_to_the_exact_sphere():
    """Rotational drag of a lone shell → 8πηa³ and a free pair's interaction → Jeffrey–Onishi, errors
    falling with the number of blobs (the shells are a discretisation of the sphere, not a model of it)."""
    rv = np.array([1.212, 0.0, 1.616])  # r = 2.02: second neighbours
    ex22 = plub.pair_resistance_matrix(rv, "FTS", "exact")
    exvv, _ = mb._vv_ve(ex22)
    one = np.diag([6 * PE * 0.5] * 3 + [8 * PE * 0.125] * 3)
    ex_int = exvv - sla.block_diag(one, one)
    rot_err, pair_err = [], []
    for n_blobs in (12, 42, 162):
        r1, _ = mb.multiblob_resistance(np.zeros((1, 3)), n_blobs, False, 1.0)
        rot_err.append(abs(r1[3, 3] / (8 * PE * 0.125) - 1))
        r2, _ = mb.multiblob_resistance(np.array([np.zeros(3), rv]), n_blobs, False, 1.0)
        pair_err.append(np.abs(r2 - sla.block_diag(r1, r1) - ex_int).max() / np.abs(ex_int).max())
    assert rot_err[0] > rot_err[1] > rot_err[2] and rot_err[2] < 0.02, rot_err
    assert pair_err[0] > pair_err[1] > pair_err[2] and pair_err[2] < 2e-3, pair_err


@pytest.mark.parametrize(
    "pos, walls",
    [
        (np.array([[0.0, 0.0, 3.0]]), True),  # one bead and the walls: a one-body term
        (np.array([[0.0, 0.0, 5.0], [0.6, 0.0, 5.8]]), False),  # a free pair: a two-body term
        (np.array([[0.0, 0.0, 5.0], [1.01, 0.0, 5.0]]), False),  # a lubricated free pair
    ],
)
def test_the_reference_changes_nothing_below_three_bodies(pos, walls):
    """MB-SD replaces only the many-body part: with one bead and the walls, or two free beads, it is `sd`."""
    sd_vv, sd_ve = mb._vv_ve(mb.sdm.sd_resistance(np.ascontiguousarray(pos), walls, H))
    vv, ve = mb.mbsd_resistance(pos, 12, walls, H)
    np.testing.assert_allclose(vv, sd_vv, rtol=0, atol=1e-12 * np.abs(sd_vv).max())
    np.testing.assert_allclose(ve, sd_ve, rtol=0, atol=1e-12)


def test_the_many_body_change_converges_with_the_shells_and_stays_positive_definite():
    pos = bent_fiber()
    sd_vv, _ = mb._vv_ve(mb.sdm.sd_resistance(np.ascontiguousarray(pos), True, H))
    change = {}
    for n_blobs in (12, mb.FITTED, 42, mb.FITTED_42, 162):
        vv, _ = mb.mbsd_resistance(pos, n_blobs, True, H)
        assert np.linalg.eigvalsh(vv).min() > 0
        change[n_blobs] = vv - sd_vv
    size = np.abs(change[162]).max()
    assert size > 0.01 * 6 * PE * 0.5  # a real change, > 1 % of a bead's drag: the FTS far field misses it
    d12 = np.abs(change[12] - change[162]).max()
    d42 = np.abs(change[42] - change[162]).max()
    assert d42 < 0.5 * d12 and d42 < 0.25 * size, (d12, d42, size)  # measured: 0.34, 0.094 of 0.454
    d12s = np.abs(change[mb.FITTED] - change[162]).max()  # the level's sphere-fitted shell: nearer than 12 blobs
    assert d42 < d12s < 0.8 * d12, (d12s, d12)
    d42s = np.abs(change[mb.FITTED_42] - change[162]).max()  # fitted 42 blobs: half the fitted 12's distance
    assert d42s < 0.6 * d12s, (d42s, d12s)  # measured: 0.104 against 0.207 (touching 42: 0.094)


def test_reference_velocities_are_sd_for_a_lone_bead_in_the_flow():
    """A force-free, torque-free lone bead moves with v0 + Faxén at both levels (the velocity route)."""
    import fibersim as fs

    model = fs.FiberModel(N=10, A=0.5, z0=8.0)
    pos = np.array([[0.0, 0.0, 8.0]])
    u = mb.velocity(pos, np.zeros((1, 3)), mb.mbsd_resistance_rows(12, True, H), True, H, model.flow.coefficients)
    u_sd = mb.velocity(pos, np.zeros((1, 3)), mb.sd_resistance_rows(True, H), True, H, model.flow.coefficients)
    np.testing.assert_allclose(u, u_sd, atol=1e-14)
    assert u[0, 0] > 0 and abs(u[0, 2]) < 1e-3 * u[0, 0]


def test_window_corrections_count_each_cluster_once_and_converge_with_the_width():
    """`sd` + consecutive windows' many-body parts: one window spanning the fiber is the whole many-body part;
    wider windows come closer to it (triplets leave 15 %, windows of four ~1.5 % on this fiber)."""
    pos = bent_fiber()
    full_vv, full_ve = mb.mbsd_resistance(pos, 12, False, H)
    vv, ve = mb.window_resistance(pos, 12, False, H, width=pos.shape[0])
    np.testing.assert_allclose(vv, full_vv, rtol=0, atol=1e-12 * np.abs(full_vv).max())
    np.testing.assert_allclose(ve, full_ve, rtol=0, atol=1e-12)
    sd_vv, _ = mb._vv_ve(mb.sdm.sd_resistance(np.ascontiguousarray(pos), False, H))
    change = np.abs(full_vv - sd_vv).max()
    left = [np.abs(mb.window_resistance(pos, 12, False, H, width=w)[0] - full_vv).max() / change for w in (3, 4)]
    assert 0.05 < left[0] < 0.3 and left[1] < 0.3 * left[0], left


# ----------------------------------------------------------------------------- the `mbsd` level (compiled)


@pytest.mark.parametrize(
    "walls, key, shell", [(True, "12s", "SHELL_12S"), (False, "12s", "SHELL_12S"), (True, "42s", "SHELL_42S")]
)
def test_the_mbsd_level_is_the_reference_mb_sd(walls, key, shell):
    """`fibersim.hydro.multiblob` (numba) against the script's Python + BLAS MB-SD with the level's shell, walls or
    none: `mbsd`'s fitted 12 blobs and `mbsd42`'s fitted 42."""
    from fibersim.hydro import multiblob as mbl

    sh = getattr(mbl, shell)
    pos = np.ascontiguousarray(bent_fiber())
    dvv, dve = mb.many_body_part(pos, key, walls, H)
    d = mbl.many_body_part(pos, walls, H, sh)
    np.testing.assert_allclose(d[:, :60], dvv, rtol=0, atol=1e-12 * np.abs(dvv).max())
    np.testing.assert_allclose(d[:, 60:], dve, rtol=0, atol=1e-12 * np.abs(dve).max())
    vv, ve = mb.mbsd_resistance(pos, key, walls, H)
    rvv, rve = mbl.mbsd_rows(pos, walls, H, sh)
    np.testing.assert_allclose(rvv, vv, rtol=0, atol=1e-13 * np.abs(vv).max())
    np.testing.assert_allclose(rve, ve, rtol=0, atol=1e-13 * np.abs(ve).max())


@pytest.mark.parametrize(
    "pos, walls",
    [
        (np.array([[0.0, 0.0, 1.2]]), True),  # one bead near a wall
        (np.array([[0.0, 0.0, 5.0], [1.01, 0.0, 5.0]]), False),  # a lubricated free pair
        (np.array([[0.0, 0.0, 5.0], [1.2, 0.3, 6.5]]), False),
    ],
)
def test_the_mbsd_mobility_is_sd_below_three_bodies(pos, walls):
    """`mbsd` and `mbsd42` add nothing to `sd` for one bead with the walls or a free pair."""
    from fibersim.hydro import multiblob as mbl
    from fibersim.hydro.stokesian import sd_mobility_and_ambient

    flow = np.array([0.0, 0.08, -0.0016])
    m_sd, u_sd = sd_mobility_and_ambient(pos, walls, H, flow)
    for level in (mbl.mbsd_mobility_and_ambient, mbl.mbsd42_mobility_and_ambient):
        m, u = level(pos, walls, H, flow)
        np.testing.assert_allclose(m, m_sd, rtol=0, atol=1e-12 * np.abs(m_sd).max())
        np.testing.assert_allclose(u, u_sd, rtol=0, atol=1e-12 * np.abs(u_sd).max())


def test_the_mbsd_many_body_part_vanishes_far_apart_and_is_a_percent_on_a_fiber():
    """Three free beads on a right triangle of legs s: the many-body part falls off like s⁻³ (measured: ×1/8
    per doubling from s = 5 to 20); on a bent fiber near the wall it is ~1 % of the resistance, and the
    mobility stays SPD and within a few per cent of `sd`'s."""
    from fibersim.hydro import multiblob as mbl
    from fibersim.hydro.stokesian import sd_mobility_and_ambient

    drag = 6 * PE * 0.5
    size = []
    for s in (5.0, 20.0):
        tri = np.array([[0.0, 0.0, 0.0], [s, 0.0, 0.0], [0.0, s, 0.0]])
        size.append(np.abs(mbl.many_body_part(tri, False, H, mbl.SHELL_12S)).max())
    assert size[1] < 1e-5 * drag and size[1] < 4.0**-2.5 * size[0], size
    pos = np.ascontiguousarray(bent_fiber())
    rvv, _ = mbl.mbsd_rows(pos, True, H, mbl.SHELL_12S)
    change = np.abs(mbl.many_body_part(pos, True, H, mbl.SHELL_12S)[:, :60]).max() / np.abs(rvv).max()
    assert 0.002 < change < 0.05, change  # measured 0.9 % of the largest (lubricated) entry
    flow = np.array([0.0, 0.08, -0.0016])
    m, _ = mbl.mbsd_mobility_and_ambient(pos, True, H, flow)
    m_sd, _ = sd_mobility_and_ambient(pos, True, H, flow)
    np.testing.assert_allclose(m, m.T, atol=1e-15)
    assert np.linalg.eigvalsh(m).min() > 0
    assert 1e-3 < np.abs(m - m_sd).max() / np.abs(m_sd).max() < 0.05


def test_mbsd_velocity_is_the_mobility_times_force_plus_ambient():
    """The stage evaluations' kernel (`mbsd_velocity`) and the Jacobian's (`mbsd_mobility_and_ambient`) agree."""
    import fibersim as fs
    from fibersim.hydro import multiblob as mbl

    model = fs.FiberModel(N=10, A=0.5, z0=8.0)
    pos = np.ascontiguousarray(bent_fiber())
    force = fs.forces.elastic_force(pos, model.k, model.l0, 0.5) + np.linspace(-0.1, 0.1, 30).reshape(10, 3)
    flow = model.flow.coefficients
    m, u_amb = mbl.mbsd_mobility_and_ambient(pos, True, H, flow)
    u = mbl.mbsd_velocity(pos, force, True, H, flow)
    np.testing.assert_allclose(u.ravel(), u_amb + m @ force.ravel(), rtol=0, atol=1e-12 * np.abs(u).max())


def test_a_fiber_started_near_the_wall_flips_at_mbsd_without_touching_it():
    import fibersim as fs

    traj = fs.run(fs.FiberModel(N=10, A=2.0, z0=3.0, hydrodynamics="mbsd"), 700.0, dt_out=1.0)
    assert traj.attrs["event"] == "t_end"
    assert len(traj.t_f) >= 1
    assert traj.positions.values[..., 2].min() > 0.5


@pytest.mark.parametrize("shell", ["SHELL_12S", "SHELL_42S"])
@pytest.mark.parametrize("rvec", [(1.01, 0.0, 0.0), (0.0, 0.0, 1.0), (0.7, 0.2, 0.75), (5.0, 1.0, -2.0)])
def test_the_free_pair_schur_route_is_the_full_pair_solve(rvec, shell):
    """`free_pair_shells_resistance` (Schur complement on the lone-shell block) = the pair's full 6B × 6B solve."""
    from fibersim.hydro import multiblob as mbl

    sh = getattr(mbl, shell)
    two = np.array([[0.0, 0.0, 0.0], rvec])
    ref = mbl.shells_resistance(two, False, 1.0, sh)
    got = mbl.free_pair_shells_resistance(two[1], sh)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-13 * np.abs(ref).max())


@pytest.mark.parametrize(
    "n, walls, shell",
    [(1, True, "SHELL_12S"), (3, False, "SHELL_12S"), (10, True, "SHELL_12S"), (3, True, "SHELL_42S")],
)
def test_the_block_substitution_is_the_dense_shells_resistance(n, walls, shell):
    """`shells_resistance` (block-sparse Cholesky substitution) = Kᵀ M_blob⁻¹ [K P] from a dense solve."""
    from fibersim.hydro import multiblob as mbl

    sh = getattr(mbl, shell)
    rng = np.random.default_rng(n)
    pos = np.zeros((n, 3))
    pos[:, 0] = 1.01 * np.arange(n)
    pos[:, 2] = 6.0 + 0.3 * np.sin(np.arange(n))
    pos += rng.normal(scale=0.02, size=pos.shape)
    m = mbl.blob_mobility(pos, walls, 50.0, sh)
    kp = sh[2]
    b = kp.shape[0]
    rhs = np.zeros((b * n, 11 * n))
    for i in range(n):
        rhs[b * i : b * i + b, 6 * i : 6 * i + 6] = kp[:, :6]
        rhs[b * i : b * i + b, 6 * n + 5 * i : 6 * n + 5 * i + 5] = kp[:, 6:]
    ref = (rhs.T @ sla.cho_solve(sla.cho_factor(m), rhs))[: 6 * n]
    np.testing.assert_allclose(mbl.shells_resistance(pos, walls, 50.0, sh), ref, rtol=0, atol=1e-12 * np.abs(ref).max())
