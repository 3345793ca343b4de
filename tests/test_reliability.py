"""Bad input at every entry point, reproducibility, provenance, and the kernels' compiled code (docs/reliability.md).

Every bad input must give one clear error that names the parameter, the value and the allowed
range: `fs.ParameterError` at the Python API, exit status 2 with a one-line ``error: ...`` and no
traceback at the CLI (``run`` and ``table``). Each case lists the words its message must contain.
"""

from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import fibersim as fs
from fibersim.cli import main

pytestmark = pytest.mark.timeout(180)

ROOT = Path(__file__).resolve().parents[1]

NAN, INF = math.nan, math.inf


def case(params, name, value, *rng, marks=()):
    return pytest.param(params, name, value, rng, marks=marks, id=f"{name}={value}")


def assert_names(msg: str, name: str, value: str, rng: tuple[str, ...]) -> None:
    """The message names the parameter (as a word), the value, and each token of the allowed range."""
    assert re.search(rf"(?<![A-Za-z_]){re.escape(name)}(?![A-Za-z_])", msg), f"parameter {name!r} not in {msg!r}"
    values = [value] + ([value + ".0"] if re.fullmatch(r"-?\d+", value) else [])
    assert any(v in msg for v in values), f"value {value!r} not in {msg!r}"
    for tok in rng:
        options = tok.split("|")
        assert any(o in msg for o in options), f"range token {tok!r} not in {msg!r}"


# ---------------------------------------------------------------------------
# the Python API

API_CASES = [
    # N: non-integer, zero, negative, huge
    case({"N": 2.5}, "N", "2.5", "3", "200"),
    case({"N": "ten"}, "N", "ten", "3", "200"),
    case({"N": 0}, "N", "0", "3"),
    case({"N": 2}, "N", "2", "3"),
    case({"N": -3}, "N", "-3", "3"),
    case({"N": 10**9}, "N", "1000000000", "200"),
    # A, k, l0, h: zero, negative, NaN, infinite
    *[
        case({p: v}, p, txt, rng)
        for p, lo in (("A", "0"), ("k", "0"))
        for v, txt, rng in (
            (0.0, "0", f"> {lo}|greater than {lo}"),
            (-1.0, "-1", f"> {lo}|greater than {lo}"),
            (NAN, "nan", f"> {lo}|greater than {lo}"),
            (INF, "inf", "1000000|1e+06|1e6"),
            (-INF, "-inf", f"> {lo}|greater than {lo}"),
        )
    ],
    case({"l0": 0.0}, "l0", "0", "1"),
    case({"l0": -1.0}, "l0", "-1", "1"),
    case({"l0": NAN}, "l0", "nan", "1", "10"),
    case({"l0": INF}, "l0", "inf", "10"),
    case({"l0": 0.9}, "l0", "0.9", "1"),  # neighbours would overlap at rest
    case({"h": 0.0}, "h", "0", "15"),
    case({"h": -1.0}, "h", "-1", "15"),
    case({"h": NAN}, "h", "nan", "15"),
    case({"h": INF}, "h", "inf", "100000|1e+05"),
    # z0: NaN, infinite, outside the channel, touching or overlapping a wall
    case({"z0": NAN}, "z0", "nan", "100000|49.5"),
    case({"z0": INF}, "z0", "inf", "100000|49.5"),
    case({"z0": -1.0}, "z0", "-1", "0.5", "49.5"),
    case({"z0": 60.0}, "z0", "60", "0.5", "49.5"),
    case({"z0": 0.5}, "z0", "0.5", "0.5", "49.5"),
    case({"z0": 0.3}, "z0", "0.3", "0.5", "49.5"),
    case({"z0": 49.7}, "z0", "49.7", "0.5", "49.5"),
    case({"z0": 3.0, "tilt": 45.0}, "z0", "3", "3.714", "46.29"),  # a tilted fiber's end bead in the wall
    # a fiber longer than the channel
    case({"N": 60}, "N", "60", "h = 50", "< h"),
    case({"N": 20, "h": 20.0, "z0": 10.0}, "N", "20", "h = 20", "< h"),
    # unknown hydrodynamic level
    case({"hydrodynamics": "magic"}, "hydrodynamics", "magic", "none", "rpy", "fts"),
    case({"hydrodynamics": "FTS"}, "hydrodynamics", "FTS", "none", "rpy", "fts"),
    # integrator settings
    case({"rtol": 0.0}, "rtol", "0", "1e-12"),
    case({"atol": NAN}, "atol", "nan", "1e-12"),
    # the near-field levels need the 0.01 gaps between beads resolved
    case({"hydrodynamics": "sd", "rtol": 1e-4}, "rtol", "0.0001", "1e-05"),
    case({"hydrodynamics": "mbsd", "atol": 3e-5}, "atol", "3e-05", "1e-05"),
    case({"hydrodynamics": "mbsd42", "rtol": 1e-4}, "rtol", "0.0001", "1e-05"),
]


@pytest.mark.parametrize("params, name, value, rng", API_CASES)
def test_api_bad_parameter_is_named_with_value_and_range(params, name, value, rng):
    with pytest.raises(fs.ParameterError) as err:
        fs.FiberModel(**params).validate()
    assert_names(str(err.value), name, value, rng)
    assert "\n" not in str(err.value)


def test_loose_tolerances_are_refused_only_where_lubrication_needs_them():
    """rtol = atol = 1e-5 is accepted at the near-field levels; 1e-4 at the far-field ones."""
    for level in ("sd", "mbsd", "mbsd42"):
        fs.FiberModel(hydrodynamics=level, rtol=1e-5, atol=1e-5).validate()
    for level in ("none", "rpy", "fts"):
        fs.FiberModel(hydrodynamics=level, rtol=1e-4, atol=1e-4).validate()


@pytest.mark.parametrize(
    "kwargs, name, value",
    [
        ({"t_end": 0.0}, "t_end", "0"),
        ({"t_end": -5.0}, "t_end", "-5"),
        ({"t_end": NAN}, "t_end", "nan"),
        ({"t_end": INF}, "t_end", "inf"),
        ({"t_end": "soon"}, "t_end", "soon"),
        ({"t_end": 10.0, "dt_out": 0.0}, "dt_out", "0"),
        ({"t_end": 10.0, "dt_out": NAN}, "dt_out", "nan"),
    ],
)
def test_api_bad_times_are_named_with_value_and_range(kwargs, name, value):
    with pytest.raises(fs.ParameterError) as err:
        fs.run(fs.FiberModel(N=5, z0=10.0), **kwargs)
    assert_names(str(err.value), name, value, ("> 0",))


def test_api_bad_stream_interval_is_refused():
    with pytest.raises(fs.ParameterError, match="interval"):
        next(fs.stream(fs.FiberModel(N=5), interval=-1.0))


def test_api_bad_assignment_after_construction_is_a_parameter_error():
    m = fs.FiberModel()
    with pytest.raises(fs.ParameterError):
        m.A = -1.0


def test_api_a_refused_assignment_leaves_the_model_unchanged():
    m = fs.FiberModel(A=0.5)
    with pytest.raises(fs.ParameterError):
        m.A = NAN
    with pytest.raises(fs.ParameterError):
        m.N = 0
    assert m.A == 0.5 and m.N == 10
    m.validate()


# ---------------------------------------------------------------------------
# the CLI: `run`


def run_cli(argv, capsys) -> tuple[int, str, str]:
    """``fibersim ...`` in-process; an uncaught exception (a traceback) fails the test by itself."""
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err


def assert_cli_error(code: int, err: str, name: str, value: str, rng) -> None:
    assert code == 2, err
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, f"expected one line, got {lines}"
    assert "error:" in lines[0]
    assert_names(lines[0], name, value, rng)


RUN_CASES = [
    case(["--N", "0"], "N", "0", "3"),
    case(["--N=-3"], "N", "-3", "3"),
    case(["--N", "1000000"], "N", "1000000", "200"),
    case(["--N", "2.5"], "N", "2.5", "3", "200"),
    case(["--N", "ten"], "N", "ten", "3", "200"),
    case(["--A", "0"], "A", "0", "> 0|greater than 0"),
    case(["--A=-1"], "A", "-1", "> 0|greater than 0"),
    case(["--A", "nan"], "A", "nan", "> 0"),
    case(["--A", "inf"], "A", "inf", "1000000"),
    case(["--A=-inf"], "A", "-inf", "> 0|greater than 0"),
    case(["--A", "stiff"], "A", "stiff", "> 0|0 <"),
    case(["--k", "0"], "k", "0", "> 0|greater than 0"),
    case(["--k", "nan"], "k", "nan", "> 0"),
    case(["--k", "inf"], "k", "inf", "1000000"),
    case(["--l0", "0"], "l0", "0", "1"),
    case(["--l0", "0.5"], "l0", "0.5", "1"),
    case(["--l0", "nan"], "l0", "nan", "1", "10"),
    case(["--l0", "inf"], "l0", "inf", "10"),
    case(["--h", "0"], "h", "0", "15"),
    case(["--h=-1"], "h", "-1", "15"),
    case(["--h", "nan"], "h", "nan", "15"),
    case(["--h", "inf"], "h", "inf", "100000"),
    case(["--z0", "nan"], "z0", "nan", "100000|49.5"),
    case(["--z0", "inf"], "z0", "inf", "100000|49.5"),
    case(["--z0=-1"], "z0", "-1", "0.5", "49.5"),
    case(["--z0", "60"], "z0", "60", "0.5", "49.5"),
    case(["--z0", "0.3"], "z0", "0.3", "0.5", "49.5"),
    case(["--z0", "3", "--tilt", "45"], "z0", "3", "3.714", "46.29"),
    case(["--N", "60"], "N", "60", "h = 50"),
    case(["--t-end", "0"], "t_end", "0", "> 0"),
    case(["--t-end=-5"], "t_end", "-5", "> 0"),
    case(["--t-end", "nan"], "t_end", "nan", "> 0"),
    case(["--t-end", "inf"], "t_end", "inf", "> 0"),
    case(["--t-end", "soon"], "t-end", "soon", "> 0"),
    case(["--dt-out", "0"], "dt_out", "0", "> 0"),
    case(["--hydro", "magic"], "hydro", "magic", "none", "rpy", "fts"),
    case(["--hydro", "FTS"], "hydro", "FTS", "none", "rpy", "fts"),
    case(["--rtol", "0"], "rtol", "0", "1e-12"),
    case(["--hydro", "sd", "--rtol", "1e-4"], "rtol", "0.0001", "1e-05"),
]


@pytest.mark.parametrize("args, name, value, rng", RUN_CASES)
def test_cli_run_bad_input_exits_2_with_one_clear_line(args, name, value, rng, capsys, tmp_path):
    out = tmp_path / "never.nc"
    code, _, err = run_cli(["run", "--quiet", "--t-end", "5", *args, "--out", str(out)], capsys)
    assert_cli_error(code, err, name, value, rng)
    assert not out.exists() and not list(tmp_path.iterdir())  # nothing written


@pytest.mark.parametrize(
    "args, word",
    [(["--A", "nan"], "A"), (["--z0", "0.3"], "z0")],
)
def test_cli_bad_input_in_a_real_process_has_no_traceback(args, word):
    proc = subprocess.run(
        [sys.executable, "-m", "fibersim", "run", "--quiet", "--t-end", "5", *args],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and proc.stdout == ""
    assert proc.stderr.startswith("error: ") and proc.stderr.count("\n") == 1 and word in proc.stderr


# ---------------------------------------------------------------------------
# the CLI: `table` (validation happens before any cell starts)

TABLE_CASES = [
    case(["--N", "2", "--A", "0.2"], "N", "2", "3", "200"),
    case(["--N", "300", "--A", "0.2"], "N", "300", "3", "200"),
    case(["--N", "10", "2", "--A", "0.2"], "N", "2", "3", "200"),  # one bad value among good ones
    case(["--N", "2.5", "--A", "0.2"], "N", "2.5", "3", "200"),
    case(["--N", "10", "--A", "0"], "A", "0", "> 0"),
    case(["--N", "10", "--A", "0.2", "-1"], "A", "-1", "> 0"),
    case(["--N", "10", "--A", "nan"], "A", "nan", "> 0"),
    case(["--N", "10", "--A", "inf"], "A", "inf", "finite"),
    case(["--N", "60", "--A", "0.2"], "N", "60", "h = 50"),
    case(["--N", "10", "--A", "0.2", "--l0", "0.5"], "l0", "0.5", "1"),
    case(["--N", "10", "--A", "0.2", "--k", "0"], "k", "0", "> 0|greater than 0"),
    case(["--N", "10", "--A", "0.2", "--h", "nan"], "h", "nan", "15"),
    case(["--N", "10", "--A", "0.2", "--hydro", "magic"], "hydrodynamics", "magic", "none", "rpy", "fts"),
    case(["--N", "10", "--A", "0.2", "--workers", "0"], "workers", "0", "at least 1"),
    case(["--N", "10", "--A", "0.2", "--workers=-2"], "workers", "-2", "at least 1"),
]


@pytest.mark.parametrize("args, name, value, rng", TABLE_CASES)
def test_cli_table_bad_arguments_exit_2_before_any_work(args, name, value, rng, capsys, tmp_path):
    out = tmp_path / "t.csv"
    code, _, err = run_cli(["table", "--quiet", "--budget", "quick", *args, "--out", str(out)], capsys)
    assert_cli_error(code, err, name, value, rng)
    assert not list(tmp_path.iterdir())  # no CSV, no cell folder


def test_cli_table_output_must_be_a_csv(capsys, tmp_path):
    out = tmp_path / "t.txt"
    code, _, err = run_cli(["table", "--quiet", "--budget", "quick", "--N", "5", "--A", "1", "--out", str(out)], capsys)
    assert_cli_error(code, err, "out", "t.txt", (".csv",))
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize(
    "args, word",
    [
        (["--N", "--A", "0.2"], "--N"),  # a flag without its values
        (["--N", "10", "--A"], "--A"),
        (["--N", "10", "--A", "0.2", "--budget", "huge"], "--budget"),
    ],
)
def test_cli_table_malformed_flags_are_argparse_errors_without_traceback(args, word, capsys, tmp_path):
    code, _, err = run_cli(["table", "--quiet", *args, "--out", str(tmp_path / "t.csv")], capsys)
    assert code == 2 and "Traceback" not in err
    last = err.strip().splitlines()[-1]
    assert "error:" in last and word in last
    if word == "--budget":
        assert "huge" in last and all(b in last for b in ("quick", "standard", "full"))
    assert not list(tmp_path.iterdir())


# ---------------------------------------------------------------------------
# reproducibility and provenance


def test_same_inputs_give_bit_identical_files_in_separate_processes(tmp_path):
    args = ["run", "--N", "8", "--A", "0.5", "--z0", "15", "--t-end", "200", "--dt-out", "2", "--quiet"]
    paths = [tmp_path / "a.nc", tmp_path / "b.nc"]
    for p in paths:
        proc = subprocess.run(
            [sys.executable, "-m", "fibersim", *args, "--out", str(p)], capture_output=True, text=True, timeout=120
        )
        assert proc.returncode == 0, proc.stderr
    a, b = (fs.load(p) for p in paths)
    assert len(a.time) == 101
    for var in a.data_vars:
        assert np.array_equal(a[var].values, b[var].values, equal_nan=True), var
    assert np.array_equal(a.time.values, b.time.values)
    assert a.attrs == b.attrs


def test_same_inputs_give_bit_identical_trajectories_in_process():
    m = fs.FiberModel(N=10, A=0.2, z0=12.0, tilt=3.0)
    runs = [fs.run(m, 600.0, dt_out=1.0) for _ in range(3)]
    for other in runs[1:]:
        assert np.array_equal(runs[0].positions.values, other.positions.values)
        assert np.array_equal(runs[0].t_f.values, other.t_f.values)
        assert runs[0].attrs == other.attrs


@pytest.mark.parametrize("t_end, dt_out", [(40.0, 0.01), (30.0, 0.3), (1000.0, 0.1)])
def test_the_trajectory_samples_the_grid_up_to_and_including_t_end(t_end, dt_out):
    ds = fs.run(fs.FiberModel(N=5, A=1.0, z0=12.0), t_end, dt_out=dt_out)
    n = round(t_end / dt_out) + 1
    assert len(ds.time) == n
    np.testing.assert_array_equal(ds.time.values, np.arange(n) * dt_out)


def test_every_model_parameter_and_the_version_are_in_the_run_file(tmp_path):
    model = fs.FiberModel(N=6, A=0.7, k=60.0, l0=1.05, h=40.0, z0=9.0, tilt=2.0, hydrodynamics="rpy", rtol=1e-7)
    ds = fs.load(fs.save(fs.run(model, 50.0, dt_out=5.0), tmp_path / "r.nc"))
    assert ds.attrs["fibersim_version"] == fs.__version__
    for name, value in model.describe().items():
        stored = ds.attrs[name]
        assert (int(value) if isinstance(value, bool) else value) == stored, name
    assert {"event", "t_final", "n_steps"} <= set(ds.attrs)


def test_the_cli_run_file_carries_version_and_parameters(tmp_path, capsys):
    out = tmp_path / "c.nc"
    args = ["run", "--N", "5", "--A", "1.5", "--z0", "8", "--h", "30", "--no-walls", "--t-end", "20", "--quiet"]
    assert run_cli([*args, "--out", str(out)], capsys)[0] == 0
    ds = fs.load(out)
    assert ds.attrs["fibersim_version"] == fs.__version__
    assert (ds.attrs["N"], ds.attrs["A"], ds.attrs["z0"], ds.attrs["h"], ds.attrs["walls"]) == (5, 1.5, 8.0, 30.0, 0)


def test_every_table_file_carries_version_and_parameters(tmp_path):
    from fibersim.planes.runs import SyntheticMap
    from fibersim.planes.sweeps import Cell, run_table

    out = tmp_path / "t.csv"
    kw = {"h": 45.0, "k": 70.0, "l0": 1.02, "rtol": 1e-7, "atol": 2e-7}
    run_table([Cell(10, 0.5)], out, budget="quick", scheduler="sync", progress=False,
              runner=SyntheticMap(lambda z: -0.04 * (z - 11.0)), **kw)  # fmt: skip
    cell = json.loads(next(out.with_suffix(".cells").glob("*.json")).read_text())
    assert cell.get("fibersim_version") == fs.__version__
    assert all(cell.get(name) == value for name, value in kw.items()), cell
    text = out.read_text()
    assert fs.__version__ in text and "budget" in text and all(name in text for name in kw)


# ---------------------------------------------------------------------------
# atomic result files


def test_a_failed_save_leaves_the_previous_file_and_no_temporary(tmp_path, monkeypatch):
    import xarray as xr

    path = tmp_path / "r.nc"
    good = fs.run(fs.FiberModel(N=5, A=1.0, z0=10.0), 20.0, dt_out=1.0)
    fs.save(good, path)
    before = path.read_bytes()

    def broken(self, target, *args, **kwargs):
        Path(target).write_bytes(b"half a file")
        raise OSError("disk full")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", broken)
    with pytest.raises(OSError, match="disk full"):
        fs.save(good, path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.nc"]


SAVE_FOREVER = textwrap.dedent(
    """
    import sys, numpy as np, fibersim as fs
    ds = fs.run(fs.FiberModel(N=10, A=1.0, z0=12.0), 40.0, dt_out=1 / 256)  # 10241 samples, 2.5 MB
    i = 0
    while True:
        ds.attrs["generation"] = i
        fs.save(ds, sys.argv[1])
        print(i, flush=True)
        i += 1
    """
)


def test_a_process_killed_while_saving_never_leaves_a_half_written_file(tmp_path):
    import signal
    import time

    path = tmp_path / "r.nc"
    for n_kill, delay in enumerate((0.0, 0.031)):  # SIGKILL at arbitrary points of a save
        proc = subprocess.Popen(
            [sys.executable, "-c", SAVE_FOREVER, str(path)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        try:
            for _ in range(2):  # two saves done, the third one under way
                assert proc.stdout.readline(), proc.stderr.read()
            time.sleep(delay)
        finally:
            proc.send_signal(signal.SIGKILL)
            proc.wait(timeout=30)
        ds = fs.load(path)  # what is under the final name is always a complete file
        assert len(ds.time) == 10241 and ds.attrs["generation"] >= 1
        stray = [p.name for p in tmp_path.iterdir() if p.name != "r.nc"]
        assert all(p.startswith(".r.nc.") and p.endswith(".tmp") for p in stray), stray  # at most temp files
        assert len(stray) <= n_kill + 1


# ---------------------------------------------------------------------------
# numba's on-disk cache: compiled kernels must be those of the current source

_OVERLAP = np.array([[0.0, 0.0, 10.0], [0.7, 0.1, 10.05], [1.3, 0.5, 10.3], [1.9, 0.6, 10.9]])


@pytest.mark.timeout(300)  # its stepper part compiles the stepper's parts for level 2 once more (cold cache)
def test_compiled_kernels_agree_with_their_current_source():
    """Each cached kernel against its own Python source (``py_func``), which calls the current callees.

    Fails when ``fibersim/__pycache__`` holds code compiled from an older version of a callee in another
    module (fibersim._cache removes such files at import; the next test checks that it does).
    """
    from fibersim import integrate as ig
    from fibersim.forces import elastic_force
    from fibersim.hydro.velocity import MOBILITY_AT_LEVEL, VELOCITY_AT_LEVEL

    pos = _OVERLAP.copy()  # overlapping neighbours: the r < 2a forms are exercised
    flow = fs.poiseuille(50.0).coefficients
    force = np.random.default_rng(0).normal(size=pos.shape)
    elastic = np.array([80.0, 1.01, 0.2])
    for level in (1, 2):  # (sd, level 3, is left out: its first call compiles for ~20 s)
        mobility, velocity = MOBILITY_AT_LEVEL[level], VELOCITY_AT_LEVEL[level]
        for walls in (True, False):
            m, u = mobility(pos, walls, 50.0, flow)
            m2, u2 = mobility.py_func(pos, walls, 50.0, flow)
            np.testing.assert_allclose(m, m2, rtol=1e-10, atol=1e-13, err_msg=f"mobility level {level}")
            np.testing.assert_allclose(u, u2, rtol=1e-10, atol=1e-13)
            v = velocity(pos, force, walls, 50.0, flow)
            v2 = velocity.py_func(pos, force, walls, 50.0, flow)
            np.testing.assert_allclose(v, v2, rtol=1e-10, atol=1e-13, err_msg=f"bead velocity level {level}")
            y = pos.reshape(-1).copy()
            f = ig.rhs(y, level, walls, 50.0, flow, elastic)
            f2 = velocity.py_func(pos, elastic_force(pos, *elastic), walls, 50.0, flow).reshape(-1)
            np.testing.assert_allclose(f, f2, rtol=1e-10, atol=1e-12, err_msg=f"integrate.rhs level {level}")
    # the stepper, a few steps, against its Python source
    args = (0.0, 1e-2, 0.05, 0.0, 0.01)
    outs = []
    for fn in (ig.advance, ig.stepper.py_func):
        buf, tbuf = np.empty((8, 12)), np.empty(8)
        outs.append(fn(pos.reshape(-1).copy(), *args, buf, tbuf, 2, True, 50.0, flow, elastic, 1e-6, 1e-6, 10.0))
    assert outs[0][0] == outs[1][0] and outs[0][1] == pytest.approx(outs[1][1])
    np.testing.assert_allclose(outs[0][2], outs[1][2], rtol=1e-9, atol=1e-12, err_msg="integrate.advance")


STALE_PROBE = textwrap.dedent(
    """
    import numpy as np
    from fibersim import integrate as ig
    y = np.array([0.0, 0.0, 3.0, 1.0, 0.0, 0.7])
    import fibersim, os
    assert os.path.realpath(fibersim.__file__).startswith(os.path.realpath(os.getcwd())), fibersim.__file__
    print(ig.wall_gap(y, 50.0), ig.wall_gap.py_func(y, 50.0))
    """
)


def test_a_change_in_another_module_reaches_the_cached_kernels(tmp_path):
    """numba keys a cached kernel on its own file only: a changed constant of units.py must still reach
    integrate.wall_gap's compiled code (this tree once ran velocity kernels compiled before the overlap
    forms of stresslets.py: mobility off by 0.02-0.16 for overlapping beads)."""
    pkg = tmp_path / "copy"
    shutil.copytree(
        ROOT / "fibersim", pkg / "fibersim", ignore=shutil.ignore_patterns("__pycache__", "planes_cells", "*.nc")
    )

    def probe() -> tuple[float, float]:
        proc = subprocess.run([sys.executable, "-c", STALE_PROBE], capture_output=True, text=True, timeout=120, cwd=pkg)
        assert proc.returncode == 0, proc.stderr
        compiled, source = map(float, proc.stdout.split())
        return compiled, source

    assert probe() == pytest.approx((0.2, 0.2))  # compiled and cached with a = 0.5
    units = pkg / "fibersim" / "units.py"
    text = units.read_text()
    assert "BEAD_RADIUS = 0.5\n" in text
    units.write_text(text.replace("BEAD_RADIUS = 0.5\n", "BEAD_RADIUS = 0.25\n"))
    compiled, source = probe()
    assert source == pytest.approx(0.45)  # the edit took effect in the source ...
    assert compiled == pytest.approx(source)  # ... and must in the compiled kernel
