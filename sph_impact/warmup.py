"""Compile the SPH solver's Numba kernels into the on-disk cache ahead of the runs that need
them, so that the processes which run the impacts load them instead of each compiling them.

:func:`compile_kernels` runs impact test 1 at 1 mm to 1 µs with the extended plate model in a
temporary folder: the one case reaches every kernel a run calls (the neighbour search, the
equations, the strength and network update, the contact, the closure measure, the
checkpoint) with the argument types every run passes, so one call fills the cache. About a
minute on one core with an empty cache (the compilation), a few seconds with a full one (the
loading and the run).

``python -m sph_impact.warmup`` does the same in its own process at the lowest CPU priority:
``ionoheal paper`` starts it beside stage 2, whose FE-in-the-loop steps mostly leave one of
the two cores idle, and the impact step's Dask workers then find the kernels compiled.
"""

from __future__ import annotations

import os
import tempfile
import time

# The case of the warm-up: test 1 (the 2 mm plate) at two particles through the plate. The
# first step and the first frame call every kernel (the later phases call the same ones), so
# 1 µs is enough, and it costs a second once they are compiled.
WARMUP_TEST = 1
WARMUP_SPACING_MM = 1.0
WARMUP_END_US = 1.0
# Either plate model compiles the same functions (the network is a branch inside them, not a
# kernel of its own); the extended one also runs that branch, in the particles hotter than
# its melt window's onset.
WARMUP_MODEL = "extended"


def compile_kernels() -> float:
    """Run the warm-up case in a temporary folder, leaving nothing behind but the kernel
    cache; its wall time in seconds."""
    from sph_impact.sweep import plate_material, run_test  # noqa: PLC0415

    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="ionoheal-warmup-") as folder:
        run_test(WARMUP_TEST, folder, spacing_mm=WARMUP_SPACING_MM,
                 model=plate_material(WARMUP_MODEL), end_us=WARMUP_END_US)
    return time.perf_counter() - start


def main() -> int:
    os.nice(19)  # only the cycles the calibration leaves idle
    compile_kernels()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
