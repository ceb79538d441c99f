"""``ionoheal paper`` end to end on tiny settings: every step with the real FE model, SPH and
Dask (five reference curves cut at 30 % strain, at most two FE iterations a stage-2 step,
two impacts to 4 us with each plate model, coarse Taylor bars), every section present, every
number of the report traced to the run's records, the records against the files the steps
wrote, the report in a browser, and a resume that recomputes nothing. The chain is under test
here, not the calibration (test_calibration_on_fe_data.py), so a stage-2 step stops after
two FE iterations where the command's default allows 8."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import pytest

from material import params
from tests.cli_runner import run_cli
from tests.paper_checks import SECTIONS, browser_check, untraced

# one curve per condition the stage-2 sequence reads: 23 °C at three rates, 40 and 60 °C
TINY_CURVES = ("T23C_10mmpmin", "T23C_500mmpmin", "T23C_6000mmpmin", "T40C_10mmpmin",
               "T60C_10mmpmin")
TINY = """name = "tiny"
[stage1]
points = 200
[stage2]
curves = {curves}
mesh = "coarse"
max_strain = 0.3
fe_iterations = 2
[impact]
spacing_mm = 0.75
end_us = 4.0
tests = [1, 3]
extended = true
[taylor]
spacing_mm = 1.905
fe_cells = 2
published = false
[diagnose]
curves = {curves}
mesh = "coarse"
folds = 0
fe_iterations = 1
max_strain = 0.3
"""


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory) -> tuple[Path, str]:
    folder = tmp_path_factory.mktemp("paper")
    (folder / "tiny.toml").write_text(TINY.format(curves=json.dumps(list(TINY_CURVES))))
    done = run_cli("paper", "--settings", folder / "tiny.toml", "--out", folder / "out")
    return folder / "out", done.stderr


def _record(out: Path, step: str) -> dict:
    return json.loads((out / step / "step.json").read_text())["record"]


def test_every_step_runs_and_every_section_shows_it(tiny_run) -> None:
    out, _ = tiny_run
    text = (out / "report.md").read_text()
    for heading in SECTIONS:
        assert f"## {heading}" in text, heading
    assert "nothing to show" not in text
    steps = json.loads((out / "paper.json").read_text())["steps"]
    assert {v["status"] for v in steps.values()} == {"computed"}, steps


def test_every_number_in_the_report_is_in_the_run_records(tiny_run) -> None:
    assert untraced(tiny_run[0]) == []


def test_the_records_hold_what_the_steps_wrote(tiny_run) -> None:
    out, _ = tiny_run
    fit1 = json.loads((out / "stage1" / "stage1.json").read_text())["values"]
    rows1 = [r for r in _record(out, "stage1")["rows"] if r["key"] in fit1]
    assert len(rows1) >= 5 and all(r["ours"] == fit1[r["key"]] for r in rows1)
    stage2 = params.load(str(out / "stage2" / "parameters.toml"))
    a_row = next(r for r in _record(out, "stage2")["rows"] if r["key"] == "A_MPa")
    assert a_row["ours"] == pytest.approx(stage2.johnson_cook.A_Pa / 1e6, rel=1e-12)
    impact = _record(out, "impact")
    for folder, rows in ((out / "impact", impact["rows"]),
                         (out / "impact" / "extended", impact["extended"]["rows"])):
        for row in rows:
            result = json.loads((folder / f"test{row['test']}" / "result.json").read_text())
            assert (row["v_out_km_s"], row["healed_simulated"]) == (result["v_out_km_s"],
                                                                    result["healed"])
    assert json.loads((out / "impact" / "extended" / "test1" / "result.json").read_text())[
        "model"] == "table7_melt_network"
    assert "The extended model, table7_melt_network:" in (out / "report.md").read_text()
    for row in _record(out, "taylor")["rows"]:
        bar = json.loads((out / "taylor" / f"v{row['velocity_m_s']:g}" / "result.json")
                         .read_text())
        assert row["sph_mm"] == bar["final_length_mm"]
    diagnosis = json.loads((out / "diagnose" / "diagnosis.json").read_text())
    assert [f["effect"] for f in _record(out, "diagnose")["findings"]] == \
        [f["effect"] for f in diagnosis["findings"]]
    # the paper's values come from the package's data, not from the report's template
    table8 = {r["test"]: r["v_out_paper_km_s"] for r in _record(out, "impact")["table8"]}
    assert table8 == {1: 1.646, 3: 0.477}


def test_progress_is_plain_lines_when_stderr_is_not_a_terminal(tiny_run) -> None:
    _, stderr = tiny_run
    assert "\r" not in stderr
    assert "paper: diagnose: done in" in stderr and "forward runs:" in stderr
    log = (tiny_run[0] / "paper.log").read_text()
    assert log.count(": done in ") == 6


def test_the_report_renders_in_a_browser(tiny_run) -> None:
    out, _ = tiny_run
    state = browser_check(out / "report.html", out / "screenshot.png")
    figures = (out / "report.md").read_text().count("![")
    assert state["broken"] == [] and state["images"] == figures >= 7
    assert state["tables"] >= 8 and len(state["headings"]) == len(SECTIONS)


def test_a_resume_recomputes_nothing(tiny_run) -> None:
    out, _ = tiny_run
    settings = tomllib.loads((out.parent / "tiny.toml").read_text())
    assert settings["name"] == "tiny"
    before = (out / "report.md").read_text()
    again = run_cli("paper", "--settings", out.parent / "tiny.toml", "--resume", "--workers",
                    "0", "--out", out)
    assert again.stderr.count("done before") == 6
    after = (out / "report.md").read_text()
    # the same report but for the run table's status column
    strip = [line for line in before.splitlines() if "| computed |" not in line]
    assert strip == [line for line in after.splitlines() if "| read back |" not in line]
