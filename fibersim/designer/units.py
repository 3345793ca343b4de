"""SI ↔ reduced units of the model (docs/model.md §1–2, docs/designer.md): d, v_m, f0 = π η d v_m, t0 = d / v_m.

A fiber of length L and diameter d is N beads of diameter d with bond length l0·d, so
L = ((N − 1)·l0 + 1)·d; its bending stiffness is A = EI / (f0 d²) = EI / (π η v_m d³); the channel is
h = H / d wide. `reduce` goes one way, `to_physical` the other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..model import FiberModel
from ..units import PhysicalScale
from .errors import DesignError
from .populations import Channel, Fiber

#: Boltzmann's constant in J/K
K_B = 1.380649e-23
#: the model's bond rest length in bead diameters and spring constant in f0 (the paper's; the shipped tables')
L0 = 1.01
K_SPRING = 80.0
#: the model's smallest channel width in diameters (two-wall superposition positive definite: model.md)
H_MIN = float(FiberModel.param.h.bounds[0])
#: the bead numbers the model allows
N_MIN, N_MAX = FiberModel.param.N.bounds
#: the bending stiffness range the designer accepts (reduced; the upper end is `FiberModel`'s)
A_RANGE = (1e-3, float(FiberModel.param.A.bounds[1]))
#: above this A the plane finder's runs are stiff and slow and no shipped cell checks the result
A_CHECKED = 100.0
#: a length that rounds to N by more than this relative change is reported
ROUNDING_NOTE = 0.03


@dataclass(frozen=True)
class Reduced:
    """A population in the model's units: N beads, stiffness A, channel width h, and the scales used (SI)."""

    N: int
    A: float
    h: float
    N_exact: float  #: (L/d − 1)/l0 + 1 before rounding
    d: float  #: length unit (m)
    v_m: float  #: speed unit (m/s)
    f0: float  #: force unit π η d v_m (N)
    t0: float  #: time unit d / v_m (s)
    reynolds: float  #: ρ v_m H / η

    @property
    def scale(self) -> PhysicalScale:
        """The channel as a `fibersim.units.PhysicalScale` (reduced lengths → µm, times → s)."""
        return PhysicalScale(channel_width_m=self.h * self.d, max_speed_m_s=self.v_m, h_reduced=self.h)

    @property
    def rounding(self) -> float:
        """Relative change of the length from rounding N: (L_model − L)/L."""
        return ((self.N - 1) * L0 + 1) / ((self.N_exact - 1) * L0 + 1) - 1.0


def beads_for_length(length_over_d: float, l0: float = L0) -> float:
    """N (not rounded) of a fiber L/d diameters long: L = ((N − 1)·l0 + 1)·d."""
    return (length_over_d - 1.0) / l0 + 1.0


def length_of_beads(N: float, l0: float = L0) -> float:
    """Length in diameters of N beads with bond length l0: (N − 1)·l0 + 1."""
    return (N - 1.0) * l0 + 1.0


def reduce(fiber: Fiber, channel: Channel, *, check: bool = True) -> Reduced:
    """Map a fiber in a channel to (N, A, h); `DesignError` where the model does not cover it (``check``)."""
    d, v, eta = fiber.diameter, channel.v_max, channel.viscosity
    who = f"fiber {fiber.name!r}"
    if check and d >= channel.width:
        raise DesignError(
            f"{who}: diameter = {d:g} m is not narrower than the channel width = {channel.width:g} m; "
            f"the model needs h = H/d ≥ {H_MIN:g}"
        )
    h = channel.width / d
    if check and h < H_MIN:
        raise DesignError(
            f"{who}: h = H/d = {h:.3g} is below {H_MIN:g}: the model needs a channel at least {H_MIN:g} fiber "
            f"diameters wide (here H ≥ {H_MIN * d:.3g} m or d ≤ {channel.width / H_MIN:.3g} m)"
        )
    n_exact = beads_for_length(fiber.length / d)
    N = max(1, int(round(n_exact)))
    if check and not N_MIN <= N <= N_MAX:
        raise DesignError(
            f"{who}: L/d = {fiber.length / d:.4g} gives N = {N} beads; the model covers {N_MIN} ≤ N ≤ {N_MAX}, "
            f"i.e. {length_of_beads(N_MIN) * d:.3g} m ≤ length ≤ {length_of_beads(N_MAX) * d:.3g} m for d = {d:g} m"
        )
    if check and length_of_beads(N) >= h:
        raise DesignError(
            f"{who}: length = {fiber.length:g} m does not fit the channel width = {channel.width:g} m "
            f"(N = {N} beads need h > {length_of_beads(N):.4g}, h = {h:.4g})"
        )
    f0 = math.pi * eta * d * v
    A = fiber.EI / (f0 * d * d)
    if check and not A_RANGE[0] <= A <= A_RANGE[1]:
        lo_v, hi_v = fiber.EI / (math.pi * eta * d**3 * A_RANGE[1]), fiber.EI / (math.pi * eta * d**3 * A_RANGE[0])
        what = "stiffer than the model allows" if A > A_RANGE[1] else "softer than the designer covers"
        raise DesignError(
            f"{who}: A = EI/(π η v_m d³) = {A:.3g} is outside {A_RANGE[0]:g} ≤ A ≤ {A_RANGE[1]:g} ({what}); "
            f"in this liquid that needs {lo_v:.3g} m/s ≤ max_speed ≤ {hi_v:.3g} m/s"
        )
    return Reduced(
        N=N, A=A, h=h, N_exact=n_exact, d=d, v_m=v, f0=f0, t0=d / v, reynolds=channel.reynolds,
    )  # fmt: skip


def to_physical(
    N: int, A: float, h: float, diameter: float, max_speed: float, viscosity: float
) -> tuple[float, float, float]:
    """(L, EI, H) in SI units of a model fiber (N, A) in a channel h, for a bead diameter, speed and viscosity."""
    f0 = math.pi * viscosity * diameter * max_speed
    return length_of_beads(N) * diameter, A * f0 * diameter**2, h * diameter


def thermal_numbers(fiber: Fiber, channel: Channel) -> dict[str, float]:
    """Persistence length over fiber length, EI/(k_B T L), and rotational Péclet number γ̇_w / D_r (wall shear).

    D_r = 3 k_B T (ln p − 0.662 + 0.917/p) / (π η L³) with p = L/d (Tirado & García de la Torre's rod, the
    bracket floored at 0.5);
    γ̇_w = 4 v_m / H is the wall shear rate of the plane Poiseuille flow.
    """
    kT = K_B * channel.temperature
    L, d = fiber.length, fiber.diameter
    p = L / d
    dr = 3.0 * kT * max(math.log(p) - 0.662 + 0.917 / p, 0.5) / (math.pi * channel.viscosity * L**3)
    return {"persistence_over_length": fiber.EI / (kT * L), "peclet": 4.0 * channel.v_max / channel.width / dr}
