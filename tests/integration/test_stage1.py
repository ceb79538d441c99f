"""Stage 1 (paper §2.4, Eq. 3) on material-point data synthesized from Table 3, and the
Table 3 / Table 7 comparison tables."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import least_squares

from calibration import stage1, tables
from calibration.data.conditions import CONDITION_SETS, crosshead
from calibration.data.tensile import TensileDataset
from calibration.synth import synthesize
from material.elasticity import youngs_modulus
from material.fileio import InputError
from material.params import jc_values, load
from material.point import uniaxial_curve
from material.units import KELVIN, MPA

FITTED = ("A_MPa", "B_MPa", "n", "m", "C")


def dataset(curves) -> TensileDataset:
    return TensileDataset(Path("synthetic"), tuple(curves), "SYNTHETIC")


def truth(material) -> dict[str, float]:
    return jc_values(material)


@pytest.fixture(scope="module")
def clean(table3):
    """Noise-free Table 3 curves: 200 points each, model steps of 1e-3 (material.point's
    MAX_STEP)."""
    return synthesize(table3, CONDITION_SETS["stage1"], noise=0.0)


@pytest.fixture(scope="module")
def clean_fit(table3, clean):
    return stage1.fit_stage1(dataset(clean), table3)


# ---------------------------------------------------------------- Eq. 3 and the yield stress


def test_eq3_plastic_strain_is_the_models_with_kirchhoff_elastic_strain(table3, clean):
    test1 = clean[0]
    eps_pl, tau = stage1.plastic_strain(test1, table3)
    model = uniaxial_curve(table3, 23 + KELVIN, test1.strain_rate_per_s,
                           np.linspace(0.0, 1.0, 1001))
    expected = model.plastic_strain[::5]
    # 1e-12: the same Hencky relation solved twice, only round-off between them
    assert np.max(np.abs(eps_pl - expected)) < 1e-12
    # the Kirchhoff stress is what the law compares with A: at plastic onset it is A
    first = np.flatnonzero(expected > 0)[0]
    assert tau[first] == pytest.approx(table3.johnson_cook.A_Pa, rel=1e-4)
    # Eq. 3 with the Cauchy stress misses by 6e-3 strain: far above the 1e-12 above
    E = youngs_modulus(table3.packed(), 23 + KELVIN)
    naive = test1.strain - test1.stress_MPa * MPA / E
    assert np.max(np.abs(naive - expected)) > 1e-3


def test_yield_stress_is_kirchhoff_median_past_the_offset(table3, clean):
    jc = table3.johnson_cook
    eps_pl, tau = stage1.plastic_strain(clean[0], table3)
    A_est, _ = stage1.yield_stress(eps_pl, tau)
    # Without the hardening correction, the median sits at the window's middle:
    # A < estimate <= A + B (offset + window)^n (4e-4 A for Table 3).
    top = jc.B_Pa * (stage1.YIELD_OFFSET + stage1.YIELD_WINDOW) ** jc.n
    assert jc.A_Pa < A_est <= jc.A_Pa + top
    # With the hardening subtracted, exact to round-off (1e-9 << the 4e-4 above).
    corrected, _ = stage1.yield_stress(eps_pl, tau, hardening_Pa=jc.B_Pa * eps_pl.clip(0) ** jc.n)
    assert corrected == pytest.approx(jc.A_Pa, rel=1e-9)
    # The Cauchy stress at the same points is 1.5 % lower: the convention matters.
    cauchy, _ = stage1.yield_stress(eps_pl, clean[0].stress_MPa * MPA)
    assert cauchy / jc.A_Pa - 1 < -0.01


def test_yield_median_ignores_a_stray_elastic_point_and_its_error_is_calibrated():
    rng = np.random.default_rng(7)
    A, noise, points = 16.5e6, 0.01, 10  # a 200-point test 1: 10 points in the window
    eps_pl = np.linspace(0.003, 0.05, points)
    # one elastic point at half the yield stress that noise pushed past the offset
    eps_stray = np.concatenate([[0.0025], eps_pl])
    tau_stray = np.concatenate([[0.5 * A], A * (1 + noise * rng.standard_normal(points))])
    est, _ = stage1.yield_stress(eps_stray, tau_stray)
    # the median moves by well under the 1 % noise; a mean would move by 0.5 A / 11 = 4.5 %
    assert abs(est / A - 1) < 0.01
    assert abs(tau_stray.mean() / A - 1) > 0.03
    # Over 2000 noisy windows, the scatter of the estimate matches its standard error: the
    # ratio's sampling error is ~2 % here, and a plain-mean formula (no 1.2533) is 20 % off.
    draws = A * (1 + noise * rng.standard_normal((2000, points)))
    fits = np.array([stage1.yield_stress(eps_pl, d) for d in draws])
    assert np.std(fits[:, 0]) / np.sqrt(np.mean(fits[:, 1] ** 2)) == pytest.approx(1.0, abs=0.1)
    with pytest.raises(InputError, match="at least 5 points"):
        stage1.yield_stress(eps_pl[:4], tau_stray[1:5])


# ---------------------------------------------------------------- recovery


def test_noise_free_recovery_of_table3(table3, clean, clean_fit):
    true = truth(table3)
    for key in FITTED:
        # measured <= 2.1e-7; 1e-5 is far inside the 1 % asked for and far below the 1.5 %
        # (Cauchy for Kirchhoff) and 3 % (nominal rate) errors this design avoids
        assert clean_fit.values[key] == pytest.approx(true[key], rel=1e-5), key
        assert clean_fit.std_errors[key] < 1e-5 * true[key], key  # no noise, no spread
    assert clean_fit.values["theta_trans_K"] == 315.0
    assert clean_fit.values["eps0_per_s"] == 0.0076
    assert clean_fit.values["theta_melt_K"] == table3.johnson_cook.theta_melt_K
    assert clean_fit.material.elasticity == table3.elasticity
    assert jc_values(clean_fit.material) == clean_fit.values
    # 1e-3 MPa: the curves' stresses are 5-60 MPa; a 1e-5 parameter error moves them 1e-4 MPa
    assert set(clean_fit.rmse_MPa) == {c.curve_id for c in clean}
    assert max(clean_fit.rmse_MPa.values()) < 1e-3


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_one_percent_noise_recovery_of_table3(table3, seed):
    # 1000 points per curve (a usual sampling for a tensile test). With the default 200 the
    # data alone limit B and n to 0.8 % rms (1.8 % worst of 20 seeds), even with A exact;
    # with 1000 the rms is 0.4 % (0.9 % worst of 20 seeds). steps_per_point=1 keeps the model
    # steps at 1e-3, as material.point.MAX_STEP.
    curves = synthesize(table3, CONDITION_SETS["stage1"], noise=0.01, seed=seed,
                        n_points=1000, steps_per_point=1)
    fit = stage1.fit_stage1(dataset(curves), table3)
    true = truth(table3)
    for key in FITTED:
        assert fit.values[key] == pytest.approx(true[key], rel=0.01), key
        # the standard errors are honest: 4 of them cover any of 20 seeds (max seen 2.2)
        assert abs(fit.values[key] - true[key]) < 4 * fit.std_errors[key], key
        # and not so large that the line above is void: measured 0.14-0.54 %
        assert fit.std_errors[key] < 0.008 * true[key], key
    for curve in curves:
        # the final set leaves only the noise: rmse = 1 % of the rms stress (+-10 %, the
        # fit removes 2-3 degrees of freedom of 1000 and the noise's own rms varies 2 %)
        noise = 0.01 * np.sqrt(np.mean(curve.stress_MPa ** 2))
        assert fit.rmse_MPa[curve.curve_id] == pytest.approx(noise, rel=0.1)


def test_fitting_with_the_plastic_rate_not_the_nominal_one(table3, clean, clean_fit):
    """The law's rate term sees d eps_p/dt, 0.65-0.9 of the nominal rate in test 3: the paper's
    closed form with the nominal rate misses C by 3 %, the model-based fit does not."""
    jc, test3 = table3.johnson_cook, clean[2]
    eps_pl, tau = stage1.plastic_strain(test3, table3)
    k = eps_pl > stage1.YIELD_OFFSET
    hardening = jc.A_Pa + jc.B_Pa * eps_pl[k] ** jc.n
    log_rate = np.log(test3.strain_rate_per_s / jc.eps0_per_s)
    nominal = least_squares(lambda c: hardening * (1 + c[0] * log_rate) - tau[k], [0.5]).x[0]
    assert nominal / jc.C - 1 < -0.02  # measured -3.1 %, with A, B, n exact
    assert clean_fit.values["C"] == pytest.approx(jc.C, rel=1e-5)


def test_replicates_are_fitted_together(table3, clean):
    # a second copy of each test, sampled at 100 points on the same model path (10 steps each)
    sparse = synthesize(table3, CONDITION_SETS["stage1"], noise=0.0, n_points=100,
                        steps_per_point=10)
    sparse = [dataclasses.replace(c, curve_id=c.curve_id + "_b") for c in sparse]
    fit = stage1.fit_stage1(dataset([*clean, *sparse]), table3)
    assert fit.curves["test 2"] == (clean[1].curve_id, sparse[1].curve_id)
    assert len(fit.rmse_MPa) == 6
    for key in FITTED:
        assert fit.values[key] == pytest.approx(truth(table3)[key], rel=1e-5), key


def test_temperature_history_drives_the_fit(table3):
    # Adiabatic curves that carry their measured temperature: the model is driven by it
    # (prescribed mode, the history interpolated between the 200 points).
    curves = synthesize(table3, CONDITION_SETS["stage1"], thermal="adiabatic", noise=0.0,
                        record_temperature=True)
    fit = stage1.fit_stage1(dataset(curves), table3)
    for key in FITTED:
        # m: 2e-3, as the paper's sequence fits test 2 without C, but heating test 2 past
        # yield softens it, so its plastic rate passes eps0 and C acts (m off by 8e-4)
        rel = 2e-3 if key == "m" else 1e-5  # others: measured <= 7e-7
        assert fit.values[key] == pytest.approx(truth(table3)[key], rel=rel), key
    # The heating matters: test 3 warms by 11 K, and an isothermal model of the same curve
    # is off by more than 1 MPa (fitting it so moves B by 12 %).
    test3 = curves[2]
    iso = dataclasses.replace(test3, temperature_history_C=None)
    assert np.max(np.abs(stage1.model_stress_Pa(table3, iso) / MPA - test3.stress_MPa)) > 1.0


# ---------------------------------------------------------------- input errors


def test_missing_condition_is_named_with_what_the_dataset_has(table3, clean):
    with pytest.raises(InputError) as info:
        stage1.fit_stage1(dataset([clean[0], clean[2]]), table3)
    message = str(info.value)
    assert "test 2" in message and "60 °C" in message
    assert clean[0].curve_id in message and clean[2].curve_id in message
    assert "\n" not in message


def test_engineering_curves_and_conditions_where_m_or_c_cannot_act_are_refused(table3, clean):
    eng = dataclasses.replace(clean[1], measure="engineering")
    with pytest.raises(InputError, match="expected measure 'true'"):
        stage1.fit_stage1(dataset([clean[0], eng, clean[2]]), table3)
    cold = (crosshead(23, 10), crosshead(30, 10), crosshead(23, 500 * 60))  # 303 K < 315 K
    with pytest.raises(InputError, match="where m acts"):
        stage1.fit_stage1(dataset(clean), table3, tests=cold)
    slow = (crosshead(23, 10), crosshead(60, 10), crosshead(23, 10))
    with pytest.raises(InputError, match="where C acts"):
        stage1.fit_stage1(dataset(clean), table3, tests=slow)


# ---------------------------------------------------------------- tables


def rows(markdown: str) -> dict[str, list[str]]:
    lines = markdown.strip().splitlines()
    assert lines[0].startswith("| parameter | paper |") and set(lines[1]) <= set("|-:")
    cells = [[c.strip() for c in line.strip("|").split("|")] for line in lines[2:]]
    return {c[0]: c[1:] for c in cells}


def test_table3_markdown_shows_paper_ours_and_difference():
    paper = tables.material_values(load("table3"))
    ours = {**paper, "A_MPa": paper["A_MPa"] * 1.01, "C": paper["C"] * 0.95}
    table = rows(tables.table3_markdown(ours))
    assert list(table) == ["A [MPa]", "B [MPa]", "n [-]", "m [-]", "C [-]", "θ_trans [K]",
                           "θ_melt [K]", "ε̇0 [1/s]"]
    assert table["A [MPa]"] == ["16.5237", "16.6889", "+1.00"]
    assert table["C [-]"][2] == "-5.00"
    assert table["B [MPa]"] == ["38.7629", "38.7629", "+0.00"]
    assert table["ε̇0 [1/s]"][0] == "0.0076"


def test_table7_markdown_adds_eos_rows_and_dashes_what_was_not_fitted(clean_fit):
    table = rows(tables.table7_markdown(clean_fit.values))
    assert table["c0 [m/s]"] == ["703.4755", "—", "—"]  # stage 1 fits no EOS
    assert table["Γ0 [-]"][0] == "1.6" and table["s [-]"][0] == "1.8"
    assert table["n [-]"][:2] == ["2.0875", "2.9348"]
    # stage 1's n against Table 7's: (2.9348 - 2.0875) / 2.0875 = +40.59 %
    assert table["n [-]"][2] == "+40.59"
    full = rows(tables.table7_markdown(tables.material_values(clean_fit.material)))
    assert full["c0 [m/s]"][1] != "—"
