"""The designer's physical inputs: a fiber population and a channel, in SI units, checked on creation."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .errors import DesignError

#: plausible ranges of the SI inputs (metres, N·m², Pa, m/s, Pa·s, kg/m³, K): a value outside is taken for a unit
#: slip (e.g. 100 meaning 100 µm) and refused
RANGES: dict[str, tuple[float, float, str]] = {
    "length": (1e-9, 1e-2, "m"),
    "diameter": (1e-10, 1e-3, "m"),
    "bending_rigidity": (1e-30, 1e-2, "N·m²"),
    "youngs_modulus": (1.0, 1e13, "Pa"),
    "length_spread": (0.0, 1e-2, "m"),
    "width": (1e-8, 1e-1, "m"),
    "max_speed": (1e-9, 1e2, "m/s"),
    "mean_speed": (1e-9, 1e2, "m/s"),
    "viscosity": (1e-5, 1e4, "Pa·s"),
    "density": (1.0, 1e5, "kg/m³"),
    "temperature": (1.0, 1e4, "K"),
}


def check_si(name: str, value, who: str = "", zero_ok: bool = False) -> float:
    """``value`` as a float inside `RANGES[name]`, else a `DesignError` naming it, its value and its range."""
    lo, hi, unit = RANGES[name]
    label = f"{who} {name}".strip()
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise DesignError(f"{label} = {value!r} is not a number; allowed: {lo:g} … {hi:g} {unit}") from None
    if not math.isfinite(v):
        raise DesignError(f"{label} = {value!r} is not finite; allowed: {lo:g} … {hi:g} {unit}")
    if v < 0 or (v == 0 and not zero_ok):
        raise DesignError(
            f"{label} = {v:g} {unit} must be {'≥' if zero_ok else '>'} 0; allowed: {lo:g} … {hi:g} {unit}"
        )
    if v == 0 and zero_ok:
        return v
    if not lo <= v <= hi:
        raise DesignError(
            f"{label} = {v:g} {unit} is outside {lo:g} … {hi:g} {unit} (SI units: metres, N·m², Pa, m/s, Pa·s; "
            "e.g. 100 µm is 1e-4)"
        )
    return v


@dataclass(frozen=True)
class Fiber:
    """A fiber population in SI units: length L and diameter d (m), EI (N·m²) or E (Pa), std of L (m)."""

    name: str
    length: float
    diameter: float
    bending_rigidity: float | None = None
    youngs_modulus: float | None = None
    length_spread: float = 0.0
    source: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        who = f"fiber {self.name!r}"
        if not isinstance(self.name, str) or not self.name.strip():
            raise DesignError(f"fiber name = {self.name!r} must be a non-empty string")
        set_ = object.__setattr__
        set_(self, "length", check_si("length", self.length, who))
        set_(self, "diameter", check_si("diameter", self.diameter, who))
        set_(self, "length_spread", check_si("length_spread", self.length_spread, who, zero_ok=True))
        if (self.bending_rigidity is None) == (self.youngs_modulus is None):
            raise DesignError(
                f"{who}: give exactly one of bending_rigidity EI (N·m²) and youngs_modulus E (Pa; EI = E·π·d⁴/64)"
            )
        if self.youngs_modulus is not None:
            E = check_si("youngs_modulus", self.youngs_modulus, who)
            set_(self, "youngs_modulus", E)
            set_(self, "bending_rigidity", E * math.pi * self.diameter**4 / 64.0)
        set_(self, "bending_rigidity", check_si("bending_rigidity", self.bending_rigidity, who))
        if self.length <= self.diameter:
            raise DesignError(
                f"{who}: length = {self.length:g} m must exceed its diameter = {self.diameter:g} m "
                "(a bead fiber has at least 3 beads)"
            )
        if self.length_spread >= self.length:
            raise DesignError(
                f"{who}: length_spread = {self.length_spread:g} m must be below its length = {self.length:g} m"
            )

    @property
    def EI(self) -> float:
        """Bending rigidity EI in N·m²."""
        return float(self.bending_rigidity)

    def with_length(self, length: float, name: str | None = None) -> Fiber:
        """The same fiber (material, diameter, source) with another length in metres."""
        return Fiber(
            name or self.name, length, self.diameter, bending_rigidity=self.bending_rigidity,
            length_spread=self.length_spread, source=self.source,
        )  # fmt: skip


@dataclass(frozen=True)
class Channel:
    """A plane channel in SI units: width H (m), max or mean speed (m/s; mean = 2/3 max), η (Pa·s), ρ (kg/m³), T (K)."""

    width: float
    max_speed: float | None = None
    mean_speed: float | None = None
    viscosity: float = 1.0e-3
    density: float = 1000.0
    name: str = ""
    temperature: float = 293.15
    source: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        who = f"channel {self.name!r}" if self.name else "channel"
        set_ = object.__setattr__
        set_(self, "width", check_si("width", self.width, who))
        if (self.max_speed is None) == (self.mean_speed is None):
            raise DesignError(
                f"{who}: give exactly one of max_speed and mean_speed (m/s; plane Poiseuille: mean = 2/3 max)"
            )
        if self.max_speed is not None:
            set_(self, "max_speed", check_si("max_speed", self.max_speed, who))
            set_(self, "mean_speed", 2.0 * self.max_speed / 3.0)
        else:
            set_(self, "mean_speed", check_si("mean_speed", self.mean_speed, who))
            set_(self, "max_speed", 1.5 * self.mean_speed)
        set_(self, "viscosity", check_si("viscosity", self.viscosity, who))
        set_(self, "density", check_si("density", self.density, who))
        set_(self, "temperature", check_si("temperature", self.temperature, who))

    @property
    def v_max(self) -> float:
        """Maximal (centreline) speed in m/s."""
        return float(self.max_speed)

    @property
    def reynolds(self) -> float:
        """Channel Reynolds number ρ v_m H / η."""
        return self.density * self.v_max * self.width / self.viscosity

    @property
    def pressure_gradient(self) -> float:
        """Pressure drop per length of the plane Poiseuille flow, 8 η v_m / H², in Pa/m."""
        return 8.0 * self.viscosity * self.v_max / self.width**2
