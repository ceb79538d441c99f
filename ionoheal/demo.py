"""``ionoheal demo``: the main job on the bundled data, from the paper's Table 7 set to the
Table 7 analog of a calibration with the FE dog-bone in the loop.

1. The Table 7 set with its derived values, and material-point curves at 23/40/60 °C and at
   500 mm/s (adiabatic), with a figure.
2. Stage 1 (the paper's §2.4 point fit) on SYNTHETIC true curves made here from Table 3 with
   1 % noise, beside the paper's Table 3: the recovery a user can see.
3. Stage 2 (the paper's FE tuning sequence, coarse mesh, on Dask) on the bundled reference
   dataset (SYNTHETIC engineering curves from Table 7, ionoheal/data/reference), from the
   stage-1 values, beside the paper's Table 7. Stage 1 itself needs true curves (Eq. 3 with
   the crosshead strain of a dog-bone puts A at half its value), which that dataset does not
   have. The FE runs are cached under OUT/stage2/forward-cache: a second demo takes seconds.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from material import params
from material.fileio import atomic_write_text
from material.point import curve_csv, strain_path, uniaxial_curve
from material.units import KELVIN

REFERENCE_DATA = Path(__file__).resolve().parent / "data" / "reference"
# (temperature °C, true strain rate 1/s, label): 10 mm/min at three temperatures, 500 mm/s
POINT_CONDITIONS = ((23, 0.0076, "23 °C, 10 mm/min"), (40, 0.0076, "40 °C, 10 mm/min"),
                    (60, 0.0076, "60 °C, 10 mm/min"), (23, 22.7, "23 °C, 500 mm/s adiabatic"))
ADIABATIC_ABOVE_PER_S = 1.0  # the fast curve heats by its own plastic work


def point_curves(out: Path) -> None:
    from calibration import figures  # noqa: PLC0415

    mat = params.load("table7")
    print("# Paper Table 7 parameter set with derived values\n")
    print(params.dumps(mat))
    curves = {}
    for temp_C, rate, label in POINT_CONDITIONS:
        thermal = "adiabatic" if rate > ADIABATIC_ABOVE_PER_S else "isothermal"
        curve = uniaxial_curve(mat, temp_C + KELVIN, rate, strain_path(1.0, 1000), thermal)
        curves[label] = curve
        name = label.replace(" ", "").replace("°", "").replace(",", "_").replace("/", "p")
        atomic_write_text(out / f"point_{name}.csv", curve_csv(curve))
    figures.point_curves(curves, out / "point_curves.png")
    print("# Material-point curves (true strain, Cauchy stress), Table 7\n")
    print(f"{'condition':28s} {'stress at 0.1':>14s} {'at 0.5':>8s} {'at 1.0':>8s} {'T end':>7s}")
    for label, c in curves.items():
        at = [np.interp(e, c.strain, c.stress_Pa) / 1e6 for e in (0.1, 0.5, 1.0)]
        print(f"{label:28s} {at[0]:11.3f} MPa {at[1]:8.3f} {at[2]:8.3f} "
              f"{c.temperature_K[-1] - KELVIN:6.2f}C")
    print(f"\nwrote {out}/point_*.csv and {out}/point_curves.png")


def run_demo(out: Path) -> None:
    from calibration import workflows  # noqa: PLC0415
    from calibration.data.conditions import read_conditions  # noqa: PLC0415
    from calibration.forward import ForwardRunner  # noqa: PLC0415
    from calibration.synth import write_synthetic  # noqa: PLC0415

    out.mkdir(parents=True, exist_ok=True)
    point_curves(out)
    data = write_synthetic(out / "synthetic_table3", params.load("table3"),
                           read_conditions("stage1"), "isothermal", 0.01, 0, n_points=1000,
                           steps_per_point=1)
    print(f"\n# Stage 1 (paper §2.4, Eq. 3) on {data} (SYNTHETIC, from Table 3, 1 % noise)\n")
    print(workflows.calibrate_stage1(data, out / "stage1", "table3"))
    print(f"wrote {out}/stage1/ (parameters.toml, table3.md, stage1.json, stage1_fits.png)")
    print(f"\n# Stage 2 (paper §2.4, FE dog-bone in the loop, coarse mesh) on {REFERENCE_DATA} "
          "(SYNTHETIC FE curves from Table 7, 1 % noise), from the stage-1 values; Table 7 "
          "analog beside the paper's\n")
    stage2 = out / "stage2"
    stage2.mkdir(parents=True, exist_ok=True)
    with ForwardRunner(stage2 / "forward-cache", log_path=stage2 / "log.jsonl") as runner:
        print(workflows.calibrate_stage2(
            REFERENCE_DATA, stage2, str(out / "stage1" / "parameters.toml"), runner, "coarse",
            lambda line: print(f"calibrate: {line}", file=sys.stderr, flush=True)))
    print(f"wrote {stage2}/ (parameters.toml, table7.md, stage2.json, fits.png, log.jsonl)")
