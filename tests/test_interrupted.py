"""Interrupted work (docs/reliability.md §6): a table killed with SIGKILL and started again recomputes
nothing finished and ends equal to an uninterrupted run; a Dask worker killed mid-task costs only
that task; the result files are complete whenever they are read.

* ``fibersim table`` is run for real (quick budget, N = 5, three cells) in a subprocess, killed
  with SIGKILL as soon as its first cell file lands, and started again: once without Dask
  (``--workers 1``) and once on a local Dask cluster (``--workers 2``), where the killed parent
  must not leave its worker processes running.
* The worker kill uses `fibersim.planes.sweeps.run_table` on a two-worker LocalCluster with a synthetic
  runner (`fibersim.planes.runs.SyntheticMap`, slowed down so that tasks are in flight) that logs every
  start and finish; one worker is killed from outside with SIGKILL in the middle of a task.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections import Counter
from pathlib import Path

import cloudpickle
import pytest

from fibersim.model import ParameterError
from fibersim.planes.runs import SyntheticMap
from fibersim.planes.sweeps import Cell, run_table
from fibersim.planes.tables import read_csv

cloudpickle.register_pickle_by_value(sys.modules[__name__])  # Dask workers cannot import this module

pytestmark = pytest.mark.timeout(240)

ROOT = Path(__file__).resolve().parents[1]
TABLE = ["table", "--N", "5", "--A", "2", "1", "0.5", "--budget", "quick"]
N_CELLS = 3


def table_cmd(out: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "fibersim", *TABLE, *extra, "--out", str(out)]


def cell_files(out: Path) -> dict[str, tuple[int, bytes]]:
    """The finished cells of a table: name -> (mtime_ns, content)."""
    folder = out.with_suffix(".cells")
    if not folder.is_dir():
        return {}
    return {p.name: (p.stat().st_mtime_ns, p.read_bytes()) for p in folder.glob("*.json")}


def kill_after_first_cell(cmd: list[str], out: Path, timeout: float = 120.0) -> tuple[dict, list[int]]:
    """Start ``cmd``, SIGKILL it when its first cell file appears; return the cells then and its children's pids."""
    import psutil

    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT)
    children: set[int] = set()
    try:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                children |= {c.pid for c in psutil.Process(proc.pid).children(recursive=True)}
            except psutil.NoSuchProcess:
                pass
            if cell_files(out):
                break
            assert proc.poll() is None, "the table finished before it could be interrupted"
            time.sleep(0.01)
        else:
            pytest.fail("no cell finished in time")
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    return cell_files(out), sorted(children)


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> str:
    """The same table computed without interruption (in this process, sync): its CSV text."""
    out = tmp_path_factory.mktemp("ref") / "t.csv"
    cells = [Cell(5, a, True) for a in (2.0, 1.0, 0.5)]
    run_table(cells, out, budget="quick", scheduler="sync", progress=False)
    assert len(cell_files(out)) == N_CELLS
    return out.read_text()


def check_resume(out: Path, before: dict, reference: str, workers: str = "1") -> None:
    assert 1 <= len(before) < N_CELLS, f"killed after {len(before)} cells"
    # what was on disk at the kill is complete: every cell file is JSON, the CSV (if written yet) parses
    # and holds only finished cells (it is rebuilt from the cell files after each cell)
    for _, content in before.values():
        json.loads(content)
    if out.exists():
        df = read_csv(out)
        assert {f"N{n}_A{a:g}_walls_fts.json" for n, a in zip(df.N, df.A, strict=True)} <= set(before)
    proc = subprocess.run(table_cmd(out, "--workers", workers), capture_output=True, text=True, timeout=200)
    assert proc.returncode == 0, proc.stderr
    assert f"{len(before)}/{N_CELLS}" in proc.stderr  # the progress bar starts at the finished cells
    after = cell_files(out)
    assert len(after) == N_CELLS
    for name, (mtime, content) in before.items():  # nothing finished was computed (or written) again
        assert after[name] == (mtime, content), name
    assert out.read_text() == reference  # the same table as an uninterrupted run
    stray = [p.name for p in out.parent.rglob("*") if p.name.endswith(".tmp")]
    assert len(stray) <= 1, stray  # at most the temporary file of the write the kill interrupted


def test_sigkilled_table_resumes_without_recomputing_and_equals_an_uninterrupted_run(tmp_path, reference):
    out = tmp_path / "t.csv"
    before, _ = kill_after_first_cell(table_cmd(out, "--workers", "1", "--quiet"), out)
    check_resume(out, before, reference)


def test_sigkilled_dask_table_leaves_no_worker_running_and_resumes(tmp_path, reference):
    import psutil

    out = tmp_path / "t.csv"
    before, children = kill_after_first_cell(table_cmd(out, "--workers", "2", "--quiet"), out)
    assert children, "the Dask table started no worker process"
    deadline = time.monotonic() + 30
    alive = children
    while alive and time.monotonic() < deadline:
        alive = [p for p in children if psutil.pid_exists(p) and psutil.Process(p).status() != psutil.STATUS_ZOMBIE]
        time.sleep(0.2)
    for pid in alive:  # do not leave them to the other tests
        os.kill(pid, signal.SIGKILL)
    assert not alive, f"worker processes {alive} outlived the killed table"
    check_resume(out, before, reference)


# ---------------------------------------------------------------------------
# a Dask worker killed in the middle of a task


def drift(z: float) -> float:
    return -0.04 * (z - 11.0)


class LoggedRunner:
    """SyntheticMap runs that take ``delay`` seconds and log ``start``/``done`` lines with their key and pid."""

    def __init__(self, log: str, delay: float):
        self.log, self.delay = log, delay
        self.inner = SyntheticMap(drift, tau=120.0)

    @staticmethod
    def key(spec) -> str:
        return f"{spec.N}/{spec.A:g}/{spec.purpose}/{spec.chain}/{spec.z0:.6f}/{spec.time:.3f}"

    def _write(self, what: str, spec) -> None:
        with open(self.log, "a") as f:
            f.write(f"{what} {self.key(spec)} {os.getpid()} {time.time():.4f}\n")

    def __call__(self, spec):
        self._write("start", spec)
        time.sleep(self.delay)
        res = self.inner(spec)
        self._write("done", spec)
        return res


CELLS = [Cell(10, 0.5, True), Cell(10, 1.0, True), Cell(10, 2.0, True)]


def test_a_dask_worker_killed_mid_task_costs_only_that_task(tmp_path):
    distributed = pytest.importorskip("distributed")

    ref_out = tmp_path / "ref.csv"
    ref_log = tmp_path / "ref.log"
    run_table(CELLS, ref_out, budget="quick", scheduler="sync", runner=LoggedRunner(str(ref_log), 0.0), progress=False)

    log = tmp_path / "dask.log"
    out = tmp_path / "dask.csv"
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address="127.0.0.1:0", silence_logs=50
    )
    client = distributed.Client(cluster)
    errors: list[BaseException] = []

    def work():
        try:
            run_table(CELLS, out, budget="quick", client=client, runner=LoggedRunner(str(log), 0.25), progress=False)
        except BaseException as exc:  # reported below
            errors.append(exc)

    killed_pid = None
    try:
        pids = set(client.run(os.getpid).values())
        thread = threading.Thread(target=work, daemon=True)
        thread.start()
        deadline = time.monotonic() + 120
        while killed_pid is None and time.monotonic() < deadline and thread.is_alive():
            rows = read_log(log)
            open_: dict[tuple[str, int], float] = {}
            for what, key, pid, t in rows:
                if what == "start":
                    open_[(key, pid)] = t
                else:
                    open_.pop((key, pid), None)
            # a run 50-150 ms into its 250 ms: it cannot finish before the kill lands, and the worker's
            # previous result has had time to be gathered
            running = [pid for (_, pid), t in open_.items() if pid in pids and 0.05 < time.time() - t < 0.15]
            if sum(r[0] == "done" for r in rows) >= 3 and running:
                killed_pid = running[0]
                os.kill(killed_pid, signal.SIGKILL)
                break
            time.sleep(0.01)
        assert killed_pid is not None, "no task was seen running"
        thread.join(timeout=150)
        assert not thread.is_alive(), "the table did not finish after the kill"
    finally:
        client.close()
        cluster.close()
    assert not errors, errors
    assert out.read_text() == ref_out.read_text()  # the same table as without the kill

    def count(path: Path, what: str, pid: int | None = None) -> Counter:
        return Counter(k for w, k, p, _ in read_log(path) if w == what and (pid is None or p == pid))

    tail = "\n".join(log.read_text().splitlines()[-12:])
    lost = count(log, "start", killed_pid) - count(log, "done", killed_pid)
    assert sum(lost.values()) == 1, tail  # the killed worker was in the middle of one run ...
    extra = count(log, "start") - count(ref_log, "start")
    assert extra == lost, (extra, lost, tail)  # ... and that run is the only one done again
    assert count(log, "done") == count(ref_log, "done"), tail  # every run finished exactly once


def read_log(path: Path) -> list[tuple[str, str, int, float]]:
    """The complete lines of a runner log (a line being appended by a worker is left out)."""
    if not path.exists():
        return []
    text = path.read_text()
    lines = text.splitlines() if text.endswith("\n") else text.splitlines()[:-1]
    rows = []
    for ln in lines:
        what, key, pid, t = ln.split()
        rows.append((what, key, int(pid), float(t)))
    return rows


# ---------------------------------------------------------------------------
# resuming with other parameters


def test_resume_with_the_same_parameters_reuses_every_cell(tmp_path):
    out = tmp_path / "t.csv"
    r1 = SyntheticMap(drift)
    run_table(CELLS[:1], out, budget="quick", scheduler="sync", runner=r1, progress=False)
    r2 = SyntheticMap(drift)
    run_table(CELLS[:1], out, budget="quick", scheduler="sync", runner=r2, progress=False)
    assert r1.calls > 0 and r2.calls == 0


@pytest.mark.parametrize("changed", [{"h": 40.0}, {"budget": "standard"}, {"k": 40.0}])
def test_resume_with_other_parameters_does_not_mix_old_cells(tmp_path, changed):
    out = tmp_path / "t.csv"
    run_table(CELLS[:1], out, budget="quick", scheduler="sync", runner=SyntheticMap(drift), progress=False)
    kw = {"budget": "quick", **changed}
    r2 = SyntheticMap(drift)
    try:
        res = run_table(CELLS[:1], out, scheduler="sync", runner=r2, progress=False, **kw)
    except ParameterError:
        return  # refusing to mix is fine too
    assert r2.calls > 0, "the old cell was reused"
    if "h" in changed:
        assert res[0].h == changed["h"]
