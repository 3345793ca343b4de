"""Pieces shared by the derivation scripts (scripts/derive_*.py): the check runner, the FTS reference, bead sets."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


class Checks:
    """Named pass/fail checks, each printed as it is made; the failed names kept for the summary and exit code."""

    def __init__(self) -> None:
        self.failures: list[str] = []

    def check(self, name: str, ok, detail: str = "") -> None:
        """Print ``[ok]`` or ``[FAIL]``, the name and the detail; record the name if it failed."""
        print(f"  [{'ok' if ok else 'FAIL'}] {name}" + (f"   {detail}" if detail else ""))
        if not ok:
            self.failures.append(name)

    def summary(self) -> str:
        """``ALL CHECKS PASSED``, or ``FAILURES:`` and the names of the failed checks."""
        return "ALL CHECKS PASSED" if not self.failures else "FAILURES: " + ", ".join(self.failures)

    def exit_code(self) -> int:
        """1 if any check failed, else 0."""
        return 1 if self.failures else 0


def load_fts_pair() -> ModuleType:
    """The tests' plain-NumPy FTS pair reference (tests/references/fts_pair.py), by path (not via fibersim)."""
    spec = importlib.util.spec_from_file_location("fts_pair", ROOT / "tests" / "references" / "fts_pair.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def random_beads(rng: np.random.Generator, n: int, kind: str, lo: float, a: float) -> np.ndarray:
    """``n`` beads, pairs at r >= lo*a, each new one [lo, 2a] from the last ("chain") or a random one ("cluster")."""
    pos = [np.zeros(3)]
    while len(pos) < n:
        anchor = pos[-1] if kind == "chain" else pos[rng.integers(len(pos))]
        d = rng.normal(size=3)
        p = anchor + rng.uniform(lo, 2.0) * a * d / np.linalg.norm(d)
        if min(np.linalg.norm(p - q) for q in pos) >= lo * a:
            pos.append(p)
    return np.array(pos)


def ball_form_factor(q: np.ndarray) -> np.ndarray:
    """W(q) = 3 j1(q)/q, the uniform ball's form factor (its series below q = 0.01)."""
    out = np.empty_like(q)
    small = q < 1e-2
    qs = q[small]
    out[small] = 1 - qs**2 / 10 + qs**4 / 280
    ql = q[~small]
    out[~small] = 3 * (np.sin(ql) - ql * np.cos(ql)) / ql**3
    return out
