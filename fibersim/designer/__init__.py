"""The fiber-sorting designer: from real fibers in a real channel (SI units) to where each kind gathers.

>>> from fibersim.designer import PRESETS, PRESET_CHANNELS, design
>>> pdms = PRESETS["pdms-10um"]
>>> result = design([pdms, pdms.with_length(202e-6, "long")], PRESET_CHANNELS["glycerol-500um"],
...                 migrate=False)  # doctest: +SKIP
>>> result.to_dataframe()  # doctest: +SKIP

The mapping and its limits: docs/designer.md.
"""

from __future__ import annotations

from .core import design
from .errors import DesignError
from .populations import Channel, Fiber
from .presets import PRESET_CHANNELS, PRESETS
from .result import Design, Migration, Plane, Population, Separation

__all__ = [
    "PRESETS", "PRESET_CHANNELS", "Channel", "Design", "DesignError", "Fiber", "Migration", "Plane",
    "Population", "Separation", "design",
]  # fmt: skip
