"""Wall images of the force–torque–stresslet couplings (fibersim.hydro.wall_images; docs/hydrodynamics.md)."""

from __future__ import annotations

import numpy as np
import pytest

from fibersim.hydro import rpy
from fibersim.hydro.stokesian import grand_mobility
from fibersim.hydro.wall_images import MIRROR, add_wall_images, wall_image_block
from fibersim.units import BEAD_RADIUS, VISCOSITY

A = BEAD_RADIUS
MU_T = 1.0 / (6 * np.pi * VISCOSITY * A)
MU_R = 1.0 / (8 * np.pi * VISCOSITY * A**3)
rng = np.random.default_rng(11)


def block(xi, yj):
    out = np.zeros((11, 11))
    wall_image_block(xi[0] - yj[0], xi[1] - yj[1], xi[2], yj[2], out)
    return out


@pytest.mark.parametrize("seed", range(5))
def test_the_translational_image_is_the_rotne_prager_blake_correction(seed):
    r = np.random.default_rng(seed)
    xi, yj = r.uniform(-3, 3, 3), r.uniform(-3, 3, 3)
    xi[2], yj[2] = r.uniform(0.6, 6), r.uniform(0.6, 6)
    ref = np.zeros((3, 3))
    rpy.wall_pair_correction(*xi, *yj, 1.0, ref)
    assert np.allclose(block(xi, yj)[:3, :3], ref, rtol=1e-12, atol=1e-15)
    ref[:] = 0.0
    rpy.wall_self_correction(xi[2], ref)
    assert np.allclose(block(xi, xi)[:3, :3], ref, rtol=1e-12, atol=1e-15)


def test_the_image_couplings_are_reciprocal():
    for _ in range(10):
        xi, yj = rng.uniform(-3, 3, 3), rng.uniform(-3, 3, 3)
        xi[2], yj[2] = rng.uniform(0.6, 6), rng.uniform(0.6, 6)
        b, back = block(xi, yj), block(yj, xi)
        assert np.allclose(b, back.T, rtol=1e-10, atol=1e-14 * np.abs(b).max())


@pytest.mark.parametrize("z", [4.0, 10.0, 40.0])
def test_self_rotation_and_rolling_coupling_near_a_wall(z):
    """Far-field single-sphere wall corrections (Goldman, Cox & Brenner 1967; Swan & Brady 2007)."""
    xi = A / z
    b = block(np.array([0.0, 0.0, z]), np.array([0.0, 0.0, z]))
    # rotation about an axis parallel / normal to the wall: 1 - 5/16 ξ³ and 1 - 1/8 ξ³
    assert b[3, 3] == pytest.approx(-5 / 16 * xi**3 * MU_R, rel=1e-12)
    assert b[4, 4] == pytest.approx(-5 / 16 * xi**3 * MU_R, rel=1e-12)
    assert b[5, 5] == pytest.approx(-1 / 8 * xi**3 * MU_R, rel=1e-12)
    # a torque about y translates the sphere along +x as if rolling on the wall, by 3/32 ξ⁴ / (6πηa²)
    assert b[0, 4] == pytest.approx(3 / 32 * xi**4 * MU_T / A, rel=1e-12)
    assert b[1, 3] == pytest.approx(-3 / 32 * xi**4 * MU_T / A, rel=1e-12)
    assert b[4, 0] == pytest.approx(b[0, 4], rel=1e-12)  # and a force along x turns it about y


def test_a_sphere_in_shear_near_a_wall_lags_by_five_sixteenths_xi_cubed():
    """Torque-free sphere in simple shear γ̇ z: U = γ̇ z (1 - 5/16 ξ³ + …), Ω = γ̇/2 (1 - 5/16 ξ³ + …) (GCB 1967).

    The correction comes from the image of the sphere's own stresslet S = (20/3)πηa³ E∞.
    """
    for z, tol in ((40.0, 2e-3), (80.0, 5e-4)):
        xi = A / z
        b = block(np.array([0.0, 0.0, z]), np.array([0.0, 0.0, z]))
        s4 = 20 / 3 * np.pi * VISCOSITY * A**3 / np.sqrt(2)  # B4 = (xz + zx)/√2 component, γ̇ = 1
        assert b[0, 9] * s4 / z == pytest.approx(-5 / 16 * xi**3, rel=tol)
        assert b[4, 9] * s4 / 0.5 == pytest.approx(-5 / 16 * xi**3, rel=tol)


def test_images_decay_away_from_the_wall():
    near = np.abs(block(np.array([0.3, 0.1, 2.0]), np.array([0.0, 0.0, 2.5])))
    far = np.abs(block(np.array([0.3, 0.1, 20.0]), np.array([0.0, 0.0, 20.5])))
    assert far.max() < 0.12 * near.max()  # the monopole image falls off like 1/R, R = 4.5 → 40.5


def _chain(n, z, tilt):
    s = np.arange(n) * 1.01
    t = np.radians(tilt)
    pos = np.stack([s * np.cos(t), 0.2 * np.sin(s), s * np.sin(t)], axis=1)
    pos[:, 2] += z - pos[:, 2].min()
    return pos


@pytest.mark.parametrize(("z", "tilt"), [(0.9, 0.0), (1.2, 25.0), (3.0, 60.0), (10.0, 90.0)])
def test_grand_mobility_with_images_is_symmetric_positive_definite(z, tilt):
    g = grand_mobility(_chain(8, z, tilt), True, 50.0)
    assert np.abs(g - g.T).max() < 1e-14
    assert np.linalg.eigvalsh(g).min() > 0.0


def test_the_two_walls_are_mirror_images():
    h = 30.0
    pos = _chain(6, 2.0, 35.0)
    mirrored = pos.copy()
    mirrored[:, 2] = h - pos[:, 2]
    s = np.tile(MIRROR, len(pos))
    g, gm = grand_mobility(pos, True, h), grand_mobility(mirrored, True, h)
    assert np.allclose(gm, s[:, None] * g * s[None, :], rtol=1e-10, atol=1e-14)


def test_both_walls_summed_before_projection_equal_the_two_projected_blocks():
    """add_wall_images mirrors the top wall's Cartesian block and projects once: the same as projecting each."""
    h = 12.0
    pos = _chain(3, 1.5, 40.0)
    g = np.zeros((33, 33))
    add_wall_images(pos, h, g, False)
    for i, j in ((0, 0), (0, 2), (2, 1)):
        bot, top = np.zeros((11, 11)), np.zeros((11, 11))
        d = pos[i] - pos[j]
        wall_image_block(d[0], d[1], pos[i, 2], pos[j, 2], bot)
        wall_image_block(d[0], d[1], h - pos[i, 2], h - pos[j, 2], top)
        ref = bot + MIRROR[:, None] * top * MIRROR[None, :]
        assert np.allclose(g[11 * i : 11 * i + 11, 11 * j : 11 * j + 11], ref, rtol=1e-12, atol=1e-15)
