"""Stage 1 of the calibration: the paper's §2.4 material-point fit (Eq. 3), automated.

The paper's sequence, on three true (log strain, Cauchy stress) curves:

1. Eq. 3 plastic strain of each curve, ``eps_pl = eps - eps_e``. In the project's Hencky
   convention (docs/data-formats.md §2) the elastic strain is Kirchhoff / E(T), with Kirchhoff
   ``tau = sigma * exp((1 - 2 nu) eps_e)``; the implicit equation is solved per point. Using
   the Cauchy stress instead puts A about 1.5 % low at 23 °C (J = 1.015 at yield).
2. A = the true yield stress of test 1 (23 °C, 10 mm/min), see :func:`yield_stress`.
3. B and n from test 1 (initial guesses 5 MPa and 1), A fixed.
4. theta_trans = 315 K fixed; m from test 2 (60 °C, 10 mm/min; initial 0.5), A, B, n fixed.
5. C from test 3 (23 °C, 500 mm/s; initial 0.5), eps0 = 0.0076 1/s, A, B, n, m fixed.

The rate subtlety, and the choice made here. The project's law evaluates the rate term at the
PLASTIC strain rate, which falls to 0.65 of the nominal rate at the end of test 3 as the curve
hardens; fitting ``(A + B eps_pl^n)(1 + C ln(rate/eps0))`` with the nominal rate biases C by
a few %. The data-implied plastic rate (rate * d eps_pl / d eps) would need the derivative of
a noisy curve, whose smoothing bias has no clean bound. So each stage's least squares uses
the material-point model itself (:func:`material.point.uniaxial_curve`) as the fitting
function: exact in the project's convention (noise-free data are recovered to round-off),
the residual is the measured Cauchy stress at the measured strains, where the noise is, and
it is the same law that the FE stage and the impact model evaluate. For tests 1 and 2 (rate
below eps0) the model's plastic part is exactly the paper's A + B eps_pl^n and
(A + B eps_pl^n)(1 - theta_hat^m); for test 3 it is the paper's expression at the rate the
law sees. Only the plastic part is fitted: points whose Eq. 3 plastic strain exceeds
YIELD_OFFSET. Points an error in Eq. 3 puts there wrongly are elastic points, which the
model (with the E(T) of Table 2) fits as well, so the selection cannot bias the fit.

Standard errors: A's from the spread of its yield points; each later stage's from the
Jacobian of its own least squares (sandwich form, as the noise grows with the stress), plus
the earlier stages' errors carried through d(values)/d(earlier values) (sequential delta
method). Without that carry the errors of m and C come out about 2x too small. On 20 noisy
synthetic datasets the errors divided by these standard errors have rms 0.9-1.1.

Curves are picked from the dataset by condition; replicates of a condition are fitted
together (their yield stresses averaged for A). A curve with a measured temperature history
drives the model and E(T) of Eq. 3 with it (docs/data-formats.md §1). Tests 1 and 2 are fitted with
C = 0, as the paper does ("quasi-static, hence C was not present"); that is exact for
isothermal curves, whose plastic rate stays below the total rate and so below eps0, but
not where a rising temperature softens test 2 past yield: its plastic rate then passes eps0
and C acts (adiabatic Table 3 data: m off by 8e-4).

Units: MPa at the edges (Stage1Result.values, rmse_MPa), Pa inside.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from calibration.data.conditions import (
    CONDITION_RATE_TOLERANCE,
    CONDITION_SETS,
    CONDITION_TOLERANCE_C,
    Condition,
    at_condition,
)
from calibration.data.tensile import TensileCurve, TensileDataset
from calibration.fitting import sandwich_covariance
from material.elasticity import youngs_modulus
from material.fileio import InputError
from material.params import Material, jc_values, with_jc_values
from material.point import MAX_STEP, CurvePath
from material.units import MPA

# 0.2 % offset: the usual engineering yield offset, and about 2.7 standard deviations of the
# Eq. 3 plastic strain that 1 % stress noise makes at yield at 23 °C (0.165 MPa / 219 MPa),
# so elastic points almost never pass it.
YIELD_OFFSET = 0.002
# The yield window (offset, offset + 0.05]: 10 points of a 200-point curve (spacing 0.005),
# 50 of a 1000-point one, so with 1 % noise the median's standard error is 0.4 % or 0.18 % of
# A; the median ignores the odd elastic point that noise pushes past the offset. Test 1 of
# Table 3 hardens by 4e-4 A across the window; the correction pass of fit_stage1 removes it.
YIELD_WINDOW = 0.05
MIN_YIELD_POINTS = 5  # fewer and one stray point moves the median
THETA_TRANS_K = 315.0  # paper §2.4: fixed in the order-disorder transition range
EPS0_PER_S = 0.0076  # paper §2.4: 10 mm/min
INITIAL = {"B_MPa": 5.0, "n": 1.0, "m": 0.5, "C": 0.5}  # paper §2.4
TEST_NAMES = ("test 1", "test 2", "test 3")


@dataclass(frozen=True)
class Stage1Result:
    """The stage-1 parameter set and how well it is determined.

    material: ``base`` with the fitted Johnson–Cook values (E table, theta_melt, EOS, thermal
    kept). values: A_MPa, B_MPa, n, m, C (fitted) and theta_trans_K, theta_melt_K, eps0_per_s
    (fixed). std_errors: one standard error per fitted value (module docstring). rmse_MPa:
    per curve id, the final set against all points of the curve. curves: test name -> ids.
    """

    material: Material
    values: dict[str, float]
    std_errors: dict[str, float]
    rmse_MPa: dict[str, float]  # noqa: N815 (unit suffix)
    curves: dict[str, tuple[str, ...]]


def curve_temperature_K(curve: TensileCurve) -> np.ndarray:
    """Specimen temperature at each point [K]: the measured history, else the initial one."""
    measured = curve.measured_temperature_K
    return np.full(curve.strain.shape, curve.temperature_K) if measured is None else measured


def elastic_strain(stress_Pa: np.ndarray, E_Pa: np.ndarray, nu: float) -> np.ndarray:
    """Uniaxial Hencky elastic strain: solves E eps_e = sigma exp((1 - 2 nu) eps_e).

    f(eps_e) = E eps_e - sigma exp(a eps_e) is concave with f(0) = -sigma, so Newton from
    sigma / E climbs monotonically to the root (no solution when sigma / E > 1 / (e a): a
    Cauchy stress that high is unreachable in uniaxial tension).
    """
    s, E, a = np.asarray(stress_Pa, float), np.asarray(E_Pa, float), 1.0 - 2.0 * nu
    if np.any(a * s / E > 1.0 / math.e):
        raise ValueError("stress beyond the largest Cauchy stress of Hencky uniaxial tension")
    ee = s / E
    for _ in range(100):
        f = E * ee - s * np.exp(a * ee)
        step = f / (E - a * s * np.exp(a * ee))
        ee = ee - step
        if np.all(np.abs(step) <= 1e-15 * (1.0 + np.abs(ee))):
            break
    return ee


def plastic_strain(curve: TensileCurve, material: Material) -> tuple[np.ndarray, np.ndarray]:
    """Paper Eq. 3 in the Hencky convention: (eps_pl, Kirchhoff stress [Pa]) per point."""
    packed = material.packed()
    E = np.array([youngs_modulus(packed, t) for t in curve_temperature_K(curve)])
    try:
        ee = elastic_strain(curve.stress_MPa * MPA, E, material.elasticity.nu)
    except ValueError:
        k = int(np.argmax(curve.stress_MPa * MPA / E))
        raise InputError(
            f"curve {curve.curve_id!r}: expected a stress that Hencky elasticity with E(T) = "
            f"{E[k] / MPA:.4g} MPa reaches in uniaxial tension, got {curve.stress_MPa[k]:.4g} "
            f"MPa at strain {curve.strain[k]:.4g}", file=curve.file) from None
    return curve.strain - ee, E * ee


def yield_stress(eps_pl: np.ndarray, tau_Pa: np.ndarray, offset: float = YIELD_OFFSET,
                 window: float = YIELD_WINDOW, hardening_Pa: np.ndarray | None = None,
                 label: str = "test 1") -> tuple[float, float]:
    """True yield stress [Pa] and its standard error [Pa].

    Definition: the median Kirchhoff stress of the points whose Eq. 3 plastic strain lies in
    (offset, offset + window], less ``hardening_Pa`` (B eps_pl^n [Pa] per point) when given,
    so that the hardening inside the window does not lift A. Kirchhoff, because that is what
    the law's yield condition compares with A. The standard error is 1.2533 (the median's
    factor for Gaussian noise) times the robust spread (1.4826 MAD) over sqrt(points).
    """
    inside = (eps_pl > offset) & (eps_pl <= offset + window)
    if np.count_nonzero(inside) < MIN_YIELD_POINTS:
        raise InputError(f"stage 1 yield of {label}: expected at least {MIN_YIELD_POINTS} "
                         f"points with "
                         f"plastic strain in ({offset:g}, {offset + window:g}], got "
                         f"{np.count_nonzero(inside)}")
    tau = tau_Pa[inside] - (0.0 if hardening_Pa is None else hardening_Pa[inside])
    med = float(np.median(tau))
    spread = 1.4826 * float(np.median(np.abs(tau - med)))
    return med, 1.2533 * spread / math.sqrt(tau.size)


def select_curves(dataset: TensileDataset, condition: Condition, name: str = "",
                  temperature_tol_C: float = CONDITION_TOLERANCE_C,
                  rate_tol: float = CONDITION_RATE_TOLERANCE) -> tuple[TensileCurve, ...]:
    """The dataset's curves at ``condition`` (temperature within temperature_tol_C °C, nominal
    rate within rate_tol relative); InputError naming the condition and the dataset's
    conditions when there is none."""
    found = tuple(at_condition(dataset.curves, condition.temperature_C,
                               condition.strain_rate_per_s, temperature_tol_C, rate_tol))
    if not found:
        have = "; ".join(f"{c.curve_id} ({c.temperature_C:g} °C, {c.strain_rate_per_s:.4g} 1/s)"
                         for c in dataset.curves) or "no curves"
        raise InputError(
            f"stage 1 {name or 'condition'}: expected a curve at {condition.temperature_C:g} °C "
            f"and {condition.strain_rate_per_s:.4g} 1/s (within {temperature_tol_C:g} °C and "
            f"{100 * rate_tol:g} %), got only {have}", file=str(dataset.root))
    for c in found:
        if c.measure != "true":
            raise InputError(f"stage 1: curve {c.curve_id!r}: expected measure 'true' (log "
                             f"strain, Cauchy stress), got {c.measure!r}", file=str(dataset.root))
    return found


def model_stress_Pa(material: Material, curve: TensileCurve,
                    max_step: float = MAX_STEP) -> np.ndarray:
    """The material-point Cauchy stress [Pa] at the curve's strains and nominal rate.

    The model runs on the curve's strain path with each interval cut into steps of at most
    ``max_step`` (the backward-Euler rate term converges with the step), from zero strain;
    a measured specimen temperature drives it.
    """
    return CurvePath.through(curve.strain, max_step).run(
        material, curve.temperature_K, curve.strain_rate_per_s, "isothermal",
        curve.measured_temperature_K).stress_Pa


_LOWER, _UPPER = {"m": 0.01, "C": 0.0}, {"m": 20.0, "C": 10.0}


@dataclass(frozen=True)
class _Fit:
    """One stage's least squares: values [edge units], their covariance with the earlier
    stages held fixed, and G = d values / d earlier values (to carry the earlier errors on)."""

    values: dict[str, float]
    cov: np.ndarray
    gain: np.ndarray


def _fit(base: Material, curves: Sequence[TensileCurve], names: Sequence[str],
         initial: Sequence[float], lower: Sequence[float], upper: Sequence[float],
         earlier: Sequence[str]) -> _Fit:
    """Least squares of the model's Cauchy stress [MPa] on the curves' plastic points."""
    masks = [plastic_strain(c, base)[0] > YIELD_OFFSET for c in curves]

    def residuals(values: dict[str, float]) -> np.ndarray:
        mat = with_jc_values(base, values)
        return np.concatenate([(model_stress_Pa(mat, c)[k] / MPA - c.stress_MPa[k])
                               for c, k in zip(curves, masks, strict=True)])

    res = least_squares(lambda x: residuals(dict(zip(names, x, strict=True))),
                        np.asarray(initial, float), bounds=(lower, upper), x_scale="jac",
                        xtol=1e-12, ftol=1e-12, gtol=1e-12)
    values = dict(zip(names, map(float, res.x), strict=True))
    J, r = res.jac, res.fun
    cov, bread = sandwich_covariance(J, r)
    # Sensitivity of the residuals to the earlier stages' values (forward differences).
    known = jc_values(base)
    Jq = np.empty((r.size, len(earlier)))
    for j, key in enumerate(earlier):
        h = 1e-6 * max(abs(known[key]), 1e-3)
        Jq[:, j] = (residuals({**values, key: known[key] + h}) - r) / h
    return _Fit(values, cov, -bread @ J.T @ Jq)


def _carry(cov: np.ndarray, fit: _Fit) -> np.ndarray:
    """Covariance of (earlier values, this stage's values): the sequential delta method."""
    G = fit.gain
    return np.block([[cov, cov @ G.T], [G @ cov, fit.cov + G @ cov @ G.T]])


def fit_stage1(
    dataset: TensileDataset,
    base: Material,
    *,
    tests: Sequence[Condition] = CONDITION_SETS["stage1"],
    theta_trans_K: float = THETA_TRANS_K,
    eps0_per_s: float = EPS0_PER_S,
    initial: dict[str, float] | None = None,
) -> Stage1Result:
    """Paper §2.4 stage 1 on ``dataset``: A, then B and n, then m, then C (module docstring).

    tests: the conditions of tests 1, 2, 3 (default the paper's: 23 °C 10 mm/min, 60 °C
    10 mm/min, 23 °C 500 mm/s). base: supplies E(T), nu, theta_melt and everything not fitted.
    """
    start = {**INITIAL, **(initial or {})}
    T1_K, T2_K = (t.temperature_K for t in tests[:2])
    melt_K = base.johnson_cook.theta_melt_K
    if not T1_K <= theta_trans_K < T2_K < melt_K:
        raise InputError(
            f"stage 1: expected test 1 ({T1_K:g} K) at or below theta_trans ({theta_trans_K:g} "
            f"K), where A is athermal, and test 2 ({T2_K:g} K) between theta_trans and "
            f"theta_melt ({melt_K:g} K), where m acts")
    if not tests[2].strain_rate_per_s > eps0_per_s:
        raise InputError(f"stage 1: test 3 at {tests[2].strain_rate_per_s:.4g} 1/s: expected a "
                         f"rate above eps0 = {eps0_per_s:g} 1/s, where C acts")
    picked = [select_curves(dataset, cond, name) for cond, name in zip(tests, TEST_NAMES,
                                                                        strict=True)]
    # C = 0 until its own stage: tests 1 and 2 are quasi-static, "hence C was not present".
    mat = base.replace_jc(theta_trans_K=theta_trans_K, eps0_per_s=eps0_per_s, C=0.0)

    # A, then B and n, on test 1; then one correction pass: A again with the hardening that
    # B, n put inside the yield window removed (6e-5 of A for Table 3), and B, n refitted.
    plastic1 = [plastic_strain(c, mat) for c in picked[0]]
    guess = [start["B_MPa"], start["n"]]
    for correct in (False, True):
        jc = mat.johnson_cook
        yields = [yield_stress(ep, tau, hardening_Pa=(jc.B_Pa * np.maximum(ep, 0.0) ** jc.n
                                                      if correct else None),
                               label=f"curve {curve.curve_id!r}")
                  for curve, (ep, tau) in zip(picked[0], plastic1, strict=True)]
        mat = mat.replace_jc(A_Pa=float(np.mean([y for y, _ in yields])))
        fit = _fit(mat, picked[0], ("B_MPa", "n"), guess, (0.0, 0.05), (1e4, 20.0),
                   ("A_MPa",))
        mat = with_jc_values(mat, fit.values)
        guess = [fit.values["B_MPa"], fit.values["n"]]
    order = ["A_MPa", "B_MPa", "n"]
    # Replicates: the mean of their yield stresses, independent errors.
    var_A = sum(se**2 for _, se in yields) / len(yields) ** 2 / MPA**2
    cov = _carry(np.array([[var_A]]), fit)
    for curves, name in ((picked[1], "m"), (picked[2], "C")):
        fit = _fit(mat, curves, (name,), [start[name]], (_LOWER[name],), (_UPPER[name],),
                   order)
        mat = with_jc_values(mat, fit.values)
        cov = _carry(cov, fit)
        order.append(name)

    values = jc_values(mat)
    errors = dict(zip(order, map(float, np.sqrt(np.diag(cov))), strict=True))
    rmse = {c.curve_id: float(np.sqrt(np.mean((model_stress_Pa(mat, c) / MPA
                                                - c.stress_MPa) ** 2)))
            for curves in picked for c in curves}
    mat = dataclasses.replace(mat, name=f"{base.name}-stage1")
    return Stage1Result(mat, values, errors, rmse,
                        {name: tuple(c.curve_id for c in curves)
                         for name, curves in zip(TEST_NAMES, picked, strict=True)})
