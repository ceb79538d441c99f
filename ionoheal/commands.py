"""One function per ``ionoheal`` command: check what the user gave, call the library, say
what was written. Units at this edge: MPa, °C, mm, mm/min, km/s, m/s, us.

A command returns its exit status (None: 0). Bad input raises
:class:`material.fileio.InputError`, which the command line prints as one line.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from pathlib import Path

from material import params
from material.fileio import InputError, atomic_write_text
from material.point import curve_csv, strain_path, uniaxial_curve
from material.progress import progress_bar
from material.units import ABSOLUTE_ZERO_C, KELVIN

DEFAULT_FIELDS_AT = (0.5, 1.0, 1.5, 2.0)  # engineering strains of `tensile`'s VTU fields


def _check_temperature_C(option: str, value: float) -> None:
    if not value > ABSOLUTE_ZERO_C:
        raise InputError(f"{option}: expected above absolute zero ({ABSOLUTE_ZERO_C:g}), got "
                         f"{value:g}")


def _check_workers(args: argparse.Namespace) -> None:
    """Before any work: a bad --workers found only when the first FE run starts would cost
    the steps before it."""
    if args.workers is not None and args.workers < 0:
        raise InputError(f"--workers: expected an integer >= 0 (0: no Dask), got {args.workers}")


def _say(prefix: str, quiet: bool) -> Callable[[str], None] | None:
    return None if quiet else (
        lambda line: print(f"{prefix}: {line}", file=sys.stderr, flush=True))


def _user_cache() -> Path:
    """The lasting folder of finished FE runs: a run that is stopped or fails keeps them."""
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "ionoheal" / "forward"


def cmd_params(args: argparse.Namespace) -> None:
    sys.stdout.write(params.dumps(params.load(args.name)))


def cmd_point(args: argparse.Namespace) -> None:
    mat = params.load(args.params, args.extension or ())
    _check_temperature_C("--temperature-C", args.temperature_C)
    if args.steps < 1:
        raise InputError(f"--steps: expected an integer >= 1, got {args.steps}")
    if not args.max_strain > 0:
        raise InputError(f"--max-strain: expected a positive strain, got {args.max_strain:g}")
    if args.unload_to is not None and not 0 <= args.unload_to < args.max_strain:
        raise InputError(f"--unload-to: expected a strain in [0, --max-strain), got "
                         f"{args.unload_to:g}")
    if not args.strain_rate > 0:
        raise InputError(f"--strain-rate: expected a positive rate (1/s), got "
                         f"{args.strain_rate:g}")
    path = strain_path(args.max_strain, args.steps, args.unload_to)
    curve = uniaxial_curve(mat, args.temperature_C + KELVIN, args.strain_rate, path, args.thermal)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out, curve_csv(curve))
    if args.png:
        from calibration import figures  # noqa: PLC0415 - matplotlib only for a figure

        figures.point_curves({f"{mat.name}, {args.temperature_C:g} °C": curve}, Path(args.png))
    t_end = curve.temperature_K[-1] - KELVIN
    print(f"wrote {out} ({len(curve.strain)} points, max stress "
          f"{curve.stress_Pa.max() / 1e6:.3f} MPa, final T {t_end:.2f} °C)")


def cmd_check(args: argparse.Namespace) -> None:
    from calibration.data.tensile import read_tensile_dataset, summarize  # noqa: PLC0415

    print(summarize(read_tensile_dataset(args.data)))


def cmd_synth(args: argparse.Namespace) -> None:
    from calibration.data.conditions import read_conditions  # noqa: PLC0415
    from calibration.forward import ForwardRunner  # noqa: PLC0415
    from calibration.synth import write_synthetic  # noqa: PLC0415

    _check_workers(args)
    mat = params.load(args.params, args.extension or ())
    conditions = read_conditions(args.conditions)
    if args.max_strain is not None:
        conditions = tuple(c.with_max_strain(args.max_strain) for c in conditions)
    kwargs = {"n_points": args.points, "record_temperature": args.record_temperature,
              "model": args.model, "mesh": args.mesh, "specimen": args.specimen,
              "noise_floor_MPa": args.noise_floor_mpa,
              "noise_correlation": args.noise_correlation, "noise_process": args.noise_process}
    if args.model == "fe":
        cache = Path(args.cache) if args.cache else _user_cache()
        with ForwardRunner(cache, n_workers=args.workers) as runner:
            out = write_synthetic(Path(args.out), mat, conditions, args.thermal, args.noise,
                                  args.seed, runner=runner, **kwargs)
    else:
        out = write_synthetic(Path(args.out), mat, conditions, args.thermal, args.noise,
                              args.seed, **kwargs)
    print(f"wrote SYNTHETIC dataset {out} ({len(conditions)} curves)")


def _fields_at(args: argparse.Namespace) -> tuple[float, ...]:
    """The default list cut at the test's end; a list the user gives is checked."""
    if args.fields_at is None:
        return tuple(e for e in DEFAULT_FIELDS_AT if e <= args.max_strain)
    try:
        return tuple(float(s) for s in args.fields_at.split(",") if s)
    except ValueError:
        raise InputError(f"--fields-at: expected engineering strains separated by commas, "
                         f"got {args.fields_at!r}") from None


def cmd_tensile(args: argparse.Namespace) -> int:
    from fem_tensile import (  # noqa: PLC0415
        SolverOptions,
        TensileCondition,
        TensileOptions,
        check_request,
        run_tensile,
    )
    from fem_tensile.output import write_outputs  # noqa: PLC0415

    mat = params.load(args.params, args.extension or ())
    condition = TensileCondition(args.temperature_C, args.crosshead_mm_per_min,
                                 args.max_strain, args.thermal)
    options = TensileOptions(mesh=args.mesh, thickness_mm=args.thickness_mm,
                             fields_at_strain=_fields_at(args),
                             solver=SolverOptions(inertia=not args.quasi_static))
    check_request(condition, options)  # before the progress bar: an error stays one line
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with progress_bar(args.max_strain, "", "strain", bar_format="{l_bar}{bar}| {n:.3f}/"
                      "{total:.3f} [{elapsed}<{remaining}]", disable=args.quiet) as bar:
        def progress(strain: float) -> None:
            bar.update(strain - bar.n)

        result = run_tensile(mat, condition, options, progress)
    write_outputs(result, out, f"{mat.name}, {args.temperature_C:g} °C, "
                  f"{args.crosshead_mm_per_min:g} mm/min, {args.thermal}, {args.mesh}")
    print(f"wrote {out}/curve.csv, {out}/curve.png and {len(result.fields)} VTU fields "
          f"({result.steps} steps, {result.newton_iterations} Newton iterations, "
          f"{result.wall_s:.1f} s)")
    if not result.completed:
        print(f"ionoheal: error: {result.message}; the curve up to there is in {out}/curve.csv",
              file=sys.stderr)
        return 1
    return 0


def cmd_calibrate(args: argparse.Namespace) -> None:
    from calibration import workflows  # noqa: PLC0415
    from calibration.forward import ForwardRunner  # noqa: PLC0415

    _check_workers(args)
    if args.max_strain is not None and args.stage != "joint":
        raise InputError(f"--max-strain: applies to --stage joint only, got --stage {args.stage}")
    out = Path(args.out)
    if args.stage == "1":
        print(workflows.calibrate_stage1(args.data, out, args.params))
        print(f"wrote {out}/parameters.toml, table3.md, stage1.json, stage1_fits.png")
        return
    # the options and the dataset are checked before a Dask cluster starts
    workflows.check_max_strain(args.max_strain)
    workflows.engineering_dataset(args.data, args.stage)
    out.mkdir(parents=True, exist_ok=True)
    with ForwardRunner(out / "forward-cache", scheduler=args.scheduler,
                       n_workers=args.workers, progress=not args.quiet,
                       log_path=out / "log.jsonl") as runner:
        say = _say("calibrate", args.quiet)
        if args.stage == "joint":
            table = workflows.calibrate_joint(args.data, out, args.params, runner, args.mesh,
                                              args.max_strain, say)
        else:
            table = workflows.calibrate_stage2(args.data, out, args.params, runner, args.mesh,
                                               say)
    print(table)
    print(f"wrote {out}/parameters.toml, table7.md, "
          f"{'joint' if args.stage == 'joint' else 'stage2'}.json, fits.png, log.jsonl")


def cmd_diagnose(args: argparse.Namespace) -> None:
    from calibration.data.tensile import read_tensile_dataset  # noqa: PLC0415
    from calibration.diagnosis.report import write_diagnosis  # noqa: PLC0415
    from calibration.diagnosis.select import Diagnoser  # noqa: PLC0415

    _check_workers(args)
    if args.folds < 0 or args.folds == 1:
        raise InputError(f"--folds: expected 0 (leave one condition out) or at least 2, got "
                         f"{args.folds}")
    dataset = read_tensile_dataset(args.data)
    base = params.load(args.params)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    progress = _say("diagnose", args.quiet)
    if all(c.measure == "engineering" for c in dataset.curves):
        from calibration.diagnosis.fe_baseline import FEBaseline  # noqa: PLC0415
        from calibration.fe_fit import FEFitOptions  # noqa: PLC0415
        from calibration.forward import ForwardRunner  # noqa: PLC0415

        cache = Path(args.cache) if args.cache else out / "forward-cache"
        with ForwardRunner(cache, scheduler=args.scheduler, n_workers=args.workers,
                           progress=not args.quiet, log_path=out / "forward-log.jsonl"
                           ) as runner:
            fe = FEBaseline(runner, FEFitOptions(mesh=args.mesh))
            diagnosis = Diagnoser(dataset, base, args.folds, progress, fe=fe).run()
    else:
        diagnosis = Diagnoser(dataset, base, args.folds, progress).run()
    write_diagnosis(diagnosis, out, dataset.comment)
    print(f"baseline johnson_cook: held-out RMSE {diagnosis.baseline.heldout_rmse_MPa:.4f} MPa")
    for f in diagnosis.findings or ():
        print(f"finding {f.effect} (covariate {f.covariate}): gain {f.gain:.2f}")
    if not diagnosis.findings:
        print("no finding: Johnson–Cook describes the data to within their noise")
    print(f"wrote {out}/diagnosis.json, report.md, log.jsonl and "
          f"{len(diagnosis.findings)} figure(s)")


RESULT_KEYS = ("v_in_km_s", "v_out_km_s", "perforated", "hole_diameter_entry_mm",
               "hole_diameter_exit_mm", "exit_melt_zone_diameter_mm", "max_temperature_K",
               "healed", "closure_time_us", "throat_radius_final_mm", "plate_mass_lost_mg",
               "stop", "end_time_us", "final_length_mm", "foot_diameter_mm")


def _print_run(result: dict, out: Path) -> None:
    for key in RESULT_KEYS:
        if key in result:
            print(f"{key:28s} {result[key]}")
    if "energy" in result:
        print(f"{'energy balance error [%]':28s} {result['energy'].get('balance_error_percent')}")
    files = "result.json, history.csv" + (" and closure.csv" if "stop" in result else "")
    print(f"wrote {files} in {out}")


def _run_sph(case, out: Path, progress: bool, resume: bool) -> int:
    """Run an SPH case; a fault ends with one line and status 1, the checkpoint kept."""
    import sph_impact  # noqa: PLC0415 - Numba kernels load only when needed

    try:
        result = sph_impact.run_case(case, out, progress=progress, resume=resume)
    except sph_impact.SimulationFaultError as exc:
        print(f"ionoheal: error: {exc} (checkpoint kept in {out})", file=sys.stderr)
        return 1
    _print_run(result, out)
    return 0


def cmd_impact(args: argparse.Namespace) -> int:
    import sph_impact  # noqa: PLC0415 - Numba kernels load only when needed
    from sph_impact.paper_tests import PAPER_IMPACT_TESTS, read_impact_tests  # noqa: PLC0415

    if args.explain is not None:
        if args.test is not None or args.case is not None or args.all or args.out is not None:
            raise InputError("impact: --explain DIR reads a finished run: no --test, --case, "
                             "--all or --out with it")
        return _impact_explain(Path(args.explain))
    if sum((args.test is not None, args.case is not None, args.all)) != 1:
        raise InputError("impact: expected exactly one of --test N, --case FILE or --all")
    if args.out is None:
        raise InputError("impact: --out DIR: expected the folder for the run's files")
    if args.model is not None and args.case is not None:
        raise InputError("impact: --model sets the paper tests' plate; a case file names its "
                         "own materials")
    if args.projectile is not None and args.case is not None:
        raise InputError("impact: --projectile sets the paper tests' sphere; a case file "
                         "names its own bodies")
    projectile = args.projectile or "rigid"
    if (args.workers is not None or args.scheduler is not None) and not args.all:
        raise InputError("impact: --workers and --scheduler go with --all")
    if args.ensemble is not None and not args.all:
        raise InputError("impact: --ensemble K goes with --all")
    if args.ensemble is not None and args.ensemble < 1:
        raise InputError(f"--ensemble: expected an integer >= 1, got {args.ensemble}")
    from sph_impact.sweep import plate_material  # noqa: PLC0415

    model = plate_material(args.model or "jc")
    if args.all:
        return _impact_sweep(args, model, projectile)
    if args.case is not None:
        case = sph_impact.load_case(args.case)
    else:
        tests = {t.test: t for t in read_impact_tests(args.tests_file or PAPER_IMPACT_TESTS)}
        if args.test not in tests:
            raise InputError(f"--test {args.test}: expected one of {sorted(tests)}")
        t = tests[args.test]
        # the spacing goes in here, not as an override: the sphere's start gap follows it
        case = sph_impact.paper_test_case(t.velocity_km_s, t.thickness_mm,
                                          t.projectile_diameter_mm, spacing_mm=args.spacing_mm,
                                          end_us=args.end_us, material=model,
                                          rigid_projectile=projectile == "rigid",
                                          name=f"test{t.test}")
    case = case.with_overrides(spacing_mm=args.spacing_mm, end_us=args.end_us)
    return _run_sph(case, Path(args.out), not args.quiet, args.resume)


def _impact_explain(run_dir: Path) -> int:
    from sph_impact import explain  # noqa: PLC0415

    text = explain.markdown(explain.explain(run_dir), run_dir)
    atomic_write_text(run_dir / "explain.md", text)
    print(text, end="")
    print(f"wrote {run_dir / 'explain.md'}")
    return 0


def _impact_sweep(args: argparse.Namespace, model: str, projectile: str) -> int:
    """Every test of the table on Dask through the forward runner (each run resumable from
    its checkpoint, each finished one cached), then DIR/table6.md and the figure."""
    from calibration.forward import ForwardError, ForwardRunner  # noqa: PLC0415
    from ionoheal.runs import impact_ensemble  # noqa: PLC0415
    from sph_impact import sweep  # noqa: PLC0415
    from sph_impact.case import resolve_material  # noqa: PLC0415
    from sph_impact.paper_tests import PAPER_IMPACT_TESTS, read_impact_tests  # noqa: PLC0415

    table = args.tests_file or PAPER_IMPACT_TESTS
    tests = read_impact_tests(table)
    resolve_material(model, None, "--model", "model")  # a bad name fails here, not on a worker
    spacing = sweep.SWEEP_SPACING_MM if args.spacing_mm is None else args.spacing_mm
    if not spacing > 0:
        raise InputError(f"--spacing-mm: expected > 0, got {spacing}")
    out = Path(args.out).resolve()
    try:
        with ForwardRunner(out / "cache", scheduler=args.scheduler, n_workers=args.workers,
                           progress=not args.quiet, log_path=out / "sweep.log") as runner:
            runs = impact_ensemble(runner, out, tests, spacing, model, args.end_us,
                                   args.tests_file, projectile, args.ensemble or 1)
    except ForwardError as exc:  # a fault in a run: the others are kept, a rerun resumes
        print(f"ionoheal: error: {exc}", file=sys.stderr)
        return 1
    tests_name = args.tests_file or "the paper (sph_impact/data/impact_tests.csv)"
    source = (f"SPH, {model}, {projectile} projectile, spacing {spacing:g} mm, tests of "
              f"{tests_name}")
    results = {test: members[0] for test, members in runs.items()}
    files = sweep.write_sweep(out, tests, results, source, runs)
    print((out / "table6.md").read_text())
    print("wrote " + ", ".join(str(f) for f in files))
    return 0


def cmd_taylor(args: argparse.Namespace) -> int:
    import sph_impact  # noqa: PLC0415

    friction = {} if args.wall_friction is None else {"friction": args.wall_friction}
    bar = {k: v for k, v in (("diameter_mm", args.diameter_mm), ("length_mm", args.length_mm),
                             ("temperature_K", args.temperature_K)) if v is not None}
    case = sph_impact.taylor_case(args.velocity_m_s, args.spacing_mm, args.end_us, **friction,
                                  **bar)
    return _run_sph(case, Path(args.out), not args.quiet, False)


def _paper(out: Path, settings_path: Path, args: argparse.Namespace, resume: bool,
           command: str) -> int:
    from ionoheal.paper import load_settings, run_paper  # noqa: PLC0415

    _check_workers(args)
    settings = load_settings(settings_path)
    status = run_paper(out, settings, workers=args.workers,
                       scheduler=getattr(args, "scheduler", None), resume=resume,
                       quiet=args.quiet, command=command)
    print(f"wrote {out.resolve() / 'report.html'} and report.md"
          + ("" if status == 0 else f" (incomplete, exit status {status}: the same "
             "command with --resume continues)"))
    return status


def cmd_paper(args: argparse.Namespace) -> int:
    from ionoheal.paper import SETTINGS_DIR  # noqa: PLC0415

    if args.quick and args.settings:
        raise InputError("paper: --quick and --settings: expected one of them")
    settings = (Path(args.settings) if args.settings else
                SETTINGS_DIR / ("quick.toml" if args.quick else "full.toml"))
    command = "ionoheal paper" + (" --quick" if args.quick else "") + (
        f" --settings {args.settings}" if args.settings else "") + f" --out {args.out}"
    return _paper(Path(args.out), settings, args, args.resume, command)


def cmd_demo(args: argparse.Namespace) -> int:
    from ionoheal.paper import SETTINGS_DIR  # noqa: PLC0415

    return _paper(Path(args.out), SETTINGS_DIR / "quick.toml", args, True,
                  f"ionoheal paper --quick --resume --out {args.out}")
