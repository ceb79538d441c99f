"""Recovery of Table 7 on FE data with the real FE model in the loop.

The data are ionoheal/data/reference (SYNTHETIC: the Table 7 set through the default-mesh FE
dog-bone, adiabatic, 1 % noise, ionoheal/data/reference/README.md); the fits run the coarse
mesh from starts off Table 7 in every value, on two Dask workers, as a user would. The tests
take subsets of the 22 curves so that the suite can afford them; bench/calibrate.py runs
stage 2 on the whole dataset.
"""

from __future__ import annotations

import pytest

from calibration.data.tensile import read_tensile_dataset
from calibration.fe_fit import FEFitOptions, fit_fe
from calibration.fitting import JC_FREE
from calibration.forward import ForwardRunner
from calibration.stage2 import (
    SEQUENCE,
    THERMAL_STEP_MAX_STRAIN,
    curves_at,
    fit_stage2,
    up_to_strain,
)
from calibration.workflows import JOINT_MAX_ITERATIONS
from ionoheal.paper import REFERENCE_DATA
from material import params
from material.params import jc_values, with_jc_values
from tests.far_start import far_start

REFERENCE = REFERENCE_DATA
# The stage-2 steps settle at moves of 0.5 % and 0.25 K (defaults 0.1 %, 0.05 K): six times
# inside the 3 % and 2 K asserted, and three FE iterations fewer per step in CI.
CI_OPTIONS = FEFitOptions(mesh="coarse", rtol=5e-3, theta_tol_K=0.25)
# The joint fit at the defaults, as the joint command runs it.
JOINT_OPTIONS = FEFitOptions(mesh="coarse", max_iterations=JOINT_MAX_ITERATIONS)
TABLE7 = params.load("table7")
# the stage-1 set's E(T), nu, theta_melt and eps0, with Johnson–Cook values far from Table 7's
START_STAGE2 = with_jc_values(params.load("table3"), far_start(TABLE7, 11))


def _reference(conditions: tuple[tuple[float, float], ...]):
    curves = read_tensile_dataset(REFERENCE).curves
    return [c for t, v in conditions for c in curves_at(curves, t, v)]


def _assert_recovers_table7(values: dict[str, float]) -> None:
    truth = jc_values(TABLE7)
    for key in ("A_MPa", "B_MPa", "n", "C", "m"):  # the target: 3 % and 2 K
        assert values[key] == pytest.approx(truth[key], rel=0.03), key
    assert values["theta_trans_K"] == pytest.approx(truth["theta_trans_K"], abs=2.0)


def test_stage2_from_far_in_every_value_recovers_a_and_c_on_fe_data(tmp_path) -> None:
    """The tuning steps of the §2.4 sequence (the comparisons change no value) on six
    curves: the 23 °C yields at 60, 500 and 600 mm/min and 500 mm/s for A and C, 500 mm/min
    for B and n, 40 and 60 °C at 10 mm/min (to strain 0.8) for theta_trans and m; from a
    start off Table 7 in every value (tests/far_start.py, draw 11: A -10.6 %, B -13 %,
    n +28.6 %, C -11.4 %, m +12.6 %, theta_trans +7.8 K).

    Measured: A -0.80 % and C +0.93 %, recovered (asserted: 3 %), 56 FE runs. Not
    recovered: B +2.0 %, n -30.9 %, m +95.7 %, theta_trans -18.4 K. The paper's sequence
    tunes B and n on one curve (23 °C, 500 mm/min), on which they are 98 % correlated:
    from a B 13 % low the fit
    slides along that valley to another pair that fits the curve, and the theta_trans-m step,
    tuned on top of the wrong hardening, compensates it and does not converge. From Table 3,
    whose B is Table 7's, the same steps recover every value (docs/calibration.md), and so
    does the sequence on the stand-in FE model from these starts (tests/integration)."""
    curves = _reference(((23, 60.0), (23, 600.0), (23, 30000.0), (23, 500.0), (40, 10.0),
                         (60, 10.0)))
    assert len(curves) == 6
    tuning = [s for s in SEQUENCE if s.free]
    with ForwardRunner(tmp_path / "cache", n_workers=2, progress=False) as runner:
        result = fit_stage2(curves, START_STAGE2, runner, CI_OPTIONS, tuning)
    assert not any(r.skipped for r in result.steps)
    assert result.steps[0].converged  # the A-C step
    truth = jc_values(TABLE7)
    for key in ("A_MPa", "C"):
        assert result.values[key] == pytest.approx(truth[key], rel=0.03), key


def test_joint_fit_from_far_in_every_value_recovers_table7_on_fe_data(tmp_path) -> None:
    """The joint mode (all six values on all curves at once, as `calibrate --stage joint
    --max-strain 0.8` does) on four curves: 23 °C at 60 mm/min and 500 mm/s, 40 and 60 °C at
    10 mm/min, every one cut at strain 0.8 (past it the 40 °C neck collapses thermally,
    stage2.THERMAL_STEP_MAX_STRAIN), from a start off Table 7 in every value (draw 12:
    A +13.6 %, B -17 %, n +14.6 %, C +23.4 %, m -12.3 %, theta_trans -7.6 K), with the joint
    command's 16 iterations (a stage-2 step has 8): measured A -0.71 %, B -1.86 %, n -2.04 %,
    C +0.13 %, m -2.25 %, theta_trans +0.43 K, settled at iteration 13 (every value moved
    by less than 0.1 % or a quarter of its standard error; the FE chi-square 1.70, 1.57,
    1.48, 1.44, 1.41, 1.40 per point over iterations 8-13), 56 FE runs, 81 s beside the
    other tests. The 3 % on m is the least margin: 0.75 %. Four curves, not five: each
    iteration's FE runs then fill two rounds of the two workers, not three. No
    standard-error check here: the coarse mesh's bias against the default-mesh data is not
    in them; tests/integration/test_fe_fit.py checks the standard errors where model and
    data share the mesh."""
    curves = _reference(((23, 60.0), (23, 30000.0), (40, 10.0), (60, 10.0)))
    assert len(curves) == 4
    cut = [up_to_strain(c, THERMAL_STEP_MAX_STRAIN) for c in curves]
    with ForwardRunner(tmp_path / "cache", n_workers=2, progress=False) as runner:
        fit = fit_fe(cut, params.load("table3"), runner, JOINT_OPTIONS,
                     start=far_start(TABLE7, 12))
    assert fit.converged
    assert fit.names == JC_FREE  # all six free
    _assert_recovers_table7(fit.values)
