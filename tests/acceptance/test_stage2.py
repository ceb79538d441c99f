"""Stage 2: the paper's §2.4 FE tuning sequence (calibration/stage2.py).

The sequence's logic is tested with the SYNTHETIC stand-in FE model of tests/fe_standin.py
(milliseconds a run); the command line with the real FE model on the coarse mesh.
"""

from __future__ import annotations

import json

import pytest

from material import params
from tests.cli_runner import run_cli


def test_stage2_command_with_the_fe_model(tmp_path, table7) -> None:
    """End to end with the real FE model (coarse mesh) on one SYNTHETIC curve at 23 °C,
    10 mm/min to 15 % (past its load maximum), from Table 3: the first step runs and
    settles, the check runs, the other steps are skipped, and every output is written. Table 3
    has Table 7's A already and no rate here acts on C, so the step must leave both where they
    are; recovery from a start off the answer is tested on the reference data
    (test_calibration_on_fe_data.py) and with the stand-in FE model (tests/integration). From
    A 20 % low, this one short curve is not enough for the step to settle in its 8 iterations
    (docs/calibration.md)."""
    data = tmp_path / "data"
    (tmp_path / "conditions.csv").write_text(
        "temperature_C,crosshead_mm_per_min,max_strain\n23,10,0.15\n")
    run_cli("synth", "--model", "fe", "--mesh", "coarse", "--conditions",
            str(tmp_path / "conditions.csv"), "--params", "table7", "--thermal", "adiabatic",
            "--noise", "0.01", "--workers", "0", "--cache", str(tmp_path / "cache"),
            "--out", str(data))
    out = tmp_path / "out"
    run_cli("calibrate", str(data), "--stage", "2", "--params", "table3", "--mesh", "coarse",
            "--workers", "0", "--quiet", "--out", str(out))
    result = json.loads((out / "stage2.json").read_text())
    steps = {s["step"]: s for s in result["steps"]}
    a_step = steps["A and C from the yields at 23 °C (up to the load maximum)"]
    assert a_step["converged"] and "skipped" not in a_step
    assert a_step["curves"] == ["T23C_10mmpmin"]
    # the step leaves A where it fits (1 % noise on one yield) and C where no rate acts on it
    assert result["values"]["A_MPa"] == pytest.approx(16.5237, rel=0.01)
    assert result["values"]["C"] == 0.1367
    assert "skipped" in steps["n (with B) from 23 °C, 500 mm/min"]
    assert steps["check at 23 °C, 10/25/65/180 mm/min"]["rmse_MPa"]["T23C_10mmpmin"] < 0.3
    table = (out / "table7.md").read_text()
    assert "c0" in table and "16.52" in table
    assert (out / "fits.png").stat().st_size > 10_000
    assert params.load(str(out / "parameters.toml")).johnson_cook.A_Pa == \
        pytest.approx(result["values"]["A_MPa"] * 1e6)
    assert (out / "log.jsonl").read_text().count("\n") >= 3
