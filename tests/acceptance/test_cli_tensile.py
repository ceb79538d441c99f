"""End to end: ionoheal tensile writes the curve, the fields and the figure; a run that cannot
converge says where it stopped and keeps the curve."""

import csv

import meshio
import pytest

from tests.cli_runner import run_cli


def _run(tmp_path, *args):
    return run_cli("tensile", "--quiet", "--mesh", "coarse", "--out", str(tmp_path / "out"),
                   *args, check=False)


def test_tensile_command_writes_curve_fields_and_png(tmp_path) -> None:
    out = _run(tmp_path, "--max-strain", "0.3", "--fields-at", "0.1,0.3")
    assert out.returncode == 0, out.stderr
    d = tmp_path / "out"
    with (d / "curve.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == ["strain_eng", "stress_eng_MPa", "strain_true", "stress_true_MPa",
                             "temperature_C"]
    assert float(rows[-1]["strain_eng"]) == pytest.approx(0.3)
    assert 12.0 < max(float(r["stress_eng_MPa"]) for r in rows) < 17.0  # yield ~ A = 16.5
    vtu = sorted((d / "fields").glob("*.vtu"))
    assert [p.name for p in vtu] == ["strain_0.100.vtu", "strain_0.300.vtu"]
    mesh = meshio.read(vtu[-1])
    assert mesh.cell_data["plastic_strain"][0].max() > 0.0
    assert (d / "curve.png").stat().st_size > 10_000


def test_tensile_failure_reports_strain_reached_and_keeps_curve(tmp_path) -> None:
    # Above theta_melt Johnson–Cook has no strength: the specimen cannot carry the pull.
    out = _run(tmp_path, "--max-strain", "0.5", "--temperature-C", "100", "--thermal",
               "isothermal")
    assert out.returncode == 1
    assert "no strength at 373.15 K" in out.stderr and "strain reached 0" in out.stderr
    assert (tmp_path / "out" / "curve.csv").exists()
