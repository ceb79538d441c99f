"""``ionoheal paper``: the paper's chain, every number computed by the run, into one folder
with a report (OUT/report.html, OUT/report.md).

The steps, in order; each writes OUT/<step>/ and its record OUT/<step>/step.json, from which
the report is made (ionoheal/report.py):

- ``material``: the Table 7 set and its material-point curves (23, 40, 60 °C at 10 mm/min;
  23 °C at 500 mm/s, adiabatic).
- ``stage1``: Table 3, stage 1 (the paper's §2.4 point fit) on SYNTHETIC true curves made
  from Table 3 (the paper's own curves are not published).
- ``stage2``: Table 7, the paper's FE tuning sequence on the bundled reference dataset
  (SYNTHETIC engineering curves from Table 7) from the stage-1 values.
- ``impact``: Tables 6 and 8, the impact tests with the baseline model (Table 7, rigid
  sphere), each run past perforation to its stop rule (docs/healing.md).
- ``taylor``: the SPH copper Taylor bar against the axisymmetric FE answer of the same model
  and Johnson & Cook's tests, and the FE against the 47 published tests.
- ``diagnose``: the diagnosis of the reference dataset with the FE baseline.

The settings of each step come from a TOML file (``--quick``: ionoheal/data/paper/quick.toml;
default: full.toml; ``--settings FILE``). A step's key is the hash of its settings, the keys
of the steps it builds on and the code's hash (CODE_HASH): with
``--resume`` a step whose record holds the same key is read back, not rerun. Below the steps,
every FE and SPH run is cached in OUT/cache and an SPH run resumes from its checkpoint, so a
stopped step loses only the runs in flight.

Exit status: 0 all steps done; 1 a run failed (the steps before it and the report of what
was done are kept); 2 bad input; 130 interrupted.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import subprocess
import sys
import time
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import UnionType
from typing import Any, Union, get_args, get_origin, get_type_hints

import numpy as np

from material import params
from material.fileio import InputError, atomic_write_text
from material.numba_cache import KERNEL_PACKAGES, source_hash
from material.point import curve_csv, strain_path, uniaxial_curve
from material.units import KELVIN

SETTINGS_DIR = Path(__file__).resolve().parent / "data" / "paper"
REFERENCE_DATA = Path(__file__).resolve().parent / "data" / "reference"
PAPER_TITLE = ("Self-healing system for hypervelocity impact protection, repair and debris "
               "mitigation")
MATERIAL = "DuPont Surlyn 8940"
IMPACT_TESTS_SOURCE = ("Grande et al., J. Appl. Polym. Sci. 130 (2013) 1949–1958 (the "
                       "paper's ref. [4])")
RECORD = "step.json"
MANIFEST = "paper.json"
LOG = "paper.log"
# (temperature °C, true strain rate 1/s, label): 10 mm/min at three temperatures, 500 mm/s
POINT_CONDITIONS = ((23.0, 0.0076, "23 °C, 10 mm/min"), (40.0, 0.0076, "40 °C, 10 mm/min"),
                    (60.0, 0.0076, "60 °C, 10 mm/min"), (23.0, 22.7, "23 °C, 500 mm/s"))
ADIABATIC_ABOVE_PER_S = 1.0  # the fast curve heats by its own plastic work
POINT_STRAINS = (0.1, 0.5, 1.0)  # where the material section reads each curve
JOHNSON_COOK_SERIES = "johnson_cook_1983"  # the Taylor tests of validation.md §C
# The code a step's result depends on: the kernels, the calibration and this app (its
# records' format). Comments and docstrings are not in it (material/numba_cache.py).
CODE_HASH = source_hash(packages=(*KERNEL_PACKAGES, "calibration", "ionoheal"))


# ------------------------------------------------------------------------------ settings


@dataclass(frozen=True)
class Stage1Settings:
    points: int = 1000  # per SYNTHETIC true curve
    noise: float = 0.01  # relative
    seed: int = 0


@dataclass(frozen=True)
class Stage2Settings:
    data: str | None = None  # engineering curves; None: the bundled reference dataset
    curves: tuple[str, ...] = ()  # the curve ids to use; (): all
    mesh: str = "coarse"
    max_strain: float | None = None  # engineering; None: whole curves
    fe_iterations: int = 8  # the most FE iterations of each step of the tuning sequence


@dataclass(frozen=True)
class ImpactSettings:
    spacing_mm: float = 0.4
    end_us: float | None = None  # None: the stop rule's own limit (300 us)
    tests: tuple[int, ...] = (1, 2, 3, 4, 5, 6)
    extended: bool = False  # the same tests with the extended model too (sweep.PLATE_MODELS)


@dataclass(frozen=True)
class TaylorSettings:
    spacing_mm: float | None = None  # SPH; None: D / 16
    fe_cells: int = 4  # across the radius
    published: bool = True  # the FE over all 47 published tests


@dataclass(frozen=True)
class DiagnoseSettings:
    data: str | None = None  # None: the bundled reference dataset
    curves: tuple[str, ...] = ()  # the curve ids to use; (): all
    mesh: str = "coarse"
    folds: int = 5
    fe_iterations: int = 8
    max_strain: float | None = None  # engineering; None: whole curves


@dataclass(frozen=True)
class PaperSettings:
    name: str
    stage1: Stage1Settings
    stage2: Stage2Settings
    impact: ImpactSettings
    taylor: TaylorSettings
    diagnose: DiagnoseSettings


SECTIONS = {"stage1": Stage1Settings, "stage2": Stage2Settings, "impact": ImpactSettings,
            "taylor": TaylorSettings, "diagnose": DiagnoseSettings}
MESHES = ("coarse", "default", "fine")


def _value(path: str, key: str, hint: Any, value: Any) -> Any:
    """``value`` as the field's type, or InputError naming the file and the key."""
    optional = get_origin(hint) in (Union, UnionType) and type(None) in get_args(hint)
    want = next(k for k in get_args(hint) if k is not type(None)) if optional else hint
    if optional and value == "none":
        return None
    if want is bool and isinstance(value, bool):
        return value
    elif want is int and isinstance(value, int) and not isinstance(value, bool):
        return value
    elif want is float and isinstance(value, int | float) and not isinstance(value, bool):
        return float(value)
    elif want is str and isinstance(value, str):
        return value
    elif get_origin(want) is tuple and isinstance(value, list) and all(
            type(v) is get_args(want)[0] for v in value):
        return tuple(value)
    shown = (f"a list of {get_args(want)[0].__name__}" if get_origin(want) is tuple
             else getattr(want, "__name__", str(want)))
    if optional:
        shown += " or 'none'"
    raise InputError(f"key {key!r}: expected {shown}, got {value!r}", file=path)


def load_settings(path: str | Path) -> PaperSettings:
    """The chain's settings from a TOML file: a section per step, each key optional (the
    dataclass default), unknown sections and keys refused."""
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError(f"expected a readable settings file, got {exc.strerror or exc}",
                         file=str(path)) from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"expected TOML, got {exc}", file=str(path)) from None
    unknown = sorted(set(doc) - set(SECTIONS) - {"name"})
    if unknown:
        raise InputError(f"unknown section(s) {', '.join(unknown)}: expected "
                         f"{', '.join(SECTIONS)}", file=str(path))
    sections = {}
    for section, cls in SECTIONS.items():
        given = doc.get(section, {})
        hints = get_type_hints(cls)
        extra = sorted(set(given) - set(hints))
        if extra:
            raise InputError(f"[{section}]: unknown key(s) {', '.join(extra)}: expected "
                             f"{', '.join(hints)}", file=str(path))
        sections[section] = cls(**{k: _value(str(path), f"{section}.{k}", hints[k], v)
                                   for k, v in given.items()})
    for section in ("stage2", "diagnose"):  # a dataset named relative to the settings file
        data = sections[section].data
        if data is not None:
            sections[section] = dataclasses.replace(
                sections[section], data=str((path.parent / data).resolve()))
    settings = PaperSettings(name=str(doc.get("name", path.stem)), **sections)
    _check(settings, str(path))
    return settings


def _check(s: PaperSettings, path: str) -> None:
    """What the steps would refuse only after the ones before them had run."""
    for key, mesh in (("stage2.mesh", s.stage2.mesh), ("diagnose.mesh", s.diagnose.mesh)):
        if mesh not in MESHES:
            raise InputError(f"key {key!r}: expected one of {', '.join(MESHES)}, got {mesh!r}",
                             file=path)
    positive = {"stage1.points": s.stage1.points, "impact.spacing_mm": s.impact.spacing_mm,
                "taylor.fe_cells": s.taylor.fe_cells,
                "stage2.fe_iterations": s.stage2.fe_iterations}
    for key, value in positive.items():
        if not value > 0:
            raise InputError(f"key {key!r}: expected > 0, got {value}", file=path)
    if s.diagnose.fe_iterations < 0:
        raise InputError(f"key 'diagnose.fe_iterations': expected >= 0, got "
                         f"{s.diagnose.fe_iterations}", file=path)
    for key, value in (("impact.end_us", s.impact.end_us),
                       ("taylor.spacing_mm", s.taylor.spacing_mm),
                       ("stage2.max_strain", s.stage2.max_strain),
                       ("diagnose.max_strain", s.diagnose.max_strain)):
        if value is not None and not value > 0:
            raise InputError(f"key {key!r}: expected > 0 or none, got {value}", file=path)
    if s.diagnose.folds < 0 or s.diagnose.folds == 1:
        raise InputError(f"key 'diagnose.folds': expected 0 (leave one out) or >= 2, got "
                         f"{s.diagnose.folds}", file=path)
    if not s.impact.tests:
        raise InputError("key 'impact.tests': expected at least one test number", file=path)
    from sph_impact.paper_tests import PAPER_IMPACT_TESTS, read_impact_tests  # noqa: PLC0415

    known = {t.test for t in read_impact_tests(PAPER_IMPACT_TESTS)}
    unknown = sorted(set(s.impact.tests) - known)
    if unknown:
        raise InputError(f"key 'impact.tests': {unknown}: expected tests of {sorted(known)}",
                         file=path)
    if not 0 <= s.stage1.noise < 1:
        raise InputError(f"key 'stage1.noise': expected a fraction in [0, 1), got "
                         f"{s.stage1.noise}", file=path)


# ---------------------------------------------------------------------------- the steps


@dataclass
class Context:
    out: Path
    settings: PaperSettings
    runner: Any  # calibration.forward.ForwardRunner
    say: Callable[[str], None]
    records: dict[str, dict] = dataclasses.field(default_factory=dict)

    def folder(self, step: str) -> Path:
        path = self.out / step
        path.mkdir(parents=True, exist_ok=True)
        return path


def _rel(ctx: Context, path: Path) -> str:
    return path.relative_to(ctx.out).as_posix()


def step_material(ctx: Context) -> dict:
    from calibration import figures  # noqa: PLC0415
    from calibration.tables import material_values  # noqa: PLC0415

    out = ctx.folder("material")
    mat = params.load("table7")
    curves, rows = {}, []
    for temp_C, rate, label in POINT_CONDITIONS:
        thermal = "adiabatic" if rate > ADIABATIC_ABOVE_PER_S else "isothermal"
        curve = uniaxial_curve(mat, temp_C + KELVIN, rate, strain_path(1.0, 1000), thermal)
        curves[label] = curve
        name = f"point_{temp_C:g}C_{rate:g}per_s.csv"
        atomic_write_text(out / name, curve_csv(curve))
        rows.append({"label": label, "temperature_C": temp_C, "strain_rate_per_s": rate,
                     "thermal": thermal, "file": _rel(ctx, out / name),
                     "stress_MPa": [float(np.interp(e, curve.strain, curve.stress_Pa)) / 1e6
                                    for e in POINT_STRAINS],
                     "final_temperature_C": float(curve.temperature_K[-1] - KELVIN)})
    figures.point_curves(curves, out / "point_curves.png")
    return {"set": mat.name, "values": material_values(mat), "strains": list(POINT_STRAINS),
            "curves": rows, "figures": [_rel(ctx, out / "point_curves.png")]}


def step_stage1(ctx: Context) -> dict:
    from calibration import workflows  # noqa: PLC0415
    from calibration.data.conditions import read_conditions  # noqa: PLC0415
    from calibration.synth import write_synthetic  # noqa: PLC0415
    from calibration.tables import TABLE3_KEYS, comparison_rows, material_values  # noqa: PLC0415

    s = ctx.settings.stage1
    out = ctx.folder("stage1")
    data = write_synthetic(out / "synthetic_table3", params.load("table3"),
                           read_conditions("stage1"), "isothermal", s.noise, s.seed,
                           n_points=s.points, steps_per_point=1)
    ctx.say(f"stage1: fitting {data} (SYNTHETIC, from Table 3)")
    workflows.calibrate_stage1(data, out, "table3")
    fit = json.loads((out / "stage1.json").read_text())
    return {"data": _rel(ctx, data), "synthetic": True, "noise_pct": 100.0 * s.noise,
            "seed": s.seed,
            "points": s.points, "rows": comparison_rows(
                TABLE3_KEYS, fit["values"], material_values(params.load("table3"))),
            "rmse_MPa": fit["rmse_MPa"], "parameters": _rel(ctx, out / "parameters.toml"),
            "figures": [_rel(ctx, out / "stage1_fits.png")]}


def step_stage2(ctx: Context) -> dict:
    from calibration import workflows  # noqa: PLC0415
    from calibration.tables import TABLE7_KEYS, comparison_rows, material_values  # noqa: PLC0415

    s = ctx.settings.stage2
    out = ctx.folder("stage2")
    start = ctx.out / ctx.records["stage1"]["parameters"]
    data = s.data or REFERENCE_DATA
    workflows.calibrate_stage2(data, out, str(start), ctx.runner, s.mesh,
                               lambda line: ctx.say(f"stage2: {line}"), s.max_strain,
                               s.curves, s.fe_iterations)
    fit = json.loads((out / "stage2.json").read_text())
    found = material_values(params.load(str(out / "parameters.toml")))
    steps = [{"name": st["step"], "converged": st["converged"]} for st in fit["steps"]]
    return {"data": _data_name(data), "provenance": fit["provenance"], "mesh": s.mesh,
            "max_strain": s.max_strain, "curves": len(fit["curves"]),
            "fe_iterations": s.fe_iterations, "fe_runs": fit["fe_runs"], "steps": steps,
            "rows": comparison_rows(TABLE7_KEYS, found, material_values(params.load("table7"))),
            "parameters": _rel(ctx, out / "parameters.toml"),
            "figures": [_rel(ctx, out / "fits.png")]}


def _data_name(data: str | Path) -> str:
    """The bundled dataset by its place in the package, any other by its path."""
    return ("ionoheal/data/reference (bundled)" if Path(data) == REFERENCE_DATA
            else str(data))


def _pct(ours: float | None, theirs: float | None) -> float | None:
    if ours is None or not theirs:
        return None
    return 100.0 * (ours - theirs) / abs(theirs)


def step_impact(ctx: Context) -> dict:
    from ionoheal.runs import impact_sweep  # noqa: PLC0415
    from sph_impact import sweep  # noqa: PLC0415
    from sph_impact.paper_tests import (  # noqa: PLC0415
        PAPER_IMPACT_TESTS,
        read_impact_tests,
        read_paper_sph_results,
    )

    s = ctx.settings.impact
    out = ctx.folder("impact")
    table = {t.test: t for t in read_impact_tests(PAPER_IMPACT_TESTS)}
    tests = [table[n] for n in s.tests]  # the numbers are checked with the settings
    ctx.say(f"impact: tests {', '.join(str(n) for n in s.tests)} at {s.spacing_mm:g} mm")
    results = impact_sweep(ctx.runner, out, tests, s.spacing_mm, "table7", s.end_us, None)
    source = f"SPH, table7, spacing {s.spacing_mm:g} mm"
    sweep.write_sweep(out, tests, results, source)
    rows = _impact_rows(tests, results)
    extended = None
    if s.extended:
        model = sweep.plate_material("extended")
        ctx.say(f"impact: the same tests with the extended model ({model})")
        ext_out = out / "extended"
        ext_out.mkdir(exist_ok=True)
        ext = impact_sweep(ctx.runner, ext_out, tests, s.spacing_mm, model, s.end_us, None)
        sweep.write_sweep(ext_out, tests, ext, f"SPH, {model}, spacing {s.spacing_mm:g} mm")
        ext_rows = _impact_rows(tests, ext)
        extended = {"model": model, "rows": ext_rows, "matched": sum(r["match"]
                                                                     for r in ext_rows),
                    "count": len(ext_rows), "figures": [_rel(ctx, ext_out / "open_area.png")]}
    paper8 = []
    for p in read_paper_sph_results():
        if p.test in results:
            r = results[p.test]
            paper8.append({"test": p.test, "v_out_paper_km_s": p.v_out_km_s,
                           "v_out_km_s": r["v_out_km_s"],
                           "difference_pct": _pct(r["v_out_km_s"], p.v_out_km_s),
                           "healing_paper": p.healing, "healed_simulated": bool(r["healed"]),
                           "closure_time_us": r.get("closure_time_us"),
                           "end_time_us": r["end_time_us"]})
    sections = [_last_section(ctx, sweep.run_directory(out, n)) for n in s.tests]
    return {"model": "table7", "spacing_mm": s.spacing_mm, "end_us": s.end_us,
            "projectile_diameter_mm": tests[0].projectile_diameter_mm,
            "tests_source": IMPACT_TESTS_SOURCE, "rows": rows,
            "matched": sum(r["match"] for r in rows), "count": len(rows), "table8": paper8,
            "figures": [_rel(ctx, out / "open_area.png")],
            "sections": [x for x in sections if x is not None], "extended": extended}


def _impact_rows(tests: list, results: dict[int, dict]) -> list[dict]:
    """Table 6's rows: each test's measured outcome and melt zone beside the run's."""
    from sph_impact import sweep  # noqa: PLC0415

    rows = []
    for t in tests:
        r = results[t.test]
        measured_zone = sweep.measured_melt_zone(t)
        rows.append({
            "test": t.test, "velocity_km_s": t.velocity_km_s, "thickness_mm": t.thickness_mm,
            "healed_measured": t.healed, "healed_simulated": bool(r["healed"]),
            "perforated": bool(r["perforated"]), "match": sweep.matches_table6(t, r),
            "closure_time_us": r.get("closure_time_us"),
            "stop": r.get("stop"), "end_time_us": r["end_time_us"],
            "melt_zone_measured_mm": measured_zone,
            "melt_zone_simulated_mm": r[sweep.MELT_ZONE_KEY],
            "melt_zone_difference_pct": _pct(r[sweep.MELT_ZONE_KEY], measured_zone),
            "v_out_km_s": r["v_out_km_s"], "particles": r["particles"],
            "energy_balance_pct": r["energy"]["balance_error_percent"],
            "plate_mass_lost_mg": r.get("plate_mass_lost_mg")})
    return rows


def _last_section(ctx: Context, run_dir: Path) -> dict | None:
    frames = sorted(run_dir.glob("section_*.png"))
    if not frames:
        return None
    return {"test": int(run_dir.name.removeprefix("test")), "figure": _rel(ctx, frames[-1])}


def step_taylor(ctx: Context) -> dict:
    from ionoheal.runs import taylor_fe, taylor_sph  # noqa: PLC0415
    from sph_impact.axisym_fe import TAYLOR_WALL_FRICTION  # noqa: PLC0415
    from sph_impact.taylor_tests import (  # noqa: PLC0415
        PUBLISHED_TAYLOR_TESTS,
        published_png,
        read_taylor_tests,
        summary,
    )

    s = ctx.settings.taylor
    out = ctx.folder("taylor")
    published = read_taylor_tests(PUBLISHED_TAYLOR_TESTS)
    jc = [t for t in published if t["source"] == JOHNSON_COOK_SERIES]
    speeds = ", ".join(f"{t['velocity_m_s']:g}" for t in jc)
    ctx.say(f"taylor: SPH bars at {speeds} m/s")
    sph = taylor_sph(ctx.runner, out, [t["velocity_m_s"] for t in jc], s.spacing_mm)
    fe_tests = published if s.published else jc
    ctx.say(f"taylor: axisymmetric FE of {len(fe_tests)} published tests")
    fe = taylor_fe(ctx.runner, fe_tests, s.fe_cells, TAYLOR_WALL_FRICTION)
    fe_by = {(r["source"], r["velocity_m_s"], r["length_mm"]): r for r in fe}
    rows = []
    for t, bar in zip(jc, sph, strict=True):
        f = fe_by[(t["source"], t["velocity_m_s"], t["length_mm"])]
        rows.append({"velocity_m_s": t["velocity_m_s"], "experiment_mm": t["final_length_mm"],
                     "fe_mm": f["model_final_length_mm"], "sph_mm": bar["final_length_mm"],
                     "sph_spacing_mm": bar["spacing_mm"],
                     "sph_vs_fe_pct": _pct(bar["final_length_mm"], f["model_final_length_mm"]),
                     "fe_vs_experiment_pct": f["difference_pct"],
                     "sph_vs_experiment_pct": _pct(bar["final_length_mm"],
                                                   t["final_length_mm"]),
                     "sph_energy_balance_pct": bar["energy"]["balance_error_percent"]})
    figures = []
    if s.published:
        published_png(fe, out / "published.png", s.fe_cells, TAYLOR_WALL_FRICTION)
        figures.append(_rel(ctx, out / "published.png"))
    return {"fe_cells": s.fe_cells, "friction": TAYLOR_WALL_FRICTION, "rows": rows,
            "series_name": JOHNSON_COOK_SERIES, "diameter_mm": jc[0]["diameter_mm"],
            "length_mm": jc[0]["length_mm"],
            "series": [{"source": k, **v} for k, v in summary(fe).items()]
            if s.published else [], "figures": figures}


def step_diagnose(ctx: Context) -> dict:
    from calibration import workflows  # noqa: PLC0415
    from calibration.data.tensile import read_tensile_dataset  # noqa: PLC0415
    from calibration.diagnosis.fe_baseline import FEBaseline  # noqa: PLC0415
    from calibration.diagnosis.report import write_diagnosis  # noqa: PLC0415
    from calibration.diagnosis.select import Diagnoser  # noqa: PLC0415
    from calibration.fe_fit import FEFitOptions  # noqa: PLC0415

    s = ctx.settings.diagnose
    out = ctx.folder("diagnose")
    data = s.data or REFERENCE_DATA
    dataset = workflows.cut_at_strain(
        workflows.select_curves(read_tensile_dataset(data), s.curves), s.max_strain)
    fe = FEBaseline(ctx.runner, FEFitOptions(mesh=s.mesh, max_iterations=s.fe_iterations))
    diagnosis = Diagnoser(dataset, params.load("table7"), s.folds,
                          lambda line: ctx.say(f"diagnose: {line}"), fe=fe).run()
    written = write_diagnosis(diagnosis, out, dataset.comment)
    summary = json.loads((out / "diagnosis.json").read_text())
    findings = [{"effect": f["effect"], "covariate": f["covariate"], "gain": f["gain"],
                 "p_value": f["p_value"], "explanation": f["explanation"]}
                for f in summary["findings"]]
    return {"data": _data_name(data), "provenance": summary["provenance"], "mesh": s.mesh,
            "max_strain": s.max_strain, "curves": len(dataset.curves),
            "baseline_rmse_MPa": summary["baseline"]["rmse_MPa"],
            "baseline_heldout_rmse_MPa": summary["baseline"]["heldout_rmse_MPa"],
            "noise": summary["noise"], "findings": findings,
            "fe_rmse_MPa": (summary["method"].get("fe_baseline") or {}).get("fe_rmse_MPa"),
            "figures": [_rel(ctx, p) for p in written if p.suffix == ".png"],
            "report": _rel(ctx, out / "report.md")}


# (name, function, the steps it builds on, its settings section)
STEPS: tuple[tuple[str, Callable[[Context], dict], tuple[str, ...], str | None], ...] = (
    ("material", step_material, (), None),
    ("stage1", step_stage1, (), "stage1"),
    ("stage2", step_stage2, ("stage1",), "stage2"),
    ("impact", step_impact, (), "impact"),
    ("taylor", step_taylor, (), "taylor"),
    ("diagnose", step_diagnose, (), "diagnose"),
)


# The steps that run the SPH solver, whose kernels sph_impact.warmup compiles beforehand.
SPH_STEPS = ("impact", "taylor")


def _start_warmup() -> subprocess.Popen:
    """``python -m sph_impact.warmup`` in the background, its output discarded: a failure
    there costs only the time it would have saved, and the step that then compiles the
    kernels itself reports any real fault."""
    return subprocess.Popen([sys.executable, "-m", "sph_impact.warmup"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def _finish_warmup(process: subprocess.Popen, say: Callable[[str], None]) -> None:
    """Wait for the warm-up, which the SPH steps would otherwise race to repeat."""
    if process.poll() is None:
        say("waiting for the SPH kernels to compile (sph_impact.warmup)")
    process.wait()


def step_key(name: str, settings: PaperSettings, keys: dict[str, str]) -> str:
    """The hash of what a step's result depends on: its settings, the keys of the steps it
    builds on, the code."""
    _, _, deps, section = next(s for s in STEPS if s[0] == name)
    doc = {"step": name, "code": CODE_HASH, "deps": {d: keys[d] for d in deps},
           "settings": dataclasses.asdict(getattr(settings, section)) if section else {}}
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()[:16]


def _read_record(path: Path, key: str) -> dict | None:
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return doc["record"] if isinstance(doc, dict) and doc.get("key") == key else None


class Log:
    """Progress lines on stderr (unless quiet) and, timestamped, in OUT/paper.log."""

    def __init__(self, path: Path, quiet: bool) -> None:
        self.path, self.quiet = path, quiet

    def __call__(self, line: str) -> None:
        if not self.quiet:
            print(f"paper: {line}", file=sys.stderr, flush=True)
        with open(self.path, "a", encoding="utf-8") as fh:
            fh.write(f"{time.strftime('%Y-%m-%d %H:%M:%S')} {line}\n")


def run_paper(out: Path, settings: PaperSettings, *, workers: int | None = None,
              scheduler: str | None = None, resume: bool = False, quiet: bool = False,
              command: str = "ionoheal paper") -> int:
    """Run the chain into ``out`` and write the report; the exit status (module docstring)."""
    from calibration.forward import ForwardRunner  # noqa: PLC0415
    from ionoheal import report  # noqa: PLC0415

    out = Path(out).resolve()
    if (out / MANIFEST).exists() and not resume:
        raise InputError(f"--out {out}: holds a run of ionoheal paper: expected --resume to "
                         "continue it, or an empty folder")
    out.mkdir(parents=True, exist_ok=True)
    say = Log(out / LOG, quiet)
    manifest = {"command": command, "settings": dataclasses.asdict(settings),
                "code": CODE_HASH, "paper": PAPER_TITLE, "material": MATERIAL,
                "steps": {}}
    atomic_write_text(out / MANIFEST, json.dumps(manifest, indent=2) + "\n")
    say(f"settings {settings.name}, into {out}")
    keys: dict[str, str] = {}
    for name, *_ in STEPS:
        keys[name] = step_key(name, settings, keys)
    done = {name: _read_record(out / name / RECORD, keys[name]) if resume else None
            for name in keys}
    # the local cluster's workers share this machine's kernel cache: compile the SPH kernels
    # there beside the calibration when an SPH step is to run (sph_impact/warmup.py)
    warmup = (_start_warmup() if scheduler is None
              and any(n in done and done[n] is None for n in SPH_STEPS) else None)
    try:
        with ForwardRunner(out / "cache", scheduler=scheduler, n_workers=workers,
                           progress=not quiet, log_path=out / "forward-log.jsonl") as runner:
            ctx = Context(out, settings, runner, say)
            status = _run_steps(ctx, keys, done, manifest, warmup)
    finally:
        if warmup is not None and warmup.poll() is None:  # the chain stopped before the SPH
            warmup.kill()
            warmup.wait()
    atomic_write_text(out / MANIFEST, json.dumps(manifest, indent=2) + "\n")
    files = report.write_report(out, settings, ctx.records, manifest)
    say("wrote " + ", ".join(str(f) for f in files))
    return status


def _run_steps(ctx: Context, keys: dict[str, str], done: dict[str, dict | None],
               manifest: dict, warmup: subprocess.Popen | None) -> int:
    """Each step computed or read back, its record stored; the exit status."""
    from calibration.forward import ForwardError  # noqa: PLC0415
    from sph_impact import SimulationFaultError  # noqa: PLC0415

    for name, function, _deps, _section in STEPS:
        key, record = keys[name], done[name]
        if name in SPH_STEPS and warmup is not None:
            _finish_warmup(warmup, ctx.say)
            warmup = None
        if record is not None:
            ctx.say(f"{name}: done before (key {key}), read back")
            ctx.records[name] = record
            manifest["steps"][name] = {"key": key, "status": "read back"}
            continue
        ctx.say(f"{name}: running")
        start = time.monotonic()
        try:
            record = function(ctx)
        except (ForwardError, SimulationFaultError) as exc:
            ctx.say(f"{name}: FAILED: {exc}")
            manifest["steps"][name] = {"key": key, "status": "failed", "error": str(exc)}
            return 1
        except KeyboardInterrupt:
            ctx.say(f"{name}: interrupted; ionoheal paper --resume continues from here")
            manifest["steps"][name] = {"key": key, "status": "interrupted"}
            return 130
        wall_s = time.monotonic() - start
        record["wall_s"] = wall_s
        ctx.records[name] = record
        atomic_write_text(ctx.out / name / RECORD, json.dumps(
            {"key": key, "step": name, "record": record}, indent=2) + "\n")
        manifest["steps"][name] = {"key": key, "status": "computed", "wall_s": wall_s}
        ctx.say(f"{name}: done in {wall_s:.0f} s")
    return 0
