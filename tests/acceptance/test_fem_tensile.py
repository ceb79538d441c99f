"""The FE dog-bone: 200 % strain, mesh convergence, adiabatic self-heating against a closed
form, inertia where the motion is steady, the symmetric part against the whole half-width
mesh."""

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor
from unittest import mock

import numpy as np
import pytest
from scipy.integrate import quad

from fem_tensile import SolverOptions, TensileCondition, TensileOptions, run_tensile

KELVIN = 273.15
@pytest.fixture(scope="module")
def dogbone_runs(table7):
    """The expensive dog-bone runs, shared by the tests below, on two processes of one Numba
    thread each: SuperLU is serial, so one process on two threads leaves a core idle most of
    the time. NUMBA_NUM_THREADS must be in the environment the children start with (read at
    import); without it the two children ran two threads each and gained only 9 %."""
    # 500 mm/s passes the snap-back of its thermally softening neck at ~1.5 by inertia
    # (quasi-static, Newton stops there; docs/fem_tensile.md).
    # Mesh convergence is checked at 100 mm/min: above the rate kink at eps0 (10 mm/min sits
    # on it, where the fine mesh's yield corner costs half the solver work; fem_tensile.md,
    # "The yield corner"); docs/fem_tensile.md has the 10 mm/min table from
    # bench/tensile_convergence.py.
    runs = (("fine_100", 100.0, "fine", 1.5),  # compared at 1.5; the longest runs first
            ("default_10", 10.0, "default", 2.0),
            ("default_500s", 500 * 60.0, "default", 2.0),
            ("default_100", 100.0, "default", 1.5))
    with (mock.patch.dict(os.environ, {"NUMBA_NUM_THREADS": "1"}),
          ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool):
        futures = {key: pool.submit(run_tensile, table7,
                                    TensileCondition(23.0, speed, strain, "adiabatic"),
                                    TensileOptions(mesh=mesh))
                   for key, speed, mesh, strain in runs}
        return {key: f.result() for key, f in futures.items()}


@pytest.mark.parametrize(("key", "strain"), [("default_10", 2.0), ("default_500s", 2.0)])
def test_dogbone_reaches_its_strain(dogbone_runs, key, strain) -> None:
    r = dogbone_runs[key]
    assert r.completed, r.message
    assert r.strain_eng[-1] == pytest.approx(strain)
    # cold drawing: a load drop after the yield peak, then the neck hardens again
    peak = np.argmax(r.stress_eng_Pa[r.strain_eng < 0.5])
    assert r.stress_eng_Pa[peak:][r.strain_eng[peak:] < 0.5].min() < r.stress_eng_Pa[peak]


def test_mesh_convergence_of_engineering_stress_at_150_percent(dogbone_runs) -> None:
    """The default mesh within a quarter of the data's 1 % noise of the fine one, so that the
    discretization does not show in a calibration. Measured +0.11 % (15.891 against
    15.873 MPa). No order is asserted: the three meshes are not in the asymptotic range at
    this strain (coarse +0.04 %, default +0.11 % from fine: not monotone; docs/fem_tensile.md)."""
    default, fine = dogbone_runs["default_100"], dogbone_runs["fine_100"]
    assert default.completed and fine.completed, (default.message, fine.message)
    s_default = np.interp(1.5, default.strain_eng, default.stress_eng_Pa)
    s_fine = np.interp(1.5, fine.strain_eng, fine.stress_eng_Pa)
    assert abs(s_default / s_fine - 1) < 0.0025


def _adiabatic_estimate_K(mat, T0, eps_p, rate):
    """Homogeneous bar, adiabatic: rho cp dT = beta R h(eps_p) g(T) d eps_p with the JC
    hardening h, rate factor R at the nominal rate and thermal factor g, separable:
    int_T0^T dT'/g(T') = beta R / (rho cp) (A eps + B eps^(n+1) / (n+1))."""
    jc = mat.johnson_cook
    R = 1 + jc.C * np.log(rate / jc.eps0_per_s)
    work = R * (jc.A_Pa * eps_p + jc.B_Pa * eps_p ** (jc.n + 1) / (jc.n + 1))
    k = 0.9 / (950 * 2300)

    def g(T):
        theta = np.clip((T - jc.theta_trans_K) / (jc.theta_melt_K - jc.theta_trans_K), 0, 1)
        return 1 - theta**jc.m

    lo, hi = T0, jc.theta_melt_K - 1e-6  # g(theta_melt) = 0: the integral diverges there
    for _ in range(60):  # bisection on the separable integral
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if quad(lambda t: 1 / g(t), T0, mid)[0] < k * work else (lo, mid)
    return 0.5 * (lo + hi)


def test_gauge_temperature_at_500_mm_per_s_matches_adiabatic_estimate(dogbone_runs,
                                                                      table7) -> None:
    # at 150 %, where the neck's thermal collapse (between 148 and 155 %, docs/fem_tensile.md)
    # starts in its hottest points; the gauge mean still rises smoothly (32.3 to 33.3 °C)
    r = dogbone_runs["default_500s"]
    eps_p = np.interp(1.5, r.strain_eng, r.plastic_strain_gauge)
    estimate = _adiabatic_estimate_K(table7, 296.15, eps_p, 500 / 22)
    T_fe = np.interp(1.5, r.strain_eng, r.temperature_K)
    assert T_fe - 296.15 == pytest.approx(estimate - 296.15, rel=0.10)
    # the paper measured 32 °C at this rate (§3.2), with heat loss to the air: same order
    assert 28.0 < T_fe - KELVIN < 60.0


def test_inertia_leaves_the_steady_curve_unchanged(table7) -> None:
    # At 500 mm/s, the fastest test, before the neck's snap-back: the inertia force M a is
    # ~0 where the motion is steady (measured 3e-6 relative on the default mesh to 140 %).
    runs = [run_tensile(table7, TensileCondition(23.0, 500 * 60.0, 1.0, "adiabatic"),
                        TensileOptions(mesh="coarse", solver=SolverOptions(inertia=inertia)))
            for inertia in (True, False)]
    assert all(r.completed for r in runs)
    dynamic, static = runs
    strain = static.strain_eng[1:]
    np.testing.assert_allclose(np.interp(strain, dynamic.strain_eng, dynamic.stress_eng_Pa),
                               static.stress_eng_Pa[1:], rtol=2e-5)


def test_the_symmetric_part_gives_the_curve_of_the_whole_half_width_mesh(table7) -> None:
    """The coarse dog-bone's symmetric part (x >= 0, z <= t/2: a quarter) against the whole
    half-width mesh, one end clamped and the other pulled, at 500 mm/s, adiabatic, on the
    same load steps (0.004 each, no cut at the yield corner) through the load maximum into
    flow, where the rate and the heating act. Measured 4.1e-7 in engineering stress, within
    Newton's tolerance (the residual converged to 1e-6 of the reaction force). Asserted
    2e-6, twice that: the pulled end at the crosshead's whole speed instead of half of it
    would move the stress by C ln 2, a plane left free by far more. With the step control
    free the two can take different steps where a step's iteration count sits at the growth
    threshold (coarse, 500 mm/min: 13 and 9 iterations for the first step, against at most
    10), and then differ by the time discretization, 0.44 % at most there (docs/fem_tensile.md,
    "Specimen and boundary conditions")."""
    condition = TensileCondition(23.0, 30000.0, 0.32, "adiabatic")
    steps = SolverOptions(first_step_strain=0.004, max_step_strain=0.004, grow=1.0,
                          max_new_yield=1.0)
    half = run_tensile(table7, condition, TensileOptions(mesh="coarse",
                                                         specimen="half_dogbone", solver=steps))
    part = run_tensile(table7, condition, TensileOptions(mesh="coarse", solver=steps))
    assert half.completed and part.completed, (half.message, part.message)
    np.testing.assert_array_equal(part.strain_eng, half.strain_eng)
    assert np.max(part.plastic_strain_gauge) > 0.01  # it flows
    for name in ("stress_eng_Pa", "stress_true_Pa", "temperature_K"):
        np.testing.assert_allclose(getattr(part, name), getattr(half, name), rtol=2e-6,
                                   err_msg=name)
