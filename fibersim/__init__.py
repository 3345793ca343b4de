"""fibersim: flexible bead fibers in Poiseuille flow between two walls.

A reimplementation of the bead model of Słowicka, Wajnryb & Ekiel-Jeżewska,
Eur. Phys. J. E 36:31 (2013); the model is written out in docs/model.md.

>>> from fibersim import FiberModel, run
>>> traj = run(FiberModel(N=10, A=2.0, z0=12), t_end=2000)   # doctest: +SKIP
"""

from __future__ import annotations

__version__ = "0.1.0"

from ._cache import ensure_fresh_numba_cache

ensure_fresh_numba_cache()

from .designer import design
from .flow import QuadraticFlow, poiseuille, simple_shear
from .model import FiberModel, ParameterError
from .planes.finder import accumulation_planes
from .simulation import (
    BeadOverlap,
    Flip,
    Frame,
    NonFiniteState,
    Simulation,
    SimulationError,
    StepSizeCollapse,
    WallContact,
    compile_levels,
    run,
    stream,
)
from .trajectory import load, resume, save

__all__ = [
    "BeadOverlap",
    "FiberModel",
    "Flip",
    "Frame",
    "NonFiniteState",
    "ParameterError",
    "QuadraticFlow",
    "Simulation",
    "SimulationError",
    "StepSizeCollapse",
    "WallContact",
    "__version__",
    "accumulation_planes",
    "compile_levels",
    "design",
    "load",
    "poiseuille",
    "resume",
    "run",
    "save",
    "simple_shear",
    "stream",
]
