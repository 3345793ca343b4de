"""What watches a running fiber: observers attached to `Simulation.run_to`, the one driver loop.

An observer is a callable ``observer(sim, times, positions)`` that the loop calls after every chunk with
the chunk's samples, times (S,) and positions (S, N, 3) on the sampling grid, and once more with the samples
a numerical fault left behind before the fault is raised. It returns None to go on, or a short reason
(a string) to stop the run there. Flips and the wall contact are detected by the stepper itself and
accumulate in ``sim.flips`` and ``sim.event``, which observers may read.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

import numpy as np

if TYPE_CHECKING:
    from .simulation import Simulation


class Observer(Protocol):
    """Called with each chunk's samples; returns a reason to stop, or None."""

    def __call__(self, sim: Simulation, times: np.ndarray, positions: np.ndarray) -> str | None: ...


class Sampler:
    """Keeps every sample: ``times`` (S,) and ``positions`` (S, N, 3) of the run so far."""

    def __init__(self, n_beads: int):
        self._n = n_beads
        self._times: list[np.ndarray] = []
        self._positions: list[np.ndarray] = []

    def __call__(self, sim: Simulation, times: np.ndarray, positions: np.ndarray) -> None:
        self._times.append(times)
        self._positions.append(positions)

    @property
    def times(self) -> np.ndarray:
        """Sample times (S,), t0."""
        return np.concatenate(self._times) if self._times else np.empty(0)

    @property
    def positions(self) -> np.ndarray:
        """Sampled bead positions (S, N, 3), absolute."""
        return np.concatenate(self._positions) if self._positions else np.empty((0, self._n, 3))


class FlipLimit:
    """Stops the run with reason ``"flips"`` once ``n`` flips have been recorded."""

    def __init__(self, n: int):
        self.n = n

    def __call__(self, sim: Simulation, times: np.ndarray, positions: np.ndarray) -> str | None:
        return "flips" if len(sim.flips) >= self.n else None


class ProgressBar:
    """A tqdm bar of simulated time (t0) towards ``t_end``, with the flips so far and the last z_f."""

    def __init__(self, t_end: float, start: float = 0.0, desc: str = "simulating"):
        from tqdm.auto import tqdm

        self._bar = tqdm(total=t_end, initial=start, unit="t0", unit_scale=True, desc=desc)
        self._last = start

    def __call__(self, sim: Simulation, times: np.ndarray, positions: np.ndarray) -> None:
        self._bar.update(sim.time - self._last)
        self._last = sim.time
        if sim.flips:
            self._bar.set_postfix(flips=len(sim.flips), z_f=f"{sim.flips[-1].z_f:.3f}")

    def close(self) -> None:
        """Close the bar."""
        self._bar.close()
