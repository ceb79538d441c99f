"""Benchmark: one material-point curve, with and without forward sensitivities
(docs/material.md, "Sensitivities").

    python bench/point.py [--json] [--repeats 200]

A 1000-step pull to true strain 1 at 23 °C with Table 7, isothermal at 0.0076 1/s and
adiabatic at 22.7 1/s (the slowest and fastest rates of the paper's tests): plain, with the
sensitivities to Johnson–Cook's six values, and to those and a rate-dependent modulus's k_E
(a direction that moves ``moduli``'s slots). Printed: the median wall time of ``repeats``
runs on the calling thread, after a compiling run, and its ratio to the plain run's.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from calibration.fitting import JC_FREE
from material import params
from material.params import jc_values, with_jc_values
from material.point import strain_path, uniaxial_curve

CASES = (("isothermal", 0.0076), ("adiabatic", 22.7))
STEP = 1e-7  # the diagnosis' SENSITIVITY_STEP: relative, at least absolute


def directions(material, with_k_E: bool) -> tuple[np.ndarray, np.ndarray]:
    """Packed directions and steps of the six Johnson–Cook values (and k_E)."""
    values = jc_values(material)
    p0 = material.packed()
    rows, steps = [], []
    for key in JC_FREE:
        h = STEP * max(1.0, abs(values[key]))
        rows.append((with_jc_values(material, {key: values[key] + h}).packed() - p0) / h)
        steps.append(h)
    if with_k_E:
        moved = material.with_extension("rate_dependent_modulus", k_E=STEP)
        rows.append((moved.packed() - p0) / STEP)
        steps.append(STEP)
    return np.array(rows), np.array(steps)


def median_ms(repeats: int, *args, **kwargs) -> float:
    """Median wall time [ms] of uniaxial_curve(*args, **kwargs)."""
    uniaxial_curve(*args, **kwargs)  # compile, or load from the cache
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        uniaxial_curve(*args, **kwargs)
        times.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--repeats", type=int, default=200)
    args = parser.parse_args()
    table7 = params.load("table7")
    strain = strain_path(1.0, 1000)
    rows = []
    for thermal, rate in CASES:
        case = (table7, 296.15, rate, strain, thermal)
        plain = median_ms(args.repeats, *case)
        rows.append({"thermal": thermal, "rate_per_s": rate, "directions": 0,
                     "ms": round(plain, 3), "ratio": 1.0})
        for with_k_E in (False, True):
            d, h = directions(table7, with_k_E)
            ms = median_ms(args.repeats, *case, directions=d, steps=h)
            rows.append({"thermal": thermal, "rate_per_s": rate, "directions": len(h),
                         "ms": round(ms, 3), "ratio": round(ms / plain, 2)})
    if args.json:
        print(json.dumps({"benchmark": "point", "steps": 1000, "rows": rows}))
    else:
        for r in rows:  # one line a case: thermal, rate, directions, ms, ratio to plain
            print("  ".join(f"{key} {value}" for key, value in r.items()))


if __name__ == "__main__":
    main()
