"""Readers and writers of the tensile data directory and the impact test table."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from calibration.data.conditions import GRIP_DISTANCE_MM
from calibration.data.tensile import (
    TensileCurve,
    read_tensile_dataset,
    summarize,
    write_tensile_dataset,
)
from ionoheal.paper import REFERENCE_DATA
from material.fileio import InputError
from sph_impact.paper_tests import (
    PAPER_IMPACT_TESTS,
    ImpactTest,
    read_impact_tests,
    write_impact_tests,
)

HEADER = "curve_id,file,temperature_C,strain_rate_per_s,crosshead_mm_per_min,measure"
ROW = "c1,curves/c1.csv,23,,10,true"
CURVE = "strain,stress_MPa\n0.0,0.0\n0.01,5.0\n0.1,15.0\n"


def make_dataset(root: Path, rows: list[str] | None = None, curves: dict[str, str] | None = None,
                 header: str = HEADER) -> Path:
    """A dataset folder: manifest header on line 1, ``rows`` from line 2."""
    root.mkdir(parents=True, exist_ok=True)
    rows = [ROW] if rows is None else rows
    (root / "manifest.csv").write_text("\n".join([header, *rows]) + "\n")
    for rel, text in ({"curves/c1.csv": CURVE} if curves is None else curves).items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text)
    return root


def tensile_error(path: Path) -> str:
    with pytest.raises(InputError) as info:
        read_tensile_dataset(path)
    message = str(info.value)
    assert "\n" not in message
    return message


def curve_error(tmp_path: Path, curve_text: str) -> tuple[str, str]:
    """Message for a dataset whose only curve file has ``curve_text``; and that file's path."""
    root = make_dataset(tmp_path / "d", curves={"curves/c1.csv": curve_text})
    return tensile_error(root), str(root / "curves" / "c1.csv")


# ---------------------------------------------------------------- InputError


def test_input_error_format_leaves_out_missing_parts() -> None:
    assert str(InputError("expected x, got y", file="f.csv", line=3, column="a")) == (
        "f.csv:3: column 'a': expected x, got y")
    assert str(InputError("expected x, got y", file="f.csv")) == "f.csv: expected x, got y"
    assert str(InputError("expected x,\n got y", file="f.csv", column=("a", "b"))) == (
        "f.csv: columns 'a' and 'b': expected x, got y")


# ---------------------------------------------------------------- tensile: good input


def test_reads_minimal_dataset_and_derives_rate_from_crosshead(tmp_path: Path) -> None:
    ds = read_tensile_dataset(make_dataset(tmp_path / "d"))
    (c,) = ds.curves
    assert c.curve_id == "c1" and c.measure == "true" and c.file == "curves/c1.csv"
    assert c.crosshead_mm_per_min == 10.0
    assert c.strain_rate_per_s == pytest.approx(10 / 60 / 22)
    assert GRIP_DISTANCE_MM == 22.0
    np.testing.assert_array_equal(c.strain, [0.0, 0.01, 0.1])
    np.testing.assert_array_equal(c.stress_MPa, [0.0, 5.0, 15.0])
    assert c.temperature_history_C is None


def test_accepts_comments_anywhere_extra_columns_and_manifest_path(tmp_path: Path) -> None:
    root = make_dataset(
        tmp_path / "d",
        header="# SYNTHETIC test data\n# second line\nnote," + HEADER + ",operator",
        rows=["x,c1,sub/c1.csv,40,0.01,,Engineering,me", "# trailing comment"],
        curves={"sub/c1.csv": "# exported\nstrain,stress_MPa,temperature_C,force_N\n"
                              "0,0,40,0\n# mid comment\n\n0.5,10,41.5,3\n"},
    )
    ds = read_tensile_dataset(root / "manifest.csv")
    assert ds.comment == "SYNTHETIC test data\nsecond line"
    (c,) = ds.curves
    assert c.measure == "engineering" and c.crosshead_mm_per_min is None
    assert c.strain_rate_per_s == 0.01
    np.testing.assert_array_equal(c.temperature_history_C, [40.0, 41.5])


def test_rate_and_crosshead_within_two_percent_are_accepted(tmp_path: Path) -> None:
    rate = 10 / 60 / 22 * 1.019
    ds = read_tensile_dataset(make_dataset(tmp_path / "d", rows=[f"c1,curves/c1.csv,23,{rate},10,"
                                                                  "true"]))
    assert ds.curves[0].strain_rate_per_s == rate


def make_curve(curve_id: str, rate: float, crosshead: float | None, history: bool) -> TensileCurve:
    strain = np.linspace(0.0, 2.0, 7) ** 1.3 / 3.0
    stress = 16.5 * np.tanh(strain / 0.05) + 0.1 / 3.0
    temp = 23.0 + 9.0 * strain if history else None
    return TensileCurve(curve_id, 23.0, rate, crosshead, "true", strain, stress, temp,
                        f"curves/{curve_id}.csv")


def test_tensile_round_trip(tmp_path: Path) -> None:
    curves = [make_curve("r1", 10 / 60 / 22, 10.0, True), make_curve("r2", 22.7, None, False)]
    out = write_tensile_dataset(tmp_path / "new" / "ds", curves, "SYNTHETIC round trip\nline 2")
    ds = read_tensile_dataset(out)
    assert ds.comment == "SYNTHETIC round trip\nline 2"
    assert (out / "manifest.csv").read_text().startswith("# SYNTHETIC round trip\n# line 2\n")
    assert [c.curve_id for c in ds.curves] == ["r1", "r2"]
    for got, want in zip(ds.curves, curves, strict=True):
        for name in ("temperature_C", "strain_rate_per_s", "crosshead_mm_per_min", "measure",
                     "file"):
            assert getattr(got, name) == getattr(want, name)
        np.testing.assert_array_equal(got.strain, want.strain)
        np.testing.assert_array_equal(got.stress_MPa, want.stress_MPa)
    np.testing.assert_array_equal(ds.curves[0].temperature_history_C,
                                  curves[0].temperature_history_C)
    assert ds.curves[1].temperature_history_C is None
    # no temp files left behind; an existing dataset may be overwritten
    assert not [p for p in out.rglob("*") if p.name.endswith(".tmp")]
    write_tensile_dataset(out, curves[:1], "")
    assert len(read_tensile_dataset(out).curves) == 1


def test_writer_refuses_non_empty_folder_without_manifest(tmp_path: Path) -> None:
    (tmp_path / "precious.txt").write_text("keep me")
    with pytest.raises(InputError, match="non-empty directory without manifest.csv"):
        write_tensile_dataset(tmp_path, [make_curve("r1", 0.01, None, False)], "")
    assert sorted(os.listdir(tmp_path)) == ["precious.txt"]


def test_summarize_lists_conditions_and_comment(tmp_path: Path) -> None:
    out = write_tensile_dataset(tmp_path / "ds", [make_curve("r1", 10 / 60 / 22, 10.0, True)],
                                "SYNTHETIC demo")
    text = summarize(read_tensile_dataset(out))
    assert "1 curve" in text and "SYNTHETIC demo" in text
    line = next(x for x in text.splitlines() if x.strip().startswith("r1"))
    for piece in ("23", "0.00758", "10", "true", "7", "yes"):
        assert piece in line.split()


# ---------------------------------------------------------------- tensile: bad manifest


def test_missing_manifest(tmp_path: Path) -> None:
    (tmp_path / "d").mkdir()
    msg = tensile_error(tmp_path / "d")
    assert msg.startswith(f"{tmp_path / 'd' / 'manifest.csv'}: expected") and "no such file" in msg
    assert "no such directory" in tensile_error(tmp_path / "nowhere")


def test_missing_curve_file_names_manifest_line(tmp_path: Path) -> None:
    root = make_dataset(tmp_path / "d", rows=[ROW, "c2,curves/c2.csv,23,,10,true"])
    msg = tensile_error(root)
    assert msg.startswith(f"{root / 'manifest.csv'}:3: column 'file': expected an existing")
    assert "'curves/c2.csv'" in msg


def test_missing_manifest_column_lists_found_columns(tmp_path: Path) -> None:
    root = make_dataset(tmp_path / "d", header=HEADER.replace(",measure", ",meas"),
                        rows=["c1,curves/c1.csv,23,,10,true"])
    msg = tensile_error(root)
    assert msg.startswith(f"{root / 'manifest.csv'}:1: column 'measure': expected")
    assert "'meas'" in msg and "'curve_id'" in msg


def test_missing_both_rate_columns(tmp_path: Path) -> None:
    root = make_dataset(tmp_path / "d", header="curve_id,file,temperature_C,measure",
                        rows=["c1,curves/c1.csv,23,true"])
    msg = tensile_error(root)
    assert msg.startswith(
        f"{root / 'manifest.csv'}:1: columns 'strain_rate_per_s' and 'crosshead_mm_per_min':")


def test_neither_rate_given(tmp_path: Path) -> None:
    root = make_dataset(tmp_path / "d", rows=["c1,curves/c1.csv,23,,,true"])
    msg = tensile_error(root)
    assert msg.startswith(
        f"{root / 'manifest.csv'}:2: columns 'strain_rate_per_s' and 'crosshead_mm_per_min':")
    assert "got both empty" in msg


def test_rate_and_crosshead_disagree(tmp_path: Path) -> None:
    root = make_dataset(tmp_path / "d", rows=["c1,curves/c1.csv,23,0.01,10,true"])
    msg = tensile_error(root)
    assert msg.startswith(f"{root / 'manifest.csv'}:2: columns 'strain_rate_per_s' and "
                          "'crosshead_mm_per_min': expected them to agree within 2 %")
    assert "0.007576" in msg and "+32 %" in msg


@pytest.mark.parametrize(("rate", "crosshead", "column"), [
    ("0", "", "strain_rate_per_s"), ("-0.01", "", "strain_rate_per_s"),
    ("", "0", "crosshead_mm_per_min"), ("", "-5", "crosshead_mm_per_min"),
])
def test_non_positive_rate(tmp_path: Path, rate: str, crosshead: str, column: str) -> None:
    root = make_dataset(tmp_path / "d", rows=[f"c1,curves/c1.csv,23,{rate},{crosshead},true"])
    msg = tensile_error(root)
    assert msg.startswith(f"{root / 'manifest.csv'}:2: column '{column}': expected a positive")


def test_bad_measure(tmp_path: Path) -> None:
    root = make_dataset(tmp_path / "d", rows=["c1,curves/c1.csv,23,,10,nominal"])
    msg = tensile_error(root)
    assert msg == (f"{root / 'manifest.csv'}:2: column 'measure': expected 'true' or "
                   "'engineering', got 'nominal'")


def test_duplicate_curve_ids_name_both_lines(tmp_path: Path) -> None:
    root = make_dataset(tmp_path / "d", rows=[ROW, "# comment counts as a line", ROW])
    msg = tensile_error(root)
    assert msg.startswith(f"{root / 'manifest.csv'}:4: column 'curve_id': expected unique")
    assert "line 2" in msg and "line 4" in msg


def test_manifest_temperature_in_kelvin(tmp_path: Path) -> None:
    root = make_dataset(tmp_path / "d", rows=["c1,curves/c1.csv,296.15,,10,true"])
    msg = tensile_error(root)
    assert msg == (f"{root / 'manifest.csv'}:2: column 'temperature_C': temperature looks "
                   "like kelvin (296.15); give it in °C")


def test_manifest_non_numeric_temperature(tmp_path: Path) -> None:
    root = make_dataset(tmp_path / "d", rows=["c1,curves/c1.csv,room,,10,true"])
    assert tensile_error(root) == (f"{root / 'manifest.csv'}:2: column 'temperature_C': "
                                   "expected a number, got 'room'")


def test_manifest_without_rows(tmp_path: Path) -> None:
    root = make_dataset(tmp_path / "d", rows=[], curves={})
    assert "expected at least one curve row" in tensile_error(root)


@pytest.mark.parametrize(("rel", "why"), [
    ("/etc/passwd", "absolute path"), ("C:\\data\\c1.csv", "absolute path"),
    ("../c1.csv", "leaves it"), ("curves/../../c1.csv", "leaves it"),
])
def test_rejects_absolute_or_escaping_paths(tmp_path: Path, rel: str, why: str) -> None:
    root = make_dataset(tmp_path / "d", rows=[f"c1,{rel},23,,10,true"])
    msg = tensile_error(root)
    assert msg.startswith(f"{root / 'manifest.csv'}:2: column 'file':") and why in msg


# ---------------------------------------------------------------- tensile: bad curve files


def test_missing_curve_column_lists_found_columns(tmp_path: Path) -> None:
    msg, file = curve_error(tmp_path, "# header follows\nstrain,stress\n0,0\n0.1,1\n")
    assert msg.startswith(f"{file}:2: column 'stress_MPa': expected this column")
    assert "'strain', 'stress'" in msg


def test_non_numeric_cell(tmp_path: Path) -> None:
    msg, file = curve_error(tmp_path, "strain,stress_MPa\n0,0\n# note\n0.1,abc\n")
    assert msg == f"{file}:4: column 'stress_MPa': expected a number, got 'abc'"


@pytest.mark.parametrize("bad", ["nan", "inf", "-Infinity"])
def test_nan_or_inf(tmp_path: Path, bad: str) -> None:
    msg, file = curve_error(tmp_path, f"strain,stress_MPa\n0,0\n{bad},1\n")
    assert msg == f"{file}:3: column 'strain': expected a finite number, got '{bad}'"


def test_decreasing_strain_names_the_line(tmp_path: Path) -> None:
    msg, file = curve_error(tmp_path, "strain,stress_MPa\n0,0\n0.2,5\n0.1,6\n")
    assert msg.startswith(f"{file}:4: column 'strain': expected non-decreasing strain")
    assert "0.1 after 0.2 on line 3" in msg


def test_strain_in_percent(tmp_path: Path) -> None:
    msg, file = curve_error(tmp_path, "strain,stress_MPa\n0,0\n50,10\n190,20\n")
    assert msg == (f"{file}:4: column 'strain': strain looks like percent (max 190.0); "
                   "give it as a fraction")


def test_stress_in_pa(tmp_path: Path) -> None:
    msg, file = curve_error(tmp_path, "strain,stress_MPa\n0,0\n0.5,16500000\n1.0,1.6e7\n")
    assert msg.startswith(f"{file}:3: column 'stress_MPa': stress looks like Pa")


def test_curve_temperature_in_kelvin(tmp_path: Path) -> None:
    msg, file = curve_error(tmp_path, "strain,stress_MPa,temperature_C\n0,0,296\n0.5,9,305.2\n")
    assert msg == (f"{file}:3: column 'temperature_C': temperature looks like kelvin "
                   "(max 305.2); give it in °C")


def test_empty_curve(tmp_path: Path) -> None:
    msg, file = curve_error(tmp_path, "strain,stress_MPa\n# nothing measured\n")
    assert msg == f"{file}: expected data rows after the header, got none"


def test_single_point_curve(tmp_path: Path) -> None:
    msg, file = curve_error(tmp_path, "strain,stress_MPa\n0,0\n")
    assert msg == f"{file}:2: expected at least 2 data rows, got 1"


# ---------------------------------------------------------------- impact table

IMPACT_HEADER = "test,velocity_km_s,thickness_mm,projectile_diameter_mm,healed"


def impact_error(tmp_path: Path, rows: list[str], header: str = IMPACT_HEADER) -> tuple[str, str]:
    path = tmp_path / "impact_tests.csv"
    path.write_text("\n".join([header, *rows]) + "\n")
    with pytest.raises(InputError) as info:
        read_impact_tests(path)
    assert "\n" not in str(info.value)
    return str(info.value), str(path)


def test_paper_table_matches_tables_1_and_6() -> None:
    tests = read_impact_tests(PAPER_IMPACT_TESTS)
    assert [t.test for t in tests] == [1, 2, 3, 4, 5, 6]
    assert [t.velocity_km_s for t in tests] == [1.93, 1.80, 1.64, 3.90, 4.00, 4.10]
    assert [t.thickness_mm for t in tests] == [2, 3, 5, 2, 3, 5]
    assert [t.healed for t in tests] == [True, True, True, False, True, True]
    assert all(t.projectile_diameter_mm == 1.5 for t in tests)
    for t in tests:
        assert float(t.observations["t_over_d"]) == pytest.approx(t.thickness_mm / 1.5, abs=0.01)
    melt = [t.observations["exit_melt_zone_diameter_mm"] for t in tests]
    assert melt == ["1.5", "", "", "4", "4", ""]
    assert tests[0].observations["morphology"] == "indented entry, melted exit zone"
    assert "filaments" in tests[1].observations["morphology"]


def test_impact_round_trip(tmp_path: Path) -> None:
    tests = read_impact_tests(PAPER_IMPACT_TESTS)
    out = write_impact_tests(tmp_path, tests)
    assert out == tmp_path / "impact_tests.csv"
    assert read_impact_tests(out) == tests
    extra = (ImpactTest(7, 2.5, 4.0, 1.0, False, {"note": "a, b"}),)
    assert read_impact_tests(write_impact_tests(tmp_path / "x.csv", extra)) == extra


def test_impact_missing_file(tmp_path: Path) -> None:
    with pytest.raises(InputError) as info:
        read_impact_tests(tmp_path / "none.csv")
    assert str(info.value) == (
        f"{tmp_path / 'none.csv'}: expected an impact test table, got no such file")


def test_impact_missing_column(tmp_path: Path) -> None:
    msg, file = impact_error(tmp_path, ["1,1.9,2,1.5,yes"],
                             header=IMPACT_HEADER.replace("healed", "sealed"))
    assert msg.startswith(f"{file}:1: column 'healed': expected this column") and "'sealed'" in msg


def test_impact_non_numeric(tmp_path: Path) -> None:
    msg, file = impact_error(tmp_path, ["1,1.9,2,1.5,yes", "2,fast,3,1.5,yes"])
    assert msg == f"{file}:3: column 'velocity_km_s': expected a number, got 'fast'"


def test_impact_healed_not_yes_no(tmp_path: Path) -> None:
    msg, file = impact_error(tmp_path, ["1,1.9,2,1.5,maybe"])
    assert msg == f"{file}:2: column 'healed': expected 'yes' or 'no', got 'maybe'"


def test_impact_duplicate_test_numbers(tmp_path: Path) -> None:
    msg, file = impact_error(tmp_path, ["1,1.9,2,1.5,yes", "# c", "1,3.9,2,1.5,no"])
    assert msg.startswith(f"{file}:4: column 'test': expected unique test numbers")
    assert "line 2" in msg and "line 4" in msg


@pytest.mark.parametrize(("row", "column"), [
    ("0,1.9,2,1.5,yes", "test"), ("1.5,1.9,2,1.5,yes", "test"),
    ("1,-1.9,2,1.5,yes", "velocity_km_s"), ("1,1.9,0,1.5,yes", "thickness_mm"),
    ("1,1.9,2,0,yes", "projectile_diameter_mm"),
])
def test_impact_non_positive_numbers(tmp_path: Path, row: str, column: str) -> None:
    msg, file = impact_error(tmp_path, [row])
    assert msg.startswith(f"{file}:2: column '{column}': expected a positive")


def test_the_bundled_reference_dataset_says_synthetic_in_every_file() -> None:
    root = REFERENCE_DATA
    ds = read_tensile_dataset(root)
    assert ds.comment.startswith("SYNTHETIC")
    for curve in ds.curves:
        assert (root / curve.file).read_text().startswith("# SYNTHETIC"), curve.file
