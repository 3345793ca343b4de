"""Keep numba's on-disk cache consistent with the package's sources.

numba keys each cached kernel on its own source file only, so a kernel that
calls into another module (hydro/velocity.py → hydro/stresslets.py, or a constant of
units.py) keeps old compiled code when only the callee changes. At import we
hash what compiled code can reach: every module of the package (subpackages
included) that imports numba, the package modules those import, transitively
(found by a scan of their import lines), and the data tables frozen into
kernels. When the hash differs from the one the cache was built with, the
package's cache files are removed and numba recompiles. A module outside that
set (the command line, the planes finder, the designer) changes nothing.
"""

from __future__ import annotations

import hashlib
import os
import re
from pathlib import Path

_PKG = Path(__file__).resolve().parent
_STAMP = "fibersim-sources.sha256"


def _modules(pkg: Path) -> dict[str, Path]:
    """The package's modules by dotted name relative to ``pkg`` ('' for its ``__init__``, 'a.b' for a/b.py)."""
    out = {}
    for path in pkg.rglob("*.py"):
        rel = path.relative_to(pkg).with_suffix("")
        if "__pycache__" in rel.parts:
            continue
        parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
        out[".".join(parts)] = path
    return out


#: an import statement at the start of a line: ``from X import names`` (names possibly in parentheses over several
#: lines) or ``import X, Y``
_IMPORT = re.compile(r"^[ \t]*(?:from[ \t]+([.\w]+)[ \t]+import[ \t]+(\([^)]*\)|[^\n]*)|import[ \t]+([^\n]+))", re.M)


def _names(text: str) -> list[str]:
    """The imported names of an import list: ``a, b as c`` or ``(a,  # note\n b)`` → ['a', 'b']."""
    text = re.sub(r"#[^\n]*", "", text).strip("() \t\n\\")
    return [part.split()[0] for part in text.replace("\\\n", " ").split(",") if part.split()]


def _imports(name: str, path: Path, modules: dict[str, Path], top: str) -> tuple[bool, set[str]]:
    """Whether module ``name`` imports numba, and the package modules it imports (dotted names as in `_modules`).

    A scan of its import lines (anywhere, function bodies included; a line in a string that looks like an import
    counts too, which only ever adds a file): much cheaper than parsing the generated kernels.
    """
    here = name.split(".") if name else []
    base_of_module = here if path.name == "__init__.py" else here[:-1]
    uses_numba, found = False, set()

    def add(dotted: list[str]) -> None:
        key = ".".join(dotted)
        if key in modules:
            found.add(key)

    for source, names, plain in _IMPORT.findall(path.read_text(encoding="utf-8")):
        if plain:  # import a.b, c as d
            for dotted in _names(plain):
                parts = dotted.split(".")
                uses_numba |= parts[0] == "numba"
                if parts[0] == top:
                    for i in range(1, len(parts) + 1):  # `import fibersim.a.b` runs a and a.b
                        add(parts[1:i])
            continue
        dots = len(source) - len(source.lstrip("."))
        module = source[dots:]
        if dots == 0:
            parts = module.split(".")
            uses_numba |= parts[0] == "numba"
            if parts[0] != top:
                continue
            base = parts[1:]
        else:
            if dots - 1 > len(base_of_module):
                continue
            base = base_of_module[: len(base_of_module) - (dots - 1)] + (module.split(".") if module else [])
        for i in range(1, len(base) + 1):
            add(base[:i])
        for alias in _names(names):  # `from . import x`: x may be a module
            add([*base, alias])
    found.discard(name)
    return uses_numba, found


def kernel_sources(pkg: Path = _PKG) -> list[Path]:
    """The sources compiled code of package ``pkg`` can reach: its numba modules and what they import, transitively."""
    modules = _modules(pkg)
    scanned = {name: _imports(name, path, modules, pkg.name) for name, path in modules.items()}
    reach = [name for name, (uses_numba, _) in scanned.items() if uses_numba]
    seen = set(reach)
    while reach:
        for dep in scanned[reach.pop()][1]:
            if dep not in seen:
                seen.add(dep)
                reach.append(dep)
    return sorted((modules[name] for name in seen), key=lambda p: p.relative_to(pkg).as_posix())


def data_tables(pkg: Path = _PKG) -> list[Path]:
    """The tables kernels freeze in at compile time: the ``*.txt`` files of the package's ``data`` folders."""
    return sorted(
        (p for p in pkg.rglob("*.txt") if "data" in p.relative_to(pkg).parts[:-1]),
        key=lambda p: p.relative_to(pkg).as_posix(),
    )


def sources_digest(pkg: Path = _PKG) -> str:
    """SHA-256 of the sources compiled code can reach (`kernel_sources`) and of the tables frozen into it."""
    h = hashlib.sha256()
    for path in kernel_sources(pkg) + data_tables(pkg):
        h.update(path.relative_to(pkg).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def ensure_fresh_numba_cache(pkg: Path = _PKG) -> bool:
    """Delete stale numba cache files of the package (all its ``__pycache__`` folders); True if any were stale."""
    cache = pkg / "__pycache__"
    stamp = cache / _STAMP
    digest = sources_digest(pkg)
    try:
        if stamp.read_text() == digest:
            return False
    except OSError:
        pass
    stale = False
    for folder in [p for p in pkg.rglob("__pycache__") if p.is_dir()]:
        for f in list(folder.glob("*.nbi")) + list(folder.glob("*.nbc")):
            try:
                f.unlink()
                stale = True
            except OSError:
                pass
    try:
        cache.mkdir(exist_ok=True)
        tmp = cache / f".{_STAMP}.{os.getpid()}"
        tmp.write_text(digest)
        os.replace(tmp, stamp)
    except OSError:  # a read-only install: numba then caches elsewhere or not at all
        pass
    return stale
