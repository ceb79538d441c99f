"""End to end: ionoheal impact and taylor write their results; bad options exit 2."""

import json

import pytest

from tests.cli_runner import run_cli


def test_impact_test1_at_coarse_spacing_writes_result_and_figures(tmp_path) -> None:
    # 0.4 mm, five particles through: the balance there is -0.25 % at 3 us; at 0.5 mm (four
    # through) it is -0.9 to -1.2 % with the sphere's start (the contact's phase within a
    # step), not within the brief's 1 % (docs/sph.md, "Validation summary")
    run_cli("impact", "--test", "1", "--spacing-mm", "0.4", "--end-us", "3", "--quiet",
            "--out", str(tmp_path / "t1"))
    result = json.loads((tmp_path / "t1" / "result.json").read_text())
    assert result["v_in_km_s"] == pytest.approx(1.93)
    assert result["perforated"] is True
    assert 0.0 < result["v_out_km_s"] < 1.93
    assert abs(result["energy"]["balance_error_percent"]) < 1.0
    assert list((tmp_path / "t1").glob("section_*.png"))
    assert list((tmp_path / "t1").glob("particles_*.vtu"))
