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
   *unstable* one (a separatrix).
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
serially, `fibersim.sweeps` drives many at once on Dask.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Generator, Sequence
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from .model import FiberModel, ParameterError, check_hydrodynamics
from .observables import jeffery_frequency, poiseuille_shear_rate
from .units import BEAD_RADIUS

#: mode 3 when max(CV of τ, CV of κ_f) over the last flips of a confirmation run exceeds this,
#: or the scatter of the drift per flip about a smooth function of z_f exceeds `IRREGULARITY_DZ`
#: (in bead diameters). Regular (mode 1/2) tumbling gives < 0.01; irregular 0.2 to 0.8.
IRREGULARITY_THRESHOLD = 0.05
IRREGULARITY_DZ = 0.02
#: κ_f fluctuations are relative to max(mean κ_f, this) (1/d): nearly straight fibers have κ_f → 0
KAPPA_FLOOR = 0.05
#: tumbling that repeats after p = 2 … MAX_PERIOD flips is periodic, not irregular, when the lag-p
#: differences of both τ and κ_f are below PERIOD_TOL of what uncorrelated flips give (√2 × their spread)
MAX_PERIOD = 6
PERIOD_TOL = 0.1

#: a no-wall run whose z_f falls below this has left the channel range ("out")
Z_OUT = -1.0


# ---------------------------------------------------------------------------
# budgets


MAX_MAP_FLIPS = 1000  #: most flips a map run may ask for


@dataclass(frozen=True)
class Budget:
    """How much simulation the finder may spend on one (N, A, walls) cell."""

    name: str = "custom"
    n_grid: int = 7  #: starting heights of the map runs
    map_flips: int = 6  #: flips per map run (the first is a transient and is skipped)
    n_refine: int = 2  #: regula-falsi refinements of each bracket
    min_bracket: float = 0.3  #: brackets narrower than this are not refined
    round_flips: int = 20  #: flips per confirmation round and side
    max_rounds: int = 4  #: confirmation rounds
    tol: float = 0.05  #: stop confirming when half the gap between the two sides is below this
    time_factor: float = 2.0  #: a run segment may last this many Jeffery flip times per requested flip
    max_time: float = 5e5  #: cap on simulated time per run segment (t0)
    mode_check: bool = True  #: no-wall runs to tell mode 1 from mode 2
    tumbling_points: int = 40  #: (z_f, 1/τ) pairs kept per cell

    def __post_init__(self) -> None:
        if not (isinstance(self.map_flips, int | np.integer) and 2 <= self.map_flips <= MAX_MAP_FLIPS):
            raise ParameterError(
                f"map_flips = {self.map_flips!r} is out of range; allowed: an integer 2 … {MAX_MAP_FLIPS} "
                "(flips per map run; the first is a transient)"
            )

    def scaled(self, **changes) -> Budget:
        """A copy with some fields changed."""
        return replace(self, **changes)

    def with_map_flips(self, map_flips: int | None) -> Budget:
        """This budget with ``map_flips`` flips per map run (None: unchanged); the name says so."""
        if map_flips is None or map_flips == self.map_flips:
            return self
        return replace(self, name=f"{self.name}, map_flips {map_flips}", map_flips=map_flips)


BUDGETS: dict[str, Budget] = {
    "quick": Budget(
        "quick", n_grid=4, map_flips=4, n_refine=1, round_flips=4, max_rounds=1, tol=0.5, time_factor=1.6,
        mode_check=False, tumbling_points=10,
    ),
    "standard": Budget("standard"),
    "full": Budget("full", n_grid=10, map_flips=8, n_refine=3, round_flips=30, max_rounds=10, tol=0.02),
}  # fmt: skip


def get_budget(budget: str | Budget) -> Budget:
    """A `Budget` from a preset name ('quick', 'standard', 'full') or a `Budget`."""
    if isinstance(budget, Budget):
        return budget
    try:
        return BUDGETS[budget]
    except KeyError:
        raise ParameterError(f"budget {budget!r} is not one of {sorted(BUDGETS)}") from None


# ---------------------------------------------------------------------------
# runs (the tasks)


@dataclass(frozen=True)
class RunSpec:
    """One independent simulation segment: a fresh start at ``z0`` or a continuation from ``positions``."""

    N: int
    A: float
    walls: bool
    z0: float
    n_flips: int
    t_max: float
    hydrodynamics: str = "fts"
    h: float = 50.0
    k: float = 80.0
    l0: float = 1.01
    rtol: float = 1e-6
    atol: float = 1e-6
    purpose: str = "map"
    positions: np.ndarray | None = field(default=None, repr=False, compare=False)
    time: float = 0.0
    chain: int = -1  #: id of the run chain a continuation belongs to

    def model(self) -> FiberModel:
        """The `FiberModel` of this run."""
        return FiberModel(
            N=self.N, A=self.A, z0=self.z0, walls=self.walls, hydrodynamics=self.hydrodynamics,
            h=self.h, k=self.k, l0=self.l0, rtol=self.rtol, atol=self.atol,
        )  # fmt: skip


@dataclass
class RunResult:
    """The flips of one run segment, how it ended, and its final state (for continuation)."""

    spec: RunSpec
    t_f: np.ndarray
    z_f: np.ndarray
    kappa_f: np.ndarray
    event: str  #: 'flips' | 't_max' | 'wall_contact' | 'out' | 'error'
    t_final: float
    positions: np.ndarray | None
    wall_s: float
    message: str = ""

    @property
    def fresh(self) -> bool:
        """True for a run started from the straight fiber (its first flip is a transient)."""
        return self.spec.positions is None

    @property
    def alive(self) -> bool:
        """Can this run be continued?"""
        return self.event in ("flips", "t_max") and self.positions is not None


def execute_run(spec: RunSpec) -> RunResult:
    """Run one segment until ``n_flips`` flips, ``t_max`` time, a wall contact or leaving the range."""
    from .simulation import Simulation, SimulationError

    start = time.perf_counter()
    model = spec.model()
    sim = Simulation(model, positions=spec.positions, time=spec.time)
    t_cap = spec.time + spec.t_max
    chunk = 250.0
    event, message = "t_max", ""
    try:
        while sim.time < t_cap:
            sim.advance(min(t_cap, sim.time + chunk), chunk)
            if sim.stopped:
                event, message = "wall_contact", str(sim.event)
                break
            if len(sim.flips) >= spec.n_flips:
                event = "flips"
                break
            if not spec.walls:
                zbar = float(sim.positions[:, 2].mean())
                zm = min(zbar, spec.h - zbar)
                if (sim.flips and sim.flips[-1].z_f < Z_OUT) or zm < Z_OUT - 5.0:
                    event = "out"
                    break
    except SimulationError as exc:
        event, message = "error", f"{type(exc).__name__}: {exc}"
    flips = sim.flips
    return RunResult(
        spec=spec,
        t_f=np.array([f.time for f in flips], dtype=float),
        z_f=np.array([f.z_f for f in flips], dtype=float),
        kappa_f=np.array([f.kappa for f in flips], dtype=float),
        event=event,
        t_final=float(sim.time),
        positions=None if event in ("wall_contact", "error", "out") else sim.positions,
        wall_s=time.perf_counter() - start,
        message=message,
    )


class SyntheticMap:
    """A stand-in for `execute_run` driven by a prescribed map: ``z_f(n+1) = z_f(n) + drift(z_f(n))``.

    For tests and demonstrations: flips come every ``tau`` time units (with a
    relative random jitter ``noise``, and the same jitter on κ_f, to mimic
    irregular tumbling), the first flip is at ``z0``. ``drift_no_walls`` is
    used for runs without walls (default: ``drift``). With ``out`` set, a run
    whose z_f falls below it ends with event 'out'. ``transient`` mimics a
    straight start's shape transient: a fresh start's n-th flip moves by
    ``transient·exp(−n/transient_flips)`` more. ``cycle`` (factors c_0 … c_p−1)
    scales τ and κ_f of flip n by c_(n mod p), and ``z_cycle`` adds its entry
    n mod p to the z_f reported: a period-p orbit. Picklable, so it runs on
    Dask workers too; ``calls`` counts the runs made in this process.
    """

    def __init__(
        self,
        drift: Callable[[float], float],
        tau: float = 100.0,
        out: float | None = None,
        drift_no_walls: Callable[[float], float] | None = None,
        noise: float = 0.0,
        transient: float = 0.0,
        transient_flips: float = 5.0,
        cycle: Sequence[float] | None = None,
        z_cycle: Sequence[float] | None = None,
    ):
        self.cycle = None if cycle is None else tuple(float(c) for c in cycle)
        self.z_cycle = None if z_cycle is None else tuple(float(c) for c in z_cycle)
        self.drift = drift
        self.transient = transient
        self.transient_flips = transient_flips
        self.drift_no_walls = drift_no_walls
        self.tau = tau
        self.out = out
        self.noise = noise
        self.calls = 0

    def __call__(self, spec: RunSpec) -> RunResult:
        self.calls += 1
        drift = self.drift if (spec.walls or self.drift_no_walls is None) else self.drift_no_walls
        rng = np.random.default_rng(abs(hash((round(spec.z0, 6), round(spec.time, 3)))) % 2**32)
        if spec.positions is None:
            z = spec.z0
        else:
            z = float(spec.positions[:, 2].mean())
            z = z + drift(z)
        zs, event = [], "flips"
        for n in range(spec.n_flips):
            zs.append(z)
            if self.out is not None and z < self.out:
                event = "out"
                break
            z = z + drift(z)
            if spec.positions is None:
                z += self.transient * np.exp(-n / self.transient_flips)
        n = len(zs)
        jitter = 1.0 + self.noise * rng.uniform(-1, 1, size=(2, n))
        first = int(round(spec.time / self.tau))  # flip numbers continue across segments (one flip per tau)
        if self.cycle is not None:
            jitter *= np.array([self.cycle[(first + i) % len(self.cycle)] for i in range(n)])
        z_f = np.array(zs)
        if self.z_cycle is not None:
            z_f += [self.z_cycle[(first + i) % len(self.z_cycle)] for i in range(n)]
        t_f = spec.time + np.cumsum(self.tau * jitter[0]) - 0.5 * self.tau
        pos = np.zeros((spec.N, 3))
        pos[:, 2] = zs[-1]
        return RunResult(
            spec, t_f, z_f, 0.5 * jitter[1], event, float(t_f[-1] + 0.5 * self.tau) if n else spec.time,
            None if event == "out" else pos, 0.0,
        )  # fmt: skip


# ---------------------------------------------------------------------------
# the map and its zeros


@dataclass
class Chain:
    """Consecutive segments of one trajectory (a map run and its continuations)."""

    id: int
    z0: float
    purpose: str
    segments: list = field(default_factory=list)

    def add(self, res: RunResult) -> None:
        self.segments.append(res)

    @property
    def last(self) -> RunResult:
        return self.segments[-1]

    def series(self, what: str = "z_f") -> np.ndarray:
        """A flip column over all segments, the transient first flip of a fresh start dropped."""
        parts = []
        for i, seg in enumerate(self.segments):
            col = getattr(seg, what)
            parts.append(col[1:] if (i == 0 and seg.fresh) else col)
        return np.concatenate(parts) if parts else np.empty(0)

    def drift_point(self) -> tuple[float, float] | None:
        """(mean z_f, mean drift per flip) over the chain, or None with fewer than 2 usable flips."""
        z = self.series("z_f")
        if len(z) < 2:  # too few flips after the transient: use them all
            z = np.concatenate([s.z_f for s in self.segments]) if self.segments else np.empty(0)
        if len(z) < 2:
            return None
        return float(z.mean()), float((z[-1] - z[0]) / (len(z) - 1))

    @property
    def n_flips(self) -> int:
        return int(sum(len(s.z_f) for s in self.segments))

    @property
    def sim_time(self) -> float:
        return float(sum(s.t_final - s.spec.time for s in self.segments))

    @property
    def wall_s(self) -> float:
        return float(sum(s.wall_s for s in self.segments))

    def summary(self) -> dict:
        z = np.concatenate([s.z_f for s in self.segments]) if self.segments else np.empty(0)
        dp = self.drift_point()
        return {
            "id": self.id,
            "purpose": self.purpose,
            "walls": bool(self.segments[0].spec.walls) if self.segments else None,
            "z0": round(self.z0, 4),
            "n_flips": self.n_flips,
            "z_first": None if len(z) == 0 else round(float(z[0]), 4),
            "z_last": None if len(z) == 0 else round(float(z[-1]), 4),
            "drift": None if dp is None else round(dp[1], 6),
            "event": self.last.event if self.segments else "none",
            "message": self.last.message if self.segments else "",
            "sim_time": round(self.sim_time, 1),
            "wall_s": round(self.wall_s, 2),
        }


def find_zeros(z: Sequence[float], d: Sequence[float], merge: float = 0.0) -> list[dict]:
    """Zeros of a sampled drift ``d(z)`` by linear interpolation between sign changes.

    Returns dicts ``{z, stability, lo, hi}`` ('stable' where d goes from > 0 to
    < 0 with increasing z, 'unstable' otherwise), ``lo, hi`` the bracketing
    samples. A stable and an unstable zero closer than ``merge`` cancel (a
    noise blip of the map).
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
                    del zeros[j : j + 2]
                    changed = True
                    break
    return zeros


def irregularity(t_f: np.ndarray, z_f: np.ndarray, kappa_f: np.ndarray, last: int = 12) -> dict:
    """Flip-to-flip fluctuations over the last flips: CV of τ and κ_f (detrended), scatter of Δz_f about D(z_f).

    ``period`` > 1 marks a periodic orbit (`tumbling_period`); its parts and index are then the fluctuations
    from one period to the next.
    """
    out = {"cv_tau": float("nan"), "cv_kappa": float("nan"), "dz_scatter": float("nan"), "index": float("nan")}
    out["period"] = 1
    if len(t_f) < 5:
        return out
    t_f, z_f, kappa_f = t_f[-last - 1 :], z_f[-last:], kappa_f[-last:]

    def cv(y, floor=0.0):
        y = np.asarray(y, dtype=float)
        n = np.arange(len(y))
        res = y - np.polyval(np.polyfit(n, y, 1), n)
        return float(res.std() / max(abs(y.mean()), floor))

    tau = np.diff(t_f)
    out["cv_tau"] = cv(tau)
    out["cv_kappa"] = cv(kappa_f, KAPPA_FLOOR)
    # scatter of the drift per flip about a smooth (quadratic) function of z_f: a regular 1D map has none,
    # however fast it converges; irregular tumbling kicks z_f up and down from flip to flip
    dz = np.diff(z_f)
    zz = z_f[:-1]
    if len(dz) >= 4 and np.ptp(zz) > 0:
        deg = 2 if len(dz) >= 6 else 1
        x = (zz - zz.mean()) / np.ptp(zz)
        out["dz_scatter"] = float((dz - np.polyval(np.polyfit(x, dz, deg), x)).std())
    else:
        out["dz_scatter"] = 0.0 if len(dz) >= 4 else float("nan")
    out["index"] = _index(out)
    if out["index"] > IRREGULARITY_THRESHOLD:
        period = tumbling_period(tau, kappa_f)
        if period > 1:  # a periodic orbit: its fluctuations are those from one period to the next
            out["period"] = period
            lag = [np.std(y[period:] - y[:-period]) / np.sqrt(2) for y in (tau, kappa_f, z_f)]
            out["cv_tau"] = float(lag[0] / tau.mean())
            out["cv_kappa"] = float(lag[1] / max(abs(kappa_f.mean()), KAPPA_FLOOR))
            out["dz_scatter"] = float(lag[2])
            out["index"] = _index(out)
    return out


def _index(parts: dict) -> float:
    """The irregularity index: the largest of CV(τ), CV(κ_f) and the Δz_f scatter scaled to count like a CV."""
    return float(
        np.nanmax([parts["cv_tau"], parts["cv_kappa"], parts["dz_scatter"] * IRREGULARITY_THRESHOLD / IRREGULARITY_DZ])
    )


def tumbling_period(tau: np.ndarray, kappa_f: np.ndarray) -> int:
    """The number of flips p (2 … `MAX_PERIOD`) after which τ and κ_f repeat (`PERIOD_TOL`), else 1.

    Lag-p differences of uncorrelated flips spread √2 × as much as the flips themselves; a periodic
    orbit's vanish. At least three periods (and four lag differences) are needed to call one.
    """
    tau, kappa_f = np.asarray(tau, dtype=float), np.asarray(kappa_f, dtype=float)
    n = min(len(tau), len(kappa_f))
    tau, kappa_f = tau[-n:], kappa_f[-n:]
    spread = [np.std(y) for y in (tau, kappa_f)]
    if n < 6 or min(spread) <= 0:
        return 1
    for p in range(2, MAX_PERIOD + 1):
        if n < max(3 * p, p + 4):
            break
        ratios = [np.std(y[p:] - y[:-p]) / (np.sqrt(2) * s) for y, s in zip((tau, kappa_f), spread, strict=True)]
        if max(ratios) < PERIOD_TOL:
            return p
    return 1


def oscillation_amplitude(z: np.ndarray, last: int = 10) -> float:
    """Half the peak-to-peak of z_f about its linear trend over the last flips."""
    z = np.asarray(z, dtype=float)[-last:]
    if len(z) < 3:
        return 0.0
    n = np.arange(len(z))
    res = z - np.polyval(np.polyfit(n, z, 1), n)
    return float((res.max() - res.min()) / 2)


# ---------------------------------------------------------------------------
# results


@dataclass
class Plane:
    """One fixed point of the flip-to-flip map."""

    z_c: float
    error: float
    stability: str  #: 'stable' | 'unstable'
    mode: int | None
    gamma: float
    irregularity: float = float("nan")
    converged: bool = False
    z_fit: float = float("nan")  #: zero of a linear fit of the drift over both sides' last flips
    no_wall_match: bool | None = None
    irregularity_parts: dict = field(default_factory=dict)  #: cv_tau, cv_kappa, dz_scatter of the more irregular side
    period: int = 1  #: flips after which the tumbling repeats (`tumbling_period`; 1: every flip alike or irregular)
    runs: list = field(default_factory=list)
    note: str = ""

    def to_dict(self) -> dict:
        d = asdict(self)
        for key, v in d.items():
            if isinstance(v, float):
                d[key] = None if math.isnan(v) else round(v, 5)
        d["irregularity_parts"] = {k: (None if math.isnan(v) else v) for k, v in self.irregularity_parts.items()}
        return d


@dataclass
class PlanesResult:
    """All planes of one (N, A, walls, hydrodynamics) cell, the runs used and the tumbling data."""

    N: int
    A: float
    walls: bool
    hydrodynamics: str
    h: float
    budget: str
    status: str  #: 'ok' | 'out' | 'none'
    planes: list
    runs: list
    map_points: list  #: [(z, drift per flip)] of the map runs
    tumbling: list  #: [(z_f, 1/τ, Jeffery 1/τ_J)]
    message: str = ""
    wall_s: float = 0.0
    sim_time: float = 0.0
    settings: dict = field(default_factory=dict)  #: `run_settings`: version, h, k, l0, tolerances, budget
    map_range: tuple | None = None  #: the map runs' range of starting heights when the caller narrowed it

    @property
    def stable(self) -> list:
        return [p for p in self.planes if p.stability == "stable"]

    def to_dict(self) -> dict:
        return {
            "N": self.N,
            "A": self.A,
            "walls": self.walls,
            "hydrodynamics": self.hydrodynamics,
            "h": self.h,
            "budget": self.budget,
            "status": self.status,
            "message": self.message,
            "planes": [p.to_dict() for p in self.planes],
            "runs": self.runs,
            "map_points": [[round(z, 5), round(d, 7)] for z, d in self.map_points],
            "tumbling": [[round(a, 5), round(b, 8), round(c, 8)] for a, b, c in self.tumbling],
            "wall_s": round(self.wall_s, 2),
            "sim_time": round(self.sim_time, 1),
            **({} if self.map_range is None else {"map_range": list(self.map_range)}),
            **self.settings,
        }

    @classmethod
    def from_dict(cls, d: dict) -> PlanesResult:
        def f(v):
            return float("nan") if v is None else v

        planes = []
        for p in d["planes"]:
            p = dict(p)
            for key in ("z_c", "error", "gamma", "irregularity", "z_fit"):
                p[key] = f(p.get(key))
            planes.append(Plane(**p))
        return cls(
            N=d["N"], A=d["A"], walls=d["walls"], hydrodynamics=d["hydrodynamics"], h=d["h"], budget=d["budget"],
            status=d["status"], planes=planes, runs=d["runs"], map_points=[tuple(x) for x in d["map_points"]],
            tumbling=[tuple(x) for x in d["tumbling"]], message=d.get("message", ""), wall_s=d.get("wall_s", 0.0),
            sim_time=d.get("sim_time", 0.0), settings=settings_of(d),
            map_range=tuple(d["map_range"]) if d.get("map_range") else None,
        )  # fmt: skip

    def rows(self) -> list[dict]:
        """Rows of the shipped table (fibersim/data/planes.csv): one per plane, or one 'out'/'none' row."""
        base = {"N": self.N, "A": self.A, "walls": int(self.walls), "hydrodynamics": self.hydrodynamics}
        st = self.settings
        base.update({name: st.get(name, self.h if name == "h" else float("nan")) for name in FINDER_DEFAULTS})
        base.update(budget=st.get("budget", self.budget), fibersim_version=st.get("fibersim_version", ""))
        if self.status != "ok" or not self.planes:
            nan = float("nan")
            return [dict(base, z_c=nan, error=nan, stability="", mode=nan, gamma=nan, status=self.status)]
        return [
            dict(
                base,
                z_c=p.z_c,
                error=p.error,
                stability=p.stability,
                mode=float("nan") if p.mode is None else p.mode,
                gamma=p.gamma,
                status="ok",
            )  # fmt: skip
            for p in sorted(self.planes, key=lambda p: -p.z_c)
        ]


# ---------------------------------------------------------------------------
# the finder


#: the keyword arguments of `plane_finder` beyond the cell itself, with their defaults
FINDER_DEFAULTS: dict[str, float] = {"h": 50.0, "k": 80.0, "l0": 1.01, "rtol": 1e-6, "atol": 1e-6}


def run_settings(budget: str | Budget, **model_kw: float) -> dict:
    """What a cell's result depends on besides (N, A, walls, level): fibersim version, h, k, l0, rtol, atol, budget."""
    from . import __version__

    unknown = set(model_kw) - set(FINDER_DEFAULTS)
    if unknown:
        raise ParameterError(f"unknown plane-finder setting(s) {sorted(unknown)}; allowed: {sorted(FINDER_DEFAULTS)}")
    b = get_budget(budget)
    values = {name: float(model_kw.get(name, default)) for name, default in FINDER_DEFAULTS.items()}
    return {"fibersim_version": __version__, **values, "budget": b.name, "budget_fields": asdict(b)}


SETTINGS_KEYS = ("fibersim_version", *FINDER_DEFAULTS, "budget", "budget_fields")


def settings_of(d: dict) -> dict:
    """The `run_settings` recorded in a cell's dict (written by `PlanesResult.to_dict`); {} if it has none."""
    return {k: d[k] for k in SETTINGS_KEYS if k in d} if "fibersim_version" in d else {}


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
    common = dict(N=N, A=A, hydrodynamics=hydrodynamics, h=h, k=k, l0=l0, rtol=rtol, atol=atol)
    chains: list[Chain] = []

    def fresh(z0: float, purpose: str, n_flips: int, walls_: bool = walls) -> RunSpec:
        ch = Chain(len(chains), z0, purpose)
        chains.append(ch)
        return RunSpec(
            walls=walls_, z0=float(z0), n_flips=n_flips, t_max=b.max_time, purpose=purpose, chain=ch.id, **common
        )

    def cont(ch: Chain, n_flips: int) -> RunSpec:
        last = ch.last
        return replace(
            last.spec, positions=last.positions, time=last.t_final, n_flips=n_flips, purpose=ch.purpose, chain=ch.id
        )

    def absorb(results: list[RunResult]) -> None:
        for r in results:
            chains[r.spec.chain].add(r)

    def map_points() -> list[tuple[float, float, int]]:
        pts = []
        for ch in chains:
            if ch.purpose in ("map", "refine") and ch.segments:
                dp = ch.drift_point()
                if dp is not None:
                    pts.append((dp[0], dp[1], ch.id))
        return sorted(pts)

    full_lo, full_hi = z_range(N, walls, h, l0)
    lo, hi = (full_lo, full_hi) if map_range is None else check_map_range(map_range, N, walls, h, l0)
    # 1. the map
    absorb((yield [fresh(z, "map", b.map_flips) for z in np.linspace(lo, hi, b.n_grid)]))
    # 2. refine brackets
    for _ in range(b.n_refine):
        pts = map_points()
        if len(pts) < 2:
            break
        specs = []
        for zr in find_zeros([p[0] for p in pts], [p[1] for p in pts]):
            za, zb = zr["lo"], zr["hi"]
            if zb - za < b.min_bracket:
                continue
            znew = min(max(zr["z"], za + 0.2 * (zb - za)), zb - 0.2 * (zb - za))
            specs.append(fresh(znew, "refine", b.map_flips))
        if not specs:
            break
        absorb((yield specs))
    pts = map_points()
    zeros = find_zeros([p[0] for p in pts], [p[1] for p in pts], merge=b.min_bracket)
    by_z = {p[0]: p[2] for p in pts}

    # 3. confirmation (and the mode check) for every stable zero
    planes: list[Plane] = []
    confirm = []  # (plane, lower chain, upper chain)
    checks = []  # (plane, chain at z - w, chain at z + w)
    first_batch = []
    for zr in zeros:
        gamma = (h / 2 - zr["z"]) / A
        if zr["stability"] == "unstable":
            planes.append(
                Plane(
                    zr["z"], (zr["hi"] - zr["lo"]) / 2, "unstable", None, gamma, runs=[by_z[zr["lo"]], by_z[zr["hi"]]]
                )
            )
            continue
        plane = Plane(zr["z"], (zr["hi"] - zr["lo"]) / 2, "stable", None, gamma)
        planes.append(plane)
        sides = []
        for zend in (zr["lo"], zr["hi"]):
            ch = chains[by_z[zend]]
            if ch.last.alive:
                side = Chain(len(chains), ch.z0, "confirm", list(ch.segments))
                chains.append(side)
                first_batch.append(cont(side, b.round_flips))
            else:
                first_batch.append(fresh(zend, "confirm", b.round_flips))
                side = chains[-1]
            sides.append(side)
        confirm.append((plane, sides[0], sides[1]))
        if walls and b.mode_check:
            w = max(2.0, 0.2 * zr["z"])
            z_up = min(zr["z"] + w, h / 2 - 1.0)
            first_batch.append(fresh(zr["z"] - w, "mode-check", b.map_flips, walls_=False))
            first_batch.append(fresh(max(z_up, zr["z"] + 0.25), "mode-check", b.map_flips, walls_=False))
            checks.append((plane, chains[-2], chains[-1]))
    top = pts[-1] if pts else None
    if top is not None and top[1] > 0 and top[0] >= hi - 1.0 and hi >= full_hi:
        planes.append(
            Plane(h / 2, h / 2 - top[0], "stable", None, 0.0, runs=[top[2]], note="drift towards the centreline")
        )
    if first_batch:
        absorb((yield first_batch))
        for _ in range(b.max_rounds - 1):
            batch = []
            for _plane, a, c in confirm:
                if _settled(a, c, b):
                    continue
                batch += [cont(ch, b.round_flips) for ch in (a, c) if ch.last.alive]
            if not batch:
                break
            absorb((yield batch))
    for plane, a, c in confirm:
        _finish_plane(plane, a, c, b, h, A)
    for plane, c1, c2 in checks:
        d1, d2 = c1.drift_point(), c2.drift_point()
        out1 = c1.last.event == "out"
        plane.no_wall_match = bool(d1 is not None and d2 is not None and not out1 and d1[1] > 0 and d2[1] < 0)
        plane.runs += [c1.id, c2.id]
    for plane in planes:
        if plane.stability != "stable" or plane.note:
            continue
        if plane.irregularity > IRREGULARITY_THRESHOLD:
            plane.mode = 3
        elif not walls:
            plane.mode = 2
        elif plane.no_wall_match is not None:
            plane.mode = 2 if plane.no_wall_match else 1

    # 4. status, runs, tumbling
    stable = [p for p in planes if p.stability == "stable"]
    map_chains = [c for c in chains if c.purpose in ("map", "refine") and c.segments]
    went_out = any(c.last.event == "out" for c in map_chains)
    if stable:
        status, message = "ok", f"{len(stable)} stable plane(s)"
    elif not walls and (went_out or (pts and pts[0][1] < 0 and lo <= full_lo)):
        status, message = "out", "no plane: fibers leave the channel range"
    else:
        status = "none"
        message = "no plane found" + (f" (lowest drift {pts[0][1]:+.4f} at z = {pts[0][0]:.2f})" if pts else "")
    tumbling = _tumbling(chains, N, h, walls, b.tumbling_points)
    seen: dict[int, dict] = {}
    for ch in chains:
        if ch.segments:
            seen[ch.id] = ch.summary()
    return PlanesResult(
        N=N, A=A, walls=walls, hydrodynamics=hydrodynamics, h=h, budget=b.name, status=status,
        planes=sorted(planes, key=lambda p: p.z_c), runs=list(seen.values()),
        map_points=[(p[0], p[1]) for p in pts], tumbling=tumbling, message=message,
        wall_s=sum(s.wall_s for s in _unique_segments(chains)),
        sim_time=sum(s.t_final - s.spec.time for s in _unique_segments(chains)),
        settings=run_settings(b, h=h, k=k, l0=l0, rtol=rtol, atol=atol),
        map_range=None if map_range is None else (lo, hi),
    )  # fmt: skip


def _unique_segments(chains: list[Chain]) -> list[RunResult]:
    seen, out = set(), []
    for ch in chains:
        for s in ch.segments:
            if id(s) not in seen:
                seen.add(id(s))
                out.append(s)
    return out


def _side_end(ch: Chain, drop: int = 0) -> float | None:
    """A side's height ``drop`` flips before its last: that z_f, or for a periodic orbit its last period's mean."""
    t, z, kappa = (ch.series(name) for name in ("t_f", "z_f", "kappa_f"))
    if drop:
        t, z, kappa = t[:-drop], z[:-drop], kappa[:-drop]
    if len(z) == 0:
        return None
    period = irregularity(t, z, kappa)["period"]
    return float(z[-period:].mean())


def _settled(a: Chain, c: Chain, b: Budget) -> bool:
    """Both sides within ``tol`` of each other, neither (unless irregular) having moved away from the other by more
    than tol/2 in its last round: two sides drifting the same way can pass close by each other off the plane."""
    ends = [_side_end(ch) for ch in (a, c)]
    if None in ends or abs(ends[1] - ends[0]) / 2 > b.tol:
        return False
    away = (-1.0, 1.0) if ends[0] <= ends[1] else (1.0, -1.0)  # moving away: the lower side down, the upper up
    for ch, end, sign in zip((a, c), ends, away, strict=True):
        if len(ch.series("z_f")) <= b.round_flips or _irregular(ch):
            continue
        before = _side_end(ch, drop=b.round_flips)
        if before is not None and sign * (end - before) > b.tol / 2:
            return False
    return True


def _irregular(ch: Chain) -> bool:
    """Whether a side tumbles irregularly: its `irregularity` index above `IRREGULARITY_THRESHOLD`."""
    index = irregularity(ch.series("t_f"), ch.series("z_f"), ch.series("kappa_f"))["index"]
    return bool(index > IRREGULARITY_THRESHOLD)


def _finish_plane(plane: Plane, a: Chain, c: Chain, b: Budget, h: float, A: float) -> None:
    za, zc = a.series("z_f"), c.series("z_f")
    plane.runs += [a.id, c.id]
    ends = [e for e in (_side_end(a), _side_end(c)) if e is not None]
    if not ends:
        plane.note = "confirmation runs produced no flips"
        return
    if len(ends) == 2:
        plane.z_c = float((ends[0] + ends[1]) / 2)
        half_gap = abs(ends[1] - ends[0]) / 2
    else:
        half_gap = abs(ends[0] - plane.z_c)
        plane.z_c = float(ends[0])
        plane.note = "confirmed from one side only"
    amp = max(oscillation_amplitude(za), oscillation_amplitude(zc))
    plane.error = float(max(half_gap, amp))
    plane.converged = _settled(a, c, b)
    plane.gamma = (h / 2 - plane.z_c) / A
    # zero of a linear fit of drift vs z over the last flips of both sides
    zz, dd = [], []
    for z in (za, zc):
        z = z[-8:]
        if len(z) >= 3:
            zz += list(z[:-1])
            dd += list(np.diff(z))
    if len(zz) >= 4 and np.ptp(zz) > 0:
        slope, icpt = np.polyfit(zz, dd, 1)
        if slope < 0:
            plane.z_fit = float(-icpt / slope)
    irr = [irregularity(ch.series("t_f"), ch.series("z_f"), ch.series("kappa_f")) for ch in (a, c)]
    irr = [x for x in irr if not math.isnan(x["index"])]
    if irr:
        worst = max(irr, key=lambda x: x["index"])
        plane.irregularity = float(worst["index"])
        plane.period = int(worst["period"])
        plane.irregularity_parts = {k: round(v, 6) for k, v in worst.items() if k not in ("index", "period")}
    if a.last.event not in ("flips", "t_max") or c.last.event not in ("flips", "t_max"):
        plane.note = (plane.note + "; " if plane.note else "") + f"confirmation ended: {a.last.event}/{c.last.event}"
        plane.converged = False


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


# ---------------------------------------------------------------------------
# thresholds


def estimate_thresholds(rows) -> dict:
    """Γ0 and Γ1 from stable planes with modes (a DataFrame or list of dicts with ``gamma``, ``mode``, ``stability``).

    Γ0 separates modes 1 and 2, Γ1 regular (modes 1, 2) from irregular (3)
    tumbling: the cut in Γ that misclassifies the fewest planes (e.g. mode 1
    above Γ0 or mode 2 below it). The
    bracket ``(lo, hi)`` is the pair of neighbouring measured Γ around the
    best cut (the lowest one if several are equally good), ``estimate`` its
    midpoint and ``overlaps`` the number of planes on the wrong side.
    Returns ``{'gamma0': {...}, 'gamma1': {...}}``, NaN where a mode is missing.
    """
    import pandas as pd

    df = pd.DataFrame(rows)
    if "stability" in df:
        df = df[df["stability"] == "stable"]
    df = df.dropna(subset=["gamma", "mode"])
    out = {}
    for name, (lo_modes, m_hi) in {"gamma0": ((1,), 2), "gamma1": ((1, 2), 3)}.items():
        sub = df[df["mode"].isin([*lo_modes, m_hi])].sort_values("gamma")
        g = sub["gamma"].to_numpy(float)
        m = np.where(sub["mode"].to_numpy(int) == m_hi, m_hi, 0)
        m_lo = 0
        res = {"lo": float("nan"), "hi": float("nan"), "estimate": float("nan"), "overlaps": 0}
        if (m == m_lo).any() and (m == m_hi).any():
            errors = [int((m[k:] == m_lo).sum() + (m[:k] == m_hi).sum()) for k in range(1, len(g))]
            k = 1 + int(np.argmin(errors))
            lo, hi = float(g[k - 1]), float(g[k])
            res = {"lo": lo, "hi": hi, "estimate": (lo + hi) / 2, "overlaps": int(min(errors))}
        out[name] = res
    return out
