"""Mesh convergence of the dog-bone model: engineering stress at fixed strains per mesh.

    python bench/tensile_convergence.py [--json] [--crosshead-mm-per-min 10]

Prints a markdown table (docs/fem_tensile.md holds its output) and, with --json, the numbers.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from fem_tensile import TensileCondition, TensileOptions, run_tensile
from material import params
from material.units import KELVIN

STRAINS = (0.1, 0.5, 1.0, 1.5, 2.0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--crosshead-mm-per-min", type=float, default=10.0)
    parser.add_argument("--meshes", default="coarse,default,fine")
    args = parser.parse_args()
    mat = params.load("table7")
    rows = {}
    for mesh in args.meshes.split(","):
        r = run_tensile(mat, TensileCondition(23.0, args.crosshead_mm_per_min, 2.0, "adiabatic"),
                        TensileOptions(mesh=mesh))
        rows[mesh] = {
            "completed": r.completed, "steps": r.steps, "newton": r.newton_iterations,
            "wall_s": round(r.wall_s, 1),
            "stress_eng_MPa": [float(np.interp(e, r.strain_eng, r.stress_eng_Pa) / 1e6)
                               for e in STRAINS],
            "gauge_T_end_C": float(r.temperature_K[-1] - KELVIN),
        }
    if args.json:
        print(json.dumps({"strains": STRAINS, "meshes": rows}))
        return
    finest = list(rows)[-1]
    print("| mesh | " + " | ".join(f"σ_eng at {e:g} [MPa]" for e in STRAINS)
          + " | Δ vs " + finest + " at 1.5 | steps | Newton | wall [s] |")
    print("|---" * (len(STRAINS) + 5) + "|")
    for mesh, row in rows.items():
        s = row["stress_eng_MPa"]
        diff = s[3] / rows[finest]["stress_eng_MPa"][3] - 1
        print(f"| {mesh} | " + " | ".join(f"{v:.3f}" for v in s)
              + f" | {100 * diff:+.2f} % | {row['steps']} | {row['newton']} | {row['wall_s']} |")


if __name__ == "__main__":
    main()
