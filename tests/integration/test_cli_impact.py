"""End to end: ionoheal impact and taylor write their results; bad options exit 2; the
impact sweep's plumbing on two tiny runs."""

import json

import pytest
from PIL import Image

from sph_impact.sweep import PROJECTILES, impact_offset_mm
from tests.cli_runner import run_cli


@pytest.mark.parametrize(("args", "message"), [
    (["impact", "--test", "9", "--out", "o"], "--test 9: expected one of [1, 2, 3, 4, 5, 6]"),
    (["impact", "--out", "o"], "expected exactly one of --test N, --case FILE or --all"),
    (["impact", "--all", "--test", "1", "--out", "o"], "expected exactly one of --test N"),
    (["impact", "--test", "1", "--workers", "2", "--out", "o"],
     "--workers and --scheduler go with --all"),
    (["impact", "--test", "1", "--ensemble", "3", "--out", "o"], "--ensemble K goes with --all"),
    (["impact", "--all", "--ensemble", "0", "--out", "o"],
     "--ensemble: expected an integer >= 1, got 0"),
    (["impact", "--all", "--model", "nope", "--out", "o"], "--model: model: expected a material"),
    (["impact", "--all", "--spacing-mm", "0", "--out", "o"], "--spacing-mm: expected > 0"),
    (["impact", "--test", "1"], "--out DIR: expected the folder"),
    (["impact", "--explain", "o", "--test", "1"], "--explain DIR reads a finished run"),
    (["impact", "--explain", "o"], "o: expected a finished impact run"),
    (["impact", "--case", "missing.toml", "--out", "o"], "missing.toml: file not found"),
    (["impact", "--case", "c.toml", "--projectile", "deformable", "--out", "o"],
     "--projectile sets the paper tests' sphere; a case file names its own bodies"),
    (["impact", "--test", "1", "--projectile", "soft", "--out", "o"],
     "--projectile: invalid choice: 'soft'"),
    (["taylor", "--velocity-m-s", "-5", "--out", "o"], "velocity_m_s"),
    (["taylor", "--velocity-m-s", "130", "--wall-friction", "-0.1", "--out", "o"],
     "wall_friction: expected a number >= 0, got -0.1"),
    # a spacing coarser than the bar rounds to zero layers: it divided by zero here once
    (["taylor", "--velocity-m-s", "130", "--spacing-mm", "60", "--out", "o"],
     "spacing_mm: expected at most 3.81 (2 particles across the 7.62 mm diameter of body 'bar')"),
    (["taylor", "--velocity-m-s", "130", "--length-mm", "-1", "--out", "o"],
     "length_mm: expected a number > 0, got -1.0"),
    (["impact", "--test", "1", "--spacing-mm", "3", "--out", "o"],
     "spacing_mm: expected at most 1 (2 particles across the 2 mm z size of body 'plate')"),
])
def test_bad_impact_options_exit_2_with_one_line(tmp_path, args, message) -> None:
    out = run_cli(*args, check=False, cwd=tmp_path)  # a traceback would raise here
    assert out.returncode == 2, out.stderr
    assert message in out.stderr


SWEEP_TABLE = ("test,velocity_km_s,thickness_mm,projectile_diameter_mm,healed,"
               "exit_melt_zone_diameter_mm\n1,1.93,2,1.5,yes,1.5\n4,3.90,2,1.5,no,4\n")


def test_sweep_writes_table6_and_a_rerun_recomputes_nothing(tmp_path) -> None:
    # two 2 mm tests at 0.8 mm (two layers) to 4 us, in process: the sweep's plumbing
    table = tmp_path / "tests.csv"
    table.write_text(SWEEP_TABLE)
    args = ("impact", "--all", "--tests-file", table, "--spacing-mm", "0.8", "--end-us", "4",
            "--workers", "0", "--quiet", "--out", tmp_path / "sweep")
    first = run_cli(*args)
    out = tmp_path / "sweep"
    results = json.loads((out / "sweep.json").read_text())["results"]
    assert sorted(results) == ["1", "4"]
    for test in ("1", "4"):
        on_disk = json.loads((out / f"test{test}" / "result.json").read_text())
        assert results[test] == on_disk and on_disk["spacing_mm"] == pytest.approx(0.8)
    md = (out / "table6.md").read_text()
    matched = sum(results[t]["healed"] == (t == "1") for t in results)
    assert f"Healing outcomes matched: **{matched} of 2**" in md
    rows = [line for line in md.splitlines() if line.startswith("| ") and line[2].isdigit()]
    assert [r.split(" | ")[0] for r in rows] == ["| 1", "| 4"]
    assert (out / "open_area.png").stat().st_size > 0
    assert "table6.md" in first.stdout
    run_cli(*args)  # again: both runs read from the cache
    log = [json.loads(line) for line in (out / "sweep.log").read_text().splitlines()]
    assert [entry["cached"] for entry in log] == [False, False, True, True]


def test_an_ensemble_runs_each_test_with_its_shot_lines_and_counts_the_verdicts(tmp_path
                                                                                ) -> None:
    # test 1 at 0.8 mm to 4 us, twice: centred (the sweep's own run) and member 1
    table = tmp_path / "tests.csv"
    table.write_text(SWEEP_TABLE.splitlines()[0] + "\n" + SWEEP_TABLE.splitlines()[1] + "\n")
    args = ("impact", "--all", "--tests-file", table, "--spacing-mm", "0.8", "--end-us", "4",
            "--ensemble", "2", "--workers", "0", "--quiet", "--out", tmp_path / "sweep")
    run_cli(*args)
    out = tmp_path / "sweep"
    centred = json.loads((out / "test1" / "result.json").read_text())
    member = json.loads((out / "test1_m1" / "result.json").read_text())
    assert centred["shot_line_xy_mm"] == [0.0, 0.0]
    offset = impact_offset_mm(1, 1, 0.8)
    assert member["shot_line_xy_mm"] == pytest.approx(list(offset), abs=1e-12)
    assert 0.0 < min(offset) and max(offset) <= 0.4  # within half a spacing
    assert member["steps"] > 0 and member["v_out_km_s"] != centred["v_out_km_s"]
    doc = json.loads((out / "sweep.json").read_text())
    assert doc["results"]["1"] == centred
    verdicts = doc["ensemble"]["1"]["verdicts"]
    assert len(verdicts) == 2 and doc["ensemble"]["1"]["members"] == [member]
    md = (out / "table6.md").read_text()
    assert "ensemble of 2: healed / open / not perforated" in md
    row = next(line for line in md.splitlines() if line.startswith("| 1 |"))
    counts = [verdicts.count(v) for v in ("healed", "open", "not perforated")]
    assert row.endswith(" " + " / ".join(map(str, counts)) + " → "
                        + doc["ensemble"]["1"]["verdict"] + " |")
    assert "By the ensembles' verdicts" in md
    run_cli(*args)  # again: both members from the cache
    log = [json.loads(line) for line in (out / "sweep.log").read_text().splitlines()]
    assert [entry["cached"] for entry in log] == [False, False, True, True]
    assert [entry["kwargs"].get("member", 0) for entry in log] == [0, 1, 0, 1]


def test_explain_names_the_state_of_the_hole_from_the_run(tmp_path) -> None:
    run = tmp_path / "t1"
    run_cli("impact", "--test", "1", "--spacing-mm", "0.8", "--end-us", "4", "--quiet",
            "--out", run)
    result = json.loads((run / "result.json").read_text())
    for face in ("entry", "exit"):  # a melt zone is the face's hole and the melt around it
        assert result[f"{face}_melt_zone_diameter_mm"] >= result[f"hole_diameter_{face}_mm"]
    with Image.open(run / "section.gif") as gif:  # the five frames, animated
        assert gif.n_frames == len(list(run.glob("section_*.png"))) == 5
    out = run_cli("impact", "--explain", run)
    text = (run / "explain.md").read_text()
    assert text in out.stdout
    state = "closed" if result["healed"] else "open"
    assert text.startswith(f"# Why the hole of {run} is {state}")
    if not result["healed"]:
        assert f"throat radius {result['throat_radius_final_mm']:.3f} mm at the end" in text
    assert f"the plate lost {result['plate_mass_lost_mg']:.2f} mg" in text


def test_the_projectile_choices_are_the_sweeps() -> None:
    from ionoheal.cli import build_parser  # noqa: PLC0415

    impact = build_parser()._subparsers._group_actions[0].choices["impact"]
    option = next(a for a in impact._actions if "--projectile" in a.option_strings)
    assert tuple(option.choices) == PROJECTILES


@pytest.mark.parametrize("projectile", PROJECTILES)
def test_the_projectile_option_reaches_the_case_of_a_test_and_of_a_sweep(
        tmp_path, monkeypatch, projectile) -> None:
    """--projectile builds the paper tests' sphere as asked, for --test and for --all (the
    runs themselves stubbed: only the case they are given is checked)."""
    from ionoheal import commands  # noqa: PLC0415
    from sph_impact import sweep  # noqa: PLC0415

    seen = []

    def capture(case, out_dir, *args, **kwargs):
        seen.append(next(b.kind for b in case.bodies if b.name == "projectile"))
        raise KeyboardInterrupt  # stop here: the case is what this test reads

    monkeypatch.setattr(commands, "_run_sph", capture)
    monkeypatch.setattr(sweep, "run_case", capture)
    kind = "rigid_sphere" if projectile == "rigid" else "sphere"
    stopped = run_cli("impact", "--test", "1", "--projectile", projectile, "--spacing-mm",
                      "0.8", "--out", tmp_path / "one", check=False)
    assert stopped.returncode == 130  # the command's answer to an interrupt
    with pytest.raises(KeyboardInterrupt):
        sweep.run_test(1, str(tmp_path / "all"), spacing_mm=0.8, projectile=projectile)
    assert seen == [kind, kind]
    with pytest.raises(ValueError, match="projectile: expected one of"):
        sweep.run_test(1, str(tmp_path / "all"), spacing_mm=0.8, projectile="soft")
