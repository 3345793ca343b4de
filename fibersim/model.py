"""The model's parameters as one declared object (model.md §1, §2, §4).

`FiberModel` is a ``param.Parameterized``: its parameters are what the app's
sliders bind to, and each is validated on assignment with an error naming
the parameter and its allowed range. Checks that involve several parameters
(the initial fiber must lie inside the channel, neighbours must not overlap
at rest, the fiber must fit the channel) run in `validate`, which every
simulation calls before it starts.
"""

from __future__ import annotations

import math

import numpy as np
import param

from . import levels
from .flow import QuadraticFlow, poiseuille, simple_shear
from .units import BEAD_RADIUS, HYDRO_CODE, HYDRO_LEVELS

#: the loosest rtol and atol the near-field levels accept: their lubrication acts across the 0.01-wide gaps
#: between neighbouring beads, which looser steps do not resolve (docs/performance.md, the integrator's tolerance)
NEAR_FIELD_MAX_TOL = 1e-5
#: the levels with pair lubrication (`fibersim.levels.Level.near_field`)
NEAR_FIELD_LEVELS = levels.NEAR_FIELD


class ParameterError(ValueError):
    """A model parameter is outside its allowed range."""


class FiberModel(param.Parameterized):
    """A bead fiber in Poiseuille flow between two walls, in the paper's reduced units."""

    N = param.Integer(10, bounds=(3, 200), doc="number of beads (integer, 3 to 200)")
    A = param.Number(0.2, bounds=(0.0, 1e6), inclusive_bounds=(False, True), doc="bending stiffness A / (f0 d²), > 0")
    k = param.Number(80.0, bounds=(0.0, 1e6), inclusive_bounds=(False, True), doc="spring constant / f0, > 0")
    l0 = param.Number(1.01, bounds=(1.0, 10.0), doc="rest length of a bond (bead diameters), 1 to 10")
    h = param.Number(
        50.0,
        bounds=(15.0, 1e5),
        doc="channel width (diameters); at least 15, where the two-wall superposition stays positive definite",
    )
    z0 = param.Number(10.0, bounds=(-1e5, 1e5), doc="initial height of the fiber's centre")
    tilt = param.Number(
        0.0, bounds=(-90.0, 90.0), doc="initial angle of the fiber to the flow in the xz plane (degrees)"
    )
    walls = param.Boolean(True, doc="two no-slip walls at z = 0 and z = h (False: the no-wall reference)")
    hydrodynamics = param.Selector(
        default="fts",
        objects=list(HYDRO_LEVELS),
        doc="hydrodynamic level: "
        + ", ".join(lv.name + (f" ({lv.summary})" if lv.summary else "") for lv in levels.LEVELS),
    )
    ambient = param.Selector(
        default="poiseuille",
        objects=["poiseuille", "simple_shear"],
        doc="ambient flow: the channel's Poiseuille profile, or simple shear v0 = shear_rate·z (validation)",
    )
    shear_rate = param.Number(0.05, bounds=(-1e3, 1e3), doc="shear rate of the simple-shear ambient flow (1/t0)")
    rtol = param.Number(1e-6, bounds=(1e-12, 1e-1), doc="integrator relative tolerance")
    atol = param.Number(1e-6, bounds=(1e-12, 1e-1), doc="integrator absolute tolerance (diameters)")
    max_step = param.Number(10.0, bounds=(1e-6, 1e4), doc="largest time step (t0)")

    def __setattr__(self, name: str, value) -> None:
        if name not in _MODEL_PARAMS:
            return super().__setattr__(name, value)
        if isinstance(value, float) and math.isnan(value):
            raise ParameterError(_invalid(self.param[name], name, value, "not a number"))
        try:
            super().__setattr__(name, value)
        except ValueError as exc:
            raise ParameterError(_invalid(self.param[name], name, value, str(exc))) from None

    # -- derived quantities -------------------------------------------------
    @property
    def length(self) -> float:
        """Fiber length from the first to the last bead's outer surface, (N-1) l0 + 2a."""
        return (self.N - 1) * self.l0 + 2 * BEAD_RADIUS

    @property
    def flow(self) -> QuadraticFlow:
        """The ambient flow: the channel's Poiseuille profile (default) or a simple shear."""
        if self.ambient == "simple_shear":
            return simple_shear(self.shear_rate)
        return poiseuille(self.h)

    @property
    def hydro_code(self) -> int:
        """Integer code of the hydrodynamic level for the kernels."""
        return HYDRO_CODE[self.hydrodynamics]

    def initial_positions(self) -> np.ndarray:
        """Straight fiber at rest length, centred at (0, 0, z0), tilted by ``tilt`` (N, 3)."""
        s = (np.arange(self.N) - (self.N - 1) / 2.0) * self.l0
        th = math.radians(self.tilt)
        pos = np.zeros((self.N, 3))
        pos[:, 0] = s * math.cos(th)
        pos[:, 2] = self.z0 + s * math.sin(th)
        return pos

    def validate(self) -> FiberModel:
        """Check the parameters together; raise `ParameterError` naming the culprit."""
        if self.length >= self.h:
            raise ParameterError(
                f"N = {self.N} with l0 = {self.l0} gives a fiber of length {self.length:.3g}, "
                f"which does not fit the channel h = {self.h}: need (N-1)·l0 + 1 < h"
            )
        if self.walls:
            z = self.initial_positions()[:, 2]
            lo, hi = BEAD_RADIUS, self.h - BEAD_RADIUS
            if z.min() <= lo or z.max() >= hi:
                zmin = BEAD_RADIUS + max(0.0, -(z.min() - self.z0))
                zmax = self.h - BEAD_RADIUS - max(0.0, z.max() - self.z0)
                raise ParameterError(
                    f"z0 = {self.z0} puts a bead against a wall: with walls every bead must satisfy "
                    f"a < z < h - a, i.e. z0 in ({zmin:.4g}, {zmax:.4g}) for tilt = {self.tilt}"
                )
        if self.hydrodynamics in NEAR_FIELD_LEVELS:
            for name in ("rtol", "atol"):
                value, p = getattr(self, name), self.param[name]
                if value > NEAR_FIELD_MAX_TOL:
                    raise ParameterError(
                        f"{name} = {value:g} is too loose for hydrodynamics {self.hydrodynamics!r}: "
                        f"its lubrication needs the 0.01-wide gaps between beads resolved, "
                        f"need {p.bounds[0]:g} ≤ {name} ≤ {NEAR_FIELD_MAX_TOL:g} (the default is {p.default:g})"
                    )
        return self

    def describe(self) -> dict:
        """All parameters as a plain dict (for output files)."""
        return {name: getattr(self, name) for name in self.param if name != "name"}


#: the model parameters (validated on every assignment by `FiberModel.__setattr__`)
_MODEL_PARAMS = frozenset(FiberModel.param) - {"name"}


def model_parameter(name: str, **overrides) -> param.Parameter:
    """A new parameter declared as `FiberModel`'s ``name`` (kind, default, bounds, doc), with ``overrides``.

    For objects whose controls stand for a model parameter (the app's sliders): e.g. ``softbounds`` narrows
    a slider's range while the model's ``bounds`` stay what validation checks.
    """
    p = FiberModel.param[name]
    kw = {"default": p.default, "doc": p.doc}
    if isinstance(p, param.Number):
        kw.update(bounds=p.bounds, inclusive_bounds=p.inclusive_bounds, softbounds=p.softbounds)
    elif isinstance(p, param.Selector):
        kw.update(objects=list(p.objects))
    kw.update(overrides)
    return type(p)(**kw)


def check_hydrodynamics(name: str) -> None:
    """ParameterError naming ``hydrodynamics`` and the levels unless ``name`` is one of them."""
    if name not in HYDRO_LEVELS:
        raise ParameterError(f"hydrodynamics {name!r} is not one of {HYDRO_LEVELS}")


def allowed_range(p: param.Parameter, name: str) -> str:
    """Human-readable allowed values of a parameter, e.g. 'an integer with 3 ≤ N ≤ 200'."""
    if isinstance(p, param.Selector):
        return "one of " + ", ".join(repr(o) for o in p.objects)
    if isinstance(p, param.Boolean):
        return "True or False"
    lo, hi = p.bounds
    inc_lo, inc_hi = p.inclusive_bounds
    kind = "an integer" if isinstance(p, param.Integer) else "a finite number"
    return f"{kind} with {lo:g} {'≤' if inc_lo else '<'} {name} {'≤' if inc_hi else '<'} {hi:g}"


def _invalid(p: param.Parameter, name: str, value, why: str) -> str:
    why = why.replace(f"'{FiberModel.__name__}.{name}'", name)
    return f"{name} = {value!r} is invalid ({why}); allowed: {allowed_range(p, name)} ({p.doc})"


def check_positive_time(name: str, value: float) -> float:
    """Validate a simulated time span: finite and > 0."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {value!r} is not a number; it must be finite and > 0") from None
    if not math.isfinite(v) or v <= 0:
        raise ParameterError(f"{name} = {value!r} must be finite and > 0")
    return v
