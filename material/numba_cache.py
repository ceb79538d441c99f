"""Numba's on-disk cache, named by a hash of the source of every package with kernels.

Numba drops a cached function when its own file changes, but not when a function it calls
(compiled into it) changes in another file: edit material/extensions.py and the cached
return map, FE element and SPH strength loop would go on running the old law. So the cache
directory is named by a hash of all kernel sources (material, fem_tensile, sph_impact) and
any edit starts a fresh one. It lives under $XDG_CACHE_HOME (default ~/.cache)/ionoheal;
a NUMBA_CACHE_DIR set by the user wins. Must run before any kernel is decorated: the
packages import it first.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

_ROOT = Path(__file__).resolve().parent.parent
KERNEL_PACKAGES = ("material", "fem_tensile", "sph_impact")


def source_hash() -> str:
    """sha256 (16 hex digits) of the kernel packages' Python sources."""
    digest = hashlib.sha256()
    for package in KERNEL_PACKAGES:
        for path in sorted((_ROOT / package).rglob("*.py")):
            digest.update(path.relative_to(_ROOT).as_posix().encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


SOURCE_HASH = source_hash()  # once per process: the forward-run cache keys use it too


def configure() -> None:
    if "NUMBA_CACHE_DIR" in os.environ:
        return
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    os.environ["NUMBA_CACHE_DIR"] = str(base / "ionoheal" / "numba" / SOURCE_HASH)
    from numba.core import config  # noqa: PLC0415 (after the variable is set)

    config.reload_config()


configure()
