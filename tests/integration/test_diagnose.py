"""Diagnosis: residual statistics, the joint fit, folds, and hidden effects found blind.

The hidden-effect tests make SYNTHETIC material-point data with `calibration.synth` (the API
of `ionoheal synth`), with the effect's magnitude and the noise seed drawn at random within
the physical ranges below, run the diagnosis without telling it the effect, and check the
name of the first finding and its gain. The draws are reproducible: they come from
IONOHEAL_DIAGNOSE_SEED (default 2026) and the case's name; set it to explore other draws.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from calibration.data.conditions import CONDITION_SETS
from calibration.diagnosis.point_fit import ModelSpec, PointModel
from calibration.diagnosis.report import _noise_lines, noise_summary
from calibration.diagnosis.residuals import structure
from calibration.diagnosis.select import condition_folds
from calibration.fitting import noise_scale_MPa
from calibration.synth import synthesize, write_synthetic
from material import params
from material.params import with_jc_values
from tests.cli_runner import run_cli

# ------------------------------------------------------------------ statistics and parts

def test_noise_scale_recovers_the_synthetic_noise(table7) -> None:
    curves = synthesize(table7, CONDITION_SETS["diagnose"], noise=0.01, seed=11)
    rel = [float(np.median(noise_scale_MPa(c) / np.maximum(np.abs(c.stress_MPa),
                                                           0.1 * c.stress_MPa.max())))
           for c in curves]
    # 200 points per curve: the MAD estimate scatters by about 8 % (1/sqrt(0.37 * 200))
    assert np.mean(rel) == pytest.approx(0.01, rel=0.05)
    assert max(abs(r / 0.01 - 1) for r in rel) < 0.3


@pytest.mark.parametrize("correlation", [0.0, 0.69])
def test_the_noise_of_each_curve_weights_whitens_and_is_reported(table7, correlation) -> None:
    """SYNTHETIC 1 % noise with a 0.05 MPa floor, independent or over a 3-point window: the
    model's weights are its sigma, its standardized residuals whitened by its rho, and the
    report's "Noise" section says whether correlated noise was found."""
    curves = synthesize(table7, CONDITION_SETS["diagnose"], noise=0.01, seed=3,
                        noise_floor_MPa=0.05, noise_correlation=correlation,
                        noise_process="ma")
    model = PointModel(curves)
    z = np.ones(curves[0].strain.size)
    assert np.allclose(model.standardized(0, model.sigma[0] * z), model.noise[0].whiten(z))
    summary = noise_summary(SimpleNamespace(curves=curves, noise=model.noise))
    assert summary["correlated"] == bool(correlation)
    assert [c["curve_id"] for c in summary["per_curve"]] == [c.curve_id for c in curves]
    lines = "\n".join(_noise_lines(SimpleNamespace(curves=curves, noise=model.noise,
                                                   sigma=model.sigma)))
    if correlation:
        assert "**Correlated noise found**" in lines and "moving average" in lines
        assert 0.6 < summary["lag1_median"] < 0.75
    else:
        assert "No correlated noise found" in lines
        assert abs(summary["lag1_median"]) < 0.2
    floors = [c["floor_MPa"] for c in summary["per_curve"]]
    assert 0.02 < np.median(floors) < 0.1


def test_structure_statistic_is_chi_square_on_noise_and_sees_a_trend(table7) -> None:
    curves = synthesize(table7, CONDITION_SETS["diagnose"], noise=0.0, seed=0)
    rng = np.random.default_rng(5)
    eps_p = [np.maximum(c.strain - 0.08, 0.0) for c in curves]
    p_values = {k: [] for k in ("strain_rate", "temperature", "plastic_strain",
                                "elastic_strain")}
    for _ in range(200):
        z = [rng.standard_normal(c.strain.size) for c in curves]
        for k, s in structure(curves, z, eps_p).items():
            p_values[k].append(s.p_value)
    for k, p in p_values.items():  # p-values of noise are uniform: 200 draws, 5 % band
        assert 0.4 < np.mean(p) < 0.6, k
        assert np.mean(np.array(p) < 0.05) < 0.1, k
    # a residual of one noise standard deviation on the ~17 elastic points of each of the
    # two fastest curves only (34 of 3015 points): the elastic-strain cells see it
    fast = np.argsort([c.strain_rate_per_s for c in curves])[-2:]
    z = [rng.standard_normal(c.strain.size) + (1.0 * (ep <= 0.002) if i in fast else 0.0)
         for i, (c, ep) in enumerate(zip(curves, eps_p, strict=True))]
    found = structure(curves, z, eps_p)
    assert found["elastic_strain"].p_value < 1e-3
    assert found["plastic_strain"].p_value > 1e-3


def _jc_truth(material) -> dict[str, float]:
    jc = material.johnson_cook
    return {"A_MPa": jc.A_Pa / 1e6, "B_MPa": jc.B_Pa / 1e6, "n": jc.n, "C": jc.C,
            "m": jc.m, "theta_trans_K": jc.theta_trans_K}


def test_joint_fit_recovers_table7_from_noise_free_data(table7) -> None:
    """From 2 % off, to round-off. (From Table 3, n = 2.93 against 2.09, the trust region
    can stall a few 1e-4 away on noise-free data: the points that straddle the yield kink
    make the cost non-smooth there. Noise hides that; see the next test.)"""
    curves = synthesize(table7, CONDITION_SETS["diagnose"], noise=0.0, seed=0)
    truth = _jc_truth(table7)
    start = with_jc_values(table7, {k: 1.02 * v for k, v in truth.items() if k != "theta_trans_K"})
    fit = PointModel(curves).fit(ModelSpec(), start, tol=1e-10)
    for key, value in truth.items():
        assert fit.values[key] == pytest.approx(value, rel=1e-8), key


def test_joint_fit_on_noisy_data_from_table3_values(table7) -> None:
    # 1 % noise, 3015 points: measured worst 0.63 % (C), theta_trans within 0.01 K
    curves = synthesize(table7, CONDITION_SETS["diagnose"], noise=0.01, seed=1)
    fit = PointModel(curves).fit(ModelSpec(), params.load("table3"))
    for key, value in _jc_truth(table7).items():
        tol = 0.05 / value if key == "theta_trans_K" else 0.01
        assert fit.values[key] == pytest.approx(value, rel=tol), key
    assert fit.chi2 / fit.n_points == pytest.approx(1.0, abs=0.1)


@pytest.mark.parametrize("spec", [ModelSpec(), ModelSpec(("rate_dependent_modulus",
                                                          "self_heating"))])
def test_the_fit_jacobian_of_sensitivities_equals_central_differences(table7, spec) -> None:
    """The weighted residuals' Jacobian from the kernel's sensitivities against central
    differences of the residuals (step 1e-5 of each value), on SYNTHETIC data with AR(1)
    noise (the whitening acts on the columns too) and a floor; with self_heating each curve
    heats by its own fraction. Measured: 2e-9 to 2e-6 of each column's largest value, and
    5e-5 for the heating's rate_th and 1e-5 for its beta, both on the heated 35 °C curve,
    which starts 0.15 K above theta_trans, where the thermal factor's slope in T is
    unbounded (m = 0.48 < 1)."""
    curves = synthesize(table7.with_extension("rate_dependent_modulus", k_E=0.03),
                        CONDITION_SETS["diagnose"], noise=0.01, seed=5,
                        noise_floor_MPa=0.05, noise_correlation=0.5, noise_process="ar1")
    model = PointModel(curves)
    which = range(len(curves))
    x = spec.start(table7)
    residuals, jac = model.with_jacobian(spec, table7, x, which, spec.bounds(table7))
    plain = model.weighted_residuals(spec.material(table7, x), which, spec.heating(x))
    assert np.array_equal(residuals, plain)
    assert model.fallback_runs == 0
    for j in range(x.size):
        h = 1e-5 * max(1.0, abs(x[j]))
        moved = [x + s * h * np.eye(x.size)[j] for s in (1, -1)]
        up, down = (model.weighted_residuals(spec.material(table7, v), which,
                                             spec.heating(v)) for v in moved)
        fd = (up - down) / (2 * h)
        assert np.abs(jac[:, j] - fd).max() <= 1e-4 * np.abs(fd).max(), spec.keys()[j]


def test_the_fit_lands_where_forward_differences_land(table7) -> None:
    """The baseline fit on SYNTHETIC 1 % data with the sensitivities' Jacobian and with
    forward differences (sensitivities=False), both to tol 1e-10: the same values
    to 1e-6 and chi-square to 1e-9, in a seventh of the curve runs (measured: 150 against
    1050; a Jacobian by differences runs every curve once per value, six here)."""
    curves = synthesize(table7, CONDITION_SETS["diagnose"], noise=0.01, seed=1)
    sens, fd = PointModel(curves), PointModel(curves, sensitivities=False)
    a = sens.fit(ModelSpec(), params.load("table3"), tol=1e-10)
    b = fd.fit(ModelSpec(), params.load("table3"), tol=1e-10)
    for key, value in b.values.items():
        assert a.values[key] == pytest.approx(value, rel=1e-6), key
    assert a.chi2 == pytest.approx(b.chi2, rel=1e-9)
    assert sens.evaluations * 6 < fd.evaluations


def test_folds_hold_each_condition_out_once_with_its_replicates(table7) -> None:
    curves = synthesize(table7, CONDITION_SETS["diagnose"], noise=0.01, seed=1)
    curves = curves + synthesize(table7, CONDITION_SETS["diagnose"][:2], noise=0.01, seed=2)
    folds = condition_folds(curves, 5)
    assert len(folds) == 5
    assert sorted(i for f in folds for i in f) == list(range(len(curves)))
    n = len(CONDITION_SETS["diagnose"])
    for replicate in (n, n + 1):  # a replicate sits in the fold of its condition
        original = replicate - n
        assert any(original in f and replicate in f for f in folds)
    assert len(condition_folds(curves, 0)) == n  # leave one condition out


# ------------------------------------------------------------------ command-line errors

def _cli(*args: str):
    return run_cli(*args, check=False)  # a traceback would raise here


def _one_line_error(out, message: str) -> None:
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ionoheal: error: "), out.stderr
    assert message in lines[0]


@pytest.mark.parametrize(("args", "message"), [
    (["--folds", "1"], "--folds: expected 0 (leave one condition out) or at least 2"),
    (["--params", "table9"], "expected a preset name"),
])
def test_diagnose_bad_options(tmp_path, table7, args, message) -> None:
    data = tmp_path / "data"
    write_synthetic(data, table7, CONDITION_SETS["stage1"], "isothermal", 0.01, 0)
    _one_line_error(_cli("diagnose", str(data), "--out", str(tmp_path / "o"), *args), message)


def test_diagnose_needs_two_conditions(tmp_path, table7) -> None:
    data = tmp_path / "data"
    write_synthetic(data, table7, CONDITION_SETS["stage1"][:1], "isothermal", 0.01, 0)
    _one_line_error(_cli("diagnose", str(data), "--out", str(tmp_path / "o")),
                    "expected curves at two or more test conditions")
