"""Diagnosis of engineering curves: the FE baseline by defect correction.

The FE dog-bone takes minutes a run, so these tests put a STAND-IN for it behind the
forward runner's interface: the homogeneous bar's engineering curve times a necking factor
that grows with plastic strain (so the defect depends on the parameters, as the FE one
does), and a run that stops early at 60 °C. Data made with it are SYNTHETIC. The real FE
model's baseline is exercised by the report on data/reference (docs/diagnose.md).
"""

from __future__ import annotations

from tests.cli_runner import run_cli


def test_a_dataset_mixing_measures_is_refused_in_one_line(tmp_path) -> None:
    data = tmp_path / "mixed"
    (data / "curves").mkdir(parents=True)
    (data / "manifest.csv").write_text(
        "curve_id,file,temperature_C,strain_rate_per_s,crosshead_mm_per_min,measure\n"
        "c1,curves/c1.csv,23,,10,engineering\nc2,curves/c1.csv,40,,10,true\n")
    (data / "curves" / "c1.csv").write_text("strain,stress_MPa\n0,0\n0.05,10\n0.1,12\n")
    out = run_cli("diagnose", str(data), "--out", str(tmp_path / "out"), "--workers", "0",
                  check=False)  # a traceback would raise here
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert "the curves mix measures engineering and true: expected one measure" in lines[0]
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == []
