"""The impact tests as a sweep: one run per test, each resumable from its own checkpoint, and
the Table 6 comparison of what they give against what the paper measured.

An ensemble (``members`` > 1) runs each test again with the shot line moved against the
plate's particle lattice (:func:`impact_offset_mm`): where the sphere meets the lattice is
an artefact of the discretization, not of the test, so a verdict that changes with it is
decided by the discretization. Member 0 is the centred run, the sweep's run of one member.

:func:`run_test` is the unit of work a scheduler hands out (its arguments are plain JSON);
:func:`table6_markdown` and :func:`open_area_png` read the finished runs' directories. The
app layer (``ionoheal impact --all``) maps the tests on Dask through the forward runner.
"""

from __future__ import annotations

import csv
import io
import json
import math
import textwrap
from collections import Counter
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from material.fileio import atomic_write_bytes, atomic_write_text
from sph_impact.case import paper_test_case
from sph_impact.paper_tests import PAPER_IMPACT_TESTS, ImpactTest, read_impact_tests
from sph_impact.run import run_case

# The sweep's default spacing: 0.4 mm, five particles through the thinnest (2 mm) plate and
# more than three across the projectile's radius, about the paper's own resolution (§2.5).
# The single-test default (ten through, docs/sph.md) costs 10-30x more per test.
SWEEP_SPACING_MM = 0.4
MELT_ZONE_KEY = "exit_melt_zone_diameter_mm"  # the observation column of impact_tests.csv
# The plate models by the names of the healing comparison: the paper's Johnson–Cook (Table 7)
# and the extended model, Table 7 plus the transient network (material/network.py) opened
# across a melt window from 60 °C to theta_melt. The window makes it the network set that
# fits the tensile data as Table 7 does (at 23-60 °C it adds nothing, so Table 7's values
# stand); the network at every temperature (table7_network) adds 2-35 % to the stress of the
# tensile tests and fits them worse (docs/healing.md, "The extended model on the tensile data").
PLATE_MODELS = {"jc": "table7", "extended": "table7_melt_network"}
# The projectile: the paper's rigid sphere held to the plate normal (§2.5), or a deformable
# aluminium 2024-T351 sphere (Johnson–Cook, sph_impact/materials), one of the named causes
# the healing comparison switches (docs/healing.md).
PROJECTILES = ("rigid", "deformable")


def plate_material(model: str) -> str:
    """The material set of a plate model: a name of PLATE_MODELS, else the name itself
    (a preset, an SPH material or a TOML path)."""
    return PLATE_MODELS.get(model, model)


# The seed of the ensemble's shot-line offsets: with the test and the member it fixes each
# offset, so that an ensemble reruns (and resumes) the same runs.
ENSEMBLE_SEED = 6


def impact_offset_mm(test: int, member: int, spacing_mm: float) -> tuple[float, float]:
    """Where member ``member`` of test ``test``'s ensemble hits the plate, from its centre
    [mm]: (0, 0) for member 0; else drawn uniformly in [0, spacing / 2]^2. The lattice's
    columns repeat every spacing and are mirror-symmetric about the centre, so that square
    holds every placing of the shot line against them."""
    if isinstance(member, bool) or not isinstance(member, int) or member < 0:
        raise ValueError(f"member: expected an integer >= 0, got {member!r}")
    if member == 0:
        return 0.0, 0.0
    rng = np.random.default_rng([ENSEMBLE_SEED, test, member])
    ox, oy = rng.uniform(0.0, 0.5 * spacing_mm, size=2)
    return float(ox), float(oy)


def run_directory(out_dir: str | Path, test: int, member: int = 0) -> Path:
    return Path(out_dir) / (f"test{test}" if member == 0 else f"test{test}_m{member}")


def run_test(test: int, out_dir: str, spacing_mm: float = SWEEP_SPACING_MM,
             model: str = "table7", end_us: float | None = None,
             tests_file: str | None = None, projectile: str = "rigid",
             member: int = 0) -> dict:
    """Run impact test ``test`` of the table into out_dir/testN (member > 0 of an ensemble:
    out_dir/testN_mK, the shot line at impact_offset_mm), from its checkpoint when one is
    there (a finished run is read back, not rerun); return its result.json. projectile:
    one of PROJECTILES."""
    if projectile not in PROJECTILES:
        raise ValueError(f"projectile: expected one of {PROJECTILES}, got {projectile!r}")
    tests = {t.test: t for t in read_impact_tests(tests_file or PAPER_IMPACT_TESTS)}
    t = tests[test]
    offset = impact_offset_mm(test, member, spacing_mm)
    name = f"test{t.test}" if member == 0 else (
        f"test{t.test} member {member}, shot at ({offset[0]:.3f}, {offset[1]:.3f}) mm")
    case = paper_test_case(t.velocity_km_s, t.thickness_mm, t.projectile_diameter_mm,
                           spacing_mm=spacing_mm, end_us=end_us, material=model,
                           rigid_projectile=projectile == "rigid", name=name,
                           offset_mm=offset)
    return run_case(case, run_directory(out_dir, test, member), progress=False, resume=True)


def _fmt(value: float | None, digits: int = 2) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    return f"{value:.{digits}f}"


VERDICTS = ("healed", "open", "not perforated")


def verdict(result: dict) -> str:
    """A run's outcome, one of VERDICTS: its hole closed, open, or no hole made."""
    if not result["perforated"]:
        return "not perforated"
    return "healed" if result["healed"] else "open"


def ensemble_verdict(results: Sequence[dict]) -> str:
    """The verdict most members give; "undecided" when two verdicts tie for the most."""
    counts = Counter(verdict(r) for r in results).most_common()
    if len(counts) > 1 and counts[0][1] == counts[1][1]:
        return "undecided"
    return counts[0][0]


def matches_table6(t: ImpactTest, result: dict) -> bool:
    """Whether a run gives test t's Table 6 outcome. Every plate of the tests was perforated
    (craters and melt zones on both sides, paper §3.1), and Table 6's healing is the closure
    of that hole: a run whose projectile did not get through matches neither outcome."""
    return verdict(result) == ("healed" if t.healed else "open")


def measured_melt_zone(t: ImpactTest) -> float | None:
    text = t.observations.get(MELT_ZONE_KEY, "")
    return float(text) if text else None


def table6_markdown(tests: Sequence[ImpactTest], results: dict[int, dict], source: str,
                    ensemble: dict[int, list[dict]] | None = None) -> str:
    """Table 6 and the §3.1 exit melt zones, measured against simulated, with the count of
    outcomes that match. results: test number -> result.json of the centred run; ensemble:
    test number -> every member's result.json (member 0 first), for a column of the
    members' verdicts and a count of the ensembles' matches."""
    members = len(next(iter(ensemble.values()))) if ensemble else 1
    extra_head = (f" ensemble of {members}: healed / open / not perforated → verdict |"
                  if members > 1 else "")
    lines = [
        f"Impact tests against the paper's Table 6 and §3.1 (simulated: {source}).",
        "",
        "| test | v [km/s] | plate [mm] | healed, measured | healed, simulated | closure "
        "[µs] | stop | exit melt zone, measured [mm] | exit melt zone, simulated [mm] | "
        "v_out [km/s] |" + extra_head,
        "|---:|---:|---:|---|---|---:|---|---:|---:|---:|" + ("---|" if members > 1 else ""),
    ]
    matched = matched_ensemble = 0
    for t in tests:
        r = results[t.test]
        matched += matches_table6(t, r)
        outcome = verdict(r)
        simulated = {"healed": "yes", "open": "no"}.get(outcome, outcome)
        extra = ""
        if members > 1:
            runs = ensemble[t.test]
            counts = Counter(verdict(m) for m in runs)
            decided = ensemble_verdict(runs)
            matched_ensemble += decided == ("healed" if t.healed else "open")
            extra = " " + " / ".join(str(counts[v]) for v in VERDICTS) + f" → {decided} |"
        lines.append(
            f"| {t.test} | {t.velocity_km_s:g} | {t.thickness_mm:g} | "
            f"{'yes' if t.healed else 'no'} | {simulated} | "
            f"{_fmt(r.get('closure_time_us'), 1)} | {r.get('stop', '–')} at "
            f"{r['end_time_us']:.0f} µs | {_fmt(measured_melt_zone(t), 1)} | "
            f"{_fmt(r[MELT_ZONE_KEY])} | {_fmt(r['v_out_km_s'])} |" + extra)
    lines += ["", f"Healing outcomes matched: **{matched} of {len(tests)}** (a run that "
              "does not perforate matches neither outcome)."]
    if members > 1:
        lines += [f"By the ensembles' verdicts (the shot line moved against the particle "
                  f"lattice, {members} runs a test): **{matched_ensemble} of {len(tests)}**."]
    return "\n".join([*lines, ""])


def read_closure(run_dir: str | Path) -> dict[str, list[float]]:
    """A run's closure.csv as columns."""
    with open(Path(run_dir) / "closure.csv", newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    return {key: [float(r[key]) for r in rows] for key in (rows[0] if rows else {})}


def open_area_png(path: Path, runs: dict[int, Path], title: str) -> None:
    """Open line-of-sight area and throat radius against time, one line per test."""
    import matplotlib  # noqa: PLC0415 - figures only when asked

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    fig, (ax_area, ax_throat) = plt.subplots(2, 1, figsize=(7.5, 6.5), dpi=120, sharex=True)
    for test, run_dir in sorted(runs.items()):
        c = read_closure(run_dir)
        ax_area.plot(c["time_us"], c["open_area_mm2"], label=f"test {test}")
        ax_throat.plot(c["time_us"], c["throat_radius_mm"], label=f"test {test}")
    ax_area.set_ylabel("open line-of-sight area [mm²]")
    ax_throat.set_ylabel("throat radius [mm]")
    ax_throat.set_xlabel("time [µs]")
    ax_area.set_title(textwrap.fill(title, 80), fontsize=9)  # the source names the model
    ax_area.legend(ncol=3, fontsize=8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())


def write_sweep(out_dir: str | Path, tests: Sequence[ImpactTest], results: dict[int, dict],
                source: str, ensemble: dict[int, list[dict]] | None = None) -> list[Path]:
    """DIR/table6.md, DIR/open_area.png (the centred runs) and DIR/sweep.json from the
    finished runs; ensemble as for table6_markdown."""
    out_dir = Path(out_dir)
    table = out_dir / "table6.md"
    atomic_write_text(table, table6_markdown(tests, results, source, ensemble))
    figure = out_dir / "open_area.png"
    open_area_png(figure, {t.test: run_directory(out_dir, t.test) for t in tests}, source)
    summary = out_dir / "sweep.json"
    doc = {"source": source, "results": {str(k): v for k, v in sorted(results.items())}}
    if ensemble and len(next(iter(ensemble.values()))) > 1:
        doc["ensemble"] = {str(k): {"verdicts": [verdict(r) for r in runs],
                                    "verdict": ensemble_verdict(runs),
                                    "members": runs[1:]}
                           for k, runs in sorted(ensemble.items())}
    atomic_write_text(summary, json.dumps(doc, indent=2) + "\n")
    return [table, figure, summary]
