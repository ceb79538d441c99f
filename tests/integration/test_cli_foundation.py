"""End to end: the foundation commands of the ionoheal command line."""

import csv
import json
import subprocess
import sys
import tomllib

import numpy as np
import pytest

from calibration.data.conditions import crosshead as condition
from calibration.data.tensile import read_tensile_dataset
from calibration.synth import synthesize, write_synthetic
from material import params
from material.point import strain_path, uniaxial_curve
from tests.cli_runner import run_cli


def test_point_command_writes_the_documented_columns(tmp_path, table7) -> None:
    path = tmp_path / "curve.csv"
    run_cli("point", "--params", "table7", "--temperature-C", "23", "--strain-rate", "0.0076",
            "--max-strain", "1.0", "--out", str(path))
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == ["strain", "stress_MPa", "plastic_strain", "temperature_C"]
    api = uniaxial_curve(table7, 296.15, 0.0076, strain_path(1.0, 1000))
    np.testing.assert_allclose([float(r["stress_MPa"]) for r in rows], api.stress_Pa / 1e6,
                               rtol=1e-15)
    assert float(rows[-1]["temperature_C"]) == pytest.approx(23.0, abs=1e-12)


def test_point_command_adiabatic_heats(tmp_path) -> None:
    path = tmp_path / "hot.csv"
    run_cli("point", "--strain-rate", "22.7", "--thermal", "adiabatic", "--out", str(path))
    with path.open() as fh:
        last = list(csv.DictReader(fh))[-1]
    assert float(last["temperature_C"]) > 30.0


def test_params_command_prints_set_and_derived_values() -> None:
    out = run_cli("params", "table7").stdout
    assert "A_MPa = 16.5237" in out
    assert "c0_m_per_s = 703.4757" in out
    assert "shear_modulus_296K_MPa" in out and "bulk_modulus_296K_MPa" in out


def test_synth_then_check_round_trip(tmp_path) -> None:
    data = tmp_path / "syn"
    run_cli("synth", "--params", "table7", "--conditions", "stage1", "--noise", "0.01",
            "--seed", "3", "--extension", "rate_dependent_modulus:k_E=0.05", "--out", str(data))
    manifest = (data / "manifest.csv").read_text()
    assert manifest.startswith("# SYNTHETIC")
    assert "rate_dependent_modulus(k_E=0.05)" in manifest and "seed=3" in manifest
    summary = run_cli("check", str(data)).stdout.splitlines()
    assert summary[0] == f"{data}: 3 curves"
    ids = [line.split()[0] for line in summary[2:5]]  # after the column header
    assert ids == ["T23C_10mmpmin", "T60C_10mmpmin", "T23C_30000mmpmin"]


def test_synth_without_noise_is_the_point_curve_and_seeds_reproduce(tmp_path, table7) -> None:
    cond = condition(40, 10)
    clean = synthesize(table7, [cond], noise=0.0, n_points=50, steps_per_point=4)[0]
    ref = uniaxial_curve(table7, 313.15, cond.strain_rate_per_s, strain_path(1.0, 200))
    np.testing.assert_array_equal(clean.stress_MPa, ref.stress_Pa[::4] / 1e6)
    a = synthesize(table7, [cond], noise=0.01, seed=7, n_points=50)[0]
    b = synthesize(table7, [cond], noise=0.01, seed=7, n_points=50)[0]
    np.testing.assert_array_equal(a.stress_MPa, b.stress_MPa)
    rel = a.stress_MPa[1:] / clean.stress_MPa[1:] - 1
    assert 0.005 < rel.std() < 0.015  # 1 % noise, 50 points


def test_synth_with_floor_and_correlated_noise_says_so_and_has_them(tmp_path) -> None:
    data = tmp_path / "syn"
    run_cli("synth", "--params", "table7", "--conditions", "stage1", "--noise", "0.01",
            "--noise-floor-mpa", "0.05", "--noise-correlation", "0.7", "--noise-process",
            "ma", "--points", "400", "--seed", "3", "--out", str(data))
    manifest = (data / "manifest.csv").read_text()
    # a window of round(1 / 0.3) = 3 draws: lag-1 correlation 2/3
    assert "noise=0.01 noise_floor_MPa=0.05 noise_process=ma noise_lag1=0.667" in manifest
    assert "ma_window=3" in manifest
    from calibration.data.tensile import read_tensile_dataset  # noqa: PLC0415
    from calibration.noise import of_curve  # noqa: PLC0415
    est = [of_curve(c) for c in read_tensile_dataset(data).curves]
    assert all(e.correlated for e in est), [e.rho for e in est]


def test_synth_api_writes_a_readable_dataset(tmp_path, table7) -> None:
    out = write_synthetic(tmp_path / "d", table7, [condition(23, 10), condition(60, 500)],
                          "adiabatic", 0.0, 1, n_points=20, record_temperature=True)
    ds = read_tensile_dataset(out)
    assert "SYNTHETIC" in ds.comment
    assert [c.curve_id for c in ds.curves] == ["T23C_10mmpmin", "T60C_500mmpmin"]
    assert ds.curves[1].temperature_history_C[-1] > 60.0


@pytest.mark.parametrize(("args", "message"), [
    (["params", "table9"], "expected a preset name"),
    (["point", "--max-strain", "-1", "--out", "x.csv"], "--max-strain: expected a positive strain"),
    (["point", "--strain-rate", "0", "--out", "x.csv"], "--strain-rate: expected a positive rate"),
    (["point", "--extension", "nope", "--out", "x.csv"], "--extension nope: expected one of"),
    (["point", "--extension", "rate_dependent_modulus:k_E=abc", "--out", "x.csv"],
     "expected NAME:coef=value"),
    (["check", "no/such/dir"], "no/such/dir"),
    (["synth", "--conditions", "nowhere.csv", "--out", "o"], "nowhere.csv: expected a condition"),
    (["synth", "--noise", "0.9", "--out", "o"], "--noise: expected a fraction"),
    (["synth", "--noise-correlation", "1.2", "--out", "o"],
     "--noise-correlation: expected in [0, 1), got 1.2"),
    (["synth", "--noise-floor-mpa", "-0.1", "--out", "o"],
     "--noise-floor-mpa: expected >= 0, got -0.1"),
    # these three ran before to a one-point curve, a curve at -300 °C, an empty dataset
    (["point", "--steps", "0", "--out", "x.csv"], "steps: expected an integer >= 1, got 0"),
    (["point", "--temperature-C", "-300", "--out", "x.csv"],
     "--temperature-C: expected above absolute zero (-273.15), got -300"),
    (["synth", "--points", "0", "--out", "o"], "--points: expected an integer >= 1, got 0"),
    # ran the whole FE test and then wrote no field
    (["tensile", "--fields-at", "0.5,5", "--max-strain", "0.5", "--out", "o"],
     "fields at strain: expected engineering strains in [0, max strain 0.5], got 5"),
    (["synth", "--model", "fe", "--workers", "-2", "--out", "o"],
     "--workers: expected an integer >= 0 (0: no Dask), got -2"),
    (["calibrate", "no/such/dir", "--stage", "2", "--workers", "-1", "--out", "o"],
     "--workers: expected an integer >= 0"),
    # stage 2 ignored it and ran
    (["calibrate", "no/such/dir", "--stage", "2", "--max-strain", "0.8", "--out", "o"],
     "--max-strain: applies to --stage joint only, got --stage 2"),
    (["diagnose", "no/such/dir", "--workers", "-1", "--out", "o"],
     "--workers: expected an integer >= 0"),
    (["tensile", "--fields-at", "0.5,half", "--out", "o"],
     "--fields-at: expected engineering strains separated by commas, got '0.5,half'"),
    (["tensile", "--thickness-mm", "-1", "--out", "o"], "thickness: expected > 0 mm, got -1.0"),
    (["tensile", "--temperature-C", "-300", "--out", "o"],
     "temperature: expected above absolute zero (-273.15 °C), got -300.0 °C"),
])
def test_bad_input_gives_one_line_and_status_2(tmp_path, args, message) -> None:
    out = run_cli(*args, check=False, cwd=tmp_path)  # a traceback would raise here
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ionoheal: error: ")
    assert message in lines[0]


def test_check_reports_a_bad_dataset_with_file_and_line(tmp_path) -> None:
    data = tmp_path / "bad"
    (data / "curves").mkdir(parents=True)
    (data / "manifest.csv").write_text(
        "curve_id,file,temperature_C,strain_rate_per_s,crosshead_mm_per_min,measure\n"
        "c1,curves/c1.csv,296.15,,10,true\n")
    (data / "curves" / "c1.csv").write_text("strain,stress_MPa\n0,0\n0.1,10\n")
    out = run_cli("check", str(data), check=False)
    assert out.returncode == 2
    assert "manifest.csv:2: column 'temperature_C'" in out.stderr and "kelvin" in out.stderr


def test_calibrate_stage1_recovers_table3_from_synthetic_point_data(tmp_path) -> None:
    data = tmp_path / "syn"
    run_cli("synth", "--params", "table3", "--conditions", "stage1", "--noise", "0",
            "--out", str(data))
    out = tmp_path / "cal"
    printed = run_cli("calibrate", str(data), "--stage", "1", "--out", str(out)).stdout
    assert "| A [MPa] | 16.5237 | 16.5237 | +0.00 |" in printed
    fitted = params.load(out / "parameters.toml").johnson_cook
    assert fitted.n == pytest.approx(2.9348, rel=1e-5)  # noise-free: the fit is exact
    assert (out / "table3.md").read_text().startswith("# Table 3 analog")
    assert (out / "stage1_fits.png").stat().st_size > 10_000
    # every output says where its data came from: SYNTHETIC here, as the manifest says
    source = f"data: {data} (SYNTHETIC data made by 'ionoheal synth'"
    assert (out / "table3.md").read_text().splitlines()[2].startswith(source)
    assert json.loads((out / "stage1.json").read_text())["provenance"].startswith(source)
    assert tomllib.loads((out / "parameters.toml").read_text())["description"].startswith(
        source)
    curve = (data / "curves" / "T23C_10mmpmin.csv").read_text()
    assert curve.startswith("# SYNTHETIC data made by 'ionoheal synth'")


def test_calibrate_names_the_missing_test_condition(tmp_path) -> None:
    conditions = tmp_path / "conditions.csv"
    conditions.write_text("temperature_C,crosshead_mm_per_min\n23,10\n23,30000\n")  # no 60 °C
    data = tmp_path / "syn"
    run_cli("synth", "--conditions", str(conditions), "--out", str(data), "--points", "20")
    out = run_cli("calibrate", str(data), "--out", str(tmp_path / "c"), check=False)
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert "60" in out.stderr and "T23C_10mmpmin" in out.stderr  # names the test, lists ours


def test_the_console_command_runs_and_refuses_bad_input_in_one_line(tmp_path) -> None:
    """The one test through a real interpreter: ``python -m ionoheal`` as installed."""
    ok = subprocess.run([sys.executable, "-m", "ionoheal", "params", "table7"],
                        capture_output=True, text=True, cwd=tmp_path)
    assert ok.returncode == 0 and "A_MPa = 16.5237" in ok.stdout
    bad = subprocess.run([sys.executable, "-m", "ionoheal", "params", "table9"],
                         capture_output=True, text=True, cwd=tmp_path)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    assert bad.stderr.strip().splitlines() == [
        "ionoheal: error: table9: expected a preset name (table3, table7, table7_melt_network, "
        "table7_network) or a TOML file"]


def test_a_bug_keeps_its_traceback_and_says_it_is_one(monkeypatch, capsys) -> None:
    """An error that is not the user's (here a ValueError from inside a command) is not
    turned into a one-line input error: it propagates, after a line saying it is a bug."""
    from ionoheal import commands

    def broken(args):
        raise ValueError("an internal inconsistency")

    monkeypatch.setattr(commands, "cmd_params", broken)
    from ionoheal.cli import main

    with pytest.raises(ValueError, match="an internal inconsistency"):
        main(["params", "table7"])
    assert "this is a bug, not bad input" in capsys.readouterr().err
