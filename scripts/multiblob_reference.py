"""A many-body reference beyond the force–torque–stresslet far field: rigid multiblob beads.

Each bead of radius a is a rigid shell of ``n_blobs`` small blobs (icosahedral: 12, 42, 162) whose
pairwise RPY / Rotne–Prager–Blake mobility (`fibersim.hydro.rpy`, rescaled to the blob radius) resolves the
bead's higher multipoles and their many-body reflections, walls included, to the shell's resolution
(Usabiaga et al., "Hydrodynamics of suspensions of passive and active rigid particles: a rigid multiblob
approach", CAMCoS 11, 217, 2016). The shell is calibrated so a lone bead has the exact translational
mobility 1/(6πηa); the keys "12s" (the level `mbsd`'s shell) and "42s" are fitted to the sphere's translational
and stresslet resistances instead (`fibersim.hydro.multiblob.fit_sphere_shell`).

Combined with the `sd` level (``MB-SD``): the `sd` resistance plus the shells' *irreducible many-body*
part minus the FTS far field's,

    R_MB-SD = R_SD + (R_mb − R_ff) − Σ_i [R_1,mb(z_i) − R_1,ff(z_i)]
                   − Σ_all pairs [(R_2,mb − R_1,mb²) − (R_2,ff − R_1,exact²)]

with R_ff the FTS far-field resistance (J G⁻¹ J of `fibersim.hydro.stokesian`, all wall images), R_1(z) a lone
bead with the walls, R_2 − R_1² a free pair's resistance minus its two lone beads'. Every one-body (bead and
walls) and free two-body term stays `sd`'s (exact near contact, FTS far field beyond), so the change is
the many-body part only — three beads and more, a pair with a wall — resolved by the shells instead of
truncated at the stresslet. It converges with the shell resolution where the shells' own two-body terms
do not (they are worse than the FTS far field below 642 blobs). Only the (U, Ω) rows are needed:
the (U, Ω)–(U, Ω) block and the (U, Ω)–E∞ block. Beads are force-given and torque-free as in `sd`.

A check, not a level: ~36 ms per velocity evaluation for N = 10 at 12 blobs, ~140 ms at 42 (`sd`: 0.5 ms). Usage:

    python scripts/multiblob_reference.py orbit A z0 [--blobs 12 42] [--flips-before 30]
        (the sd periodic orbit near z0, then U_cm,z of sd and MB-SD along one flip)
    python scripts/multiblob_reference.py drift A z0 --blobs 12 [--flips 4]
        (MB-SD dynamics from the sd orbit's state, scipy Radau; the drift per flip against sd's)
    python scripts/multiblob_reference.py drift A z0 --blobs --triplets 12 --width 4
        (the same with `sd` plus only the many-body parts of consecutive windows of 4 beads)
    python scripts/multiblob_reference.py summary [docs/data/multiblob_drift.jsonl]
        (the planes fitted to the drift runs, as Markdown)
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from functools import cache

import numpy as np
import scipy.linalg as sla

import fibersim as fs
from fibersim.flow import bead_ambient_strain, bead_free_stream
from fibersim.hydro import multiblob as mbl
from fibersim.hydro import stokesian as sdm
from fibersim.hydro.rpy import translational_mobility
from fibersim.units import BEAD_RADIUS, VISCOSITY

A = BEAD_RADIUS


# ----------------------------------------------------------------------------- the shell of blobs


def blob_mobility(blobs: np.ndarray, a_blob: float, walls: bool, h: float) -> np.ndarray:
    """RPY (+ both walls' Rotne–Prager–Blake) mobility (3B, 3B) of blobs of radius a_blob at (B, 3).

    `fibersim.hydro.rpy` is written for radius a; the mobility is homogeneous of degree −1 in lengths, so
    M(r; a_b) = (a / a_b) M(r a / a_b; a).
    """
    s = A / a_blob
    return s * translational_mobility(np.ascontiguousarray(blobs * s), walls, h * s)


#: the shell key of the level `mbsd`'s sphere-fitted 12-blob shell; an int key is the touching shell `shell(n)`
FITTED = "12s"
#: the sphere-fitted 42-blob shell (translation and stresslet exact, rotation 0.982): a check, not the level's
FITTED_42 = "42s"


@cache
def blob_shell(key: int | str) -> tuple[np.ndarray, float]:
    """Blob offsets and radius of a shell key: 12, 42, 162, 642 the touching shells (`fibersim.hydro.multiblob.shell`,
    translation exact), "12s" the level's sphere-fitted 12 blobs and "42s" the fitted 42 blobs (translation and
    stresslet exact, `fibersim.hydro.multiblob.fit_sphere_shell`)."""
    if key == FITTED:
        return mbl.SHELL_OFFSETS, mbl.BLOB_RADIUS
    if key == FITTED_42:
        return mbl.SHELL_42S[1], mbl.BLOB42_RADIUS  # the level `mbsd42`'s, `fit_sphere_shell(42)` (tests hold it)
    return mbl.shell(int(key))


def shell_key(text: str) -> int | str:
    """A command-line shell key: "12s", "42s" or a number of blobs."""
    return text if text in (FITTED, FITTED_42) else int(text)


@cache
def _rigid_maps(n_blobs: int | str) -> tuple[np.ndarray, np.ndarray]:
    """For one bead's shell: K (3B, 6) and P (3B, 5) (`fibersim.hydro.multiblob.rigid_maps`)."""
    return mbl.rigid_maps(blob_shell(n_blobs)[0])


def multiblob_resistance(pos: np.ndarray, n_blobs: int, walls: bool, h: float) -> tuple[np.ndarray, np.ndarray]:
    """(U, Ω) rows of the multiblob resistance: R_VV (6N, 6N) and R_VE (6N, 5N) (force on held beads by E∞)."""
    q, ab = blob_shell(n_blobs)
    n = pos.shape[0]
    blobs = (pos[:, None, :] + q[None]).reshape(-1, 3)
    m = blob_mobility(blobs, ab, walls, h)
    k1, p1 = _rigid_maps(n_blobs)
    kk = sla.block_diag(*([k1] * n))
    pp = sla.block_diag(*([p1] * n))
    sol = sla.cho_solve(sla.cho_factor(m, lower=True, check_finite=False), np.hstack([kk, pp]), check_finite=False)
    r = kk.T @ sol
    return r[:, : 6 * n], r[:, 6 * n :]


# ----------------------------------------------------------------------------- the FTS / sd counterparts


def _vv_ve(res11: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(U, Ω) rows of a bead-major 11N resistance (Jeffrey–Onishi convention, as `fibersim.hydro.stokesian`)."""
    n = res11.shape[0] // 11
    vi = np.array([11 * i + k for i in range(n) for k in range(6)])
    ei = np.array([11 * i + 6 + k for i in range(n) for k in range(5)])
    return res11[np.ix_(vi, vi)], res11[np.ix_(vi, ei)]


def far_field_resistance(pos: np.ndarray, walls: bool, h: float) -> np.ndarray:
    """The FTS far-field resistance J G⁻¹ J (11N, 11N) of `fibersim.hydro.stokesian`."""
    r = np.linalg.inv(sdm.grand_mobility(np.ascontiguousarray(pos), walls, h))
    sdm._flip_strain(r)
    return r


def single_exact() -> tuple[np.ndarray, np.ndarray]:
    """A lone bead's exact (U, Ω) resistance (6, 6) and strain coupling (6, 5) (zero)."""
    pe = np.pi * VISCOSITY
    return np.diag([6 * pe * A] * 3 + [8 * pe * A**3] * 3), np.zeros((6, 5))


def _lone_bead(z: float, n_blobs: int, walls: bool, h: float) -> tuple[np.ndarray, np.ndarray]:
    """A lone bead at height z: its one-body part, multiblob minus FTS far field (with the walls' images),
    (U, Ω) rows (6, 6) and (6, 5). Without walls the far field is the exact sphere's."""
    if not walls:
        return _lone_free(n_blobs)
    p1 = np.array([[0.0, 0.0, z]])
    mvv, mve = multiblob_resistance(p1, n_blobs, walls, h)
    fvv, fve = _vv_ve(far_field_resistance(p1, walls, h))
    return mvv - fvv, mve - fve


@cache
def _lone_free(n_blobs: int) -> tuple[np.ndarray, np.ndarray]:
    """A free lone shell's resistance minus the exact sphere's, (6, 6) and (6, 5)."""
    mvv, mve = multiblob_resistance(np.zeros((1, 3)), n_blobs, False, 1.0)
    exvv, exve = single_exact()
    return mvv - exvv, mve - exve


def _pair_two_body(rv: np.ndarray, n_blobs: int) -> tuple[np.ndarray, np.ndarray]:
    """A free pair's two-body part, multiblob minus FTS far field: (R_2,mb − R_1,mb²) − (R_2,ff − R_1,exact²)."""
    d1vv, d1ve = _lone_free(n_blobs)
    mbvv, mbve = multiblob_resistance(np.array([np.zeros(3), rv]), n_blobs, False, 1.0)
    r22 = np.empty((22, 22))
    sdm.pair_far_field_resistance(np.ascontiguousarray(rv), r22)
    ffvv, ffve = _vv_ve(r22)
    return mbvv - ffvv - sla.block_diag(d1vv, d1vv), mbve - ffve - sla.block_diag(d1ve, d1ve)


def many_body_part(
    pos: np.ndarray, n_blobs: int, walls: bool, h: float, two: dict | None = None, first: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """The shells' irreducible many-body part minus the FTS far field's, (U, Ω) rows (6N, 6N), (6N, 5N):

    (R_mb − R_ff) − Σ_i [R_1,mb(z_i) − R_1,ff(z_i)] − Σ_all pairs [two-body part, mb − ff]. Every one-body
    (a bead and the walls) and free two-body term of the shells is taken out, so what is left is the part of
    three beads and more, and of a pair with a wall. ``two`` caches the pairs' parts by bead index
    (``first`` = the index of pos[0]), for windows of one fiber that share pairs.
    """
    pos = np.ascontiguousarray(pos, dtype=float)
    n = pos.shape[0]
    two = {} if two is None else two
    mbvv, mbve = multiblob_resistance(pos, n_blobs, walls, h)
    ffvv, ffve = _vv_ve(far_field_resistance(pos, walls, h))
    dvv, dve = mbvv - ffvv, mbve - ffve
    for k in range(n):
        d1vv, d1ve = _lone_bead(pos[k, 2], n_blobs, walls, h)
        dvv[6 * k : 6 * k + 6, 6 * k : 6 * k + 6] -= d1vv
        dve[6 * k : 6 * k + 6, 5 * k : 5 * k + 5] -= d1ve
    for k in range(n):
        for m in range(k + 1, n):
            key = (first + k, first + m)
            if key not in two:
                two[key] = _pair_two_body(pos[m] - pos[k], n_blobs)
            pvv, pve = two[key]
            rows, cols = np.r_[6 * k : 6 * k + 6, 6 * m : 6 * m + 6], np.r_[5 * k : 5 * k + 5, 5 * m : 5 * m + 5]
            dvv[np.ix_(rows, rows)] -= pvv
            dve[np.ix_(rows, cols)] -= pve
    return dvv, dve


def mbsd_resistance(pos: np.ndarray, n_blobs: int, walls: bool, h: float) -> tuple[np.ndarray, np.ndarray]:
    """(U, Ω) rows of R_MB-SD (6N, 6N) and (6N, 5N): `sd` plus the shells' many-body part (`many_body_part`)."""
    pos = np.ascontiguousarray(pos, dtype=float)
    vv, ve = _vv_ve(sdm.sd_resistance(pos, walls, h))
    dvv, dve = many_body_part(pos, n_blobs, walls, h)
    vv += dvv
    ve += dve
    return 0.5 * (vv + vv.T), ve


def window_resistance(
    pos: np.ndarray, n_blobs: int, walls: bool, h: float, width: int = 3
) -> tuple[np.ndarray, np.ndarray]:
    """(U, Ω) rows of `sd` plus the many-body parts of consecutive windows of ``width`` beads (free space),
    as a ``width``-body correction would add them: Σ over windows of ``width`` minus Σ over their overlaps
    (windows of ``width`` − 1 from the second bead on), so each cluster inside a window counts once."""
    pos = np.ascontiguousarray(pos, dtype=float)
    n = pos.shape[0]
    vv, ve = _vv_ve(sdm.sd_resistance(pos, walls, h))
    two: dict = {}
    terms = [(s, width, 1.0) for s in range(n - width + 1)]
    if width > 3:
        terms += [(s, width - 1, -1.0) for s in range(1, n - width + 1)]
    for s, w, sign in terms:
        dvv, dve = many_body_part(pos[s : s + w], n_blobs, False, h, two, s)
        rows, cols = np.r_[6 * s : 6 * (s + w)], np.r_[5 * s : 5 * (s + w)]
        vv[np.ix_(rows, rows)] += sign * dvv
        ve[np.ix_(rows, cols)] += sign * dve
    return 0.5 * (vv + vv.T), ve


def mobility_and_ambient(pos: np.ndarray, resist, flow: np.ndarray):
    """``(M (3N, 3N), U_amb (3N,))`` of force-given, torque-free beads for a (U, Ω)-row resistance ``resist(pos)``.

    The bead velocities are M·F + U_amb: one solve of the (U, Ω) rows for the 3N unit forces and the
    ambient strain's stresslet coupling R_VE·E∞ together, then the free stream at the bead centres.
    """
    pos = np.ascontiguousarray(pos, dtype=float)
    n = pos.shape[0]
    vv, ve = resist(pos)
    rhs = np.zeros((6 * n, 3 * n + 1))
    for i in range(n):
        rhs[6 * i : 6 * i + 3, 3 * i : 3 * i + 3] = np.eye(3)
    rhs[:, -1] = ve @ bead_ambient_strain(pos, flow)
    x = np.linalg.solve(vv, rhs).reshape(n, 6, 3 * n + 1)[:, :3, :].reshape(3 * n, 3 * n + 1)
    return x[:, :-1], x[:, -1] + bead_free_stream(pos, flow, True)


def velocity(pos: np.ndarray, force: np.ndarray, resist, walls: bool, h: float, flow: np.ndarray) -> np.ndarray:
    """Bead velocities (N, 3) of force-given, torque-free beads for a (U, Ω)-row resistance ``resist(pos)``."""
    m, u_amb = mobility_and_ambient(pos, resist, flow)
    return (m @ np.ravel(force) + u_amb).reshape(-1, 3)


def fiber_velocity(pos: np.ndarray, model: fs.FiberModel, resist) -> np.ndarray:
    """Bead velocities (N, 3) of the fiber ``model`` at pos (N, 3) under its elastic forces, for ``resist``."""
    pos = np.ascontiguousarray(pos, dtype=float)
    force = fs.forces.elastic_force(pos, model.k, model.l0, model.A)
    return velocity(pos, force, resist, model.walls, model.h, model.flow.coefficients)


def sd_resistance_rows(walls: bool, h: float):
    """``resist(pos)`` of the `sd` level itself (the reference's baseline)."""
    return lambda pos: _vv_ve(sdm.sd_resistance(pos, walls, h))


def mbsd_resistance_rows(n_blobs: int, walls: bool, h: float):
    """``resist(pos)`` of MB-SD at a shell resolution."""
    return lambda pos: mbsd_resistance(pos, n_blobs, walls, h)


# ----------------------------------------------------------------------------- experiments


def periodic_state(a_bend: float, z0: float, flips: int) -> tuple[fs.Simulation, np.ndarray, np.ndarray]:
    """An `sd` run from a straight fiber at z0 through ``flips`` flips; then one more flip sampled every 1 t0."""
    sim = fs.Simulation(fs.FiberModel(N=10, A=a_bend, z0=z0, hydrodynamics="sd"))
    while len(sim.flips) < flips:
        sim.advance(sim.time + 500.0, 500.0)
    t_start = sim.flips[-1].time
    sim2 = fs.Simulation(sim.model, positions=sim.flips[-1].positions, time=t_start)
    ts, ps = [], []
    while len(sim2.flips) < 2:  # the flip at the start may be found again; sample to the next one
        t, p = sim2.advance(sim2.time + 50.0, 1.0)
        ts.append(t)
        ps.append(p)
    t, p = np.concatenate(ts), np.concatenate(ps)
    keep = t <= sim2.flips[-1].time
    return sim2, t[keep], p[keep]


def orbit(args) -> None:
    """U_cm,z of sd and of MB-SD along one sd flip near the plane; the integrated difference per flip."""
    model = fs.FiberModel(N=10, A=args.A, z0=args.z0, hydrodynamics="sd")
    sim, t, p = periodic_state(args.A, args.z0, args.flips_before)
    z_f = [f.z_f for f in sim.flips]
    print(f"A={args.A} z0={args.z0}: one flip {t[0]:.1f}–{t[-1]:.1f} ({len(t)} samples), z_f {z_f}")
    res = {"A": args.A, "z0": args.z0, "t": t.tolist(), "z_f": z_f}
    for name, resist in [("sd", sd_resistance_rows(True, model.h))] + [
        (f"mb{nb_}", mbsd_resistance_rows(nb_, True, model.h)) for nb_ in args.blobs
    ]:
        t0 = time.perf_counter()
        u = np.array([fiber_velocity(pi, model, resist).mean(axis=0) for pi in p[:: args.every]])
        dt = time.perf_counter() - t0
        tt = t[:: args.every]
        zint = float(np.trapezoid(u[:, 2], tt))
        res[name] = {"ucm": u.tolist(), "dz": zint, "s_per_eval": dt / len(tt)}
        print(f"  {name}: ∫U_cm,z dt over the flip = {zint:+.6f}   ({dt / len(tt) * 1e3:.1f} ms per evaluation)")
        sys.stdout.flush()
    if args.out:
        with open(args.out, "a") as fh:
            fh.write(json.dumps({"kind": "orbit", **res}) + "\n")


def radau_flips(
    pos0: np.ndarray, t0: float, model: fs.FiberModel, resist, flips: int, t_max: float, rtol: float
) -> dict:
    """Integrate dr/dt = U (``resist``) with scipy's Radau from pos0 until ``flips`` flips; flip times and z_f.

    The Jacobian is the `sd` level's W-method Jacobian (M K + ∂v0/∂r): exact enough for Radau's Newton steps.
    """
    from scipy.integrate import solve_ivp

    from fibersim import integrate as ig
    from fibersim.observables import distance_to_wall

    n, h, flow = model.N, model.h, model.flow.coefficients
    elastic = np.array([model.k, model.l0, model.A])
    code = model.hydro_code

    def fun(_t, y):
        return fiber_velocity(y.reshape(n, 3), model, resist).ravel()

    def jac(_t, y):
        return ig.rhs_and_jacobian(np.ascontiguousarray(y), code, model.walls, h, flow, elastic)[1]

    def flip(_t, y):
        return ig.flip_function(np.ascontiguousarray(y))

    y0 = np.array(pos0, dtype=float)
    y0[:, 0] -= y0[:, 0].mean()
    out_t, out_z, t, y = [], [], t0, y0.ravel()
    w0 = time.perf_counter()
    nfev = 0
    while len(out_t) < flips and t < t0 + t_max:
        sol = solve_ivp(fun, (t, t + 200.0), y, method="Radau", jac=jac, rtol=rtol, atol=rtol,
                        events=flip)  # fmt: skip
        nfev += sol.nfev
        for te, ye in zip(sol.t_events[0], sol.y_events[0], strict=True):
            if te > t0 + 1.0:
                out_t.append(float(te))
                out_z.append(float(distance_to_wall(ye.reshape(n, 3), h)))
        t, y = float(sol.t[-1]), sol.y[:, -1]
        y = y.reshape(n, 3)
        y[:, 0] -= y[:, 0].mean()
        y = y.ravel()
        print(f"    t = {t:.0f}: {len(out_t)} flips, {nfev} evaluations, {time.perf_counter() - w0:.0f} s")
        sys.stdout.flush()
    return {"t_f": out_t, "z_f": out_z, "nfev": nfev, "wall_s": time.perf_counter() - w0}


def drift(args) -> None:
    """From a flip on the sd periodic orbit near z0: z_f over ``--flips`` more flips, sd and MB-SD (Radau)."""
    model = fs.FiberModel(N=10, A=args.A, z0=args.z0, hydrodynamics="sd")
    sim, _, _ = periodic_state(args.A, args.z0, args.flips_before)
    start = sim.flips[0]
    print(f"A={args.A} z0={args.z0}: start at the flip t = {start.time:.1f}, z_f = {start.z_f:.6f}")
    res = {"A": args.A, "z0": args.z0, "t_start": start.time, "z_start": start.z_f, "rtol": args.rtol}
    runs = [("sd-radau", sd_resistance_rows(True, model.h))] if args.check else []
    runs += [(f"mb{nb_}", mbsd_resistance_rows(nb_, True, model.h)) for nb_ in args.blobs]
    runs += [
        (f"win{args.width}-{nb_}", lambda p, nb_=nb_: window_resistance(p, nb_, True, model.h, args.width))
        for nb_ in args.triplets
    ]
    ref = fs.Simulation(model, positions=start.positions, time=start.time)
    while len([f for f in ref.flips if f.time > start.time + 1.0]) < args.flips:
        ref.advance(ref.time + 200.0, 200.0)
    fl = [f for f in ref.flips if f.time > start.time + 1.0][: args.flips]
    res["sd"] = {"t_f": [f.time for f in fl], "z_f": [f.z_f for f in fl]}
    print(f"  sd (stepper): z_f {[round(f.z_f, 6) for f in fl]}")
    # default: 1.5 × the sd run's time to the same flip (near the centreline a flip takes ~4000 t0; a fixed
    # 3000 per flip once ended a 69-minute 162-blob run at A = 0.05, z0 = 22.24 short of its flip)
    t_max = args.t_max or 1.5 * (fl[-1].time - start.time)
    for name, resist in runs:
        r = radau_flips(start.positions, start.time, model, resist, args.flips, t_max, args.rtol)
        res[name] = r
        print(f"  {name}: z_f {[round(z, 6) for z in r['z_f']]}  ({r['nfev']} evaluations, {r['wall_s']:.0f} s)")
        if args.out:
            with open(args.out, "a") as fh:
                fh.write(json.dumps({"kind": "drift", "name": name, **res}) + "\n")


def fit_plane(z_f: list[float], skip: int = 2) -> tuple[float, float, float]:
    """The plane z_c, its fit error and the contraction q of ``z_n = z_c − B qⁿ`` fitted to flips skip… ."""
    from scipy.optimize import curve_fit

    z = np.asarray(z_f, dtype=float)
    n = np.arange(z.size)
    guess = (z[-1] + 5.0 * (z[-1] - z[-2]), z[-1] - z[skip], 0.85)
    p, cov = curve_fit(lambda k, zc, b, q: zc - b * q**k, n[skip:], z[skip:], p0=guess, maxfev=20000)
    return float(p[0]), float(np.sqrt(cov[0, 0])), float(p[2])


def _run_label(name: str) -> str:
    """'mb12' → '12', 'tri12' → 'triplets, 12', 'win4-12' → 'windows of 4, 12'."""
    if name.startswith("win"):
        width, blobs = name[3:].split("-")
        return ("triplets" if width == "3" else f"windows of {width}") + f", {blobs}"
    return name.replace("mb", "").replace("tri", "triplets, ")


def summary(path: str) -> str:
    """Markdown rows: per drift run, the `sd` plane it starts from, the MB-SD plane fitted, the paper's."""
    from fibersim.planes.reference import PAPER_ZC_N10_WALLS

    found = []
    rows = [
        "| A | blobs | flips | `sd` plane (start) | MB-SD last z_f | MB-SD plane (fit) | q | shift | paper | MB-SD vs paper |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for line in open(path):
        r = json.loads(line)
        if r.get("kind") != "drift" or r["name"].startswith("sd") or len(r[r["name"]]["z_f"]) < 5:
            continue
        z = r[r["name"]]["z_f"]
        zc, _, q = fit_plane(z)
        paper = min((zp for zp, _ in PAPER_ZC_N10_WALLS.get(r["A"], [])), key=lambda zp: abs(zp - zc), default=None)
        diff = f"{100 * (zc - paper) / paper:+.1f} %" if paper else ""
        found.append(
            (
                r["name"][:3],
                r["A"],
                len(z),
                f"| {r['A']:g} | {_run_label(r['name'])} | {len(z)} | {r['z_start']:.3f} | {z[-1]:.3f} | {zc:.3f} "
                f"| {q:.3f} | {zc - r['z_start']:+.3f} | {paper or ''} | {diff} |",
            )
        )
    return "\n".join(rows + [row for *_, row in sorted(found)])


def first_flip_shares(path: str) -> str:
    """Markdown rows: per A, the first flip's z_f drift and interval of MB-SD at each shell resolution, each
    many-body part over `sd` as a share of the 12-blob one (the plane shift's proxy across resolutions)."""
    first: dict = {}
    for line in open(path):
        r = json.loads(line)
        name = r.get("name", "")
        if r.get("kind") != "drift" or not name.startswith("mb"):
            continue
        run = r[name]
        sd_dz, sd_tau = r["sd"]["z_f"][0] - r["z_start"], r["sd"]["t_f"][0] - r["t_start"]
        first.setdefault(r["A"], {})[name[2:]] = (
            run["z_f"][0] - r["z_start"] - sd_dz,
            run["t_f"][0] - r["t_start"] - sd_tau,
            sd_tau,
        )
    rows = [
        "| A | blobs | first-flip drift over `sd` | share of 12 blobs | flip interval over `sd` (`sd`) | share |",
        "|---|---|---|---|---|---|",
    ]
    for a in sorted(first):
        ref = first[a].get("12")
        for nb_, (dz, dtau, sd_tau) in sorted(first[a].items(), key=lambda kv: (int(kv[0].rstrip("s")), kv[0])):
            share = f"{dz / ref[0]:.3f} | {dtau:+.1f} ({sd_tau:.1f}) | {dtau / ref[1]:.3f}" if ref else "| |"
            rows.append(f"| {a:g} | {nb_} | {dz:+.5f} | {share} |")
    return "\n".join(rows)


def main() -> None:
    if sys.argv[1:2] == ["summary"]:
        path = sys.argv[2] if len(sys.argv) > 2 else "docs/data/multiblob_drift.jsonl"
        print(summary(path) + "\n\nFirst flip from the `sd` orbit, by shell resolution:\n\n" + first_flip_shares(path))
        return
    p = argparse.ArgumentParser()
    p.add_argument("what", choices=["orbit", "drift"])
    p.add_argument("A", type=float)
    p.add_argument("z0", type=float)
    p.add_argument("--blobs", type=shell_key, nargs="*", default=[12, 42], help='blobs per shell; "12s": the level\'s')
    p.add_argument("--flips", type=int, default=4)
    p.add_argument("--every", type=int, default=1)
    p.add_argument("--triplets", type=shell_key, nargs="*", default=[], help="shells for sd + windows only")
    p.add_argument("--width", type=int, default=3, help="beads per window for --triplets (3: triplets)")
    p.add_argument("--flips-before", type=int, default=30)
    p.add_argument(
        "--t-max", type=float, default=0.0, help="t0 of MB-SD at most (default 1.5 × sd's time to the flips)"
    )
    p.add_argument("--rtol", type=float, default=1e-8, help="Radau's rtol = atol")
    p.add_argument("--check", action="store_true", help="also integrate sd itself with Radau (the baseline)")
    p.add_argument("--out", default="")
    args = p.parse_args()
    {"orbit": orbit, "drift": drift}[args.what](args)


if __name__ == "__main__":
    main()
