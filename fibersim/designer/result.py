"""The designer's result objects: planes, migration estimates, populations, separations and the whole `Design`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .populations import Channel, Fiber


def _num(v):
    """A JSON-able number: None for NaN/inf or None, floats rounded to 6 significant digits."""
    if v is None:
        return None
    if isinstance(v, bool | int | np.integer):
        return int(v)
    v = float(v)
    return float(f"{v:.6g}") if math.isfinite(v) else None


@dataclass
class Plane:
    """One stable accumulation plane of a population: reduced z_c ± error from the nearer wall, and in µm."""

    z_c: float  #: reduced (bead diameters) from the nearer wall, 0 < z_c ≤ h/2
    error: float  #: total error bar (reduced): the plane's own and `interpolation_error` in quadrature
    mode: int | None  #: 1 (wall-induced), 2 (flow-induced), 3 (irregular tumbling), None (the centreline)
    stability: str  #: 'stable'
    h: float  #: channel width (reduced)
    d_um: float  #: bead diameter in µm
    source: str  #: 'table' | 'interpolated' | 'finder'
    interpolation_error: float = 0.0  #: reduced; measured for the table's log-A interpolation (docs/designer.md)
    note: str = ""

    @property
    def z_c_um(self) -> float:
        """z_c in µm from the nearer wall."""
        return self.z_c * self.d_um

    @property
    def error_um(self) -> float:
        """Error bar in µm."""
        return self.error * self.d_um

    @property
    def fraction_of_H(self) -> float:
        """z_c / h."""
        return self.z_c / self.h

    def to_dict(self) -> dict:
        return {
            "z_c": _num(self.z_c), "z_c_um": _num(self.z_c_um), "error": _num(self.error),
            "error_um": _num(self.error_um), "fraction_of_H": _num(self.fraction_of_H), "mode": self.mode,
            "stability": self.stability, "source": self.source,
            "interpolation_error": _num(self.interpolation_error), "note": self.note,
        }  # fmt: skip


@dataclass
class Migration:
    """Centre-of-mass heights z_m(t) from `n_inlets` starts and when `fraction` of them sit at a plane."""

    t_s: np.ndarray  #: (T,) seconds
    inlets_um: np.ndarray  #: (I,) starting heights in µm from the wall
    z_um: np.ndarray  #: (I, T) distance of the centre of mass to the nearer wall, µm (NaN after a run ended)
    x_mm: np.ndarray  #: (I, T) downstream distance travelled by the centre of mass, mm
    arrival_time_s: float | None  #: time after which `fraction` of the starts stay within tolerance of a plane
    arrival_length_mm: float | None  #: downstream distance by then (the channel length needed)
    arrived_fraction: float  #: share of the starts that stay within tolerance of a plane by the end of the runs
    fraction: float
    tolerance_um: float
    t_end_s: float
    arrivals_s: list = field(default_factory=list)  #: per start: its arrival time in s, None if not arrived
    plane_of_start: list = field(default_factory=list)  #: per start: index of the plane it reached, None if none
    events: list = field(default_factory=list)  #: per start: how its run ended ('t_end', 'wall_contact', 'error')

    def to_dict(self) -> dict:
        return {
            "t_s": [_num(t) for t in self.t_s],
            "inlets_um": [_num(z) for z in self.inlets_um],
            "z_um": [[_num(z) for z in row] for row in self.z_um],
            "arrival_time_s": _num(self.arrival_time_s),
            "arrival_length_mm": _num(self.arrival_length_mm),
            "arrived_fraction": _num(self.arrived_fraction),
            "fraction": _num(self.fraction),
            "tolerance_um": _num(self.tolerance_um),
            "t_end_s": _num(self.t_end_s),
            "arrivals_s": [_num(t) for t in self.arrivals_s],
            "plane_of_start": list(self.plane_of_start),
            "events": list(self.events),
        }


@dataclass
class Population:
    """One fiber population mapped to the model: N, A, h, Re, warnings, its planes and migration estimate."""

    fiber: Fiber
    N: int
    A: float
    h: float
    reynolds: float
    d_um: float
    t0_s: float
    warnings: list = field(default_factory=list)
    planes: list = field(default_factory=list)  #: list[Plane], by z_c
    migration: Migration | None = None
    spread_um: float = 0.0  #: half the range of the main plane over L ± length_spread (0 without a spread)
    N_exact: float = float("nan")

    @property
    def name(self) -> str:
        return self.fiber.name

    def to_dict(self) -> dict:
        f = self.fiber
        return {
            "name": f.name, "N": self.N, "A": _num(self.A), "h": _num(self.h), "reynolds": _num(self.reynolds),
            "N_exact": _num(self.N_exact), "d_um": _num(self.d_um), "t0_s": _num(self.t0_s),
            "fiber": {
                "length_m": _num(f.length), "diameter_m": _num(f.diameter), "bending_rigidity_Nm2": _num(f.EI),
                "youngs_modulus_Pa": _num(f.youngs_modulus), "length_spread_m": _num(f.length_spread),
                "source": f.source,
            },
            "warnings": list(self.warnings), "planes": [p.to_dict() for p in self.planes],
            "spread_um": _num(self.spread_um),
            "migration": None if self.migration is None else self.migration.to_dict(),
        }  # fmt: skip


@dataclass
class Separation:
    """Whether two populations separate: gap between their planes against their spread, a split, its purity."""

    a: str
    b: str
    gap_um: float  #: distance between the nearest planes of the two populations
    spread_um: float  #: combined spread (1 σ) of the two populations at their planes
    separable: bool  #: gap ≥ 4 × spread
    split_height_um: float | None  #: height of the split (from the wall)
    purity: float | None  #: the worse outlet's purity at the split (equal feeds of the two, arrived fibers)
    length_mm: float | None  #: channel length both populations need (the longer of the two), None if unknown
    note: str = ""

    def to_dict(self) -> dict:
        return {
            "a": self.a, "b": self.b, "gap_um": _num(self.gap_um), "spread_um": _num(self.spread_um),
            "separable": bool(self.separable), "split_height_um": _num(self.split_height_um),
            "purity": _num(self.purity), "length_mm": _num(self.length_mm), "note": self.note,
        }  # fmt: skip


@dataclass
class Design:
    """The designer's answer: the channel, each population's planes and migration, their separations, a verdict."""

    channel: Channel
    populations: list
    separations: list
    verdict: str
    settings: dict = field(default_factory=dict)  #: walls, level, inlet, n_inlets, fraction, tolerance, t_end

    def to_dict(self) -> dict:
        """A JSON-able dict (what ``fibersim design --json`` prints)."""
        c = self.channel
        return {
            "channel": {
                "name": c.name, "width_m": _num(c.width), "max_speed_m_s": _num(c.max_speed),
                "mean_speed_m_s": _num(c.mean_speed), "viscosity_Pa_s": _num(c.viscosity),
                "density_kg_m3": _num(c.density), "temperature_K": _num(c.temperature),
                "reynolds": _num(c.reynolds), "pressure_gradient_Pa_m": _num(c.pressure_gradient),
            },
            "populations": [p.to_dict() for p in self.populations],
            "separations": [s.to_dict() for s in self.separations],
            "verdict": self.verdict,
            "settings": {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.settings.items()},
        }  # fmt: skip

    def to_dataframe(self):
        """One row per (population, plane): name, N, A, h, z_c, error, z_c_um, error_um, fraction_of_H, mode, ..."""
        import pandas as pd

        rows = []
        for p in self.populations:
            m = p.migration
            base = {
                "population": p.name, "N": p.N, "A": p.A, "h": p.h, "reynolds": p.reynolds,
                "arrival_time_s": None if m is None else m.arrival_time_s,
                "arrival_length_mm": None if m is None else m.arrival_length_mm,
            }  # fmt: skip
            if not p.planes:
                rows.append({**base, "z_c": float("nan"), "source": "", "mode": None})
            for pl in p.planes:
                rows.append(
                    {
                        **base, "z_c": pl.z_c, "error": pl.error, "z_c_um": pl.z_c_um, "error_um": pl.error_um,
                        "fraction_of_H": pl.fraction_of_H, "mode": pl.mode, "source": pl.source,
                        "interpolation_error": pl.interpolation_error,
                    }
                )  # fmt: skip
        return pd.DataFrame(rows)

    def plot(self):
        """HoloViews layout: the channel to scale with each plane and its band; z_m(t) in µm against s."""
        from .plot import design_plot

        return design_plot(self)
