"""The numba cache guard (fibersim._cache): what compiled code can reach makes the cache stale, nothing else does."""

from __future__ import annotations

from pathlib import Path

import pytest

from fibersim import _cache

PACKAGE = {
    "__init__.py": "from .kern import f\n",
    "kern.py": (
        "import numba as nb\n\nfrom .helper import C\nfrom . import sub\n\n"
        "@nb.njit(cache=True)\ndef f(x):\n    return x + C\n"
    ),
    "helper.py": "C = 1.0\n",
    "pure.py": "from .kern import f\n\ndef g():\n    return f(1.0)\n",
    "sub/__init__.py": "",
    "sub/deep.py": (
        "from numba import njit\nfrom ..far import (\n    D,  # a constant\n    E,\n)\n\n"
        "@njit(cache=True)\ndef h(x):\n    return x * D * E\n"
    ),
    "far.py": "import math\n\nD, E = 2.0, math.pi\n",
    "cli_like.py": "import argparse\n\nfrom .sub import deep\n",
    "data/table.txt": "1 2 3\n",
    "data/notes.md": "not a table\n",
}


@pytest.fixture
def pkg(tmp_path) -> Path:
    root = tmp_path / "pkgx"
    for rel, text in PACKAGE.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root


def _names(paths: list[Path], root: Path) -> list[str]:
    return [p.relative_to(root).as_posix() for p in paths]


def test_the_guard_hashes_numba_modules_and_what_they_import_in_subpackages_too(pkg):
    assert _names(_cache.kernel_sources(pkg), pkg) == [
        "far.py",
        "helper.py",
        "kern.py",
        "sub/__init__.py",
        "sub/deep.py",
    ]
    assert _names(_cache.data_tables(pkg), pkg) == ["data/table.txt"]


@pytest.mark.parametrize(
    "rel, stale",
    [
        ("kern.py", True),  # a kernel's module
        ("helper.py", True),  # a module a kernel imports
        ("sub/deep.py", True),  # a kernel in a subpackage
        ("far.py", True),  # imported from a subpackage's kernel, by a parenthesised relative import
        ("data/table.txt", True),  # a table frozen into kernels
        ("pure.py", False),  # pure Python that calls kernels
        ("cli_like.py", False),
        ("__init__.py", False),
        ("data/notes.md", False),
    ],
)
def test_an_edit_makes_the_cache_stale_only_where_compiled_code_reaches(pkg, rel, stale):
    cached = [pkg / "__pycache__" / "kern.f-6.py311.nbi", pkg / "sub" / "__pycache__" / "deep.h-7.py311.1.nbc"]
    for f in cached:
        f.parent.mkdir(exist_ok=True)
        f.write_bytes(b"compiled")
    assert _cache.ensure_fresh_numba_cache(pkg)  # no stamp yet: every cache file goes
    assert not any(f.exists() for f in cached)
    for f in cached:
        f.write_bytes(b"compiled")
    assert not _cache.ensure_fresh_numba_cache(pkg)  # nothing changed: the cache stays
    path = pkg / rel
    path.write_text(path.read_text() + "\n# edited\n")
    assert _cache.ensure_fresh_numba_cache(pkg) is stale
    assert all(f.exists() is not stale for f in cached)


def test_the_real_package_hashes_its_kernels_not_its_drivers():
    names = set(_names(_cache.kernel_sources(), _cache._PKG))
    kernels = {"hydro/velocity.py", "hydro/stokesian.py", "hydro/_wall_image_kernel.py", "hydro/multiblob.py"}
    assert kernels | {"integrate.py", "levels.py", "units.py", "flow.py"} <= names
    assert not names & {"cli.py", "simulation.py", "model.py", "__init__.py"}
    assert not any(n.startswith(("designer/", "planes/")) for n in names)
