"""The plane finder's tasks: budgets, independent run segments and the chains they form (model.md §5).

A `RunSpec` is one simulation segment (a fresh start at ``z0`` or a continuation), `execute_run` runs it
until a number of flips, a time cap, a wall contact or leaving the channel range, and returns a
`RunResult` with its flips. `SyntheticMap` stands in for `execute_run` with a prescribed flip-to-flip
map (tests, demonstrations). A `Chain` strings a trajectory's segments together. A `Budget` says how
much simulation the finder (`fibersim.planes.finder`) may spend on one cell.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from ..model import FiberModel, ParameterError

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


#: `FiberModel`'s defaults, which a `RunSpec`'s model settings take
_DEFAULT = {name: FiberModel.param[name].default for name in ("hydrodynamics", "h", "k", "l0", "rtol", "atol")}


@dataclass(frozen=True)
class RunSpec:
    """One independent simulation segment: a fresh start at ``z0`` or a continuation from ``positions``."""

    N: int
    A: float
    walls: bool
    z0: float
    n_flips: int
    t_max: float
    hydrodynamics: str = _DEFAULT["hydrodynamics"]
    h: float = _DEFAULT["h"]
    k: float = _DEFAULT["k"]
    l0: float = _DEFAULT["l0"]
    rtol: float = _DEFAULT["rtol"]
    atol: float = _DEFAULT["atol"]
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


class LeftRange:
    """Stops a run without walls with reason ``"out"`` once it has left the channel range (`Z_OUT`)."""

    def __init__(self, h: float):
        self.h = h

    def __call__(self, sim, times: np.ndarray, positions: np.ndarray) -> str | None:
        zbar = float(sim.positions[:, 2].mean())
        zm = min(zbar, self.h - zbar)
        return "out" if (sim.flips and sim.flips[-1].z_f < Z_OUT) or zm < Z_OUT - 5.0 else None


def execute_run(spec: RunSpec) -> RunResult:
    """Run one segment until ``n_flips`` flips, ``t_max`` time, a wall contact or leaving the range."""
    from ..observers import FlipLimit
    from ..simulation import Simulation, SimulationError

    start = time.perf_counter()
    sim = Simulation(spec.model(), positions=spec.positions, time=spec.time)
    observers = [FlipLimit(spec.n_flips)] + ([] if spec.walls else [LeftRange(spec.h)])
    message = ""
    try:
        event = sim.run_to(spec.time + spec.t_max, 250.0, observers, chunk=250.0)
        event = "t_max" if event == "t_end" else event
        message = str(sim.event) if sim.stopped else ""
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
    n mod p to the z_f reported: a period-p orbit. ``z_noise`` adds to the z_f
    reported a stationary AR(1) fluctuation of that standard deviation and
    lag-1 correlation ``z_corr``, the same sequence for every segment of one
    trajectory (seeded by ``seed`` and the start z0): an irregular attractor's
    slow wandering. Picklable, so it runs on Dask workers too; ``calls`` counts
    the runs made in this process.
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
        z_noise: float = 0.0,
        z_corr: float = 0.0,
        seed: int = 0,
    ):
        self.z_noise, self.z_corr, self.seed = float(z_noise), float(z_corr), int(seed)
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
        if self.z_noise and n:
            z_f += self._wander(spec.z0, first + n)[first:]
        t_f = spec.time + np.cumsum(self.tau * jitter[0]) - 0.5 * self.tau
        pos = np.zeros((spec.N, 3))
        pos[:, 2] = zs[-1]
        return RunResult(
            spec, t_f, z_f, 0.5 * jitter[1], event, float(t_f[-1] + 0.5 * self.tau) if n else spec.time,
            None if event == "out" else pos, 0.0,
        )  # fmt: skip

    def _wander(self, z0: float, n: int) -> np.ndarray:
        """The AR(1) fluctuation of flips 0 … n−1 of the trajectory started at ``z0`` (`z_noise`, `z_corr`)."""
        rng = np.random.default_rng([self.seed, abs(hash(round(z0, 6))) % 2**32])
        kicks = rng.normal(size=n) * self.z_noise * np.sqrt(1.0 - self.z_corr**2)
        out = np.empty(n)
        x = rng.normal() * self.z_noise  # the stationary distribution from the first flip
        for i in range(n):
            out[i] = x
            x = self.z_corr * x + kicks[i]
        return out


# ---------------------------------------------------------------------------
# run chains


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
