"""The report of ``ionoheal paper``: OUT/report.md and OUT/report.html (one file, figures
embedded as data URIs, readable offline) from the records of the steps.

Every number in the report is formatted from a step record (OUT/<step>/step.json) or the
run's manifest (OUT/paper.json); the text around them carries none of its own but the
paper's section, table and equation numbers. A section whose step did not run says so.
"""

from __future__ import annotations

import base64
import html
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from material.fileio import atomic_write_text

DASH = "–"


@dataclass(frozen=True)
class Heading:
    text: str
    level: int = 2


@dataclass(frozen=True)
class Para:
    text: str


@dataclass(frozen=True)
class Table:
    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]


@dataclass(frozen=True)
class Figure:
    path: str  # relative to OUT
    caption: str


Block = Heading | Para | Table | Figure


def fixed(value: float | None, digits: int = 2, sign: bool = False) -> str:
    """``value`` with ``digits`` decimals ('+' for a difference), a dash for none."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return DASH
    return f"{value:{'+' if sign else ''}.{digits}f}"


def general(value: float | None, digits: int = 6) -> str:
    """``value`` to ``digits`` significant digits, a dash for none."""
    if value is None:
        return DASH
    return f"{value:.{digits}g}"


def yes_no(flag: bool) -> str:
    return "yes" if flag else "no"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> Table:
    return Table(tuple(header), tuple(tuple(r) for r in rows))


def _missing(name: str, manifest: dict) -> list[Block]:
    state = manifest.get("steps", {}).get(name, {}).get("status", "not run")
    return [Para(f"Step `{name}`: {state}; nothing to show (see paper.log).")]


def material_section(rec: dict) -> list[Block]:
    strains = rec["strains"]
    rows = [[c["label"], c["thermal"], *(fixed(s, 3) for s in c["stress_MPa"]),
             fixed(c["final_temperature_C"], 2)] for c in rec["curves"]]
    return [
        Para(f"The paper's Table 7 set (`{rec['set']}`) at the material point: true stress "
             "against true strain at constant true strain rate (Eqs. 1–2 with E(T) of "
             "Table 2). The fast curve heats by its own plastic work (adiabatic); the others "
             "are isothermal."),
        _table(["condition", "thermal", *(f"stress at {general(e, 3)} [MPa]" for e in strains),
                "final T [°C]"], rows),
        Figure(rec["figures"][0], "Material-point curves of the Table 7 set."),
    ]


def _jc_table(rows: Sequence[dict]) -> Table:
    return _table(["parameter", "paper", "this run", "difference [%]"],
                  [[r["label"], general(r["paper"], 7), general(r["ours"], 6),
                    fixed(r["difference_pct"], 2, sign=True)] for r in rows])


def stage1_section(rec: dict) -> list[Block]:
    return [
        Para(f"Stage 1, the paper's §2.4 point fit (Eq. 3), on SYNTHETIC true curves made "
             f"from the paper's Table 3 with {general(rec['noise_pct'], 3)} % noise "
             f"({rec['points']} points a curve, seed {rec['seed']}): the paper's own curves "
             "are not published, so this shows that the fit recovers a known set, not that "
             "it reproduces the paper's measurements."),
        _jc_table(rec["rows"]),
        Figure(rec["figures"][0], "Stage 1: the SYNTHETIC curves (points) and the fit "
               "(lines)."),
    ]


def stage2_section(rec: dict) -> list[Block]:
    steps = ", ".join(f"{s['name']} ({'converged' if s['converged'] else 'NOT converged'})"
                      for s in rec["steps"])
    cut = ("whole curves" if rec["max_strain"] is None
           else f"curves up to engineering strain {general(rec['max_strain'], 3)}")
    return [
        Para(f"Stage 2, the paper's FE tuning sequence with the dog-bone in the loop "
             f"({rec['curves']} curves, {rec['mesh']} mesh, {cut}, {rec['fe_runs']} FE runs), "
             f"from the stage-1 values; "
             f"{rec['provenance']}. On SYNTHETIC curves made with the FE model from Table 7, "
             "recovering Table 7 checks the calibration chain, not the paper's data. Steps: "
             + steps + "."),
        _jc_table(rec["rows"]),
        Figure(rec["figures"][0], "Stage 2: the reference curves at 10 mm/min (points) and "
               "the FE model at the calibrated values (lines)."),
    ]


def _hole(r: dict) -> str:
    """The hole at the run's end: closed (from when, if the stop rule saw it close for
    good) or open."""
    end = fixed(r["end_time_us"], 0)
    if not r["healed_simulated"]:
        return f"open at {end} µs"
    if r["closure_time_us"] is None:
        return f"closed at {end} µs"
    return f"closed from {fixed(r['closure_time_us'], 1)} µs"


def table8_section(rec: dict) -> list[Block]:
    rows = [[str(r["test"]), fixed(r["v_out_paper_km_s"], 3), fixed(r["v_out_km_s"], 3),
             fixed(r["difference_pct"], 1, sign=True), r["healing_paper"],
             _hole(r)] for r in rec["table8"]]
    return [
        Para("The paper's two simulations (its Table 8) against this run's SPH of the same "
             f"tests ({fixed(rec['spacing_mm'], 2)} mm spacing, rigid sphere, Table 7 plate). "
             "Both are simulations: the exit speed was not measured."),
        _table(["test", "v_out, paper [km/s]", "v_out, this run [km/s]", "difference [%]",
                "healing, paper", "hole, this run"], rows),
    ]


TABLE6_HEADER = ["test", "v [km/s]", "plate [mm]", "healed, measured", "healed, simulated",
                 "closure [µs]", "stop", "exit melt zone, measured [mm]",
                 "exit melt zone, simulated [mm]", "melt zone difference [%]", "v_out [km/s]",
                 "energy balance [%]"]


def _table6_rows(rows: list[dict]) -> list[list[str]]:
    return [[str(r["test"]), general(r["velocity_km_s"], 3), general(r["thickness_mm"], 3),
             yes_no(r["healed_measured"]),
             yes_no(r["healed_simulated"]) if r["perforated"] else "not perforated",
             fixed(r["closure_time_us"], 1), f"{r['stop']} at {fixed(r['end_time_us'], 0)} µs",
             fixed(r["melt_zone_measured_mm"], 1), fixed(r["melt_zone_simulated_mm"], 2),
             fixed(r["melt_zone_difference_pct"], 0, sign=True), fixed(r["v_out_km_s"], 2),
             fixed(r["energy_balance_pct"], 2, sign=True)] for r in rows]


def table6_section(rec: dict) -> list[Block]:
    ext = rec.get("extended")
    if ext is None:
        extended_text = ("The extended model (Table 7 plus a transient network, a melt with "
                         "elastic memory: ionoheal impact --model extended) is not run with "
                         "these settings ([impact] extended): only the baseline is shown. ")
    else:
        extended_text = (f"The extended model ({ext['model']}: Table 7 plus a transient "
                         "network, a melt with elastic memory, across a melt window from "
                         "the top of the tensile tests' temperatures to theta_melt) matches "
                         f"{ext['matched']} of {ext['count']}, in the second table; its "
                         "network values are literature estimates, and below the window, "
                         "where the tensile tests are, it adds nothing, so Table 7's "
                         "Johnson–Cook stands (docs/healing.md, The extended model). ")
    blocks: list[Block] = [
        Para(f"Impact tests of {rec['tests_source']} (the paper's Table 1 and Table 6, the "
             f"exit melt zones of §3.1) against the SPH baseline: Table 7 Johnson–Cook with its "
             f"Mie–Grüneisen EOS, rigid aluminium sphere of "
             f"{general(rec['projectile_diameter_mm'], 3)} mm, {fixed(rec['spacing_mm'], 2)} "
             "mm spacing, each run past perforation until its hole has stayed closed or "
             "stopped changing, or its end time (docs/healing.md). Healed = no open path "
             "through the plate at the particles' resolution."),
        _table(TABLE6_HEADER, _table6_rows(rec["rows"])),
        Para(f"Healing outcomes matched by the baseline: {rec['matched']} of {rec['count']}. "
             + extended_text
             + "Limits: the projectile is rigid, the plate has no decomposition or mass loss "
             "by vaporization, and the verdict of test 1 changes with the spacing "
             "(docs/healing.md, Resolution)."),
        Figure(rec["figures"][0], "Open line-of-sight area and throat radius of the hole "
               "against time, each test, baseline."),
    ]
    if ext is not None:
        blocks += [Para(f"The extended model, {ext['model']}:"),
                   _table(TABLE6_HEADER, _table6_rows(ext["rows"])),
                   Figure(ext["figures"][0], "Open line-of-sight area and throat radius of "
                          "the hole against time, each test, extended model.")]
    blocks += [Figure(s["figure"], f"Test {s['test']}: section through the shot line at "
                      "the run's end.") for s in rec["sections"]]
    return blocks


def taylor_section(rec: dict) -> list[Block]:
    rows = [[general(r["velocity_m_s"], 4), fixed(r["experiment_mm"], 2), fixed(r["fe_mm"], 2),
             fixed(r["sph_mm"], 2), fixed(r["sph_vs_fe_pct"], 1, sign=True),
             fixed(r["fe_vs_experiment_pct"], 1, sign=True),
             fixed(r["sph_vs_experiment_pct"], 1, sign=True)] for r in rec["rows"]]
    blocks: list[Block] = [
        Para("Validation of the SPH solver on the OFHC copper Taylor bar "
             f"({general(rec['diameter_mm'], 4)} × {general(rec['length_mm'], 4)} mm on a rigid "
             f"wall, friction {general(rec['friction'], 3)}): the SPH final length against "
             f"the axisymmetric FE answer of the same Johnson–Cook model "
             f"({rec['fe_cells']} cells across the radius) and the tests of the series "
             f"`{rec['series_name']}`. "
             "The model's own bias (its copper constants) shows as FE − experiment; the "
             "solver's as SPH − FE."),
        _table(["v [m/s]", "experiment Lf [mm]", "FE Lf [mm]", "SPH Lf [mm]", "SPH − FE [%]",
                "FE − experiment [%]", "SPH − experiment [%]"], rows),
    ]
    if rec["series"]:
        blocks.append(_table(["series", "tests", "mean FE − experiment [%]",
                              "largest |difference| [%]"],
                             [[s["source"], str(s["tests"]),
                               fixed(s["mean_difference_pct"], 1, sign=True),
                               fixed(s["max_abs_difference_pct"], 1)] for s in rec["series"]]))
        blocks.append(Figure(rec["figures"][0], "The FE model against the published OFHC "
                             "copper Taylor tests, Lf / L0."))
    return blocks


def diagnose_section(rec: dict) -> list[Block]:
    findings = rec["findings"]
    blocks: list[Block] = [
        Para(f"What Johnson–Cook gets wrong on {rec['curves']} curves ({rec['provenance']}), "
             f"with the FE dog-bone as the baseline ({rec['mesh']} mesh): baseline RMSE "
             f"{fixed(rec['baseline_rmse_MPa'], 4)} MPa, held out "
             f"{fixed(rec['baseline_heldout_rmse_MPa'], 4)} MPa, FE RMSE "
             f"{fixed(rec['fe_rmse_MPa'], 4)} MPa. On SYNTHETIC curves made with Johnson–Cook, "
             "a finding is a difference between the FE model that made them and the one that "
             "fits them here (docs/diagnose.md), not a property of the ionomer."),
    ]
    if findings:
        blocks.append(_table(["finding", "covariate", "held-out gain", "p-value"],
                             [[f["effect"], f["covariate"], fixed(f["gain"], 2),
                               general(f["p_value"], 2)] for f in findings]))
        blocks += [Para(f["explanation"]) for f in findings]
    else:
        blocks.append(Para("No finding: Johnson–Cook describes the data to within their "
                           "noise."))
    blocks += [Figure(p, "Diagnosis: " + Path(p).stem.replace("_", " ") + ".")
               for p in rec["figures"]]
    blocks.append(Para(f"The full diagnosis: `{rec['report']}`."))
    return blocks


def run_section(manifest: dict, records: dict) -> list[Block]:
    rows = [[name, info.get("status", DASH), fixed(records.get(name, {}).get("wall_s"), 0),
             info.get("key", DASH)] for name, info in manifest["steps"].items()]
    settings = manifest["settings"]
    srows = [[section, key, str(value)] for section, values in settings.items()
             if isinstance(values, dict) for key, value in values.items()]
    return [Para(f"Made by `{manifest['command']}` with the settings `{settings['name']}`, "
                 f"code {manifest['code']}. A step is read back by `--resume` when its key "
                 "(its settings, the steps it builds on, the code) is unchanged."),
            _table(["step", "status", "wall [s]", "key"], rows),
            _table(["section", "setting", "value"], srows)]


SECTIONS = (
    ("material", "The material model (Table 7 set)", material_section),
    ("stage1", "Table 3: stage 1 calibration", stage1_section),
    ("stage2", "Table 7: stage 2 calibration with the FE model in the loop", stage2_section),
    ("impact", "Table 8: the paper's impact simulations", table8_section),
    ("impact", "Table 6: does the hole heal?", table6_section),
    ("taylor", "Taylor bar: the SPH solver against FE and experiment", taylor_section),
    ("diagnose", "Diagnosis of the reference data", diagnose_section),
)


def blocks(records: dict, manifest: dict) -> list[Block]:
    out: list[Block] = [
        Heading("ionoheal: the paper, recomputed", 1),
        Para(f"The paper *{manifest['paper']}* (on {manifest['material']}; its Eqs. 1–7 and "
             "Tables 1–8 are the specification), recomputed by this run. Inputs marked "
             "SYNTHETIC were made by this project from the paper's parameter sets; the impact "
             "observations are the paper's."),
    ]
    for step, title, render in SECTIONS:
        out.append(Heading(title))
        out += render(records[step]) if step in records else _missing(step, manifest)
    out.append(Heading("This run"))
    out += run_section(manifest, records)
    return out


def markdown(blocks_: Sequence[Block]) -> str:
    lines: list[str] = []
    for b in blocks_:
        if isinstance(b, Heading):
            lines += ["#" * b.level + " " + b.text, ""]
        elif isinstance(b, Para):
            lines += [b.text, ""]
        elif isinstance(b, Table):
            lines.append("| " + " | ".join(b.header) + " |")
            lines.append("|" + "---|" * len(b.header))
            lines += ["| " + " | ".join(r) + " |" for r in b.rows]
            lines.append("")
        else:
            lines += [f"![{b.caption}]({b.path})", "", f"*{b.caption}*", ""]
    return "\n".join(lines)


STYLE = """body{font-family:sans-serif;max-width:62rem;margin:2rem auto;padding:0 1rem;
line-height:1.45;color:#222}table{border-collapse:collapse;margin:1rem 0;font-size:.9rem}
th,td{border:1px solid #bbb;padding:.25rem .5rem;text-align:right}th{background:#eee}
td:first-child,th:first-child{text-align:left}figure{margin:1rem 0}img{max-width:100%}
figcaption{font-size:.9rem;color:#555}code{background:#f3f3f3;padding:0 .2rem}"""


def _inline(text: str) -> str:
    """Escaped text with `code` and *emphasis* as in the markdown."""
    parts = html.escape(text).split("`")
    out = []
    for k, part in enumerate(parts):
        if k % 2:
            out.append(f"<code>{part}</code>")
        else:
            chunks = part.split("*")
            out.append("".join(f"<em>{c}</em>" if j % 2 else c for j, c in enumerate(chunks)))
    return "".join(out)


def to_html(blocks_: Sequence[Block], out: Path) -> str:
    body: list[str] = []
    for b in blocks_:
        if isinstance(b, Heading):
            body.append(f"<h{b.level}>{_inline(b.text)}</h{b.level}>")
        elif isinstance(b, Para):
            body.append(f"<p>{_inline(b.text)}</p>")
        elif isinstance(b, Table):
            head = "".join(f"<th>{_inline(h)}</th>" for h in b.header)
            rows = "".join("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in r) + "</tr>"
                           for r in b.rows)
            body.append(f"<table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table>")
        else:
            data = base64.b64encode((out / b.path).read_bytes()).decode()
            body.append(f'<figure><img alt="{html.escape(b.caption)}" '
                        f'src="data:image/png;base64,{data}"><figcaption>'
                        f"{_inline(b.caption)}</figcaption></figure>")
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<title>ionoheal: the paper, recomputed</title>"
            f"<style>{STYLE}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n")


def write_report(out: Path, settings: object, records: dict, manifest: dict) -> list[Path]:
    """OUT/report.md and OUT/report.html from the records; the paths."""
    content = blocks(records, manifest)
    atomic_write_text(out / "report.md", markdown(content))
    atomic_write_text(out / "report.html", to_html(content, out))
    return [out / "report.html", out / "report.md"]
