"""Sweeps of the plane finder over (N, A, walls) cells on dask.distributed, resumable.

A table run is a set of *cells* (one plane finder each). Every finder yields
batches of independent runs (`fibersim.planes.runs.RunSpec`); they are submitted as
Dask tasks with ``retries``, so an exception costs one retry and a worker that
dies only costs its task (the scheduler reschedules it on another worker).
Several cells are in flight at once; cells start in the order given, so the
important ones finish first.

On disk, a table ``out.csv`` has a sidecar folder ``out.cells/`` with one JSON
file per finished cell (its planes, runs, map and tumbling data). Each cell
file is written atomically (temporary file, then rename) the moment its cell
finishes, and ``out.csv`` is rewritten atomically from all cell files after
each. A rerun reads the folder and skips every finished cell, so an
interrupted table resumes where it stopped and nothing finished is computed
again; it also rebuilds ``out.csv`` when a cell file is newer than it (a cell
copied in from another table's folder).

Each cell file records what its result depends on besides the cell
(`fibersim.planes.results.run_settings`: fibersim version, h, k, l0, rtol, atol and
the budget with all its fields), and so does every CSV row. A rerun reuses a
cell only when these match (the version is recorded, not compared); a cell
computed with other settings stops the run with a `ParameterError` naming the
setting, its old and new value, so that two tables are never mixed.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..files import atomic_write_text
from ..model import ParameterError, check_hydrodynamics
from .finder import plane_finder
from .results import PlanesResult, run_settings, settings_of
from .runs import Budget, RunResult, RunSpec, execute_run, get_budget


@dataclass(frozen=True)
class Cell:
    """One table cell: a fiber (N, A) with or without walls at one hydrodynamic level."""

    N: int
    A: float
    walls: bool = True
    hydrodynamics: str = "fts"

    @property
    def key(self) -> str:
        """File-name key, e.g. ``N10_A0.2_walls_fts``."""
        return f"N{self.N}_A{self.A:g}_{'walls' if self.walls else 'nowalls'}_{self.hydrodynamics}"

    def label(self) -> str:
        return f"N={self.N} A={self.A:g} {'walls' if self.walls else 'no walls'}"


def make_cells(
    Ns: Iterable[int], As: Iterable[float], walls: Iterable[bool] = (True,), hydrodynamics: str = "fts"
) -> list[Cell]:
    """Cells for every combination, validated (`ParameterError` with a clear message on bad values)."""
    Ns, As, walls = list(Ns), list(As), list(walls)
    if not Ns:
        raise ParameterError("--N needs at least one number of beads")
    if not As:
        raise ParameterError("--A needs at least one bending stiffness")
    check_hydrodynamics(hydrodynamics)
    for n in Ns:
        if int(n) != n or not 3 <= n <= 200:
            raise ParameterError(f"N = {n} must be an integer from 3 to 200")
    for a in As:
        if not (isinstance(a, int | float) and math.isfinite(a) and a > 0):
            raise ParameterError(f"A = {a} must be a finite number > 0")
    out = []
    for w in walls:
        for n in Ns:
            for a in As:
                c = Cell(int(n), float(a), bool(w), hydrodynamics)
                if c not in out:
                    out.append(c)
    return out


class TableStore:
    """The files of one table: ``out.csv`` and the per-cell JSON files in ``cells_dir``."""

    def __init__(self, out: str | os.PathLike, cells_dir: str | os.PathLike | None = None):
        self.out = Path(out)
        if self.out.suffix.lower() != ".csv":
            raise ParameterError(f"--out {str(out)!r} must name a .csv file")
        self.cells_dir = Path(cells_dir) if cells_dir is not None else self.out.with_suffix(".cells")

    def path(self, cell: Cell) -> Path:
        return self.cells_dir / f"{cell.key}.json"

    def has(self, cell: Cell) -> bool:
        return self.path(cell).is_file()

    def check(self, cell: Cell, settings: dict) -> bool:
        """True if the cell is on disk and was computed with ``settings``; `ParameterError` if with others."""
        if not self.has(cell):
            return False
        stored = settings_of(json.loads(self.path(cell).read_text()))
        where = f"{self.path(cell)} (cell {cell.label()})"
        if not stored:
            raise ParameterError(
                f"{where} records no settings (h, k, l0, tolerances, budget), so it cannot be reused safely; "
                "delete it or give another --out"
            )
        for name, value in settings.items():
            if name != "fibersim_version" and stored.get(name) != value:
                old, new = stored.get(name), value
                if name == "budget_fields":
                    diff = sorted(f for f in value if (stored.get(name) or {}).get(f) != value[f])
                    old = {f: (stored.get(name) or {}).get(f) for f in diff}
                    new = {f: value[f] for f in diff}
                raise ParameterError(
                    f"{where} was computed with {name} = {old}, this run asks for {new}; a table is never "
                    "mixed from cells with different settings: give another --out (or delete the cell file)"
                )
        return True

    def read(self, cell: Cell) -> PlanesResult:
        return PlanesResult.from_dict(json.loads(self.path(cell).read_text()))

    def results(self) -> list[PlanesResult]:
        """All finished cells on disk."""
        if not self.cells_dir.is_dir():
            return []
        out = []
        for p in sorted(self.cells_dir.glob("*.json")):
            out.append(PlanesResult.from_dict(json.loads(p.read_text())))
        return out

    def write(self, cell: Cell, result: PlanesResult) -> None:
        """Write the cell file, then rebuild the CSV (both atomically)."""
        atomic_write_text(self.path(cell), json.dumps(result.to_dict(), indent=1) + "\n")
        self.rebuild()

    def stale(self) -> bool:
        """True if ``out.csv`` is missing or older than a cell file (e.g. one copied in by hand)."""
        if not self.out.exists():
            return True
        built = self.out.stat().st_mtime_ns
        return self.cells_dir.is_dir() and any(p.stat().st_mtime_ns > built for p in self.cells_dir.glob("*.json"))

    def rebuild(self) -> None:
        from .tables import results_to_frame, to_csv

        atomic_write_text(self.out, to_csv(results_to_frame(self.results())))


class _CellState:
    def __init__(self, cell: Cell, gen):
        self.cell, self.gen = cell, gen
        self.batch: list[RunSpec] = []
        self.results: dict[int, RunResult] = {}
        self.started = time.perf_counter()


def _failed(spec: RunSpec, exc: BaseException) -> RunResult:
    empty = np.empty(0)
    return RunResult(spec, empty, empty, empty, "error", spec.time, None, 0.0, f"task failed: {exc!r}")


def run_table(
    cells: list[Cell],
    out: str | os.PathLike,
    budget: str | Budget = "standard",
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = True,
    runner: Callable[[RunSpec], RunResult] = execute_run,
    cells_dir: str | os.PathLike | None = None,
    max_active: int | None = None,
    retries: int = 2,
    budget_for: Callable[[Cell], str | Budget] | None = None,
    client=None,
    on_cell: Callable[[Cell, PlanesResult], None] | None = None,
    **model_kw,
) -> list[PlanesResult]:
    """Compute the cells not yet on disk and write each as it finishes; return all results of ``cells``.

    ``scheduler``: None for a local Dask cluster with ``workers`` processes
    (default: all cores), 'tcp://host:port' for an existing cluster, or
    'sync' to run in this process without Dask. ``budget_for(cell)`` can give
    a budget per cell (default ``budget``).
    """
    store = TableStore(out, cells_dir)
    get_budget(budget)

    def budget_of(cell: Cell) -> str | Budget:
        return budget_for(cell) if budget_for is not None else budget

    todo = [c for c in cells if not store.check(c, run_settings(budget_of(c), **model_kw))]
    if workers is not None and workers < 1:
        raise ParameterError(f"--workers {workers} must be at least 1")
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(cells), initial=len(cells) - len(todo), desc="cells", unit="cell")

    def make_gen(cell):
        return plane_finder(cell.N, cell.A, cell.walls, cell.hydrodynamics, budget=budget_of(cell), **model_kw)

    def finish(cell: Cell, result: PlanesResult) -> None:
        store.write(cell, result)
        if on_cell is not None:
            on_cell(cell, result)
        if bar is not None:
            bar.update(1)
            bar.set_postfix_str(f"{cell.label()}: {result.status}")

    try:
        if todo and scheduler == "sync":
            from .finder import drive

            for cell in todo:
                finish(cell, drive(make_gen(cell), runner))
        elif todo:
            _run_dask(todo, make_gen, finish, runner, scheduler, workers, max_active, retries, client)
    finally:
        if bar is not None:
            bar.close()
    if store.stale():
        store.rebuild()
    return [store.read(c) for c in cells if store.has(c)]


def _run_dask(todo, make_gen, finish, runner, scheduler, workers, max_active, retries, client) -> None:
    from distributed import Client, LocalCluster, as_completed

    own_client = client is None
    cluster = None
    if client is None:
        if scheduler:
            client = Client(scheduler)
        else:
            n = workers or os.cpu_count() or 1
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0")
            client = Client(cluster)
    try:
        n_workers = max(1, len(client.scheduler_info().get("workers", {})) or (workers or 1))
        limit = max_active or max(2, n_workers)
        queue = list(todo)
        states: dict[str, _CellState] = {}
        owner: dict[str, tuple[str, int]] = {}
        ac = as_completed()

        def submit(st: _CellState, batch: list[RunSpec]) -> None:
            st.batch, st.results = list(batch), {}
            for i, spec in enumerate(batch):
                fut = client.submit(runner, spec, retries=retries, pure=False)
                owner[fut.key] = (st.cell.key, i)
                ac.add(fut)

        def advance(st: _CellState, results) -> None:
            try:
                batch = st.gen.send(results) if results is not None else next(st.gen)
            except StopIteration as stop:
                del states[st.cell.key]
                finish(st.cell, stop.value)
                start_more()
                return
            if not batch:  # a finder must always ask for something; guard anyway
                advance(st, [])
                return
            submit(st, batch)

        def start_more() -> None:
            while queue and len(states) < limit:
                cell = queue.pop(0)
                st = _CellState(cell, make_gen(cell))
                states[cell.key] = st
                advance(st, None)

        start_more()
        for fut in ac:
            key, i = owner.pop(fut.key)
            st = states[key]
            try:
                res = fut.result()
            except Exception as exc:  # the task failed after its retries: record it as a failed run
                res = _failed(st.batch[i], exc)
            fut.release()
            st.results[i] = res
            if len(st.results) == len(st.batch):
                advance(st, [st.results[j] for j in range(len(st.batch))])
    finally:
        if own_client:
            client.close()
            if cluster is not None:
                cluster.close()
