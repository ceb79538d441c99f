"""The noise model of a tensile curve (calibration/noise.py) on constructed curves with
SYNTHETIC noise of known floor, relative part and correlation, and the draws of
calibration.synth that make such noise."""

from __future__ import annotations

import math

import numpy as np
import pytest

from calibration.data.tensile import TensileCurve
from calibration.noise import (
    NoiseModel,
    _window_rho,
    estimate,
    estimate_shared,
    of_curve,
    of_curves,
)
from calibration.synth import add_noise, ma_window, noise_draws
from material.fileio import InputError


def _rising(n: int) -> tuple[np.ndarray, np.ndarray]:
    """A smooth curve with a quarter of its points below 5 MPa, where a floor of a few
    hundredths of an MPa shows: 40 strain^1.5 [MPa] to strain 1."""
    strain = np.linspace(0.0, 1.0, n)
    return strain, 40.0 * strain**1.5


def _tensile(n: int) -> tuple[np.ndarray, np.ndarray]:
    """A tensile-like curve: a steep elastic rise to ~16 MPa by strain 0.05, then hardening
    to ~55 MPa at strain 1 [MPa]."""
    strain = np.linspace(0.0, 1.0, n)
    return strain, 16.0 * (1.0 - np.exp(-strain / 0.015)) + 39.0 * strain**2


def _lag1(u: np.ndarray) -> float:
    return float(np.corrcoef(u[:-1], u[1:])[0, 1])


def test_the_draws_have_unit_variance_and_the_stated_correlation() -> None:
    rng = np.random.default_rng(1)
    for rho in (0.3, 0.6, 0.9):  # 200000 draws: the lag-1 estimate is good to ~0.005
        u = noise_draws(rng, 200_000, rho, "ar1")
        assert np.var(u) == pytest.approx(1.0, abs=0.05 if rho == 0.9 else 0.02)
        assert _lag1(u) == pytest.approx(rho, abs=0.01)
        v = noise_draws(rng, 200_000, rho, "ma")
        assert np.var(v) == pytest.approx(1.0, abs=0.02)
        assert _lag1(v) == pytest.approx(1.0 - 1.0 / ma_window(rho), abs=0.01)
    # white without correlation: the same draws as rng.standard_normal (old datasets remake)
    assert np.array_equal(noise_draws(np.random.default_rng(3), 10),
                          np.random.default_rng(3).standard_normal(10))


@pytest.mark.parametrize(("floor", "rel", "rho"), [
    (0.0, 0.01, 0.0), (0.05, 0.01, 0.0), (0.2, 0.005, 0.0), (0.0, 0.01, 0.6),
    (0.05, 0.01, 0.6), (0.05, 0.01, 0.9)])
def test_the_estimate_recovers_floor_relative_part_and_correlation(floor, rel, rho) -> None:
    """2001 points. Measured over seeds 0-19: relative part within 9 % (25 % where the
    0.2 MPa floor dominates, 22 % at rho 0.9), floor within 25 % + 0.003 MPa, rho within
    0.09; white noise gives rho -0.04 to 0.12 (the curve's own curvature at the longer lags
    reads as a little correlation)."""
    strain, y = _rising(2001)
    est = estimate(add_noise(y, np.random.default_rng(7), rel, floor, rho, "ar1"), strain)
    assert est.process == "ar1"
    hard = floor > 10 * rel or rho == 0.9
    assert est.relative == pytest.approx(rel, rel=0.3 if hard else 0.1)
    assert est.floor_MPa == pytest.approx(floor, abs=0.25 * floor + 0.003)
    if rho:
        assert est.rho == pytest.approx(rho, abs=0.1)
        assert est.correlated
    else:
        assert -0.15 < est.rho < 0.2 and not est.correlated


@pytest.mark.parametrize("correlation", [0.5, 0.69, 0.9])
def test_moving_average_noise_is_told_from_ar1_with_its_window(correlation) -> None:
    """2001 points, a 0.05 MPa floor and 1 %, windows of 2, 3 and 10 points. Measured over
    seeds 0-19: the window within 5 % (2 and 3 points; 10 points: within 12 % in 18 of 20,
    AR(1) in the other two), the median sigma within 5 % (10 points: -6 % to +30 %); this
    seed is the one at 5 % and 12 %."""
    strain, y = _rising(2001)
    est = estimate(add_noise(y, np.random.default_rng(7), 0.01, 0.05, correlation, "ma"),
                   strain)
    window = ma_window(correlation)
    assert est.process == "ma"
    assert est.window == pytest.approx(window, rel=0.07 if window < 10 else 0.15)
    assert est.lag1 == pytest.approx(1.0 - 1.0 / window, abs=0.02)
    assert est.correlated
    sigma = np.median(est.sigma_MPa(y) / NoiseModel(0.05, 0.01, 0.0, 1.0).sigma_MPa(y))
    assert sigma == pytest.approx(1.0, abs=0.05 if window < 10 else 0.3)


def test_a_short_window_on_a_tensile_curve_is_not_read_as_ar1_at_its_bound() -> None:
    """201 points, a window of 3 (lag-1 0.69) and a 0.056 MPa floor: AR(1) alone fitted rho
    at its bound (0.98) and five times the noise on such curves of the `diagnose`
    conditions, so that the fits wandered in level. Measured over seeds 0-19: the window
    shape in 15 of 20 (windows 2.4-3.6), the others AR(1) with rho 0.64-0.98 (two at the
    bound); the median over seeds of the median sigma ratio 1.08."""
    strain, y = _tensile(201)
    truth = NoiseModel(0.056, 0.01, 0.0, 1.0).sigma_MPa(y)
    fits = [estimate(add_noise(y, np.random.default_rng(seed), 0.01, 0.056, 0.69, "ma"),
                     strain) for seed in range(20)]
    windows = [e.window for e in fits if e.process == "ma"]
    assert len(windows) >= 12 and all(2.3 < w < 3.7 for w in windows)
    assert sum(e.rho >= 0.95 for e in fits) <= 3
    ratio = np.median([np.median(e.sigma_MPa(y) / truth) for e in fits])
    assert ratio == pytest.approx(1.0, abs=0.15)


@pytest.mark.parametrize("window", [2, 3, 10])
def test_whitening_moving_average_noise_keeps_the_long_run_variance(window) -> None:
    """The AR(1) of a window's long-run variance: a window of L points has tau = L, so
    rho = (L - 1) / (L + 1); sums over 1000 whitened points then have 1000 times a point's
    unit variance, while single points are over-corrected (variance below 1)."""
    assert _window_rho(window) == pytest.approx((window - 1) / (window + 1))
    z = noise_draws(np.random.default_rng(2), 200_000, 1.0 - 1.0 / window, "ma")
    w = NoiseModel(0.0, 0.01, _window_rho(window), 1.0, 0, "ma", window).whiten(z)
    assert np.var(w) < 0.9
    sums = w.reshape(200, 1000).sum(axis=1)
    assert np.var(sums) / 1000 == pytest.approx(1.0, abs=0.3)  # 200 blocks: +-10 % sd


@pytest.mark.parametrize("rho", [0.0, 0.6, 0.9])
def test_the_estimate_on_a_steep_elastic_rise(rho) -> None:
    """201 points, a 0.03 MPa floor and 1 %: the rise's curvature adds to the differences
    there. Measured over 20 draws: the median of the estimated over the true sigma 1.06 (rho
    0 and 0.6); rho at most 0.21 below the truth (0.9: 0.63-0.98, the bound). At rho 0.9 the
    four lags within 0.02 strain do not pin the correlation: the estimates split between
    AR(1) at its bound (sigma 2.5 times the truth) and lower rho or a window of 13-15
    points; the long-run standard deviation, sigma sqrt((1 + rho) / (1 - rho)), which the
    level of a curve and a cell test rest on, is within 0.32-6.2 of the truth, median 1.04
    (AR(1) alone: 0.24-6.2, median 0.84)."""
    strain, y = _tensile(201)
    rng = np.random.default_rng(4)
    truth = NoiseModel(0.03, 0.01, rho, float(y.max()))
    ratios, rhos, long_run = [], [], []
    for _ in range(20):
        est = estimate(add_noise(y, rng, 0.01, 0.03, rho, "ar1"), strain)
        ratios.append(np.median(est.sigma_MPa(y) / truth.sigma_MPa(y)))
        rhos.append(est.rho)
        long_run.append(ratios[-1] * math.sqrt((1 + est.rho) / (1 - est.rho)
                                               * (1 - rho) / (1 + rho)))
    if rho < 0.9:
        assert np.median(ratios) == pytest.approx(1.0, abs=0.1)
    else:
        assert np.median(long_run) == pytest.approx(1.0, abs=0.1)
    assert min(rhos) >= rho - (0.3 if rho == 0.9 else 0.25)


def test_whitening_an_ar1_sequence_leaves_white_unit_noise() -> None:
    rng = np.random.default_rng(2)
    z = noise_draws(rng, 100_000, 0.8, "ar1")
    w = NoiseModel(0.0, 0.01, 0.8, 1.0).whiten(z)
    assert np.var(w) == pytest.approx(1.0, abs=0.02)
    assert abs(_lag1(w)) < 0.01
    # the sum over a block of 1000 points: its variance 1000 per point's, as a test assumes
    sums = w[:100_000].reshape(100, 1000).sum(axis=1)
    assert np.var(sums) / 1000 == pytest.approx(1.0, abs=0.35)  # 100 blocks: +-14 % sd
    assert np.array_equal(NoiseModel(0.0, 0.01, 0.0, 1.0).whiten(z), z)


def test_sigma_is_bounded_below_at_the_start_of_a_curve() -> None:
    m = NoiseModel(0.0, 0.01, 0.0, 40.0)
    # a pure relative part would give the zero-stress point infinite weight
    assert m.sigma_MPa(np.array([0.0, 40.0])) == pytest.approx([0.01 * 0.1 * 40.0, 0.4])
    with_floor = NoiseModel(0.05, 0.01, 0.0, 40.0)
    assert with_floor.sigma_MPa(np.array([0.0]))[0] == pytest.approx(0.05)
    assert with_floor.sigma_MPa(np.array([30.0]))[0] == pytest.approx(math.hypot(0.05, 0.3))


def test_a_curve_too_short_to_estimate_its_noise_is_refused() -> None:
    strain, y = _rising(9)
    with pytest.raises(InputError, match="at least 12 points"):
        estimate(y, strain)


def test_a_short_curve_of_a_dataset_is_named_with_its_file() -> None:
    strain, y = _rising(9)
    curve = TensileCurve(curve_id="T23C_short", temperature_C=23.0, strain_rate_per_s=0.01,
                         crosshead_mm_per_min=None, measure="true", strain=strain,
                         stress_MPa=y, temperature_history_C=None, file="curves/short.csv")
    with pytest.raises(InputError, match=r"^curves/short.csv: curve T23C_short: noise"):
        of_curve(curve)


@pytest.mark.parametrize(("rho", "process"), [(0.3, "ar1"), (0.6, "ar1"), (0.69, "ma")])
def test_curves_of_one_dataset_share_one_correlation(rho, process) -> None:
    """15 curves of 201 points (the tensile-like curve at 0.5-1.5 times its stress), a 0.03
    MPa floor, 1 %, one correlation for all, 10 datasets. Measured: the shared lag-1
    correlation 0.28-0.38 (AR(1) 0.3), 0.57-0.69 (AR(1) 0.6), and for a window of 3 points
    (lag-1 0.69) the window in all 10, lag-1 0.66-0.68; each curve's own estimate spreads
    over 0.16-0.51, 0.43-0.82 and 0.60-0.88 (5-95 %), some at the bound 0.98. The median
    sigma within 10 % of the truth (1.07-1.10)."""
    strain, y = _tensile(201)
    scales = np.linspace(0.5, 1.5, 15)
    rng = np.random.default_rng(11)
    lag1, ratios = [], []
    for _ in range(10):
        models = estimate_shared([(add_noise(s * y, rng, 0.01, 0.03, rho, process), strain)
                                  for s in scales])
        assert len({(m.rho, m.process, m.window) for m in models}) == 1
        assert {m.process for m in models} == {process}
        lag1.append(models[0].lag1)
        ratios += [np.median(m.sigma_MPa(s * y)
                             / NoiseModel(0.03, 0.01, 0.0, 1.0).sigma_MPa(s * y))
                   for m, s in zip(models, scales, strict=True)]
    assert max(abs(np.array(lag1) - rho)) < 0.1
    assert np.median(ratios) == pytest.approx(1.0, abs=0.1)


def test_a_short_curve_among_others_is_named_with_its_file() -> None:
    strain, y = _tensile(201)
    short_strain, short_y = _rising(9)
    curves = [TensileCurve(curve_id=name, temperature_C=23.0, strain_rate_per_s=0.01,
                           crosshead_mm_per_min=None, measure="true", strain=e, stress_MPa=s,
                           temperature_history_C=None, file=f"curves/{name}.csv")
              for name, e, s in (("T23C_a", strain, y), ("T23C_b", short_strain, short_y))]
    with pytest.raises(InputError, match=r"^curves/T23C_b.csv: curve T23C_b: noise"):
        of_curves(curves)
    assert of_curves(curves[:1]) == [of_curve(curves[0])]


def test_curves_of_fewer_than_four_lags_keep_their_own_correlation() -> None:
    """63 points per unit strain give three lags: those curves are estimated alone, the
    201-point ones of the same dataset share one correlation."""
    rng = np.random.default_rng(5)
    short = [(add_noise(s * y, rng, 0.01, 0.03, 0.6, "ar1"), e)
             for s, (e, y) in zip((0.8, 1.0, 1.2), [_tensile(63)] * 3, strict=True)]
    long = [(add_noise(s * y, rng, 0.01, 0.03, 0.6, "ar1"), e)
            for s, (e, y) in zip((0.8, 1.0, 1.2), [_tensile(201)] * 3, strict=True)]
    models = estimate_shared(short + long)
    assert models[:3] == [estimate(*c) for c in short]
    assert len({m.rho for m in models[:3]}) == 3
    assert len({m.rho for m in models[3:]}) == 1
    assert models[3:] == estimate_shared(long)
