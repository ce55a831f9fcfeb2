"""Keep numba's on-disk cache of the radar kernels in step with their sources.

numba invalidates a cached function only when *its own* file changes, not when a function it
calls (in another module of this package) does, so after an edit or a merge a stale kernel
could run. Before the kernels are imported, the package's sources are hashed; when the hash
differs from the one stamped next to the cache, every cached radar kernel is removed and
numba recompiles.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

_PKG = Path(__file__).resolve().parent
_MODULES = ("clutter", "gait", "kernel", "lift", "measurement", "receiver", "rngbox",
            "scatterers")


def _cache_dirs() -> list[Path]:
    dirs = [_PKG / "__pycache__"]
    root = os.environ.get("NUMBA_CACHE_DIR")
    if root and Path(root).is_dir():
        dirs += [p for p in Path(root).glob(f"{_PKG.name}_*") if p.is_dir()]
    return dirs


def refresh() -> None:
    """Remove the cached kernels if any source of the package changed since they were made."""
    digest = hashlib.sha256()
    for name in _MODULES + ("params",):
        digest.update((_PKG / f"{name}.py").read_bytes())
    stamp = digest.hexdigest()
    for d in _cache_dirs():
        mark = d / "radar_sources.sha256"
        try:
            if mark.exists() and mark.read_text() == stamp:
                continue
            for f in d.iterdir():
                if f.name.split(".", 1)[0] in _MODULES and f.suffix in (".nbi", ".nbc"):
                    f.unlink(missing_ok=True)
            d.mkdir(parents=True, exist_ok=True)
            mark.write_text(stamp)
        except OSError:  # read-only install: numba falls back to compiling in memory
            continue
