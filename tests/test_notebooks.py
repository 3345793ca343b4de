"""Execute the teaching notebooks (notebooks/*.ipynb) in their quick setting and check they run cleanly.

Each notebook runs in a fresh kernel of *this* interpreter (the venv's python), with notebooks/ as its
working directory and a timeout of 300 s. A notebook passes when no cell raises and no cell prints a
traceback (HoloViews reports failed renders on stderr instead of raising).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")
pytest.importorskip("holoviews")

NOTEBOOKS_DIR = Path(__file__).resolve().parents[1] / "notebooks"
NOTEBOOKS = sorted(NOTEBOOKS_DIR.glob("[0-9][0-9]_*.ipynb"))
TIMEOUT = 300
KERNEL = "python3"


@pytest.fixture(scope="session")
def kernel_name() -> str:
    """The python3 kernelspec (installed in this interpreter's prefix if missing), checked to start this python."""
    from jupyter_client.kernelspec import KernelSpecManager, NoSuchKernel

    try:
        spec = KernelSpecManager().get_kernel_spec(KERNEL)
    except NoSuchKernel:
        subprocess.run([sys.executable, "-m", "ipykernel", "install", "--sys-prefix"], check=True)
        spec = KernelSpecManager().get_kernel_spec(KERNEL)
    # jupyter_client replaces a bare "python" in argv with the interpreter that starts the kernel
    exe = spec.argv[0]
    if exe not in ("python", "python3", f"python{sys.version_info[0]}.{sys.version_info[1]}"):
        assert Path(exe).resolve() == Path(sys.executable).resolve(), (
            f"kernelspec {KERNEL!r} runs {exe}, not this interpreter {sys.executable}: "
            f"run `{sys.executable} -m ipykernel install --sys-prefix`"
        )
    return KERNEL


def test_the_five_notebooks_exist():
    names = [p.stem for p in NOTEBOOKS]
    for stem in ("01_quickstart", "02_tumbling_and_jeffery", "03_migration_and_accumulation",
                 "04_walls_or_flow", "05_modes_and_gamma", "06_sorting_design"):  # fmt: skip
        assert stem in names


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_is_stored_without_outputs_and_quick(path):
    nb = nbformat.read(path, as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code, "a notebook without code"
    assert "QUICK = True" in code[0].source, "the first code cell must set QUICK = True"
    for cell in code:
        assert not cell.get("outputs") and cell.get("execution_count") is None, "outputs are stored: clear them"


def _tracebacks(nb) -> list[str]:
    found = []
    for n, cell in enumerate(nb.cells):
        for out in cell.get("outputs", []):
            text = out.get("text", "") if out.get("output_type") == "stream" and out.get("name") == "stderr" else ""
            if "Traceback" in text:
                found.append(f"cell {n}: {text[-2000:]}")
    return found


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs(path, kernel_name):
    nb = nbformat.read(path, as_version=4)
    nb.cells.insert(0, nbformat.v4.new_code_cell("import sys\nprint(sys.prefix)"))
    client = nbclient.NotebookClient(
        nb, timeout=TIMEOUT, kernel_name=kernel_name, resources={"metadata": {"path": str(NOTEBOOKS_DIR)}}
    )
    client.execute()  # raises CellExecutionError, with the failing cell, if a cell raises
    prefix = nb.cells[0].outputs[0]["text"].strip()
    assert Path(prefix) == Path(sys.prefix), f"the kernel ran the python of {prefix}, not of {sys.prefix}"
    assert not _tracebacks(nb), json.dumps(_tracebacks(nb), indent=1)
