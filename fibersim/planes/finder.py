"""Accumulation planes z_c(N, A) from the flip-to-flip migration map (model.md §5).

Method
------
1. **Map.** Short runs from a grid of starting heights ``z0`` in the channel
   half ``0 < z ≤ h/2``. After the first flip (a transient of the straight,
   flow-aligned start) each run gives pairs ``(z_f(n), z_f(n+1))``; their mean
   gives one point ``(z̄, D̄)`` of the drift per flip ``D(z) = z_f(n+1) - z_f(n)``.
2. **Zeros.** Sign changes of ``D`` between neighbouring points bracket the
   fixed points of the map; each bracket is narrowed by runs started at the
   linearly interpolated zero (regula falsi). A zero where ``D`` goes from
   positive (below) to negative (above) is a *stable* plane, the opposite an
   *unstable* one (a separatrix). A stable and an unstable zero closer than
   ``min_bracket`` cancel as a blip of the map, unless the runs around the
   stable one tumble irregularly: that pair is confirmed, and kept (``rescued``)
   if its sides stay in its bracket and away from the other stable planes.
3. **Confirmation.** Each stable plane is approached from both sides by
   continuing the runs at the two ends of its bracket, in rounds, until the
   increasing and the decreasing ``z_f`` curves are closer than the budget's
   tolerance and neither (regular) side moves away from the other. As in the
   paper, ``z_c`` is the midpoint of the two curves at the last flip (over a
   periodic orbit, of each side's last-period mean) and the error bar is the
   larger of half their distance and the oscillation amplitude of ``z_f``.
4. **Mode** (model.md §5): 3 if the tumbling is irregular (irregularity index
   above `IRREGULARITY_THRESHOLD`; a periodic orbit is regular), else 1 if with walls there is no matching
   plane without walls (checked by two short no-wall runs at ``z_c ± w``),
   else 2.

The finder is a generator (`plane_finder`) that yields batches of independent
`RunSpec` and receives their `RunResult`: `accumulation_planes` drives it
serially, `fibersim.planes.sweeps` drives many at once on Dask. Its parts: `fibersim.planes.runs` (budgets,
run segments and chains), `fibersim.planes.sides` (step 3: a plane's two sides), `fibersim.planes.tumbling` (the
irregularity index of step 4) and `fibersim.planes.results` (`Plane`, `PlanesResult`, the settings a cell
depends on, the Γ thresholds of a table).
"""

from __future__ import annotations

from collections.abc import Callable, Generator, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from ..model import FiberModel, ParameterError, check_hydrodynamics
from ..observables import jeffery_frequency, poiseuille_shear_rate
from ..units import BEAD_RADIUS
from .results import FINDER_DEFAULTS, Plane, PlanesResult, run_settings
from .runs import Budget, Chain, RunResult, RunSpec, execute_run, get_budget
from .sides import finish_plane, irregular_chain, settled
from .tumbling import IRREGULARITY_THRESHOLD

__all__ = ["accumulation_planes", "check_map_range", "drive", "find_zeros", "flip_time", "plane_finder", "z_range"]


# ---------------------------------------------------------------------------
# the map's zeros


def find_zeros(z: Sequence[float], d: Sequence[float], merge: float = 0.0, cancelled: list | None = None) -> list[dict]:
    """Zeros of a sampled drift ``d(z)`` by linear interpolation between sign changes.

    Returns dicts ``{z, stability, lo, hi}`` ('stable' where d goes from > 0 to
    < 0 with increasing z, 'unstable' otherwise), ``lo, hi`` the bracketing
    samples. A stable and an unstable zero closer than ``merge`` cancel (a
    noise blip of the map); each such pair is appended to ``cancelled`` when given.
    """
    z = np.asarray(z, dtype=float)
    d = np.asarray(d, dtype=float)
    order = np.argsort(z)
    z, d = z[order], d[order]
    exact = z[d == 0.0]  # samples exactly at a zero: used as the zero between their nonzero neighbours
    z, d = z[d != 0.0], d[d != 0.0]
    zeros = []
    for i in range(len(z) - 1):
        if d[i] * d[i + 1] < 0:
            inside = exact[(exact > z[i]) & (exact < z[i + 1])]
            zc = inside.mean() if len(inside) else z[i] - d[i] * (z[i + 1] - z[i]) / (d[i + 1] - d[i])
            stab = "stable" if d[i] > 0 else "unstable"
            zeros.append({"z": float(zc), "stability": stab, "lo": float(z[i]), "hi": float(z[i + 1])})
    if merge > 0:
        changed = True
        while changed:
            changed = False
            for j in range(len(zeros) - 1):
                if zeros[j + 1]["z"] - zeros[j]["z"] < merge and zeros[j]["stability"] != zeros[j + 1]["stability"]:
                    if cancelled is not None:
                        cancelled.append(zeros[j : j + 2])
                    del zeros[j : j + 2]
                    changed = True
                    break
    return zeros


# ---------------------------------------------------------------------------
# the finder


def flip_time(N: int, z: float, h: float = 50.0) -> float:
    """Jeffery's time between flips, π (N + 1/N) / |γ̇(z)|, with γ̇ floored at its value 1 d from the centreline."""
    rate = max(abs(float(poiseuille_shear_rate(z, h))), float(poiseuille_shear_rate(h / 2 - 1.0, h)))
    return 1.0 / float(jeffery_frequency(rate, N))


def z_range(N: int, walls: bool, h: float = 50.0, l0: float = 1.01) -> tuple[float, float]:
    """Range of starting heights of the map runs: off the wall by half a fiber length (walls) to h/2 - 1.5."""
    half = ((N - 1) * l0 + 2 * BEAD_RADIUS) / 2
    lo = half + 0.75 if walls else 1.5
    return lo, h / 2 - 1.5


def check_map_range(map_range, N: int, walls: bool, h: float = 50.0, l0: float = 1.01) -> tuple[float, float]:
    """A caller's map range (lo, hi) checked: lo < hi inside `z_range`'s full range, else a ParameterError."""
    full_lo, full_hi = z_range(N, walls, h, l0)
    try:
        lo, hi = (float(v) for v in map_range)
    except (TypeError, ValueError):
        raise ParameterError(f"map_range must be two heights (lo, hi), got {map_range!r}") from None
    if not (full_lo <= lo < hi <= full_hi):
        raise ParameterError(
            f"map_range ({lo:g}, {hi:g}) must satisfy {full_lo:.2f} ≤ lo < hi ≤ {full_hi:.2f} "
            f"(the finder's full range for N = {N}, {'walls' if walls else 'no walls'}, h = {h:g})"
        )
    return lo, hi


@dataclass
class _Search:
    """The finder's state: its budget, the settings every run shares and every chain of runs so far."""

    budget: Budget
    walls: bool
    common: dict
    chains: list[Chain] = field(default_factory=list)

    def fresh(self, z0: float, purpose: str, n_flips: int, walls: bool | None = None) -> RunSpec:
        """A run from the straight start at ``z0``, the first of a new chain."""
        ch = Chain(len(self.chains), z0, purpose)
        self.chains.append(ch)
        walls = self.walls if walls is None else walls
        return RunSpec(
            walls=walls, z0=float(z0), n_flips=n_flips, t_max=self.budget.max_time, purpose=purpose, chain=ch.id,
            **self.common,
        )  # fmt: skip

    @staticmethod
    def cont(ch: Chain, n_flips: int) -> RunSpec:
        """The continuation of chain ``ch`` by ``n_flips`` flips."""
        last = ch.last
        return replace(
            last.spec, positions=last.positions, time=last.t_final, n_flips=n_flips, purpose=ch.purpose, chain=ch.id
        )

    def absorb(self, results: list[RunResult]) -> None:
        """Append each result to its chain."""
        for r in results:
            self.chains[r.spec.chain].add(r)

    def map_points(self) -> list[tuple[float, float, int]]:
        """The map's drift points (z, drift per flip, chain id), sorted by z."""
        pts = []
        for ch in self.chains:
            if ch.purpose in ("map", "refine") and ch.segments:
                dp = ch.drift_point()
                if dp is not None:
                    pts.append((dp[0], dp[1], ch.id))
        return sorted(pts)


@dataclass
class _Sides:
    """The planes at the map's zeros and the runs that confirm them (step 3) and check their mode (step 4)."""

    planes: list[Plane] = field(default_factory=list)
    pairs: dict[int, list[tuple[Plane, dict]]] = field(default_factory=dict)  #: rescued pairs' planes and zeros
    confirm: list[tuple[Plane, Chain, Chain]] = field(default_factory=list)  #: (plane, lower side, upper side)
    checks: list[tuple[Plane, Chain, Chain]] = field(default_factory=list)  #: (plane, no-wall run below, above)
    first_batch: list[RunSpec] = field(default_factory=list)


def _map(s: _Search, lo: float, hi: float) -> Generator[list[RunSpec], list[RunResult], list]:
    """Step 1 and the brackets' refinement of step 2: map runs over ``lo … hi``, then runs at the interpolated
    zeros; returns the drift points."""
    b = s.budget
    s.absorb((yield [s.fresh(z, "map", b.map_flips) for z in np.linspace(lo, hi, b.n_grid)]))
    for _ in range(b.n_refine):
        pts = s.map_points()
        if len(pts) < 2:
            break
        specs = []
        for zr in find_zeros([p[0] for p in pts], [p[1] for p in pts]):
            za, zb = zr["lo"], zr["hi"]
            if zb - za < b.min_bracket:
                continue
            znew = min(max(zr["z"], za + 0.2 * (zb - za)), zb - 0.2 * (zb - za))
            specs.append(s.fresh(znew, "refine", b.map_flips))
        if not specs:
            break
        s.absorb((yield specs))
    return s.map_points()


def _crossings(s: _Search, pts: list) -> tuple[list[dict], dict[float, int]]:
    """Step 2: the map's zeros (close stable/unstable pairs cancelled, unless rescued) and each point's chain."""
    cancelled: list[list[dict]] = []
    zeros = find_zeros([p[0] for p in pts], [p[1] for p in pts], merge=s.budget.min_bracket, cancelled=cancelled)
    by_z = {p[0]: p[2] for p in pts}
    # a close stable/unstable pair whose stable zero lies between irregular runs is not taken for a blip: there
    # the map's drift is noisy and an irregular attractor can sit closer to its separatrix than min_bracket;
    # its confirmation decides (`_confirmed_pairs`)
    for index, pair in enumerate(cancelled):
        stable_zero = next(zr for zr in pair if zr["stability"] == "stable")
        if all(irregular_chain(s.chains[by_z[stable_zero[end]]]) for end in ("lo", "hi")):
            zeros += [{**zr, "pair": index} for zr in pair]
    zeros.sort(key=lambda zr: zr["z"])
    return zeros, by_z


def _plan_sides(s: _Search, zeros: list[dict], by_z: dict[float, int], A: float, h: float) -> _Sides:
    """A plane at each zero; for a stable one, the first runs of its two sides and of its mode check."""
    b, out = s.budget, _Sides()
    for zr in zeros:
        gamma = (h / 2 - zr["z"]) / A
        half = (zr["hi"] - zr["lo"]) / 2
        if zr["stability"] == "unstable":
            plane = Plane(zr["z"], half, "unstable", None, gamma, runs=[by_z[zr["lo"]], by_z[zr["hi"]]])
            out.planes.append(plane)
            if "pair" in zr:
                out.pairs.setdefault(zr["pair"], []).append((plane, zr))
            continue
        plane = Plane(zr["z"], half, "stable", None, gamma)
        out.planes.append(plane)
        if "pair" in zr:
            out.pairs.setdefault(zr["pair"], []).append((plane, zr))
        sides = []
        for zend in (zr["lo"], zr["hi"]):
            ch = s.chains[by_z[zend]]
            if ch.last.alive:
                side = Chain(len(s.chains), ch.z0, "confirm", list(ch.segments))
                s.chains.append(side)
                out.first_batch.append(s.cont(side, b.round_flips))
            else:
                out.first_batch.append(s.fresh(zend, "confirm", b.round_flips))
                side = s.chains[-1]
            sides.append(side)
        out.confirm.append((plane, sides[0], sides[1]))
        if s.walls and b.mode_check:
            w = max(2.0, 0.2 * zr["z"])
            z_up = min(zr["z"] + w, h / 2 - 1.0)
            out.first_batch.append(s.fresh(zr["z"] - w, "mode-check", b.map_flips, walls=False))
            out.first_batch.append(s.fresh(max(z_up, zr["z"] + 0.25), "mode-check", b.map_flips, walls=False))
            out.checks.append((plane, s.chains[-2], s.chains[-1]))
    return out


def _centreline(pts: list, hi: float, full_hi: float, h: float) -> Plane | None:
    """The centreline as a stable plane when the map's top point still drifts up there, else None."""
    top = pts[-1] if pts else None
    if top is not None and top[1] > 0 and top[0] >= hi - 1.0 and hi >= full_hi:
        return Plane(h / 2, h / 2 - top[0], "stable", None, 0.0, runs=[top[2]], note="drift towards the centreline")
    return None


def _confirm(s: _Search, sides: _Sides) -> Generator[list[RunSpec], list[RunResult], None]:
    """Step 3: the first batch, then rounds continuing both sides of each plane not yet settled."""
    b = s.budget
    if not sides.first_batch:
        return
    s.absorb((yield sides.first_batch))
    for _ in range(b.max_rounds - 1):
        batch = []
        for _plane, lower, upper in sides.confirm:
            if settled(lower, upper, b):
                continue
            batch += [s.cont(ch, b.round_flips) for ch in (lower, upper) if ch.last.alive]
        if not batch:
            break
        s.absorb((yield batch))


def _classify(s: _Search, sides: _Sides, h: float, A: float) -> list[Plane]:
    """Steps 3 and 4: each stable plane's z_c, error and irregularity from its sides, then its mode."""
    for plane, lower, upper in sides.confirm:
        finish_plane(plane, lower, upper, s.budget, h, A)
    planes = _confirmed_pairs(sides.planes, sides.pairs, s.budget.min_bracket)
    for plane, c1, c2 in sides.checks:
        d1, d2 = c1.drift_point(), c2.drift_point()
        out1 = c1.last.event == "out"
        plane.no_wall_match = bool(d1 is not None and d2 is not None and not out1 and d1[1] > 0 and d2[1] < 0)
        plane.runs += [c1.id, c2.id]
    for plane in planes:
        if plane.stability != "stable" or plane.note:
            continue
        if plane.irregularity > IRREGULARITY_THRESHOLD:
            plane.mode = 3
        elif not s.walls:
            plane.mode = 2
        elif plane.no_wall_match is not None:
            plane.mode = 2 if plane.no_wall_match else 1
    return planes


def _verdict(s: _Search, planes: list[Plane], pts: list, lo: float, full_lo: float) -> tuple[str, str]:
    """The result's status ('ok', 'out' or 'none') and message, with the runs stopped on a fault."""
    stable = [p for p in planes if p.stability == "stable"]
    map_chains = [c for c in s.chains if c.purpose in ("map", "refine") and c.segments]
    went_out = any(c.last.event == "out" for c in map_chains)
    if stable:
        status, message = "ok", f"{len(stable)} stable plane(s)"
    elif not s.walls and (went_out or (pts and pts[0][1] < 0 and lo <= full_lo)):
        status, message = "out", "no plane: fibers leave the channel range"
    else:
        status = "none"
        message = "no plane found" + (f" (lowest drift {pts[0][1]:+.4f} at z = {pts[0][0]:.2f})" if pts else "")
    faulted = [c for c in s.chains if c.segments and c.last.event == "error"]
    if faulted:
        n_runs = sum(1 for c in s.chains if c.segments)
        message += f"; {len(faulted)} of {n_runs} runs stopped on a fault: {faulted[0].last.message}"
    return status, message


def plane_finder(
    N: int,
    A: float,
    walls: bool = True,
    hydrodynamics: str = "fts",
    budget: str | Budget = "standard",
    h: float = FINDER_DEFAULTS["h"],
    k: float = FINDER_DEFAULTS["k"],
    l0: float = FINDER_DEFAULTS["l0"],
    rtol: float = FINDER_DEFAULTS["rtol"],
    atol: float = FINDER_DEFAULTS["atol"],
    map_range: tuple[float, float] | None = None,
) -> Generator[list[RunSpec], list[RunResult], PlanesResult]:
    """The plane finder as a generator: yields batches of `RunSpec`, receives their `RunResult` (same order).

    ``map_range`` (lo, hi): start the map runs in this band only (inside `z_range`), to resolve planes
    closer together than the full map's spacing; the centreline and "out" verdicts then need the full range.
    """
    b = get_budget(budget)
    check_hydrodynamics(hydrodynamics)
    FiberModel(N=N, A=A, z0=h / 4, walls=walls, hydrodynamics=hydrodynamics, h=h, k=k, l0=l0).validate()
    s = _Search(b, walls, dict(N=N, A=A, hydrodynamics=hydrodynamics, h=h, k=k, l0=l0, rtol=rtol, atol=atol))
    full_lo, full_hi = z_range(N, walls, h, l0)
    lo, hi = (full_lo, full_hi) if map_range is None else check_map_range(map_range, N, walls, h, l0)
    pts = yield from _map(s, lo, hi)
    zeros, by_z = _crossings(s, pts)
    sides = _plan_sides(s, zeros, by_z, A, h)
    centre = _centreline(pts, hi, full_hi, h)
    if centre is not None:
        sides.planes.append(centre)
    yield from _confirm(s, sides)
    planes = _classify(s, sides, h, A)
    status, message = _verdict(s, planes, pts, lo, full_lo)
    segments = _unique_segments(s.chains)
    return PlanesResult(
        N=N, A=A, walls=walls, hydrodynamics=hydrodynamics, h=h, budget=b.name, status=status,
        planes=sorted(planes, key=lambda p: p.z_c), runs=[ch.summary() for ch in s.chains if ch.segments],
        map_points=[(p[0], p[1]) for p in pts], tumbling=_tumbling(s.chains, N, h, walls, b.tumbling_points),
        message=message, wall_s=sum(seg.wall_s for seg in segments),
        sim_time=sum(seg.t_final - seg.spec.time for seg in segments),
        settings=run_settings(b, h=h, k=k, l0=l0, rtol=rtol, atol=atol),
        map_range=None if map_range is None else (lo, hi),
    )  # fmt: skip


def _confirmed_pairs(planes: list[Plane], pairs: dict, min_bracket: float) -> list[Plane]:
    """The planes without the rescued close pairs that were a blip of the map after all: those whose stable
    plane's sides left its bracket (by more than ``min_bracket``), or reached a stable plane found without
    rescue (within ``min_bracket``: the same attractor twice). The pairs kept are marked ``rescued``."""
    in_pairs = {id(p) for pair in pairs.values() for p, _ in pair}
    others = [p for p in planes if p.stability == "stable" and id(p) not in in_pairs]
    dropped: set[int] = set()
    for pair in pairs.values():
        plane, zr = next((p, zr) for p, zr in pair if p.stability == "stable")
        inside = zr["lo"] - min_bracket <= plane.z_c <= zr["hi"] + min_bracket
        twice = any(abs(plane.z_c - q.z_c) < min_bracket for q in others)
        for p, _ in pair:
            if inside and not twice:
                p.rescued = True
            else:
                dropped.add(id(p))
    return [p for p in planes if id(p) not in dropped]


def _unique_segments(chains: list[Chain]) -> list[RunResult]:
    seen, out = set(), []
    for ch in chains:
        for s in ch.segments:
            if id(s) not in seen:
                seen.add(id(s))
                out.append(s)
    return out


def _tumbling(chains: list[Chain], N: int, h: float, walls: bool, n_max: int) -> list[tuple[float, float, float]]:
    pts = []
    for s in _unique_segments(chains):
        if len(s.t_f) >= 2 and s.spec.walls == walls:
            z = (s.z_f[1:] + s.z_f[:-1]) / 2
            inv = 1.0 / np.diff(s.t_f)
            start = 1 if s.fresh else 0  # skip the transient first interval
            pts += list(zip(z[start:], inv[start:], strict=True))
    pts = [p for p in pts if p[0] > 0]
    pts.sort()
    if len(pts) > n_max:
        idx = np.linspace(0, len(pts) - 1, n_max).round().astype(int)
        pts = [pts[i] for i in idx]
    return [(float(z), float(f), float(jeffery_frequency(poiseuille_shear_rate(z, h), N))) for z, f in pts]


def drive(gen: Generator, runner: Callable[[RunSpec], RunResult] = execute_run, progress=None):
    """Run a finder generator serially with ``runner``; return its `PlanesResult`."""
    try:
        batch = next(gen)
        while True:
            results = []
            for spec in batch:
                results.append(runner(spec))
                if progress is not None:
                    progress(results[-1])
            batch = gen.send(results)
    except StopIteration as stop:
        return stop.value


def accumulation_planes(
    N: int,
    A: float,
    walls: bool = True,
    hydrodynamics: str = "fts",
    budget: str | Budget = "standard",
    runner: Callable[[RunSpec], RunResult] | None = None,
    progress: bool = False,
    map_range: tuple[float, float] | None = None,
    **model_kw,
) -> PlanesResult:
    """All accumulation planes of an (N, A) fiber in ``0 < z ≤ h/2`` (model.md §5), with error bars and modes.

    ``budget`` is 'quick' (seconds to a minute; coarse: for tests and
    previews), 'standard' (a few minutes for N = 10) or 'full', or a
    `Budget`. ``model_kw``: h, k, l0, rtol, atol. Returns a `PlanesResult`
    with ``status`` 'ok', 'out' (no plane: fibers leave the channel range) or
    'none'. ``map_range`` (lo, hi) narrows the map to a band of starting heights (`plane_finder`).
    """
    gen = plane_finder(N, A, walls=walls, hydrodynamics=hydrodynamics, budget=budget, map_range=map_range, **model_kw)
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(desc=f"N={N} A={A:g} {'walls' if walls else 'no walls'}", unit="run")
    try:
        return drive(gen, runner or execute_run, None if bar is None else (lambda r: bar.update(1)))
    finally:
        if bar is not None:
            bar.close()
