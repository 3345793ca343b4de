"""The designer's error: bad physical input, named with its value and allowed range."""

from __future__ import annotations

from ..model import ParameterError


class DesignError(ParameterError):
    """A physical input is outside what the designer (or the model behind it) covers; the message names it."""
