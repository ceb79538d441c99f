"""Numba's on-disk cache, named by a hash of the code of every package with kernels.

Numba drops a cached function when its own file changes, but not when a function it calls
(compiled into it) changes in another file: edit material/extensions.py and the cached
return map, FE element and SPH strength loop would go on running the old law. So the cache
directory is named by a hash of the code of the kernel packages (material, fem_tensile,
sph_impact) and any change of code starts a fresh one. The hash is taken over each module's
syntax tree with docstrings removed (comments and layout are not in the tree), so editing a
comment or a docstring keeps the cache and the forward-run cache keys built on the hash.
Numba's own per-file check still recompiles the functions of the one file that was edited.

The cache lives under $XDG_CACHE_HOME (default ~/.cache)/ionoheal/numba/<hash>; a
NUMBA_CACHE_DIR set by the user wins. Must run before any kernel is decorated: the packages
import it first.
"""

from __future__ import annotations

import ast
import hashlib
import os
from pathlib import Path

_ROOT = Path(__file__).resolve().parent.parent
KERNEL_PACKAGES = ("material", "fem_tensile", "sph_impact")


def code_fingerprint(source: str) -> str:
    """The code of a module as text: its syntax tree, docstrings removed, no positions."""
    tree = ast.parse(source)
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if (isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef)
                and body and isinstance(body[0], ast.Expr)
                and isinstance(body[0].value, ast.Constant)
                and isinstance(body[0].value.value, str)):
            node.body = body[1:] or [ast.Pass()]
    return ast.dump(tree, annotate_fields=False, include_attributes=False)


def source_hash(root: Path = _ROOT, packages: tuple[str, ...] = KERNEL_PACKAGES) -> str:
    """sha256 (16 hex digits) of the code of the packages' Python modules."""
    digest = hashlib.sha256()
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            digest.update(path.relative_to(root).as_posix().encode())
            digest.update(code_fingerprint(path.read_text(encoding="utf-8")).encode())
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
