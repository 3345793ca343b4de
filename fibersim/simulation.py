"""Running a fiber: a stateful `Simulation`, `run` to a trajectory and `stream` for live views.

The numba stepper (`integrate.advance`) moves the beads; this module keeps
the bookkeeping that needs Python: the downstream offset (positions are
integrated relative to the fiber's centre in x so that tolerances stay
meaningful after 10⁵ time units of advection), flips located on the dense
output, the wall-contact event, and the named errors for numerical faults.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field

import numpy as np
from threadpoolctl import ThreadpoolController

from . import integrate as ig
from . import levels as registry
from .model import NEAR_FIELD_LEVELS, FiberModel, check_hydrodynamics, check_positive_time
from .observables import compression, curvature, distance_to_wall
from .observers import Observer, ProgressBar, Sampler
from .units import BEAD_RADIUS, HYDRO_LEVELS

_BLAS = None


def _one_blas_thread():
    """Context limiting BLAS/LAPACK to one thread: the matrices are small, and a threaded OpenBLAS on a
    loaded machine is far slower on them (docs/performance.md)."""
    global _BLAS
    if _BLAS is None:
        _BLAS = ThreadpoolController()
    return _BLAS.limit(limits=1, user_api="blas")


class SimulationError(RuntimeError):
    """A numerical fault: carries the time and last good positions (N, 3), and the trajectory so far."""

    def __init__(self, message: str, time: float, positions: np.ndarray):
        super().__init__(message)
        self.time = time
        self.positions = positions
        self.trajectory = None
        self.samples = (np.empty(0), np.empty((0,) + np.shape(positions)))


class NonFiniteState(SimulationError):
    """The velocities became NaN or infinite."""


class StepSizeCollapse(SimulationError):
    """The step size fell below 1e-10 of the time: the system cannot be integrated further."""


class BeadOverlap(SimulationError):
    """At a near-field level (``sd`` and above) a step would have overlapped two beads by more than 0.1 d.

    Pair lubrication is evaluated at its smallest gap (`fibersim.hydro.lubrication.XI_MIN`) for closer beads, so
    it alone cannot keep pressed beads apart; the contact repulsion (`fibersim.forces.contact_force`) keeps
    non-bonded beads apart, the springs bonded ones. This is what gets past both: springs much softer than the
    paper's for the bending, which press neighbours through.
    """


@dataclass(frozen=True)
class Flip:
    """A flip: the end-to-end vector crosses perpendicular to the flow at ``time``."""

    time: float
    z_f: float
    alpha: float
    kappa: float
    positions: np.ndarray = field(repr=False)


@dataclass(frozen=True)
class WallContact:
    """A bead centre reached z = a (bottom) or z = h - a (top) at ``time``; the run stops."""

    time: float
    bead: int
    wall: str
    positions: np.ndarray = field(repr=False)

    def __str__(self) -> str:
        return f"wall contact: bead {self.bead} touched the {self.wall} wall at t = {self.time:.6g}"


class Simulation:
    """One fiber advancing in time; ``advance`` returns the sampled states, flips accumulate."""

    def __init__(self, model: FiberModel, positions: np.ndarray | None = None, time: float = 0.0):
        self.model = model.validate()
        pos = model.initial_positions() if positions is None else np.array(positions, dtype=float)
        if pos.shape != (model.N, 3) or not np.all(np.isfinite(pos)):
            raise ValueError(f"positions must be a finite array of shape ({model.N}, 3)")
        if model.hydrodynamics in NEAR_FIELD_LEVELS and model.N > 1:
            gap, i, j = ig.closest_pair(pos.reshape(-1))
            if gap < ig.OVERLAP_LIMIT:
                raise ValueError(
                    f"positions: beads {i + 1} and {j + 1} overlap by {-gap:.3g} d; the near-field level "
                    f"{model.hydrodynamics} runs with overlaps up to {-ig.OVERLAP_LIMIT:g} d (beads are rigid spheres)"
                )
        self._offset = float(pos[:, 0].mean())
        pos[:, 0] -= self._offset
        self._y = pos.reshape(-1).copy()
        self.time = float(time)
        self._dt = 1e-2
        self._t_sample = None
        self._dt_sample = None
        self.flips: list[Flip] = []
        self.event: WallContact | None = None
        self.n_steps = 0
        self.n_rejected = 0
        m = model
        self._args = (
            m.hydro_code,
            bool(m.walls),
            float(m.h),
            m.flow.coefficients,
            np.array([m.k, m.l0, m.A], dtype=np.float64),
            float(m.rtol),
            float(m.atol),
            float(m.max_step),
        )

    @property
    def positions(self) -> np.ndarray:
        """Current bead positions (N, 3), absolute (including the downstream offset)."""
        pos = self._y.reshape(-1, 3).copy()
        pos[:, 0] += self._offset
        return pos

    @property
    def step_size(self) -> float:
        """The integrator's next step (t0): what one step of the adaptive stepper will try."""
        return self._dt

    @property
    def stopped(self) -> bool:
        """True once a wall contact has ended the run."""
        return self.event is not None

    def _absolute(self, y: np.ndarray) -> np.ndarray:
        y = np.array(y, dtype=float)
        pos = y.reshape(y.shape[:-1] + (self.model.N, 3))
        pos[..., 0] += self._offset
        return pos

    def _record_flip(self, theta: float, t0: float, dt: float, y0, f0, y1, f1) -> None:
        pos = self._absolute(ig.hermite(y0, f0, y1, f1, dt, theta))
        self.flips.append(
            Flip(
                time=t0 + theta * dt,
                z_f=float(distance_to_wall(pos, self.model.h)),
                alpha=float(compression(pos)),
                kappa=float(curvature(pos)),
                positions=pos,
            )
        )

    def advance(self, t_target: float, dt_sample: float) -> tuple[np.ndarray, np.ndarray]:
        """Integrate to ``t_target``; return sample times (S,) and positions (S, N, 3) on the grid k·dt_sample."""
        t_target, dt_sample = float(t_target), float(dt_sample)
        if self._dt_sample != dt_sample:
            self._dt_sample = dt_sample
            self._t_sample = math.ceil(self.time / dt_sample - 1e-9) * dt_sample
        with _one_blas_thread():
            return self._advance(t_target, dt_sample)

    def _advance(self, t_target: float, dt_sample: float) -> tuple[np.ndarray, np.ndarray]:
        level, walls, h, flow, elastic, rtol, atol, dt_max = self._args
        times_out, pos_out = [], []
        while self.time < t_target and self.event is None:
            t_stop = min(t_target, self.time + 4000 * dt_sample)
            nbuf = int((t_stop - self._t_sample) / dt_sample) + 3
            buf = np.empty((max(nbuf, 1), self._y.size))
            tbuf = np.empty(max(nbuf, 1))
            shift = self._y[0::3].mean()
            self._y[0::3] -= shift
            self._offset += shift
            try:
                res = ig.advance(
                    self._y, self.time, self._dt, t_stop, self._t_sample, dt_sample, buf, tbuf,
                    level, walls, h, flow, elastic, rtol, atol, dt_max,
                )  # fmt: skip
            except np.linalg.LinAlgError as exc:
                err = NonFiniteState(
                    f"hydrodynamic matrix lost positive definiteness near t = {self.time:.6g} ({exc})",
                    self.time,
                    self.positions,
                )
                err.samples = self._joined(times_out, pos_out)
                raise err from None
            status, t, y, dt, ns, t_sample, t_prev, y_prev, f_prev, f, nst, nrej = res
            self.n_steps += nst
            self.n_rejected += nrej
            times_out.append(tbuf[:ns].copy())
            pos_out.append(self._absolute(buf[:ns]))
            if status in (ig.NONFINITE, ig.COLLAPSE, ig.OVERLAP):
                self._y, self.time = y.copy(), t
                if status == ig.OVERLAP:
                    cls, message = BeadOverlap, self._overlap_message(y, t)
                elif status == ig.NONFINITE:
                    cls, message = NonFiniteState, f"non-finite velocities at t = {t:.6g}"
                else:
                    cls, message = StepSizeCollapse, f"step size collapsed to {dt:.3g} at t = {t:.6g}"
                err = cls(message, t, self.positions)
                err.samples = self._joined(times_out, pos_out)
                raise err
            if status == ig.WALL:
                dt_used = t - t_prev
                theta = ig.locate(y_prev, f_prev, y, f, dt_used, ig.WALL, h)
                tc = t_prev + theta * dt_used
                yc = ig.hermite(y_prev, f_prev, y, f, dt_used, theta)
                extra_t, extra_p = [], []
                k = round(t_sample / dt_sample)
                while k * dt_sample <= tc:
                    th = (k * dt_sample - t_prev) / dt_used
                    extra_t.append(k * dt_sample)
                    extra_p.append(self._absolute(ig.hermite(y_prev, f_prev, y, f, dt_used, th)))
                    k += 1
                t_sample = k * dt_sample
                extra_t.append(tc)
                extra_p.append(self._absolute(yc))
                times_out.append(np.array(extra_t))
                pos_out.append(np.array(extra_p))
                z = yc[2::3]
                gaps = np.minimum(z - BEAD_RADIUS, h - BEAD_RADIUS - z)
                bead = int(np.argmin(gaps))
                wall = "bottom" if z[bead] < h / 2 else "top"
                self._y, self.time, self._t_sample = yc.copy(), tc, t_sample
                self.event = WallContact(tc, bead + 1, wall, self._absolute(yc))
                break
            if status == ig.FLIP:
                dt_used = t - t_prev
                theta = ig.locate(y_prev, f_prev, y, f, dt_used, ig.FLIP, h)
                self._record_flip(theta, t_prev, dt_used, y_prev, f_prev, y, f)
            self._y, self.time, self._dt, self._t_sample = y.copy(), t, dt, t_sample
        return self._joined(times_out, pos_out)

    def run_to(
        self, t_end: float, dt_sample: float, observers: Sequence[Observer] = (), chunk: float | None = None
    ) -> str:
        """Advance to ``t_end`` in chunks of ``chunk`` (default ``dt_sample``) t0, the one driver loop.

        After each chunk every observer gets its samples (`fibersim.observers`); the run stops at ``t_end``
        (reason ``"t_end"``), at a wall contact (``"wall_contact"``) or where an observer returns a reason.
        A numerical fault hands its samples so far to the observers, then raises its `SimulationError`.
        """
        chunk = dt_sample if chunk is None else float(chunk)
        while self.time < t_end and not self.stopped:
            try:
                times, positions = self.advance(min(t_end, self.time + chunk), dt_sample)
            except SimulationError as exc:
                for observer in observers:
                    observer(self, *exc.samples)
                raise
            reasons = [reason for observer in observers if (reason := observer(self, times, positions))]
            if not self.stopped and reasons:
                return reasons[0]
        return "wall_contact" if self.stopped else "t_end"

    def _overlap_message(self, y: np.ndarray, t: float) -> str:
        gap, i, j = ig.closest_pair(y)
        m = self.model
        return (
            f"beads {i + 1} and {j + 1} were about to overlap by more than {-ig.OVERLAP_LIMIT:g} d at t = {t:.6g} "
            f"(by {-gap:.3g} d before the step): bending and flow press them together harder than the springs "
            f"(k = {m.k:g}, l0 = {m.l0:g}), the contact repulsion and the {m.hydrodynamics} lubrication hold them "
            "apart, which happens to springs much softer than the paper's (k = 80) for the bending"
        )

    def _joined(self, times_out: list, pos_out: list) -> tuple[np.ndarray, np.ndarray]:
        if not times_out:
            return np.empty(0), np.empty((0, self.model.N, 3))
        return np.concatenate(times_out), np.concatenate(pos_out)


def run(
    model: FiberModel,
    t_end: float,
    dt_out: float | None = None,
    progress: bool = False,
):
    """Simulate from the model's initial state to ``t_end``; return the trajectory (xarray.Dataset).

    ``dt_out`` is the sampling interval (default: t_end/20000, at least 1).
    A wall contact ends the run early and is stored in the attributes; a
    numerical fault raises `SimulationError` with the trajectory so far in
    its ``trajectory`` attribute.
    """
    from .trajectory import to_dataset

    t_end = check_positive_time("t_end", t_end)
    dt_out = max(1.0, t_end / 20000) if dt_out is None else check_positive_time("dt_out", dt_out)
    sim = Simulation(model)
    sampler = Sampler(model.N)
    bar = ProgressBar(t_end) if progress else None
    try:
        sim.run_to(t_end, dt_out, [sampler] + ([bar] if bar else []), chunk=max(dt_out, t_end / 200))
    except SimulationError as exc:
        exc.trajectory = to_dataset(sim, sampler.times, sampler.positions, error=exc)
        raise
    finally:
        if bar is not None:
            bar.close()
    return to_dataset(sim, sampler.times, sampler.positions)


@dataclass
class Frame:
    """A streamed state: time, positions (N, 3), flips so far, and the event if the run stopped."""

    time: float
    positions: np.ndarray
    flips: list
    event: WallContact | None


def stream(model: FiberModel, interval: float, t_end: float = math.inf) -> Iterator[Frame]:
    """Yield the state every ``interval`` of simulated time (for live views) until ``t_end`` or an event."""
    interval = check_positive_time("interval", interval)
    sim = Simulation(model)
    yield Frame(sim.time, sim.positions, list(sim.flips), None)
    while sim.time < t_end and not sim.stopped:
        sim.run_to(min(t_end, sim.time + interval), interval)
        yield Frame(sim.time, sim.positions, list(sim.flips), sim.event)


def compile_levels(levels: Iterable[str] = HYDRO_LEVELS, N: int = 4) -> dict[str, float]:
    """Compile (or load from numba's disk cache) each level's stepper with its probe run; seconds per level.

    Each hydrodynamic level has its own compiled stepper (`fibersim.integrate.STEPPER_AT_LEVEL`) and a compile
    probe, a tiny run of N beads (`fibersim.levels.Level.probe_model`): a first use compiles only its kernels;
    afterwards every process loads them from the cache (docs/performance.md gives the times).
    """
    seconds = {}
    for name in levels:
        check_hydrodynamics(name)
        level = registry.level(name)
        t0 = time.perf_counter()
        Simulation(FiberModel(**level.probe_model(N))).advance(level.probe_time, 1.0)
        seconds[name] = time.perf_counter() - t0
    return seconds
