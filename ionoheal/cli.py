"""The ``ionoheal`` command line: the parser, the dispatch and the error policy.

What the user gave wrong (:class:`material.fileio.InputError`: a file, a row, an option) ends
with one line ``ionoheal: error: ...`` on stderr and exit status 2; so does an operating
system error on a path (a folder that cannot be written). Anything else is a bug: it says so
in one line and keeps its traceback, exit status 1. IONOHEAL_DEBUG=1 shows the traceback of
input errors too. Units at this edge: MPa, °C, mm, mm/min, km/s, m/s, us.
"""

from __future__ import annotations

import argparse
import os
import sys

from ionoheal import commands
from material.fileio import InputError
from material.point import THERMAL_MODES

BUG_LINE = ("ionoheal: internal error: this is a bug, not bad input; please report it with "
            "the traceback below")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ionoheal", description="Johnson–Cook calibration, FE tensile and SPH impact "
        "simulation of the self-healing ionomer Surlyn 8940")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("params", help="print a parameter set as TOML with derived values")
    p.add_argument("name", help="preset name (table3, table7) or TOML file")
    p.set_defaults(func=commands.cmd_params)

    p = sub.add_parser("point", help="uniaxial material-point curve at constant true strain rate")
    p.add_argument("--params", default="table7")
    p.add_argument("--temperature-C", type=float, default=23.0)
    p.add_argument("--strain-rate", type=float, default=0.0076, help="true strain rate, 1/s")
    p.add_argument("--max-strain", type=float, default=1.0, help="true (log) strain")
    p.add_argument("--unload-to", type=float, default=None, help="unload to this strain")
    p.add_argument("--steps", type=int, default=1000)
    p.add_argument("--thermal", choices=THERMAL_MODES[:2], default="isothermal")
    p.add_argument("--extension", action="append", metavar="NAME[:coef=value,...]")
    p.add_argument("--out", default="curve.csv")
    p.add_argument("--png", default=None, help="also plot the curve to this PNG")
    p.set_defaults(func=commands.cmd_point)

    p = sub.add_parser("check", help="validate a tensile data directory and summarize it")
    p.add_argument("data")
    p.set_defaults(func=commands.cmd_check)

    p = sub.add_parser("synth", help="write a SYNTHETIC tensile dataset from a parameter set")
    p.add_argument("--params", default="table7")
    p.add_argument("--conditions", default="stage1",
                   help="a condition set (stage1, paper, diagnose) or a CSV file")
    p.add_argument("--thermal", choices=THERMAL_MODES[:2], default="isothermal",
                   help="thermal model of the synthetic test (FE: use adiabatic for the paper's)")
    p.add_argument("--noise", type=float, default=0.01, help="relative stress noise (0.01 = 1 %%)")
    p.add_argument("--noise-floor-mpa", type=float, default=0.0,
                   help="constant noise floor [MPa] beside the relative part (a load cell's)")
    p.add_argument("--noise-correlation", type=float, default=0.0,
                   help="lag-1 correlation of the noise from point to point (0: independent)")
    p.add_argument("--noise-process", choices=("ar1", "ma"), default="ar1",
                   help="correlated noise as AR(1) or as a moving average")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--points", type=int, default=200)
    p.add_argument("--max-strain", type=float, default=None)
    p.add_argument("--model", choices=("point", "fe"), default="point",
                   help="material point (true curves) or FE dog-bone (engineering curves)")
    p.add_argument("--mesh", choices=("coarse", "default", "fine"), default="default",
                   help="FE mesh, with --model fe")
    p.add_argument("--specimen", choices=("dogbone", "half_dogbone"), default="dogbone",
                   help="with --model fe: the dog-bone's symmetric part, or the whole "
                   "half-width mesh (the paper's model; the same curves, 2-4x slower)")
    p.add_argument("--workers", type=int, default=None,
                   help="with --model fe: Dask LocalCluster workers for the FE runs (default "
                   "one per core; 0: one after another in this process)")
    p.add_argument("--cache", default=None,
                   help="with --model fe: folder of finished FE runs (default "
                   "$XDG_CACHE_HOME/ionoheal/forward), reused by a rerun")
    p.add_argument("--record-temperature", action="store_true",
                   help="write the model temperature as the curves' temperature_C column")
    p.add_argument("--extension", action="append", metavar="NAME[:coef=value,...]")
    p.add_argument("--out", required=True)
    p.set_defaults(func=commands.cmd_synth)

    p = sub.add_parser("tensile", help="FE simulation of the half ASTM D1708 tensile test")
    p.add_argument("--params", default="table7")
    p.add_argument("--temperature-C", type=float, default=23.0)
    p.add_argument("--crosshead-mm-per-min", type=float, default=10.0)
    p.add_argument("--max-strain", type=float, default=2.0, help="engineering strain")
    p.add_argument("--thermal", choices=("adiabatic", "isothermal"), default="adiabatic")
    p.add_argument("--mesh", choices=("coarse", "default", "fine"), default="default")
    p.add_argument("--thickness-mm", type=float, default=2.0)
    p.add_argument("--quasi-static", action="store_true",
                   help="no inertia: fails where the neck snaps back (docs/fem_tensile.md)")
    p.add_argument("--fields-at", default=None,
                   help="engineering strains at which VTU fields are written (comma list; "
                   "default: those of 0.5, 1.0, 1.5, 2.0 up to --max-strain)")
    p.add_argument("--extension", action="append", metavar="NAME[:coef=value,...]")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--out", required=True)
    p.set_defaults(func=commands.cmd_tensile)

    p = sub.add_parser("calibrate", help="calibrate Johnson–Cook on a tensile dataset")
    p.add_argument("data", help="tensile data directory (data-format §1)")
    p.add_argument("--out", required=True)
    p.add_argument("--stage", choices=("1", "2", "joint"), default="1",
                   help="1: the paper's material-point fit (Table 3 analog); 2: the paper's "
                   "FE tuning sequence from --params (Table 7 analog, engineering curves); "
                   "joint: all Johnson–Cook values at once with the FE model in the loop")
    p.add_argument("--params", default="table3",
                   help="set giving the values not fitted (E(T), theta_melt, ...) and the "
                   "starting values")
    p.add_argument("--mesh", choices=("coarse", "default", "fine"), default="coarse",
                   help="FE mesh of --stage joint (coarse: 0.1 %% from fine at 150 %%)")
    p.add_argument("--max-strain", type=float, default=None,
                   help="--stage joint: fit every curve only up to this engineering strain "
                   "(0.8 keeps the 40 and 60 °C curves before the adiabatic neck's thermal "
                   "collapse; docs/calibration.md)")
    p.add_argument("--scheduler", default=None,
                   help="address of an existing Dask scheduler (default: a LocalCluster)")
    p.add_argument("--workers", type=int, default=None,
                   help="LocalCluster workers (default: one per core; 0: no Dask)")
    p.add_argument("--quiet", action="store_true", help="no progress")
    p.set_defaults(func=commands.cmd_calibrate)

    p = sub.add_parser("diagnose", help="what Johnson–Cook gets wrong in a tensile dataset, "
                       "which extension explains it, and the held-out gain")
    p.add_argument("data", help="tensile data directory (data-format §1): measure = true "
                   "(material-point baseline) or engineering (FE baseline)")
    p.add_argument("--out", required=True)
    p.add_argument("--params", default="table7",
                   help="set giving E(T), nu, theta_melt, eps0 and the starting values")
    p.add_argument("--folds", type=int, default=5,
                   help="cross-validation folds over test conditions (0: leave one out)")
    p.add_argument("--mesh", choices=("coarse", "default", "fine"), default="default",
                   help="FE mesh of the baseline for engineering curves")
    p.add_argument("--cache", default=None,
                   help="finished FE runs (default: OUT/forward-cache)")
    p.add_argument("--scheduler", default=None,
                   help="address of an existing Dask scheduler (default: a LocalCluster)")
    p.add_argument("--workers", type=int, default=None,
                   help="LocalCluster workers (default: one per core; 0: no Dask)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=commands.cmd_diagnose)

    p = sub.add_parser("impact", help="SPH simulation of an impact test (paper §2.5)")
    p.add_argument("--test", type=int, default=None, help="test number of Table 1")
    p.add_argument("--case", default=None, help="TOML case file")
    p.add_argument("--all", action="store_true",
                   help="every test of the table on Dask: DIR/testN, DIR/table6.md")
    p.add_argument("--model", default=None,
                   help="the plate's material: jc (Table 7, the default), extended (Table 7 "
                        "plus the transient network across the melt window, "
                        "table7_melt_network), or a preset or TOML path")
    # sph_impact.sweep.PROJECTILES, spelt out: the parser does not import the solver
    # (tests/integration/test_cli_impact.py checks the two agree)
    p.add_argument("--projectile", choices=("rigid", "deformable"), default=None,
                   help="the paper tests' sphere: rigid, held to the plate normal (the "
                        "paper's, the default), or deformable aluminium 2024-T351")
    p.add_argument("--workers", type=int, default=None,
                   help="with --all: LocalCluster workers (default: one per core; 0: no Dask)")
    p.add_argument("--scheduler", default=None,
                   help="with --all: address of an existing Dask scheduler")
    p.add_argument("--ensemble", type=int, default=None, metavar="K",
                   help="with --all: each test K times, the shot line moved against the "
                        "particle lattice (DIR/testN_mK; table6.md counts the verdicts)")
    p.add_argument("--explain", default=None, metavar="DIR",
                   help="why the finished run in DIR has an open or a closed hole "
                        "(DIR/explain.md)")
    p.add_argument("--tests-file", default=None,
                   help="impact test table (default: the paper's, "
                   "sph_impact/data/impact_tests.csv)")
    p.add_argument("--spacing-mm", type=float, default=None, help="particle spacing")
    p.add_argument("--end-us", type=float, default=None, help="simulated time, microseconds")
    p.add_argument("--resume", action="store_true", help="continue from DIR's checkpoint")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--out", default=None, help="the run's folder (not with --explain)")
    p.set_defaults(func=commands.cmd_impact)

    p = sub.add_parser("taylor", help="SPH copper Taylor bar on a rigid wall (validation)")
    p.add_argument("--velocity-m-s", type=float, required=True)
    p.add_argument("--spacing-mm", type=float, default=None)
    p.add_argument("--wall-friction", type=float, default=None,
                   help="Coulomb coefficient between bar and wall (default: "
                        "sph_impact.case.TAYLOR_WALL_FRICTION, 0.3; 0: frictionless)")
    p.add_argument("--diameter-mm", type=float, default=None,
                   help="bar diameter (default 7.62, validation.md §C)")
    p.add_argument("--length-mm", type=float, default=None,
                   help="bar length (default 25.4, validation.md §C)")
    p.add_argument("--temperature-K", type=float, default=None,
                   help="initial temperature (default 295)")
    p.add_argument("--end-us", type=float, default=None,
                   help="end time (default 80 us, scaled with the length beyond 25.4 mm)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--out", required=True)
    p.set_defaults(func=commands.cmd_taylor)

    p = sub.add_parser("paper", help="reproduce the paper from real computation: "
                       "calibration (Tables 3, 7), impacts (Tables 6, 8), Taylor bar, "
                       "diagnosis; OUT/report.html and OUT/report.md")
    p.add_argument("--out", required=True)
    p.add_argument("--quick", action="store_true",
                   help="coarse settings (ionoheal/data/paper/quick.toml): minutes, not hours")
    p.add_argument("--settings", default=None,
                   help="a settings TOML of the chain (default: ionoheal/data/paper/full.toml)")
    p.add_argument("--resume", action="store_true",
                   help="continue the run in OUT: finished steps are read back")
    p.add_argument("--workers", type=int, default=None,
                   help="LocalCluster workers (default: one per core; 0: no Dask)")
    p.add_argument("--scheduler", default=None,
                   help="address of an existing Dask scheduler (default: a LocalCluster)")
    p.add_argument("--quiet", action="store_true", help="no progress (OUT/paper.log keeps it)")
    p.set_defaults(func=commands.cmd_paper)

    p = sub.add_parser("demo", help="ionoheal paper --quick --resume into --out: the main "
                       "job on the bundled data")
    p.add_argument("--out", default="out/demo")
    p.add_argument("--workers", type=int, default=None,
                   help="LocalCluster workers (default: one per core; 0: no Dask)")
    p.add_argument("--quiet", action="store_true", help="no progress")
    p.set_defaults(func=commands.cmd_demo)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        status = args.func(args)
    except (InputError, OSError) as exc:
        if os.environ.get("IONOHEAL_DEBUG"):
            raise
        print(f"ionoheal: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("ionoheal: interrupted", file=sys.stderr)
        return 130
    except Exception:
        print(BUG_LINE, file=sys.stderr, flush=True)
        raise
    return status or 0


if __name__ == "__main__":
    sys.exit(main())
