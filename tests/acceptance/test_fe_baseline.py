"""Diagnosis of engineering curves: the FE baseline by defect correction.

The FE dog-bone takes minutes a run, so these tests put a STAND-IN for it behind the
forward runner's interface: the homogeneous bar's engineering curve times a necking factor
that grows with plastic strain (so the defect depends on the parameters, as the FE one
does), and a run that stops early at 60 °C. Data made with it are SYNTHETIC. The real FE
model's baseline is exercised by the report on data/reference (docs/diagnose.md).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from calibration.data.conditions import CONDITION_SETS
from calibration.data.tensile import TensileDataset
from calibration.diagnosis.fe_baseline import FEBaseline
from calibration.diagnosis.report import write_diagnosis
from calibration.diagnosis.select import diagnose
from calibration.fe_fit import FEFitOptions
from calibration.synth import synthesize
from tests.doubles import STOP_AT_60C, StandInFE


def _engineering(material, seed: int) -> TensileDataset:
    curves = synthesize(material, CONDITION_SETS["diagnose"], "adiabatic", 0.01, seed,
                        n_points=100, model="fe", runner=StandInFE())
    return TensileDataset(Path("synthetic"), tuple(curves),
                          "SYNTHETIC (tests/test_fe_baseline.py, stand-in FE)")


def _fe() -> FEBaseline:
    return FEBaseline(StandInFE(), FEFitOptions(mesh="coarse", max_iterations=6))


def test_hidden_rate_dependent_modulus_in_engineering_curves_is_found(table7,
                                                                       tmp_path) -> None:
    # k_E = 0.03: the middle of tests/test_diagnose.py's range
    data = _engineering(table7.with_extension("rate_dependent_modulus", k_E=0.03), 7)
    d = diagnose(data, table7, fe=_fe())
    assert d.measure == "engineering" and "self_heating" not in d.candidates
    assert [f.effect for f in d.findings][:1] == ["rate_dependent_modulus"], \
        [(f.effect, f.gain) for f in d.findings]
    assert d.findings[0].gain >= 1.5
    fitted = d.findings[0].evaluated.fit.values["rate_dependent_modulus.k_E"]
    assert fitted == pytest.approx(0.03, rel=0.1)
    # the FE check runs the stand-in at the extended values: better than the baseline's
    assert d.fe["fe_check"]["fe_rmse_MPa"] < d.fe["fe_rmse_MPa"] / 1.5
    write_diagnosis(d, tmp_path)
    report = (tmp_path / "report.md").read_text()
    assert "## FE baseline" in report and "FE check (in sample)" in report
    # the stand-in has no cache: every run is this run's, and the counts read as English
    iterations, runs = d.fe["iterations"], d.fe["fe_runs_total"]
    assert (f"{iterations} FE iteration{'s' * (iterations != 1)}, {runs} FE runs "
            "(all computed by this run; stop:") in report
    summary = json.loads((tmp_path / "diagnosis.json").read_text())
    assert summary["method"]["measure"] == "engineering"
    assert summary["method"]["fe_baseline"]["fe_check"]["model"] == \
        "johnson_cook+rate_dependent_modulus"
    assert (tmp_path / "finding_1_rate_dependent_modulus.png").stat().st_size > 10_000


def test_engineering_curves_without_an_effect_give_no_finding(table7) -> None:
    data = _engineering(table7, 8)
    d = diagnose(data, table7, fe=_fe())
    assert d.findings == [], [(f.effect, f.gain) for f in d.findings]
    assert d.fe["converged"]
    # the 60 °C curves end where the stand-in stops, and the fit reaches all their points
    assert max(c.strain[-1] for c in d.curves if c.temperature_C == 60) == \
        pytest.approx(STOP_AT_60C)
    assert d.fe["dropped_points"] == {}
