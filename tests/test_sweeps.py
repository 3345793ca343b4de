"""Sweeps: resumable atomic table files, Dask execution with retries, the table CLI."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import cloudpickle
import pandas as pd
import pytest

from fibersim.cli import main
from fibersim.files import atomic_write_text
from fibersim.model import ParameterError
from fibersim.planes.runs import SyntheticMap
from fibersim.planes.sweeps import Cell, TableStore, make_cells, run_table
from fibersim.planes.tables import COLUMNS, read_csv

cloudpickle.register_pickle_by_value(sys.modules[__name__])  # Dask workers cannot import this test module


def wall_drift(z):
    """One stable plane at 12 (with walls)."""
    return -0.03 * (z - 12.0)


def no_wall_drift(z):
    """Without walls: fibers drift out of the channel."""
    return -0.2


CELLS = [Cell(10, 0.2, True), Cell(10, 1.0, True), Cell(10, 0.2, False)]


def runner():
    return SyntheticMap(wall_drift, drift_no_walls=no_wall_drift, out=-1.0)


def test_resume_skips_finished_cells(tmp_path):
    out = tmp_path / "t.csv"
    r1 = runner()
    run_table(CELLS[:2], out, budget="quick", scheduler="sync", runner=r1, progress=False)
    assert r1.calls > 0
    files = sorted(p.name for p in (tmp_path / "t.cells").iterdir())
    assert files == ["N10_A0.2_walls_fts.json", "N10_A1_walls_fts.json"]
    mtimes = {p: p.stat().st_mtime_ns for p in (tmp_path / "t.cells").iterdir()}

    r2 = runner()  # same two cells again: nothing is computed
    res = run_table(CELLS[:2], out, budget="quick", scheduler="sync", runner=r2, progress=False)
    assert r2.calls == 0 and len(res) == 2

    r3 = runner()  # one more cell: only it is computed, the others are untouched
    res = run_table(CELLS, out, budget="quick", scheduler="sync", runner=r3, progress=False)
    r_alone = runner()
    run_table(CELLS[2:], tmp_path / "alone.csv", budget="quick", scheduler="sync", runner=r_alone, progress=False)
    assert r3.calls == r_alone.calls > 0
    assert {p: p.stat().st_mtime_ns for p in mtimes} == mtimes
    assert [r.status for r in res] == ["ok", "ok", "out"]
    df = read_csv(out)
    assert list(df.columns) == COLUMNS and len(df) == 3
    assert set(df["status"]) == {"ok", "out"}


def test_atomic_write_leaves_no_partial_file(tmp_path, monkeypatch):
    target = tmp_path / "table.csv"
    atomic_write_text(target, "old\n")

    def boom(fd):
        raise OSError("disk full")

    monkeypatch.setattr(os, "fsync", boom)
    with pytest.raises(OSError, match="disk full"):
        atomic_write_text(target, "new content that must never appear half-written\n" * 1000)
    assert target.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["table.csv"]  # no temporary left behind


def test_interrupted_cell_leaves_no_cell_file(tmp_path):
    class Interrupt(SyntheticMap):
        def __call__(self, spec):
            if self.calls >= 4:
                raise KeyboardInterrupt
            return super().__call__(spec)

    out = tmp_path / "t.csv"
    run_table(CELLS[:1], out, budget="quick", scheduler="sync", runner=runner(), progress=False)
    with pytest.raises(KeyboardInterrupt):
        run_table(CELLS, out, budget="quick", scheduler="sync", runner=Interrupt(wall_drift), progress=False)
    names = sorted(p.name for p in (tmp_path / "t.cells").iterdir())
    assert names == ["N10_A0.2_walls_fts.json"]  # the interrupted cell was not written, the finished one kept
    assert len(read_csv(out)) == 1
    json.loads((tmp_path / "t.cells" / names[0]).read_text())  # complete JSON


class KillFirstAttempt:
    """Kills the worker process the first time it runs the run at z0 = ``z_kill`` (marker file = tried once)."""

    def __init__(self, marker: str, z_kill: float):
        self.marker, self.z_kill = marker, z_kill
        self.inner = runner()

    def __call__(self, spec):
        if abs(spec.z0 - self.z_kill) < 1e-9 and spec.positions is None and not os.path.exists(self.marker):
            Path(self.marker).write_text("killed once\n")
            os._exit(1)
        return self.inner(spec)


@pytest.fixture(scope="module")
def client():
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0", silence_logs=40
    )
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def _planes(results):
    return [(r.status, [(round(p.z_c, 9), p.stability) for p in r.planes]) for r in results]


def test_dask_local_cluster_runs_a_tiny_sweep(tmp_path, client):
    assert len(client.scheduler_info()["workers"]) == 2
    serial = run_table(CELLS, tmp_path / "s.csv", budget="quick", scheduler="sync", runner=runner(), progress=False)
    dask = run_table(CELLS, tmp_path / "d.csv", budget="quick", client=client, runner=runner(), progress=False)
    assert _planes(dask) == _planes(serial)
    assert (tmp_path / "d.csv").read_text() == (tmp_path / "s.csv").read_text()
    workers_used = client.run(lambda: os.getpid())
    assert len(set(workers_used.values())) == 2


def test_killed_worker_task_is_retried(tmp_path, client):
    marker = tmp_path / "killed.txt"
    from fibersim.planes.finder import z_range

    z_kill = z_range(10, True)[0]  # the first map run of the first cell
    killer = KillFirstAttempt(str(marker), z_kill)
    res = run_table(CELLS[:1], tmp_path / "k.csv", budget="quick", client=client, runner=killer, progress=False)
    assert marker.exists()  # a worker really died running that task
    expected = run_table(
        CELLS[:1], tmp_path / "e.csv", budget="quick", scheduler="sync", runner=runner(), progress=False
    )
    assert _planes(res) == _planes(expected)
    assert not any(r["event"] == "error" for r in res[0].runs)


# -- arguments ---------------------------------------------------------------


def test_make_cells_validation():
    assert len(make_cells([5, 10], [0.1, 0.2], [True, False])) == 8
    with pytest.raises(ParameterError, match="A = -1"):
        make_cells([10], [-1.0])
    with pytest.raises(ParameterError, match="N = 2"):
        make_cells([2], [0.2])
    with pytest.raises(ParameterError, match="hydrodynamics"):
        make_cells([10], [0.2], hydrodynamics="lbm")
    with pytest.raises(ParameterError, match=".csv"):
        TableStore("table.txt")


@pytest.mark.parametrize(
    "argv, word",
    [
        (["--N", "10", "--A", "-0.5"], "A = -0.5"),
        (["--N", "1", "--A", "0.2"], "N = 1"),
        (["--N", "10", "--A", "0.2", "--workers", "0"], "--workers"),
        (["--N", "10", "--A", "0.2", "--hydro", "lbm"], "hydro"),
        (["--N", "10", "--A", "0.2", "--map-flips", "1"], "map_flips"),
    ],
)
def test_bad_table_arguments_exit_2(tmp_path, capsys, argv, word):
    out = tmp_path / "t.csv"
    assert main(["table", *argv, "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and word in err and "Traceback" not in err
    assert not out.exists()


def test_bad_table_arguments_exit_2_subprocess(tmp_path):
    for argv in (["--A", "0.2", "--out", str(tmp_path / "t.txt")], ["--A", "x", "--out", str(tmp_path / "t.csv")]):
        p = subprocess.run(
            [sys.executable, "-m", "fibersim", "table", "--N", "10", *argv], capture_output=True, text=True, timeout=60
        )
        assert p.returncode == 2, p.stderr
        assert "error" in p.stderr and "Traceback" not in p.stderr


def test_table_cli_resumes_and_prints_layout(tmp_path, capsys):
    out = tmp_path / "t.csv"
    run_table(CELLS, out, budget="quick", scheduler="sync", runner=runner(), progress=False)
    before = out.read_text()
    # every cell is on disk: the CLI computes nothing and prints the paper's layout
    args = ["table", "--N", "10", "--A", "0.2", "1", "--out", str(out), "--quiet", "--workers", "1"]
    assert main([*args, "--budget", "quick"]) == 0
    text = capsys.readouterr().out
    assert "| N \\ A | 0.2 | 1 |" in text
    cells = re.findall(r"([0-9.]+) ± ([0-9.]+)", text)
    assert len(cells) == 2 and all(abs(float(z) - 12.0) <= float(e) for z, e in cells)  # the error bar covers z_c
    assert out.read_text() == before
    df = pd.read_csv(out)
    assert len(df) == 3
    # the same table asked for with another budget is refused, naming the setting and both values
    assert main([*args, "--budget", "standard"]) == 2
    err = capsys.readouterr().err
    assert "budget = quick" in err and "standard" in err and "another --out" in err and "Traceback" not in err
    # so is one with longer map runs: the budget's map_flips is part of what a cell depends on
    assert main([*args, "--budget", "quick", "--map-flips", "12"]) == 2
    err = capsys.readouterr().err
    assert "map_flips 12" in err and "another --out" in err


def test_a_cell_copied_in_by_hand_reaches_the_csv_on_the_next_run(tmp_path):
    """A rerun with nothing to compute rebuilds out.csv when a cell file is newer than it, and only then."""
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    run_table(CELLS[:1], a, budget="quick", scheduler="sync", runner=runner(), progress=False)
    run_table(CELLS[1:2], b, budget="quick", scheduler="sync", runner=runner(), progress=False)
    assert len(read_csv(a)) == 1
    built = a.stat().st_mtime_ns
    r = runner()
    run_table(CELLS[:1], a, budget="quick", scheduler="sync", runner=r, progress=False)
    assert r.calls == 0 and a.stat().st_mtime_ns == built  # nothing new: the CSV is left as it is
    name = "N10_A1_walls_fts.json"
    (tmp_path / "a.cells" / name).write_text((tmp_path / "b.cells" / name).read_text())
    os.utime(tmp_path / "a.cells" / name, ns=(built + 10**9, built + 10**9))
    r = runner()
    run_table(CELLS[:2], a, budget="quick", scheduler="sync", runner=r, progress=False)
    assert r.calls == 0
    assert sorted(read_csv(a)["A"]) == [0.2, 1.0]
