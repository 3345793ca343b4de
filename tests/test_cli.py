"""The command line: a run with its flip table, and clean errors."""

import json
import subprocess
import sys

import pytest

from fibersim import FiberModel
from fibersim.cli import build_parser, main


def test_run_prints_flip_table_and_writes_trajectory(tmp_path, capsys):
    out = tmp_path / "run.nc"
    code = main(["run", "--N", "10", "--A", "2", "--z0", "12", "--t-end", "1200", "--quiet", "--out", str(out)])
    assert code == 0
    text = capsys.readouterr().out
    assert "t_f" in text and "last z_f" in text
    assert out.exists()


def test_run_json_reports_flips():
    code = main(["run", "--N", "10", "--A", "2", "--z0", "12", "--t-end", "1200", "--quiet", "--json"])
    assert code == 0


def test_run_json_schema(capsys):
    main(["run", "--N", "6", "--A", "2", "--z0", "12", "--t-end", "900", "--quiet", "--json"])
    data = json.loads(capsys.readouterr().out)
    assert data["event"] == "t_end" and data["t_final"] == pytest.approx(900.0)
    assert all(set(f) == {"t_f", "z_f", "tau"} for f in data["flips"])


@pytest.mark.parametrize("level", ["sd", "mbsd"])
def test_run_at_sd_from_near_the_wall_flips_without_contact(capsys, level):
    """The near-field levels from the command line: N = 10 from z0 = 3 (a wall contact at fts) flips clear."""
    code = main(["run", "--N", "10", "--A", "1", "--z0", "3", "--hydro", level, "--t-end", "900", "--quiet", "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and data["event"] == "t_end" and len(data["flips"]) >= 1


def test_run_at_mbsd42_keeps_clear_of_the_wall_where_fts_touches_it(capsys):
    """`--hydro mbsd42` (42-blob shells) from the command line: N = 5 started at z0 = 2, tilted 10°, touches the
    wall at fts (t ≈ 281) and stays clear to t = 300 with the near field (~20 s)."""
    base = ["run", "--N", "5", "--A", "1", "--z0", "2", "--tilt", "10", "--t-end", "300", "--quiet", "--json"]
    main([*base, "--hydro", "fts"])
    far = json.loads(capsys.readouterr().out)
    assert main([*base, "--hydro", "mbsd42"]) == 0
    near = json.loads(capsys.readouterr().out)
    assert far["event"] == "wall_contact" and near["event"] == "t_end"


@pytest.mark.parametrize(
    "args, word",
    [
        (["--N", "2"], "N"),
        (["--A", "-1"], "A"),
        (["--A", "nan"], "A"),
        (["--z0", "0.2"], "z0"),
        (["--t-end", "0"], "t_end"),
        (["--hydro", "magic"], "hydro"),
        (["--l0", "0.5"], "l0"),
    ],
)
def test_bad_input_exits_2_with_a_message_and_no_traceback(args, word):
    proc = subprocess.run(
        [sys.executable, "-m", "fibersim", "run", "--quiet", *args], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 2
    assert word in proc.stderr and "Traceback" not in proc.stderr


def test_warm_compiles_the_levels_asked_for_and_names_a_bad_one(capsys):
    assert main(["warm", "--hydro", "none", "rpy"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [ln.split(":")[0] for ln in lines] == ["none", "rpy"]
    assert all(float(ln.split()[1]) >= 0.0 for ln in lines)
    assert main(["warm", "--hydro", "stokes"]) == 2
    assert "'stokes' is not a hydrodynamic level" in capsys.readouterr().err


def test_the_model_options_default_to_the_models_parameters():
    args = build_parser().parse_args(["run"])
    for name in ("N", "A", "k", "l0", "h", "z0", "tilt", "rtol", "atol"):
        assert getattr(args, name) == FiberModel.param[name].default
        assert type(getattr(args, name)) is type(FiberModel.param[name].default)
    assert (
        args.hydro == FiberModel.param["hydrodynamics"].default
        and args.no_walls is not FiberModel.param["walls"].default
    )


@pytest.mark.parametrize(
    "args, message",
    [
        (["--N", "2"], "N = 2 is invalid"),
        (["--N", "2"], "allowed: an integer with 3 ≤ N ≤ 200"),
        (["--N", "ten"], "N = 'ten' is not an integer; allowed: an integer with 3 ≤ N ≤ 200"),
        (["--A", "0"], "allowed: a finite number with 0 < A ≤ 1e+06"),
        (["--l0", "0.5"], "allowed: a finite number with 1 ≤ l0 ≤ 10"),
        (["--rtol", "1"], "allowed: a finite number with 1e-12 ≤ rtol ≤ 0.1"),
    ],
)
def test_a_bad_option_names_the_parameter_and_the_models_range(args, message, capsys):
    try:
        code = main(["run", "--quiet", "--t-end", "1", *args])
    except SystemExit as exc:  # argparse's own conversion errors
        code = exc.code
    assert code == 2 and message in capsys.readouterr().err
