"""Observables of the paper (model.md §5).

Positions are arrays of shape (..., N, 3); lengths in bead diameters, times in t0.
"""

from __future__ import annotations

import numpy as np


def centre_height(pos: np.ndarray) -> np.ndarray:
    """Height z̄ of the centre of mass, shape (...)."""
    return np.asarray(pos)[..., 2].mean(axis=-1)


def distance_to_wall(pos: np.ndarray, h: float) -> np.ndarray:
    """``z_m = min(z̄, h - z̄)``: centre-of-mass distance to the closer wall (or v0 = 0 plane)."""
    zbar = centre_height(pos)
    return np.minimum(zbar, h - zbar)


def end_to_end(pos: np.ndarray) -> np.ndarray:
    """End-to-end vector ``r_N - r_1``, shape (..., 3)."""
    pos = np.asarray(pos)
    return pos[..., -1, :] - pos[..., 0, :]


def curvature(pos: np.ndarray) -> np.ndarray:
    """Mean curvature ``κ = (1/(N-2)) Σ_i 1/R_i`` over circles through beads i-1, i, i+1."""
    pos = np.asarray(pos, dtype=float)
    t1 = pos[..., 1:-1, :] - pos[..., :-2, :]
    t2 = pos[..., 2:, :] - pos[..., 1:-1, :]
    chord = pos[..., 2:, :] - pos[..., :-2, :]
    cross = np.linalg.norm(np.cross(t1, t2), axis=-1)
    denom = np.linalg.norm(t1, axis=-1) * np.linalg.norm(t2, axis=-1) * np.linalg.norm(chord, axis=-1)
    return (2.0 * cross / denom).mean(axis=-1)


def compression(pos: np.ndarray) -> np.ndarray:
    """Fractional compression ``α = 1 - δ/N``, δ the end-to-end distance."""
    n = np.asarray(pos).shape[-2]
    return 1.0 - np.linalg.norm(end_to_end(pos), axis=-1) / n


def shear_to_bending(z_f: np.ndarray | float, A: float, h: float) -> np.ndarray | float:
    """Shear-to-bending number ``Γ = (h/2 - z_f) / A``."""
    return (h / 2.0 - np.asarray(z_f)) / A


def poiseuille_shear_rate(z: np.ndarray | float, h: float) -> np.ndarray | float:
    """Shear rate of the channel flow ``γ̇(z) = 4 (h - 2z) / h²``."""
    return 4.0 * (h - 2.0 * np.asarray(z)) / (h * h)


def jeffery_frequency(shear_rate: np.ndarray | float, aspect_ratio: float) -> np.ndarray | float:
    """Jeffery tumbling frequency ``1/τ_J = γ̇ / (π (r_e + 1/r_e))`` (one flip = half a period)."""
    return np.abs(shear_rate) / (np.pi * (aspect_ratio + 1.0 / aspect_ratio))


def tumbling_times(flip_times: np.ndarray) -> np.ndarray:
    """Tumbling times ``τ_n = t_f(n+1) - t_f(n)``, one fewer than the flips."""
    return np.diff(np.asarray(flip_times, dtype=float))


def drift_per_flip(z_f: np.ndarray, skip: int = 2) -> float:
    """Drift of the flip heights per flip (diameters/flip): the slope of a line through z_f (F,) from flip
    ``skip`` on (the first flips carry the start's transient); NaN with fewer than ``skip + 3`` flips."""
    z = np.asarray(z_f, dtype=float)[skip:]
    if len(z) < 3:
        return float("nan")
    return float(np.polyfit(np.arange(len(z)), z, 1)[0])


def flip_times_from_samples(times: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """Flip instants from sampled positions (S, N, 3): zeros of x_N - x_1, linearly interpolated.

    The simulation locates flips on its dense output; this is for trajectories
    from elsewhere (or saved ones), accurate to O(Δt²) of the sampling.
    """
    times = np.asarray(times, dtype=float)
    ex = end_to_end(positions)[..., 0]
    idx = np.nonzero(np.signbit(ex[1:]) != np.signbit(ex[:-1]))[0]
    t0, t1, g0, g1 = times[idx], times[idx + 1], ex[idx], ex[idx + 1]
    return t0 - g0 * (t1 - t0) / (g1 - g0)
