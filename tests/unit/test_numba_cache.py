"""The compiled-kernel cache is named by the kernel packages' code: a code change gives a new
name (and new forward-run cache keys), a comment or docstring edit keeps it."""

from __future__ import annotations

import shutil
from pathlib import Path

from material import numba_cache

KERNEL = '''"""A kernel module."""
from numba import njit


@njit(cache=True)
def twice(x):
    """Twice x."""
    return 2.0 * x  # doubled
'''


def _tree(tmp_path: Path, source: str) -> str:
    root = tmp_path / "tree"
    shutil.rmtree(root, ignore_errors=True)
    (root / "kernels").mkdir(parents=True)
    (root / "kernels" / "law.py").write_text(source)
    return numba_cache.source_hash(root, ("kernels",))


def test_a_comment_or_docstring_edit_keeps_the_cache_name(tmp_path) -> None:
    before = _tree(tmp_path, KERNEL)
    edited = (KERNEL.replace("# doubled", "# times two, the law of doubling")
              .replace('"""Twice x."""', '"""Two times x, documented at length."""')
              .replace('"""A kernel module."""', '"""Kernels.\n\nMore words."""')
              + "\n# a trailing comment\n")
    assert _tree(tmp_path, edited) == before


def test_a_code_edit_changes_the_cache_name(tmp_path) -> None:
    before = _tree(tmp_path, KERNEL)
    assert _tree(tmp_path, KERNEL.replace("2.0 * x", "3.0 * x")) != before
    assert _tree(tmp_path, KERNEL.replace("cache=True", "cache=False")) != before


def test_a_function_left_with_only_a_docstring_is_still_code(tmp_path) -> None:
    """Removing a docstring must not leave a body-less tree that two functions share."""
    a = _tree(tmp_path, 'def f():\n    """Doc."""\n\n\ndef g():\n    return 1\n')
    b = _tree(tmp_path, 'def f():\n    return 1\n\n\ndef g():\n    """Doc."""\n')
    assert a != b


def test_the_cache_directory_is_named_by_the_installed_kernels_hash() -> None:
    assert numba_cache.SOURCE_HASH == numba_cache.source_hash()
    assert len(numba_cache.SOURCE_HASH) == 16
