"""The Taylor bar by axisymmetric explicit Lagrangian FE (sph_impact/axisym_fe.py): the continuum
answer of the Johnson–Cook copper model that the SPH bar is compared with (docs/sph.md).

    .venv/bin/python bench/taylor_axisym.py --velocity-m-s 130 --json
    .venv/bin/python bench/taylor_axisym.py --velocity-m-s 190 --cells 8,16 --wall-friction 0
    .venv/bin/python bench/taylor_axisym.py --velocity-m-s 130 --cells 8 --png out/taylor_fe.png

One run per entry of --cells (cells across the radius; the axial cells as square as the bar
allows). Prints final_length_mm, foot_diameter_mm and the energy balance per run.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from sph_impact.axisym_fe import END_US, TAYLOR_WALL_FRICTION, solve

# validation.md §C: final length and foot diameter [mm] of the experiments
EXPERIMENT_MM = {130.0: (19.56, 9.91), 146.0: (18.69, 10.67), 190.0: (16.21, 13.56)}


def _fail(message: str) -> None:
    print(message, file=sys.stderr)
    raise SystemExit(2)


def write_png(run: dict, path: Path) -> None:
    """The deformed meridian section of one run coloured by the element-mean plastic
    strain, mirrored about the axis, with the experiment's length and foot where known."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    f = run["fields"]
    x, quads = f["x"] * 1e3, f["quads"]
    eps = f["eps_p"].mean(axis=1)
    fig, ax = plt.subplots(figsize=(5.5, 6.0))
    for sign in (1.0, -1.0):
        polys = [np.column_stack([sign * x[q, 0], x[q, 1]]) for q in quads]
        pc = PolyCollection(polys, array=eps, cmap="viridis", edgecolors="none")
        ax.add_collection(pc)
    fig.colorbar(pc, ax=ax, label="equivalent plastic strain")
    known = EXPERIMENT_MM.get(run["velocity_m_s"])
    if known is not None:
        lf, foot = known
        ax.axhline(lf + x[:, 1].min(), color="k", ls="--", lw=0.8, label="experiment Lf")
        ax.plot([-foot / 2, foot / 2], [x[:, 1].min()] * 2, "r|-", ms=12,
                label="experiment foot")
        ax.legend(loc="upper right", fontsize=8)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("r [mm]")
    ax.set_ylabel("z [mm]")
    ax.set_title(f"Taylor bar, axisymmetric FE, {run['velocity_m_s']:g} m/s, "
                 f"{run['cells_radial']} cells\nLf {run['final_length_mm']:.2f} mm, foot "
                 f"{run['foot_diameter_mm']:.2f} mm, {run['end_us']:.0f} us", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--velocity-m-s", type=float, default=130.0)
    ap.add_argument("--cells", default="8,16",
                    help="cells across the radius, comma-separated (one run each)")
    ap.add_argument("--end-us", type=float, default=END_US)
    ap.add_argument("--wall-friction", type=float, default=TAYLOR_WALL_FRICTION,
                    help="Coulomb friction of the wall (default %(default)s, as `ionoheal "
                    "taylor`; 0: frictionless)")
    ap.add_argument("--png", type=Path, default=None,
                    help="write the deformed section of the last run to this PNG")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    if not args.velocity_m_s > 0.0:
        _fail(f"--velocity-m-s: expected a number > 0, got {args.velocity_m_s}")
    if not args.end_us > 0.0:
        _fail(f"--end-us: expected a number > 0, got {args.end_us}")
    try:
        cells = [int(c) for c in args.cells.split(",")]
        if any(c < 1 for c in cells):
            raise ValueError
    except ValueError:
        _fail(f"--cells: expected positive integers separated by commas, got {args.cells!r}")
    if not args.wall_friction >= 0.0:
        _fail(f"--wall-friction: expected a number >= 0, got {args.wall_friction}")
    runs = [solve(args.velocity_m_s, c, args.end_us, args.wall_friction, keep_fields=True)
            for c in cells]
    if args.png is not None:
        write_png(runs[-1], args.png)
    for r in runs:
        del r["fields"]
    if args.json:
        print(json.dumps({"runs": runs}))
    else:
        for r in runs:
            print(f"{r['cells_radial']:3d} cells  Lf {r['final_length_mm']:.3f} mm  foot "
                  f"{r['foot_diameter_mm']:.3f} mm  balance {r['energy_balance_error_pct']:+.2f} %"
                  f"  {r['steps']} steps {r['wall_s']:.1f} s")


if __name__ == "__main__":
    main()
