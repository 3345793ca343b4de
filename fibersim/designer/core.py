"""`design`: physical fiber populations in a channel → their planes, migration estimates and separations."""

from __future__ import annotations

import math

import numpy as np

from ..model import FiberModel
from . import lookup, migration
from .errors import DesignError
from .populations import Channel, Fiber
from .result import Design, Migration, Plane, Population, Separation
from .units import A_CHECKED, ROUNDING_NOTE, Reduced, length_of_beads, reduce, thermal_numbers

#: Brownian motion matters (and the model, which neglects it, does not apply) below these
PERSISTENCE_MIN = 100.0  #: persistence length EI/(k_B T) over the fiber length
PECLET_MIN = 1000.0  #: rotational Péclet number γ̇_wall / D_r
#: inertia matters above this channel Reynolds number ρ v_m H / η
REYNOLDS_MAX = 1.0
#: a split is called separating when both outlets are at least this pure
PURITY_TARGET = 0.95


def _check_options(inlet, n_inlets, fraction, tolerance, t_end, hydro) -> tuple[tuple[float, float], str]:
    try:
        lo, hi = (float(v) for v in inlet)
    except (TypeError, ValueError):
        raise DesignError(f"inlet = {inlet!r} must be two fractions of H (lo, hi) with 0 < lo ≤ hi ≤ 0.5") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi <= 0.5):
        raise DesignError(f"inlet = ({lo:g}, {hi:g}) must satisfy 0 < lo ≤ hi ≤ 0.5 (fractions of H from the wall)")
    if isinstance(n_inlets, bool) or not isinstance(n_inlets, int | np.integer) or not 1 <= n_inlets <= 200:
        raise DesignError(f"n_inlets = {n_inlets!r} must be an integer 1 … 200")
    for name, v, top in (("fraction", fraction, 1.0), ("tolerance", tolerance, 0.5)):
        if not (isinstance(v, int | float) and math.isfinite(v) and 0 < v <= top):
            raise DesignError(f"{name} = {v!r} must satisfy 0 < {name} ≤ {top:g}")
    if t_end is not None and not (isinstance(t_end, int | float) and math.isfinite(t_end) and t_end > 0):
        raise DesignError(f"t_end = {t_end!r} must be a finite time > 0 in seconds")
    level = lookup.default_level() if hydro is None else hydro
    if level not in FiberModel.param.hydrodynamics.objects:
        raise DesignError(
            f"hydro = {level!r} is not a hydrodynamic level; "
            f"choose one of {tuple(FiberModel.param.hydrodynamics.objects)}"
        )
    return (lo, hi), level


def warnings_for(fiber: Fiber, channel: Channel, r: Reduced, level: str) -> list[str]:
    """What the model leaves out that matters for this population: rounding of N, inertia, Brownian motion."""
    out = []
    if abs(r.rounding) > ROUNDING_NOTE:
        out.append(
            f"length {fiber.length * 1e6:.4g} µm is L/d = {fiber.length / fiber.diameter:.4g} diameters: N = {r.N} "
            f"beads model {length_of_beads(r.N) * fiber.diameter * 1e6:.4g} µm ({100 * r.rounding:+.1f} %)"
        )
    if r.reynolds > REYNOLDS_MAX:
        out.append(
            f"Reynolds number ρ v_m H / η = {r.reynolds:.3g} > {REYNOLDS_MAX:g}: inertia, which the Stokes model "
            "neglects, moves particles too (inertial migration); the planes below ignore it"
        )
    th = thermal_numbers(fiber, channel)
    if th["persistence_over_length"] < PERSISTENCE_MIN or th["peclet"] < PECLET_MIN:
        out.append(
            f"the model neglects Brownian motion, which matters here: persistence length EI/(k_B T) = "
            f"{th['persistence_over_length']:.3g} L (want ≫ {PERSISTENCE_MIN:g} L), rotational Péclet number "
            f"γ̇_wall/D_r = {th['peclet']:.3g} (want ≫ {PECLET_MIN:g}); thermal fluctuations blur or erase the planes"
        )
    if r.A > A_CHECKED:
        out.append(f"A = {r.A:.3g} > {A_CHECKED:g}: stiffer than any checked fiber; the finder's runs are slow")
    if level == "none":
        out.append("hydrodynamics 'none' (free draining) has no migration: no plane is expected")
    return out


def _planes_for(N, A, h, walls, level, d_um, opts) -> tuple[list[Plane], str, str]:
    got = lookup.table_planes(N, A, h, walls, level)
    if got is None:
        got = lookup.finder_planes(
            N, A, h, walls, level, cache=opts["cache_dir"], scheduler=opts["scheduler"], budget=opts["budget"],
            progress=opts["progress"],
        )  # fmt: skip
    rows, source, status = got
    planes = []
    for p in rows:
        ie = float(p.get("interpolation_error", 0.0))
        err = math.hypot(p["error"], ie) if math.isfinite(ie) else float("nan")
        planes.append(
            Plane(
                z_c=p["z_c"],
                error=err,
                mode=p["mode"],
                stability="stable",
                h=h,
                d_um=d_um,
                source=source,
                interpolation_error=ie,
                note=p.get("note", ""),
            )  # fmt: skip
        )
    return planes, source, status


def _spread(fiber: Fiber, channel: Channel, pop: Population, walls, level, opts) -> tuple[float, list[str]]:
    """Half the change of the nearest plane over L ± σ (µm), and notes."""
    if fiber.length_spread == 0 or not pop.planes:
        return 0.0, []
    zs, notes = [], []
    for sign in (-1, 1):
        L = fiber.length + sign * fiber.length_spread
        try:
            r = reduce(fiber.with_length(L), channel)
        except DesignError as exc:
            return float("nan"), [f"length spread: L = {L * 1e6:.4g} µm is outside the model ({exc})"]
        if r.N == pop.N:
            zs.append([p.z_c for p in pop.planes])
            continue
        planes, _, _ = _planes_for(r.N, r.A, r.h, walls, level, pop.d_um, opts)
        zs.append([p.z_c for p in planes])
    if not zs[0] or not zs[1]:
        return float("nan"), ["length spread: no plane at one end of L ± σ"]
    main = pop.planes[0].z_c if len(pop.planes) == 1 else None
    if main is None:
        notes.append("length spread taken at the lowest plane")
        main = pop.planes[0].z_c
    lo = min(zs[0], key=lambda z: abs(z - main))
    hi = min(zs[1], key=lambda z: abs(z - main))
    return abs(hi - lo) / 2 * pop.d_um, notes


def _migration(pop: Population, r: Reduced, walls, level, opts) -> Migration:
    scale = r.scale
    h = r.h
    t_end = opts["t_end"] / r.t0 if opts["t_end"] is not None else migration.DEFAULT_T_END
    starts = migration.inlet_heights(opts["inlet"], opts["n_inlets"], h, pop.N)
    tol = opts["tolerance"] * h
    zc = [p.z_c for p in pop.planes]
    runs, arrivals, lengths, which, events = [], [], [], [], []
    for z0 in starts:
        run = migration.start_run(pop.N, pop.A, h, walls, level, float(z0), t_end, opts["cache_dir"])
        runs.append(run)
        ta, j = migration.arrival(run["t"], run["z"], zc, tol)
        if run["event"] != "t_end":
            ta, j = None, None
        arrivals.append(ta)
        which.append(j)
        events.append(run["event"])
        lengths.append(None if ta is None else float(np.interp(ta, run["t"], run["x"])))
    grid = np.linspace(0.0, t_end, migration.KEPT_SAMPLES)
    z_um = np.full((len(starts), len(grid)), np.nan)
    x_mm = np.full_like(z_um, np.nan)
    for i, run in enumerate(runs):
        if len(run["t"]):
            inside = grid <= run["t"][-1]
            z_um[i, inside] = np.interp(grid[inside], run["t"], run["z"]) * pop.d_um
            x_mm[i, inside] = np.interp(grid[inside], run["t"], run["x"]) * pop.d_um * 1e-3
    t_a = migration.quantile_arrival(arrivals, opts["fraction"])
    x_a = migration.quantile_arrival(lengths, opts["fraction"])
    return Migration(
        t_s=grid * scale.time_s, inlets_um=starts * pop.d_um, z_um=z_um, x_mm=x_mm,
        arrival_time_s=None if t_a is None else scale.to_seconds(t_a),
        arrival_length_mm=None if x_a is None else scale.to_micrometres(x_a) * 1e-3,
        arrived_fraction=sum(a is not None for a in arrivals) / len(arrivals), fraction=opts["fraction"],
        tolerance_um=tol * pop.d_um, t_end_s=scale.to_seconds(t_end),
        arrivals_s=[None if a is None else scale.to_seconds(a) for a in arrivals], plane_of_start=which,
        events=events,
    )  # fmt: skip


def _cdf(x: np.ndarray) -> np.ndarray:
    from scipy.special import ndtr

    return ndtr(x)


def _components(pop: Population, tol_um: float) -> list[tuple[float, float, float]]:
    """(z_um, σ_um, weight) per plane: σ from the plane's error, the length spread and the tolerance band."""
    if not pop.planes:
        return []
    m = pop.migration
    counts = np.ones(len(pop.planes))
    if m is not None and any(j is not None for j in m.plane_of_start):
        counts = np.array([sum(j == i for j in m.plane_of_start) for i in range(len(pop.planes))], float)
    w = counts / counts.sum()
    spread = pop.spread_um if math.isfinite(pop.spread_um) else 0.0
    return [
        (p.z_c_um, math.sqrt((p.error_um if math.isfinite(p.error_um) else 0.0) ** 2 + spread**2 + tol_um**2 / 3),
         float(wi))
        for p, wi in zip(pop.planes, w, strict=True)
        if wi > 0
    ]  # fmt: skip


def _purity(lower, upper, s: np.ndarray) -> np.ndarray:
    """The worse outlet's purity of a split at heights ``s`` (µm) between two mixtures (equal feeds)."""
    a_low = sum(w * _cdf((s - z) / sig) for z, sig, w in lower)
    b_low = sum(w * _cdf((s - z) / sig) for z, sig, w in upper)
    with np.errstate(invalid="ignore", divide="ignore"):
        p_low = np.where(a_low + b_low > 0, a_low / (a_low + b_low), 0.0)
        p_high = np.where(2 - a_low - b_low > 0, (1 - b_low) / (2 - a_low - b_low), 0.0)
    return np.minimum(p_low, p_high)


def _separation(p: Population, q: Population, channel: Channel, opts) -> Separation:
    tol_um = opts["tolerance"] * channel.width * 1e6
    ca, cb = _components(p, tol_um), _components(q, tol_um)
    if not ca or not cb:
        return Separation(
            p.name, q.name, float("nan"), float("nan"), False, None, None, None, "a population has no plane"
        )
    mean_a = sum(z * w for z, _, w in ca)
    mean_b = sum(z * w for z, _, w in cb)
    lower, upper = (ca, cb) if mean_a <= mean_b else (cb, ca)
    pairs = [(abs(za - zb), math.hypot(sa, sb)) for za, sa, _ in ca for zb, sb, _ in cb]
    gap, spread = min(pairs)
    if opts["split_height"] is not None:
        s = np.array([opts["split_height"] * 1e6])
    else:
        zs = [z for z, _, _ in ca + cb]
        s = np.linspace(min(zs), max(zs), 2001)
    pur = _purity(lower, upper, s)
    k = int(np.argmax(pur))
    purity, split = float(pur[k]), float(s[k])
    lengths = [pop.migration.arrival_length_mm if pop.migration is not None else None for pop in (p, q)]
    length = None if any(v is None for v in lengths) else max(lengths)
    note = "" if mean_a <= mean_b else f"{q.name} gathers nearer the wall"
    return Separation(p.name, q.name, gap, spread, purity >= PURITY_TARGET, split, purity, length, note)


def _verdict(pops: list[Population], seps: list[Separation], migrate: bool) -> str:
    def where(pop: Population) -> str:
        if not pop.planes:
            return f"{pop.name} has no plane"
        zs = " and ".join(f"{pl.z_c_um:.4g} ± {pl.error_um:.2g} µm" for pl in pop.planes)
        return f"{pop.name} gathers at {zs} from the wall"

    def length(v) -> str:
        if v is not None:
            return f" after {v:.3g} mm of channel"
        return " (channel length not estimated)" if not migrate else " (channel length: not reached in the runs)"

    if len(pops) == 1:
        m = pops[0].migration
        return (
            where(pops[0])
            + ("" if m is None and not migrate else length(None if m is None else m.arrival_length_mm))
            + "."
        )
    parts = []
    for s in seps:
        if s.purity is None:
            parts.append(f"{s.a} and {s.b} cannot be compared ({s.note})")
        elif s.separable:
            parts.append(
                f"{s.a} and {s.b} separate: planes {s.gap_um:.3g} µm apart against a spread of {s.spread_um:.2g} µm; "
                f"a split {s.split_height_um:.4g} µm from the wall is {100 * s.purity:.3g} % pure{length(s.length_mm)}"
            )
        else:
            parts.append(
                f"{s.a} and {s.b} do not separate: planes {s.gap_um:.3g} µm apart against a spread of "
                f"{s.spread_um:.2g} µm (best split {s.split_height_um:.4g} µm from the wall, "
                f"{100 * s.purity:.3g} % pure)"
            )
    return "; ".join(parts) + "."


def design(
    fibers: Fiber | list[Fiber],
    channel: Channel,
    *,
    walls: bool = True,
    hydro: str | None = None,
    inlet: tuple[float, float] = (0.05, 0.5),
    n_inlets: int = 5,
    fraction: float = 0.9,
    tolerance: float = 0.05,
    migrate: bool = True,
    t_end: float | None = None,
    scheduler: str | None = None,
    cache_dir: str | None = None,
    progress: bool = False,
    split_height: float | None = None,
    budget: str = "standard",
) -> Design:
    """Where each fiber population gathers in ``channel``, how long the channel must be, and whether they separate.

    ``inlet``: range of inlet heights as fractions of H from the nearer wall (0 < lo ≤ hi ≤ 0.5), ``n_inlets``
    starts spread over it; ``tolerance``: a start counts as arrived when |z_m − z_c| ≤ tolerance·H;
    ``fraction``: the share of starts that must have arrived; ``t_end``: simulated time per start in seconds
    (default: `migration.DEFAULT_T_END` model time units); ``hydro``: the level (default: `fibersim.FiberModel`'s);
    ``split_height``: the split's height in m from the wall (default: the purest); ``budget``: the plane finder's
    where the tables do not answer. Bad input: `DesignError` naming the quantity and its allowed range.
    """
    fibers = [fibers] if isinstance(fibers, Fiber) else list(fibers)
    if not fibers or not all(isinstance(f, Fiber) for f in fibers):
        raise DesignError("fibers must be one Fiber or a non-empty list of Fiber")
    if not isinstance(channel, Channel):
        raise DesignError(f"channel must be a Channel, got {type(channel).__name__}")
    names = [f.name for f in fibers]
    if len(set(names)) != len(names):
        raise DesignError(f"fiber names must differ, got {names}")
    inlet, level = _check_options(inlet, n_inlets, fraction, tolerance, t_end, hydro)
    if split_height is not None and not (
        isinstance(split_height, int | float) and math.isfinite(split_height) and 0 < split_height <= channel.width / 2
    ):
        raise DesignError(
            f"split_height = {split_height!r} m must satisfy 0 < split_height ≤ H/2 = {channel.width / 2:g} m"
        )
    from ..planes.runs import get_budget

    get_budget(budget)
    reduced = [reduce(f, channel) for f in fibers]  # every population checked before anything runs
    opts = dict(inlet=inlet, n_inlets=int(n_inlets), fraction=float(fraction), tolerance=float(tolerance),
                t_end=t_end, scheduler=scheduler, cache_dir=cache_dir, progress=progress,
                split_height=split_height, budget=budget)  # fmt: skip
    pops = []
    for f, r in zip(fibers, reduced, strict=True):
        d_um = f.diameter * 1e6
        pop = Population(
            fiber=f, N=r.N, A=r.A, h=r.h, reynolds=r.reynolds, d_um=d_um, t0_s=r.t0, N_exact=r.N_exact,
            warnings=warnings_for(f, channel, r, level),
        )  # fmt: skip
        pop.planes, source, status = _planes_for(r.N, r.A, r.h, walls, level, d_um, opts)
        if status == "out":
            pop.warnings.append("no plane: without walls these fibers leave the channel range")
        elif not pop.planes:
            pop.warnings.append("no stable plane found")
        if source == "finder" and not lookup.covered(r.N, r.h, walls, level):
            pop.warnings.append(
                f"(N, h) = ({r.N}, {r.h:.4g}) is not in the shipped tables (N = 5, 10, 20 at h = 50, {level}): "
                f"planes from the plane finder ({budget} budget), cached"
            )
        pop.spread_um, notes = _spread(f, channel, pop, walls, level, opts)
        pop.warnings += notes
        if migrate and pop.planes:
            pop.migration = _migration(pop, r, walls, level, opts)
        pops.append(pop)
    seps = [_separation(p, q, channel, opts) for i, p in enumerate(pops) for q in pops[i + 1 :]]
    settings = dict(walls=bool(walls), hydro=level, inlet=inlet, n_inlets=int(n_inlets), fraction=float(fraction),
                    tolerance=float(tolerance), migrate=bool(migrate), t_end=t_end, budget=budget,
                    split_height=split_height)  # fmt: skip
    return Design(channel=channel, populations=pops, separations=seps, verdict=_verdict(pops, seps, migrate),
                  settings=settings)  # fmt: skip
