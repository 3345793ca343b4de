"""The app's preset replays: app/data/presets/*.nc, one trajectory per preset and system it shows.

Every preset of app/presets.py (the paper's cases; all at the `fts` level) is computed by the core,
``fibersim.run(model, REPLAY_T_END, REPLAY_DT)`` from the preset's start, once per system the preset shows
(its walls setting and, when side by side, the other one), and saved in fibersim's
NetCDF format (``fibersim.save``; read back with ``fibersim.load``). The positions, z_m and κ are stored in
single precision (a thin sample: every 100 t0 up to t = 20 000, about 50 kB a file). The app replays a
file the moment its preset is picked and continues live from its last state.

Usage (about 30 s on one core with a warm numba cache)::

    OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 .venv/bin/python scripts/app_presets.py
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import fibersim as fs  # noqa: E402
from app.presets import REPLAY_DT, REPLAY_T_END, replay_models, replay_path  # noqa: E402

#: the variables stored in single precision (the trajectory's samples; the flip table keeps double precision)
SINGLE = ("positions", "z_m", "kappa")


def make(name: str, model: fs.FiberModel) -> Path:
    """Compute and save the replay of preset ``name`` in ``model``'s system (walls or none); return its path."""
    ds = fs.run(model, REPLAY_T_END, REPLAY_DT)
    for var in SINGLE:
        ds[var].encoding.update(dtype="float32")
    ds.attrs["app_preset"] = name
    path = replay_path(name, bool(model.walls))
    path.parent.mkdir(parents=True, exist_ok=True)
    return fs.save(ds, path)


def main(argv: list[str] | None = None) -> int:
    """Write every preset's replay files; print one line per file."""
    for name, models in replay_models().items():
        for model in models:
            t0 = time.perf_counter()
            path = make(name, model)
            print(f"{path.relative_to(ROOT)}: {path.stat().st_size / 1e3:.0f} kB in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
