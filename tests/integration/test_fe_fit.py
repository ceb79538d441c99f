"""Johnson–Cook fitted to engineering curves with the FE model in the loop (defect
correction, calibration/fe_fit.py)."""

from __future__ import annotations

import numpy as np
import pytest

from calibration.data.conditions import CONDITION_SETS, crosshead
from calibration.data.tensile import TensileCurve
from calibration.fe_fit import (
    STALL_WINDOW,
    WOBBLE_TOLERANCE,
    Anderson,
    BarPath,
    FEFitOptions,
    curve_task,
    fe_forward,
    fe_task,
    fit_fe,
    stalled_at,
)
from calibration.forward import cache_key
from calibration.synth import synthesize, write_synthetic
from ionoheal.paper import REFERENCE_DATA
from material.point import uniaxial_curve
from tests.cli_runner import run_cli
from tests.doubles import StandInFE


def test_anderson_solves_a_linear_contraction_in_memory_plus_one_steps() -> None:
    # G(x) = M x + b with an alternating contraction, like the (B, n) pair of the FE fit
    M = np.array([[-0.6, 0.2, 0.0], [0.1, -0.5, 0.1], [0.0, 0.3, 0.2]])
    b = np.array([1.0, -2.0, 0.5])
    fixed = np.linalg.solve(np.eye(3) - M, b)
    acc = Anderson(np.ones(3), memory=3)
    x = np.zeros(3)
    for _ in range(5):  # the first step is plain; then three mixes span the space
        x = acc.next(x, M @ x + b)
    np.testing.assert_allclose(x, fixed, rtol=1e-10)
    plain = np.zeros(3)
    for _ in range(5):
        plain = M @ plain + b
    assert np.abs(plain - fixed).max() > 1e-2  # what the acceleration saves


def test_anderson_takes_the_plain_step_when_its_mix_would_leap() -> None:
    # two nearly equal steps (the map barely changed): the mix extrapolates ~1000 steps
    # away, as it did from A = 16.5 to A's lower bound in a stage-2 run; take G(x) instead
    acc = Anderson(np.ones(2), memory=3)
    acc.next(np.zeros(2), np.array([1.0, 0.0]))
    x1, g1 = np.array([1.0, 0.0]), np.array([1.999, 1e-6])
    np.testing.assert_array_equal(acc.next(x1, g1), g1)
    assert acc.xs == [] and acc.fs == []


def test_fe_fit_returns_the_iterate_with_the_lowest_fe_error(table7) -> None:
    """On SYNTHETIC stand-in FE curves (tests/fe_standin.py), from 8 % off in B and n."""
    conditions = [crosshead(23, 10, 1.0), crosshead(23, 500, 1.0)]
    curves = synthesize(table7, conditions, "adiabatic", 0.01, 2, model="fe",
                        runner=StandInFE())
    start = {"B_MPa": 1.08 * 38.7692, "n": 0.92 * 2.0875}
    fit = fit_fe(curves, table7, StandInFE(), FEFitOptions(free=("B_MPa", "n")), start)
    chi2 = [h["fe_chi2_per_point"] for h in fit.iterations]
    assert fit.best_iteration == int(np.argmin(chi2))
    assert fit.values["n"] == fit.iterations[fit.best_iteration]["values"]["n"]
    assert fit.stop in ("converged", "stalled") and fit.converged
    assert fit.values["n"] == pytest.approx(2.0875, rel=0.03)


# A recorded FE chi-square per point of a joint fit from a far start on FE data, iterations
# 0-16 (the 16 of the joint mode) with no stall rule: from iteration 9 on it wobbles within
# 1.39-1.53 and still falls a little now and then (13, 14)
JOINT_FROM_FAR_CHI2 = (545.77, 117.02, 54.719, 48.689, 8.3324, 2.5998, 3.4923, 1.6846, 1.6201,
                       1.4967, 1.4670, 1.4618, 1.5269, 1.3963, 1.3939, 1.4225, 1.4179)


def _lowest(chi2):
    return list(np.minimum.accumulate(chi2))


def test_stall_rule_stops_where_the_lowest_fe_error_only_wobbles() -> None:
    lowest = _lowest(JOINT_FROM_FAR_CHI2)
    stops = [k for k in range(len(lowest)) if stalled_at(lowest[:k + 1])]
    assert stops[0] == 14  # 1.3939 against 1.4670 at iteration 10: 4.98 %, inside 5 %
    # "no lower FE error for STALL_WINDOW iterations" would not stop: it fell at 13 and 14
    assert int(np.argmin(JOINT_FROM_FAR_CHI2)) == 14
    # steady progress of 6 % an iteration never stalls; a flat error stalls after the window
    steady = _lowest(10.0 * (1 - 1.2 * WOBBLE_TOLERANCE) ** np.arange(12))
    assert not any(stalled_at(steady[:k + 1]) for k in range(12))
    flat = [2.0] * 8
    assert [k for k in range(8) if stalled_at(flat[:k + 1])][0] == STALL_WINDOW


class _WobblyFE(StandInFE):
    """The stand-in with a run-to-run wobble: the engineering stress scaled by 1 + 1 % of a
    sine of the values, as FE runs at nearly equal values differ (necks, step sizes)."""

    @staticmethod
    def run(material: dict, condition: dict, options: dict) -> dict:
        res = StandInFE.run(material, condition, options)
        phase = 1e4 * sum(float(v) for v in material["johnson_cook"].values())
        res["stress_eng_MPa"] = res["stress_eng_MPa"] * (1 + 0.01 * np.sin(phase))
        return res


def test_fe_fit_on_a_wobbling_model_stops_stalled_at_its_best_iterate(table7) -> None:
    """SYNTHETIC stand-in curves (23 °C, 10 and 500 mm/min, to 60 %, 1 % noise), fitted with a
    model whose runs wobble by 1 %: the values cannot settle to a quarter of their standard
    errors; the fit stops stalled and returns the iterate with the lowest FE error."""
    conditions = [crosshead(23, 10, 0.6), crosshead(23, 500, 0.6)]
    curves = synthesize(table7, conditions, "adiabatic", 0.01, 3, n_points=120, model="fe",
                        runner=StandInFE())
    fit = fit_fe(curves, table7, _WobblyFE(), FEFitOptions(free=("A_MPa", "B_MPa", "n", "C"),
                                                           max_iterations=16),
                 start={"A_MPa": 15.0, "B_MPa": 60.0, "n": 2.9, "C": 0.2})
    chi2 = [h["fe_chi2_per_point"] for h in fit.iterations]
    assert fit.stop == "stalled" and len(chi2) - 1 < 16
    assert stalled_at(_lowest(chi2)) and not stalled_at(_lowest(chi2[:-1]))
    assert fit.best_iteration == int(np.argmin(chi2))
    assert fit.values["B_MPa"] == fit.iterations[fit.best_iteration]["values"]["B_MPa"]


def test_homogeneous_bar_is_the_point_curve_at_the_crosshead_rate(table7) -> None:
    """H of the defect correction: true strain ln(1 + e), true rate e_dot / (1 + e),
    engineering stress sigma exp(-eps)."""
    e = np.linspace(0.0, 1.0, 101)
    curve = TensileCurve(curve_id="c", temperature_C=23.0, strain_rate_per_s=22.7 / 60 / 22,
                         crosshead_mm_per_min=22.7, measure="engineering", strain=e,
                         stress_MPa=np.ones_like(e), temperature_history_C=None, file="c.csv")
    got = BarPath.of(curve, max_step=1e-4).stress_eng_MPa(table7, "isothermal")
    # the same bar by hand: constant true rates piecewise, from the true strain path
    eps = np.log1p(np.linspace(0.0, 1.0, 10001))
    time = np.expm1(eps) / (22.7 / 60 / 22)
    ref = uniaxial_curve(table7, 296.15, 1.0, eps, "isothermal", time_s=time)
    expected = ref.stress_Pa[::100] * np.exp(-eps[::100]) / 1e6
    np.testing.assert_allclose(got, expected, rtol=2e-4)


def test_fe_run_of_a_curve_with_measured_temperature_prescribes_it(table7) -> None:
    """The FE baseline uses the measured temperature column when there is one."""
    e = np.array([0.0, 0.01, 0.02])
    curve = TensileCurve(curve_id="c", temperature_C=23.0, strain_rate_per_s=10 / 60 / 22,
                         crosshead_mm_per_min=10.0, measure="engineering", strain=e,
                         stress_MPa=np.ones_like(e), temperature_history_C=np.array(
                             [23.0, 30.0, 40.0]), file="c.csv")
    task = curve_task(table7, curve, "adiabatic", "coarse")
    assert task.kwargs["condition"]["thermal"] == "prescribed"
    res = fe_forward(**task.kwargs)
    assert res["completed"]
    np.testing.assert_allclose(res["temperature_C"][-1], 40.0, atol=1e-9)
    mid = np.interp(0.01, res["strain_eng"], res["temperature_C"])
    assert mid == pytest.approx(30.0, abs=0.3)  # piecewise linear, sampled at the steps
    without = dict(curve.__dict__, temperature_history_C=None)
    plain = curve_task(table7, TensileCurve(**without), "adiabatic", "coarse")
    assert "temperature_history" not in plain.kwargs["condition"]


def test_joint_fit_standard_errors_cover_the_truth_where_model_and_data_agree(table7) -> None:
    """Two SYNTHETIC stand-in FE curves (23 °C, 10 and 500 mm/min, to 60 %, 1 % noise)
    fitted from 9-55 % away: A, B, n, C within 3 % and within 3 standard errors, and the
    correlation shows what two curves cannot separate (B and n). The stand-in is both the
    data's model and the fit's, so nothing but the noise is in the error: the real FE joint
    fit, whose coarse mesh is biased against the data's default mesh, is
    tests/acceptance/test_calibration_on_fe_data.py (with the coarse FE model on coarse FE
    data: A +0.2 %, B +2.1 %, n +1.9 %, C -0.1 %, 114 s). Measured here:
    A +0.17 %, B +1.32 %, n +1.29 %, C -0.03 % (at most 1.0 SE), B-n correlation 0.984."""
    conditions = [crosshead(23, 10, 0.6), crosshead(23, 500, 0.6)]
    curves = synthesize(table7, conditions, "adiabatic", 0.01, 3, n_points=120, model="fe",
                        runner=StandInFE())
    fit = fit_fe(curves, table7, StandInFE(), FEFitOptions(free=("A_MPa", "B_MPa", "n", "C")),
                 start={"A_MPa": 15.0, "B_MPa": 60.0, "n": 2.9, "C": 0.2})
    assert fit.converged
    truth = {"A_MPa": 16.5237, "B_MPa": 38.7692, "n": 2.0875, "C": 0.1367}
    for key, value in truth.items():
        assert fit.values[key] == pytest.approx(value, rel=0.03), key
        assert abs(fit.values[key] - value) < 3 * fit.std_errors[key], key
    assert abs(fit.correlation[1, 2]) > 0.9  # B and n


def test_calibrate_joint_refuses_true_curves_with_one_line(tmp_path, table7) -> None:
    data = tmp_path / "true"
    write_synthetic(data, table7, CONDITION_SETS["stage1"], "isothermal", 0.01, 0)
    out = run_cli("calibrate", str(data), "--stage", "joint", "--out", str(tmp_path / "o"),
                  check=False)  # a traceback would raise here
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "expected measure 'engineering'" in lines[0]


def test_calibrate_joint_refuses_a_non_positive_max_strain_with_one_line(tmp_path) -> None:
    out = run_cli("calibrate", str(REFERENCE_DATA), "--stage", "joint", "--max-strain", "0",
                  "--out", str(tmp_path / "o"), check=False)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert lines == ["ionoheal: error: calibrate --max-strain: expected a positive engineering "
                     "strain, got 0"]
    assert not (tmp_path / "o").exists()  # refused before anything is written


class _FakeRunner:
    """Stands in for a ForwardRunner: returns prepared FE results."""

    def __init__(self, results):
        self.results = results

    def map(self, tasks):
        assert len(tasks) == len(self.results)
        return self.results


def test_synth_keeps_an_fe_curve_that_stopped_early_and_says_so(table7) -> None:
    e = np.linspace(0.0, 0.9, 46)
    stopped = {"strain_eng": e, "stress_eng_MPa": 5.0 + e, "temperature_C": 60.0 + 0 * e,
               "completed": False, "message": "Newton did not converge at 0.9"}
    notes: list[str] = []
    curves = synthesize(table7, [crosshead(60, 10, 1.5)], thermal="adiabatic", noise=0.0,
                        model="fe", runner=_FakeRunner([stopped]), notes=notes, n_points=90)
    assert curves[0].strain[-1] == pytest.approx(0.9)
    np.testing.assert_allclose(curves[0].stress_MPa, 5.0 + curves[0].strain, rtol=1e-12)
    assert notes == ["T60C_10mmpmin ends at engineering strain 0.9: Newton did not converge "
                     "at 0.9"]


def test_the_specimen_is_in_the_fe_tasks_key(table7) -> None:
    """An FE run of the whole half-width mesh is another cache entry than its quarter's
    (the two can take different load steps, docs/fem_tensile.md); the default specimen adds
    nothing to the key."""
    part = fe_task(table7, 23.0, 10.0, 0.5, "adiabatic", "coarse")
    half = fe_task(table7, 23.0, 10.0, 0.5, "adiabatic", "coarse", specimen="half_dogbone")
    assert part.kwargs["options"] == {"mesh": "coarse"}
    assert half.kwargs["options"] == {"mesh": "coarse", "specimen": "half_dogbone"}
    assert cache_key(part) != cache_key(half)
