"""Compile the FE model's and the material point's Numba kernels into the on-disk cache ahead
of the processes that need them (sph_impact/warmup.py does the same for the SPH solver).

:func:`compile_kernels` runs the coarse dog-bone for a few load steps (the element kernel
with and without its tangent, the point update, the return map, the step control's calls)
and a material-point curve with and without sensitivities (the driver of the calibration,
the FE fit's bar and the diagnosis): the argument types every run passes, so one call
fills the cache. About 50 s on one core with an empty cache, a second with a full one.

``python -m fem_tensile.warmup`` does the same in its own process: ``make test`` runs it
beside ``python -m sph_impact.warmup`` before the tests, so that the test processes and the
Dask workers their fits start load the kernels instead of each compiling them
(docs/testing.md).
"""

from __future__ import annotations

import time

import numpy as np

# A few load steps reach every kernel of a run: the first is quasi-static, the next ones
# carry inertia and the residual-only evaluations of the line search.
WARMUP_MAX_STRAIN = 0.02


def compile_kernels() -> float:
    """One short FE run and two material-point curves; the wall time in seconds."""
    from fem_tensile import TensileCondition, TensileOptions, run_tensile  # noqa: PLC0415
    from material import params  # noqa: PLC0415
    from material.layout import A as SLOT_A  # noqa: PLC0415
    from material.point import strain_path, uniaxial_curve  # noqa: PLC0415

    start = time.perf_counter()
    table7 = params.load("table7")
    run_tensile(table7, TensileCondition(23.0, 10.0, WARMUP_MAX_STRAIN, "adiabatic"),
                TensileOptions(mesh="coarse"))
    path = strain_path(0.1, 50)
    uniaxial_curve(table7, 296.15, 0.01, path, "adiabatic")
    direction = np.zeros((1, table7.packed().size))
    direction[0, SLOT_A] = 1.0
    uniaxial_curve(table7, 296.15, 0.01, path, "adiabatic", directions=direction,
                   steps=np.array([1e3]))
    return time.perf_counter() - start


def main() -> int:
    compile_kernels()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
