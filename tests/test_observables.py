"""Observables (model.md §5) on synthetic configurations of known geometry."""

import numpy as np
import pytest

from fibersim.observables import (
    compression,
    curvature,
    distance_to_wall,
    drift_per_flip,
    flip_times_from_samples,
    jeffery_frequency,
    poiseuille_shear_rate,
    shear_to_bending,
    tumbling_times,
)


def rod(n: int, angle: float, l0: float = 1.01, z: float = 10.0) -> np.ndarray:
    s = (np.arange(n) - (n - 1) / 2) * l0
    return np.stack([s * np.cos(angle), np.zeros(n), z + s * np.sin(angle)], axis=-1)


def test_rotating_rod_flips_every_half_turn():
    omega = 2 * np.pi / 300.0  # one full turn in 300 time units
    times = np.arange(0.0, 1000.0, 0.5)
    pos = np.stack([rod(10, omega * t + 0.1) for t in times])
    t_f = flip_times_from_samples(times, pos)
    expected = (np.pi / 2 - 0.1 + np.pi * np.arange(len(t_f))) / omega
    np.testing.assert_allclose(t_f, expected, atol=1e-3)
    np.testing.assert_allclose(tumbling_times(t_f), np.pi / omega, atol=1e-3)


@pytest.mark.parametrize("radius", [3.0, 10.0, 50.0])
def test_curvature_of_beads_on_a_circle(radius):
    n, l0 = 12, 1.01
    dphi = 2 * np.arcsin(l0 / (2 * radius))
    phi = dphi * np.arange(n)
    pos = np.stack([radius * np.sin(phi), np.zeros(n), radius * (1 - np.cos(phi))], axis=1)
    assert curvature(pos) == pytest.approx(1 / radius, rel=1e-12)


def test_straight_rod_has_no_curvature_and_known_compression():
    pos = rod(10, 0.3)
    assert curvature(pos) == pytest.approx(0.0, abs=1e-12)
    assert compression(pos) == pytest.approx(1 - 9 * 1.01 / 10)


def test_distance_to_wall_is_symmetric_and_signed_without_walls():
    assert distance_to_wall(rod(5, 0, z=10.0), 50.0) == pytest.approx(10.0)
    assert distance_to_wall(rod(5, 0, z=40.0), 50.0) == pytest.approx(10.0)
    assert distance_to_wall(rod(5, 0, z=-3.0), 50.0) == pytest.approx(-3.0)


def test_gamma_and_jeffery():
    assert shear_to_bending(5.0, 0.5, 50.0) == pytest.approx(40.0)
    g = poiseuille_shear_rate(10.0, 50.0)
    assert g == pytest.approx(8 * (25 - 10) / 2500)
    assert jeffery_frequency(g, 10.0) == pytest.approx(g / (np.pi * 10.1))


def test_drift_per_flip_is_the_slope_after_the_transient():
    z = 8.0 - 0.01 * np.arange(12.0)
    z[:2] = [3.0, 20.0]  # the start's transient, skipped
    assert drift_per_flip(z) == pytest.approx(-0.01, rel=1e-10)
    assert drift_per_flip(z, skip=0) != pytest.approx(-0.01, rel=1e-2)
    assert np.isnan(drift_per_flip(z[:4]))  # two flips after the transient: no slope
