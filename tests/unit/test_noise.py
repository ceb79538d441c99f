"""The noise model of a tensile curve (calibration/noise.py) on constructed curves with
SYNTHETIC noise of known floor, relative part and correlation, and the draws of
calibration.synth that make such noise."""

from __future__ import annotations

import math

import numpy as np
import pytest

from calibration.data.tensile import TensileCurve
from calibration.noise import NoiseModel, estimate, of_curve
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
    hard = floor > 10 * rel or rho == 0.9
    assert est.relative == pytest.approx(rel, rel=0.3 if hard else 0.1)
    assert est.floor_MPa == pytest.approx(floor, abs=0.25 * floor + 0.003)
    if rho:
        assert est.rho == pytest.approx(rho, abs=0.1)
        assert est.correlated
    else:
        assert -0.15 < est.rho < 0.2 and not est.correlated


@pytest.mark.parametrize("rho", [0.0, 0.6, 0.9])
def test_the_estimate_on_a_steep_elastic_rise(rho) -> None:
    """201 points, a 0.03 MPa floor and 1 %: the rise's curvature adds to the differences
    there. Measured over 20 draws: the median of the estimated over the true sigma 1.06
    (rho 0 and 0.6) and 0.90 (rho 0.9); the lag-1 correlation at most 0.21 below the truth
    (0.9: 0.6-0.98, the bound)."""
    strain, y = _tensile(201)
    rng = np.random.default_rng(4)
    truth = NoiseModel(0.03, 0.01, rho, float(y.max()))
    ratios, rhos = [], []
    for _ in range(20):
        est = estimate(add_noise(y, rng, 0.01, 0.03, rho, "ar1"), strain)
        ratios.append(np.median(est.sigma_MPa(y) / truth.sigma_MPa(y)))
        rhos.append(est.rho)
    assert np.median(ratios) == pytest.approx(1.0, abs=0.1)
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
