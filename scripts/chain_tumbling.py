"""How fast a rigid straight bead chain tumbles in simple shear, level by level (docs/results.md §7).

A straight chain of N spheres is a body of revolution, so as a rigid body in the shear u = γ̇ z x̂ it
turns as Jeffery's ellipsoid of some equivalent aspect ratio r_e (Bretherton 1962): with φ its angle
from the flow direction, |φ̇| = γ̇ (r_e² sin²φ + cos²φ) / (r_e² + 1). So two instantaneous rigid-body
solves, aligned with the flow (φ = 0) and across it (φ = π/2), give r_e² = Ω(π/2) / Ω(0) and the
half period τ = π (r_e + 1/r_e) / γ̇ — no time integration. Beads are torque-free as in the model
(each spins freely; the chain is rigid in its bead centres only), and the chain is in free space.

Rigid-body solve (least squares: a spin about the chain's axis moves no centre): bead velocities V = U_amb + M F (the level's effective mobility and ambient velocity),
V_i = U + Ω × r_i, Σ F_i = 0, Σ r_i × F_i = 0, so (U, Ω) = (Kᵀ R K)⁻¹ Kᵀ R U_amb with R = M⁻¹.

The levels: the package's `rpy`, `fts`, `sd`, `mbsd` (sphere-fitted 12-blob shells) and the reference's MB-SD
(`scripts/multiblob_reference.py`) with touching shells of 12, 42 and 162 blobs (642 on a large machine), which
tell how far a 12-blob many-body part is from resolved. Usage:

    python scripts/chain_tumbling.py [--N 10] [--blobs 12 42 162]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import fibersim as fs
from fibersim.hydro.velocity import mobility_and_ambient
from fibersim.units import HYDRO_CODE

if not __package__:  # run as a file: the repository root makes `scripts` importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from scripts import multiblob_reference as mb  # noqa: E402

SHEAR = fs.simple_shear(1.0).coefficients  # γ̇ = 1: rates below are in units of γ̇


def straight_chain(n: int, l0: float, phi: float) -> np.ndarray:
    """Bead centres (n, 3) of a straight chain centred at the origin, at angle ``phi`` from x in the x–z plane."""
    s = (np.arange(n) - (n - 1) / 2.0) * l0
    return np.stack([s * np.cos(phi), np.zeros(n), s * np.sin(phi)], axis=1)


def package_response(level: str):
    """``response(pos) -> (M (3N, 3N), U_amb (3N,))`` of a package level in free space."""
    code = HYDRO_CODE[level]
    return lambda pos: mobility_and_ambient(np.ascontiguousarray(pos), code, False, 1.0, SHEAR)


def reference_response(n_blobs: int | str):
    """``response(pos)`` of the reference's MB-SD at a shell resolution, free space."""
    resist = mb.mbsd_resistance_rows(n_blobs, False, 1.0)
    return lambda pos: mb.mobility_and_ambient(pos, resist, SHEAR)


def rigid_rotation(pos: np.ndarray, response) -> np.ndarray:
    """Angular velocity Ω (3,) of the chain at ``pos`` (N, 3) moving as a rigid body (force- and torque-free)."""
    m, u_amb = response(pos)
    n = pos.shape[0]
    r = pos - pos.mean(axis=0)
    k = np.zeros((3 * n, 6))
    for i in range(n):
        k[3 * i : 3 * i + 3, :3] = np.eye(3)
        x, y, z = r[i]
        k[3 * i : 3 * i + 3, 3:] = [[0, z, -y], [-z, 0, x], [y, -x, 0]]  # Ω × r_i
    res = np.linalg.inv(0.5 * (m + m.T))
    # a spin about the chain's own axis moves no bead centre (beads are torque-free): that null direction
    # of Kᵀ R K is left at zero by the least-squares solve
    xi = np.linalg.lstsq(k.T @ res @ k, k.T @ res @ u_amb, rcond=1e-10)[0]
    return xi[3:]


def jeffery(n: int, l0: float, response) -> dict:
    """Equivalent aspect ratio, half period τ (units 1/γ̇) and τ / τ_J(r_e = N) of the rigid chain."""
    w0 = abs(rigid_rotation(straight_chain(n, l0, 0.0), response)[1])
    w90 = abs(rigid_rotation(straight_chain(n, l0, np.pi / 2), response)[1])
    if w0 == 0.0:  # `rpy`: an aligned chain of torque-free monopoles does not turn (infinite period)
        return {"omega_0": w0, "omega_90": w90, "sum": w0 + w90, "r_e": np.inf, "tau": np.inf, "tau_over_tau_J": np.inf}
    r_e = float(np.sqrt(w90 / w0))
    tau = np.pi * (r_e + 1.0 / r_e)
    tau_j = np.pi * (n + 1.0 / n)
    return {"omega_0": w0, "omega_90": w90, "sum": w0 + w90, "r_e": r_e, "tau": tau, "tau_over_tau_J": tau / tau_j}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--N", type=int, default=10)
    ap.add_argument("--l0", type=float, default=fs.FiberModel.param.l0.default)
    ap.add_argument("--blobs", type=mb.shell_key, nargs="*", default=[12, 42, 162], help='shells; "12s": the level\'s')
    args = ap.parse_args()
    rows = [(lv, package_response(lv)) for lv in ("rpy", "fts", "sd", "mbsd", "mbsd42")]
    rows += [(f"MB-SD {b} blobs", reference_response(b)) for b in args.blobs]
    print(f"rigid straight chain, N = {args.N}, l0 = {args.l0}, free space, simple shear (γ̇ = 1)\n")
    print("| level | Ω(0)/γ̇ | Ω(π/2)/γ̇ | sum | r_e | τ γ̇ | τ/τ_J (r_e = N) | s |")
    print("|---|---|---|---|---|---|---|---|")
    for name, resp in rows:
        t = time.perf_counter()
        j = jeffery(args.N, args.l0, resp)
        print(
            f"| {name} | {j['omega_0']:.6f} | {j['omega_90']:.6f} | {j['sum']:.6f} | {j['r_e']:.4f} | "
            f"{j['tau']:.3f} | {j['tau_over_tau_J']:.4f} | {time.perf_counter() - t:.1f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
