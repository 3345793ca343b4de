"""Keep numba's on-disk cache consistent with the package's sources.

numba keys each cached kernel on its own source file only, so a kernel that
calls into another module (velocity.py → stresslets.py, or a constant of
units.py) keeps old compiled code when only the callee changes. At import we
hash every module of the package; when the hash differs from the one the
cache was built with, the package's cache files are removed and numba
recompiles. Cost: reading ~20 small files (< 1 ms).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

_PKG = Path(__file__).resolve().parent
_STAMP = "fibersim-sources.sha256"


def sources_digest() -> str:
    """SHA-256 of every Python source of the package and of the tables compiled into its kernels."""
    h = hashlib.sha256()
    for path in sorted(_PKG.glob("*.py")) + sorted((_PKG / "data").glob("*.txt")):  # tables frozen into kernels
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def ensure_fresh_numba_cache() -> bool:
    """Delete stale numba cache files of the package; return True if any were stale."""
    cache = _PKG / "__pycache__"
    stamp = cache / _STAMP
    digest = sources_digest()
    try:
        if stamp.read_text() == digest:
            return False
    except OSError:
        pass
    stale = False
    if cache.is_dir():
        for f in list(cache.glob("*.nbi")) + list(cache.glob("*.nbc")):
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
