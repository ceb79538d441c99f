"""Stage 2: the paper's §2.4 FE tuning sequence (calibration/stage2.py).

The sequence's logic is tested with the SYNTHETIC stand-in FE model of tests/fe_standin.py
(milliseconds a run); the command line with the real FE model on the coarse mesh.
"""

from __future__ import annotations

import numpy as np
import pytest

from calibration.data.conditions import CONDITION_SETS, crosshead
from calibration.fe_fit import FEFitOptions, fit_fe
from calibration.stage2 import (
    SEQUENCE,
    THERMAL_STEP_MAX_STRAIN,
    fit_stage2,
    up_to_load_maximum,
    up_to_strain,
)
from calibration.synth import synthesize, write_synthetic
from material import params
from material.params import jc_values
from tests.cli_runner import run_cli
from tests.doubles import StandInFE
from tests.far_start import far_start


def _paper_programme(material, seed: int, max_strain: float = 1.5):
    conditions = [crosshead(c.temperature_C, c.crosshead_mm_per_min, max_strain)
                  for c in CONDITION_SETS["paper"]]
    return synthesize(material, conditions, "adiabatic", 0.01, seed, n_points=300,
                      model="fe", runner=StandInFE())


@pytest.mark.parametrize("seed", [3, 4])
def test_stage2_from_table3_recovers_table7_on_stand_in_fe_data(table7, seed) -> None:
    """From the paper's Table 3 (n 40 % off, m 19 %, theta_trans 7 K, eps0 0.0076 against
    Table 7's 0.00776) to Table 7: 3 % and 2 K, the issue's tolerance; over seeds 1-12 the
    worst value is C at 1.7 % (it absorbs the eps0 difference), theta_trans 0.23 K."""
    curves = _paper_programme(table7, seed)
    result = fit_stage2(curves, params.load("table3"), StandInFE(),
                        FEFitOptions(mesh="coarse"))
    truth = jc_values(table7)
    for key in ("A_MPa", "B_MPa", "n", "C", "m"):
        assert result.values[key] == pytest.approx(truth[key], rel=0.03), key
    assert result.values["theta_trans_K"] == pytest.approx(truth["theta_trans_K"], abs=2.0)
    assert [r.step.name for r in result.steps] == [s.name for s in SEQUENCE]
    assert all(r.converged and not r.skipped for r in result.steps)
    # the comparison steps ran the FE model on their curves
    check = result.steps[2]
    assert sorted(check.rmse_MPa) == ["T23C_10mmpmin", "T23C_180mmpmin", "T23C_25mmpmin",
                                      "T23C_65mmpmin"]
    assert max(check.rmse_MPa.values()) < 0.5  # 1 % noise on stresses up to ~40 MPa


def test_a_step_without_its_curves_is_skipped_and_says_so(table7) -> None:
    curves = [c for c in _paper_programme(table7, 5) if c.temperature_C != 40]
    result = fit_stage2(curves, params.load("table3"), StandInFE(),
                        FEFitOptions(mesh="coarse"))
    by_name = {r.step.name: r for r in result.steps}
    assert by_name["compare at 40 and 60 °C, 10 mm/min"].skipped == ""  # 60 °C is there
    theta = by_name[SEQUENCE[3].name]
    assert theta.step.free == ("theta_trans_K", "m")
    assert theta.curve_ids == ["T60C_10mmpmin"]


def test_up_to_strain_cuts_the_thermal_step_curves(table7) -> None:
    curve = [c for c in _paper_programme(table7, 6) if c.temperature_C == 40][0]
    short = up_to_strain(curve, THERMAL_STEP_MAX_STRAIN)
    assert short.strain[-1] <= THERMAL_STEP_MAX_STRAIN < curve.strain[short.strain.size]
    np.testing.assert_array_equal(short.stress_MPa, curve.stress_MPa[:short.strain.size])


def test_up_to_load_maximum_keeps_the_homogeneous_part(table7) -> None:
    curve = _paper_programme(table7, 6)[0]
    short = up_to_load_maximum(curve)
    peak = int(np.argmax(curve.stress_MPa[curve.strain <= 0.5]))
    assert short.strain.size == peak + 1
    assert short.stress_MPa[-1] == curve.stress_MPa.max() or curve.strain[
        np.argmax(curve.stress_MPa)] > 0.5
    assert 0.05 < short.strain[-1] < 0.3  # the yield's load maximum, before cold drawing


def test_stage2_refuses_true_curves_with_one_line(tmp_path, table7) -> None:
    data = tmp_path / "true"
    write_synthetic(data, table7, CONDITION_SETS["stage1"], "isothermal", 0.01, 0)
    out = run_cli("calibrate", str(data), "--stage", "2", "--out", str(tmp_path / "o"),
                  "--workers", "0", check=False)  # a traceback would raise here
    assert out.returncode == 2
    assert len(out.stderr.strip().splitlines()) == 1
    assert "calibrate --stage 2: curves" in out.stderr
    assert "expected measure 'engineering'" in out.stderr


@pytest.mark.parametrize("draw", [11, 12, 13])
def test_stage2_from_far_in_every_value_recovers_table7_on_stand_in_fe_data(table7,
                                                                           draw) -> None:
    """From a start 10-30 % off in each of A, B, n, C, m and 4-8 K in theta_trans (signs
    drawn), not from Table 3 (which has Table 7's A and C): every value is recovered within
    3 % and theta_trans within 2 K."""
    curves = _paper_programme(table7, draw)
    start = params.with_jc_values(table7, far_start(table7, draw))
    result = fit_stage2(curves, start, StandInFE(), FEFitOptions(mesh="coarse"))
    truth = jc_values(table7)
    for key in ("A_MPa", "B_MPa", "n", "C", "m"):
        assert result.values[key] == pytest.approx(truth[key], rel=0.03), (key, draw)
    assert result.values["theta_trans_K"] == pytest.approx(truth["theta_trans_K"], abs=2.0)


@pytest.mark.parametrize("draw", [11, 12, 13])
def test_joint_fit_from_far_in_every_value_recovers_table7_on_stand_in_fe_data(table7,
                                                                              draw) -> None:
    """The joint mode (all six values at once, curves cut at strain 0.8 as
    ``calibrate --stage joint --max-strain 0.8``) on the four curves of the FE-data test
    (23 °C at 60 mm/min and 500 mm/s, 40 and 60 °C at 10 mm/min), from the same far starts."""
    picks = {(23, 60.0), (23, 30000.0), (40, 10.0), (60, 10.0)}
    curves = [up_to_strain(c, THERMAL_STEP_MAX_STRAIN) for c in _paper_programme(table7, draw)
              if (c.temperature_C, c.crosshead_mm_per_min) in picks]
    assert len(curves) == 4
    fit = fit_fe(curves, table7, StandInFE(), FEFitOptions(mesh="coarse"),
                 start=far_start(table7, draw))
    assert fit.converged, fit.stop
    truth = jc_values(table7)
    for key in ("A_MPa", "B_MPa", "n", "C", "m"):
        assert fit.values[key] == pytest.approx(truth[key], rel=0.03), (key, draw)
    assert fit.values["theta_trans_K"] == pytest.approx(truth["theta_trans_K"], abs=2.0)
