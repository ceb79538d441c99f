"""``ionoheal paper`` on its two light steps (the material curves, stage 1), in process and
without Dask: settings, refusals, resume, the report's numbers traced to the records, the
report in a browser. The whole chain on tiny settings is tests/acceptance/test_paper.py."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ionoheal import paper
from material.fileio import InputError
from tests.cli_runner import run_cli
from tests.paper_checks import SECTIONS, browser_check, untraced

LIGHT = """name = "light"
[stage1]
points = 200
"""


@pytest.fixture
def light(monkeypatch, tmp_path) -> Path:
    """A settings file, with the chain cut to the steps that take seconds."""
    monkeypatch.setattr(paper, "STEPS", tuple(s for s in paper.STEPS
                                              if s[0] in ("material", "stage1")))
    path = tmp_path / "light.toml"
    path.write_text(LIGHT)
    return path


@pytest.fixture(scope="module")
def light_run(tmp_path_factory) -> Path:
    """One light run shared by the checks of its report (module scope: seconds once)."""
    mp = pytest.MonkeyPatch()
    mp.setattr(paper, "STEPS", tuple(s for s in paper.STEPS if s[0] in ("material", "stage1")))
    folder = tmp_path_factory.mktemp("paper")
    (folder / "light.toml").write_text(LIGHT)
    try:
        run_cli("paper", "--settings", folder / "light.toml", "--workers", "0", "--quiet",
                "--out", folder / "out")
    finally:
        mp.undo()
    return folder / "out"


def test_the_bundled_settings_load() -> None:
    quick = paper.load_settings(paper.SETTINGS_DIR / "quick.toml")
    full = paper.load_settings(paper.SETTINGS_DIR / "full.toml")
    assert (quick.name, full.name) == ("quick", "full")
    assert full.impact.tests == (1, 2, 3, 4, 5, 6) and full.impact.spacing_mm == 0.4
    assert quick.impact.spacing_mm > full.impact.spacing_mm


@pytest.mark.parametrize(("text", "message"), [
    ("[stage1]\npoints = 'many'\n", "key 'stage1.points': expected int, got 'many'"),
    ("[stage1]\nspeed = 3\n", "[stage1]: unknown key(s) speed"),
    ("[stage3]\n", "unknown section(s) stage3"),
    ("[impact]\ntests = []\n", "key 'impact.tests': expected at least one test number"),
    ("[impact]\ntests = [1, 9]\n", "key 'impact.tests': [9]: expected tests of [1, 2, 3, 4, 5"),
    ("[stage2]\nmesh = 'medium'\n", "key 'stage2.mesh': expected one of coarse, default, fine"),
    ("[impact]\nend_us = -1\n", "key 'impact.end_us': expected > 0 or none"),
    ("[diagnose]\nfolds = 1\n", "key 'diagnose.folds': expected 0 (leave one out) or >= 2"),
    ("[stage1\n", "expected TOML"),
    ("[stage2]\ncurves = [1]\n", "key 'stage2.curves': expected a list of str, got [1]"),
])
def test_bad_settings_are_refused_naming_the_file_and_key(tmp_path, text, message) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(InputError) as err:
        paper.load_settings(path)
    assert str(err.value).startswith(str(path)) and message in str(err.value)


def test_a_dataset_is_named_relative_to_the_settings_file(tmp_path) -> None:
    path = tmp_path / "s.toml"
    path.write_text("[stage2]\ndata = 'curves'\n[diagnose]\ndata = 'none'\n")
    settings = paper.load_settings(path)
    assert settings.stage2.data == str(tmp_path / "curves") and settings.diagnose.data is None


def test_the_command_refuses_in_one_line(tmp_path, light) -> None:
    both = run_cli("paper", "--quick", "--settings", light, "--out", tmp_path / "a",
                   check=False)
    assert both.returncode == 2 and both.stderr.count("\n") == 1
    assert "--quick and --settings" in both.stderr
    workers = run_cli("paper", "--settings", light, "--workers", "-1", "--out",
                      tmp_path / "b", check=False)
    assert workers.returncode == 2 and "--workers" in workers.stderr


def test_a_finished_folder_is_refused_without_resume_and_read_back_with_it(tmp_path,
                                                                          light) -> None:
    out = tmp_path / "out"
    run_cli("paper", "--settings", light, "--workers", "0", "--quiet", "--out", out)
    fit = out / "stage1" / "stage1.json"
    made = fit.stat().st_mtime_ns
    again = run_cli("paper", "--settings", light, "--workers", "0", "--out", out, check=False)
    assert again.returncode == 2 and "--resume" in again.stderr
    resumed = run_cli("paper", "--settings", light, "--workers", "0", "--resume", "--out", out)
    assert "stage1: done before" in resumed.stderr and fit.stat().st_mtime_ns == made
    steps = json.loads((out / "paper.json").read_text())["steps"]
    assert {k: v["status"] for k, v in steps.items()} == {"material": "read back",
                                                          "stage1": "read back"}
    # a changed setting is a new key: the step runs again
    light.write_text(LIGHT.replace("200", "250"))
    run_cli("paper", "--settings", light, "--workers", "0", "--quiet", "--resume", "--out", out)
    assert fit.stat().st_mtime_ns != made
    assert json.loads((out / "stage1" / "step.json").read_text())["record"]["points"] == 250


def test_the_report_has_every_section_and_says_which_steps_did_not_run(light_run) -> None:
    text = (light_run / "report.md").read_text()
    for heading in SECTIONS:
        assert f"## {heading}" in text, heading
    assert text.count("nothing to show") == 5  # stage2, impact (two sections), taylor, diagnose
    assert "| A [MPa] | 16.5237 |" in text  # the paper's Table 3 value beside ours


def test_every_number_in_the_report_is_in_the_run_records(light_run, tmp_path) -> None:
    assert untraced(light_run) == []
    # the check can fail: a number typed into the text is found
    copy = tmp_path / "copy"
    copy.mkdir()
    for path in [light_run / "paper.json", *light_run.glob("*/step.json")]:
        (copy / path.relative_to(light_run)).parent.mkdir(exist_ok=True)
        (copy / path.relative_to(light_run)).write_text(path.read_text())
    (copy / "report.md").write_text((light_run / "report.md").read_text()
                                    + "\nA typed 12.345 MPa and 7.62 mm.\n")
    assert untraced(copy) == ["12.345", "7.62"]


def test_the_html_embeds_every_figure_of_the_markdown(light_run) -> None:
    md = (light_run / "report.md").read_text()
    html = (light_run / "report.html").read_text()
    assert html.count('src="data:image/png;base64,') == md.count("![") == 2
    assert "<table>" in html and "http" not in html.split("<body>")[1]


def test_the_report_renders_in_a_browser(light_run) -> None:
    state = browser_check(light_run / "report.html", light_run / "screenshot.png")
    assert state["broken"] == [] and state["images"] == 2
    assert state["tables"] >= 4 and len(state["headings"]) == len(SECTIONS)
    assert (light_run / "screenshot.png").stat().st_size > 10_000


def test_an_unknown_curve_is_refused_naming_the_dataset() -> None:
    from calibration.data.tensile import read_tensile_dataset
    from calibration.workflows import select_curves

    dataset = read_tensile_dataset(paper.REFERENCE_DATA)
    assert [c.curve_id for c in select_curves(dataset, ["T60C_10mmpmin", "T23C_10mmpmin"]
                                              ).curves] == ["T23C_10mmpmin", "T60C_10mmpmin"]
    with pytest.raises(InputError, match="curves T99C: not in the dataset"):
        select_curves(dataset, ["T99C", "T23C_10mmpmin"])


class FakeWarmup:
    """Stands in for the ``python -m sph_impact.warmup`` process: records what was asked."""

    def __init__(self, events: list[str]) -> None:
        self.events, self.finished = events, False
        events.append("warm-up started")

    def poll(self) -> int | None:
        return 0 if self.finished else None

    def wait(self) -> int:
        self.finished = True
        self.events.append("warm-up waited for")
        return 0

    def kill(self) -> None:
        self.events.append("warm-up killed")


def test_the_sph_kernels_compile_beside_the_calibration(monkeypatch, tmp_path) -> None:
    """The warm-up starts with the chain, the first SPH step waits for it, and it is killed
    when the chain stops before any SPH step."""
    events: list[str] = []
    monkeypatch.setattr(paper, "_start_warmup", lambda: FakeWarmup(events))

    def step(name: str):
        def run(ctx: paper.Context) -> dict:
            events.append(f"{name} ran")
            raise KeyboardInterrupt
        return run

    def chain(*names: str) -> tuple:
        return tuple((n, step(n), (), n) for n in names)

    settings = paper.load_settings(paper.SETTINGS_DIR / "quick.toml")
    monkeypatch.setattr(paper, "STEPS", chain("stage1", "impact"))
    # stage1 "interrupted": the chain stops before the impacts, the warm-up is not needed
    assert paper.run_paper(tmp_path / "a", settings, workers=0, quiet=True) == 130
    assert events == ["warm-up started", "stage1 ran", "warm-up killed", "warm-up waited for"]
    events.clear()
    monkeypatch.setattr(paper, "STEPS", chain("impact"))
    assert paper.run_paper(tmp_path / "b", settings, workers=0, quiet=True) == 130
    assert events == ["warm-up started", "warm-up waited for", "impact ran"]
    events.clear()
    monkeypatch.setattr(paper, "STEPS", chain("stage1"))  # no SPH step: no warm-up
    paper.run_paper(tmp_path / "c", settings, workers=0, quiet=True)
    assert events == ["stage1 ran"]
