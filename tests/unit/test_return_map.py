"""The J2 return map and the material-point driver against closed forms."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from material.elasticity import moduli, youngs_modulus
from material.johnson_cook import flow_stress
from material.params import Material
from material.point import strain_path, uniaxial_curve
from material.return_map import (
    deviatoric_return,
    equivalent_rate,
    plastic_increment,
    update,
    update_into,
)

MPA = 1e6


def _uniaxial_plastic_state(mat: Material, rate: float, T: float):
    """A state well past yield, and a general (non-coaxial) increment with rate `rate`."""
    p = mat.packed()
    eps_e = np.diag([0.12, -0.05, -0.05])
    eps_e[0, 1] = eps_e[1, 0] = 0.01
    dt = 1e-3 / rate
    deps = np.array([[1e-3, 2e-4, 0.0], [2e-4, -4e-4, 1e-4], [0.0, 1e-4, -5e-4]])
    return p, eps_e, 0.3, deps, dt, T


def _fd_tangent(p, eps_e, eps_p, deps, dt, T, h=1e-7):
    """Central differences of tau with respect to symmetric perturbations of deps."""
    fd = np.zeros((3, 3, 3, 3))
    for k in range(3):
        for m in range(3):
            d = np.zeros((3, 3))
            d[k, m] = d[m, k] = h  # a symmetric perturbation moves both kl and lk
            plus = update(p, eps_e, eps_p, deps + d, dt, T)[0]
            minus = update(p, eps_e, eps_p, deps - d, dt, T)[0]
            fd[:, :, k, m] = (plus - minus) / (2 * h) / (1.0 if k == m else 2.0)
    return fd


def _sym_tangent(D):
    return 0.5 * (D + D.transpose(0, 1, 3, 2))


@pytest.mark.parametrize("case", ["elastic", "plastic_slow", "plastic_fast",
                                  "plastic_rate_modulus", "plastic_yield_peak"])
def test_consistent_tangent_equals_central_differences(table7: Material, case: str) -> None:
    mat = table7
    rate, T = (0.001, 296.0) if case == "plastic_slow" else (5.0, 300.0)
    if case == "plastic_rate_modulus":
        mat = table7.with_extension("rate_dependent_modulus", k_E=0.05)
    if case == "plastic_yield_peak":  # softening: a negative slope in the return
        mat = table7.with_extension("yield_peak", peak=0.3, eps_soft=0.2)
    p, eps_e, eps_p, deps, dt, T = _uniaxial_plastic_state(mat, rate, T)
    if case == "elastic":
        eps_e = eps_e * 0.1
    tau, _, eps_p_new, D = update(p, eps_e, eps_p, deps, dt, T)
    assert (eps_p_new > eps_p) == (case != "elastic")
    fd = _fd_tangent(p, eps_e, eps_p, deps, dt, T)
    scale = np.abs(fd).max()
    # 1e-6 of the largest entry: FD truncation is ~h^2 * third derivative, far below that.
    np.testing.assert_allclose(_sym_tangent(D), fd, rtol=0, atol=1e-6 * scale)


@pytest.mark.parametrize("elastic", [False, True])
def test_update_without_the_tangent_gives_the_same_state(table7: Material, elastic) -> None:
    """with_tangent=False (the FE residual-only evaluations) skips the tangent and nothing
    else: the same stress and state to the bit, a (1, 1, 1, 1) zero for the tangent."""
    p, eps_e, eps_p, deps, dt, T = _uniaxial_plastic_state(table7, 5.0, 300.0)
    if elastic:
        eps_e = eps_e * 0.1
    full = update(p, eps_e, eps_p, deps, dt, T)
    bare = update(p, eps_e, eps_p, deps, dt, T, False)
    assert (full[2] > eps_p) != elastic
    for a, b in zip(full[:3], bare[:3], strict=True):
        np.testing.assert_array_equal(a, b)
    assert bare[3].shape == (1, 1, 1, 1) and full[3].shape == (3, 3, 3, 3)


@pytest.mark.parametrize("guess_factor", [0.5, 1.0, 3.0])
def test_first_guess_of_the_plastic_increment_leaves_the_answer(table7: Material,
                                                                guess_factor) -> None:
    """update_into's dg_guess (the point driver passes the last evaluation's increment)
    changes the iterations only: the state agrees with update's to the return's tolerance."""
    p, eps_e, eps_p, deps, dt, T = _uniaxial_plastic_state(table7, 5.0, 300.0)
    tau, _, eps_p_new, D = update(p, eps_e, eps_p, deps, dt, T)
    dg = eps_p_new - eps_p
    assert dg > 0.0
    got_tau, got_ee, got_D = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3, 3, 3))
    got = update_into(p, eps_e, eps_p, deps, dt, T, got_tau, got_ee, got_D, True,
                      guess_factor * dg)
    assert got == pytest.approx(eps_p_new, rel=1e-12)
    np.testing.assert_allclose(got_tau, tau, rtol=0, atol=1e-12 * np.abs(tau).max())
    np.testing.assert_allclose(got_D, D, rtol=0, atol=1e-9 * np.abs(D).max())


def test_plastic_state_lies_on_the_yield_surface(table7: Material) -> None:
    p, eps_e, eps_p, deps, dt, T = _uniaxial_plastic_state(table7, 5.0, 300.0)
    tau, _, eps_p_new, _ = update(p, eps_e, eps_p, deps, dt, T)
    dev = tau - np.trace(tau) / 3 * np.eye(3)
    q = np.sqrt(1.5 * np.sum(dev * dev))
    sigma_y = flow_stress(p, eps_p_new, (eps_p_new - eps_p) / dt, T)[0]
    assert q == pytest.approx(sigma_y, rel=1e-12)


@pytest.mark.parametrize(("rate", "T"), [(0.001, 296.15), (0.5, 296.15), (30.0, 330.0),
                                         (1e5, 296.15)])
def test_plastic_increment_is_independent_of_its_first_guess(table7: Material, rate,
                                                             T) -> None:
    # below eps0, across the rate term (where the Newton in ln dg works), in the transition
    # range, and at impact rates: any guess, too small, too large or none, gives one answer
    p = table7.packed()
    _, G, _ = moduli(p, T, rate)
    dt = 1e-3 / rate
    sy0 = flow_stress(p, 0.3, rate, T)[0]
    q_trial = sy0 + 3 * G * 0.5e-3  # half of the step's 1e-3 goes into plastic flow
    ref = plastic_increment(p, q_trial, G, 0.3, dt, T, 0.0)
    assert 0 < ref[0] < 1e-3
    f = q_trial - 3 * G * ref[0] - flow_stress(p, 0.3 + ref[0], ref[0] / dt, T)[0]
    assert abs(f) <= 1e-12 * q_trial
    for guess in (1e-12, 1e-6, ref[0], 1e-3, 1.0, np.inf):
        dg, sy, H = plastic_increment(p, q_trial, G, 0.3, dt, T, guess)
        assert dg == pytest.approx(ref[0], rel=1e-11), guess
        assert sy == pytest.approx(ref[1], rel=1e-12) and H == pytest.approx(ref[2], rel=1e-8)


def test_deviatoric_return_shares_the_hencky_return(table7: Material) -> None:
    # SPH's deviatoric update and the FE/point update must give the same deviator for the
    # same trial state: one law, two callers.
    p, eps_e, eps_p, deps, dt, T = _uniaxial_plastic_state(table7, 5.0, 300.0)
    tau, _, eps_p_new, _ = update(p, eps_e, eps_p, deps, dt, T)
    _, G, _ = moduli(p, T, 0.0)
    trial = eps_e + deps
    s_trial = 2 * G * (trial - np.trace(trial) / 3 * np.eye(3))
    s, eps_p_sph, _ = deviatoric_return(p, s_trial, eps_p, dt, T, G,
                                        equivalent_rate(deps, dt) * dt)
    np.testing.assert_allclose(s, tau - np.trace(tau) / 3 * np.eye(3), rtol=1e-12, atol=1e-3)
    assert eps_p_sph == pytest.approx(eps_p_new, rel=1e-12)


def closed_form_isothermal(mat: Material, eps_p: np.ndarray, T: float):
    """data-format §2 with rate <= eps0: tau = sigma_y(eps_p), eps = eps_p + tau/E,
    Cauchy = tau / exp((1 - 2 nu) tau / E)."""
    jc, nu = mat.johnson_cook, mat.elasticity.nu
    E = youngs_modulus(mat.packed(), T)
    theta = np.clip((T - jc.theta_trans_K) / (jc.theta_melt_K - jc.theta_trans_K), 0, 1)
    tau = (jc.A_Pa + jc.B_Pa * eps_p**jc.n) * (1 - theta**jc.m)
    return eps_p + tau / E, tau / np.exp((1 - 2 * nu) * tau / E)


@pytest.mark.parametrize("T", [296.0, 313.0, 330.0])
def test_isothermal_point_curve_equals_closed_form(table7: Material, T: float) -> None:
    # 10 mm/min = 0.007576 1/s is below eps0 = 0.00776: the rate term is exactly 1.
    curve = uniaxial_curve(table7, T, 10 / 60 / 22, strain_path(1.0, 500))
    plastic = curve.plastic_strain > 0
    strain_cf, stress_cf = closed_form_isothermal(table7, curve.plastic_strain[plastic], T)
    np.testing.assert_allclose(curve.strain[plastic], strain_cf, rtol=1e-6)
    np.testing.assert_allclose(curve.stress_Pa[plastic], stress_cf, rtol=1e-6)
    # Before yield: Hencky uniaxial, sigma = E eps / exp((1 - 2 nu) eps).
    e = curve.strain[~plastic]
    E = youngs_modulus(table7.packed(), T)
    np.testing.assert_allclose(curve.stress_Pa[~plastic], E * e / np.exp(0.2 * e), rtol=1e-9)


def test_adiabatic_point_curve_equals_closed_form_below_theta_trans(table3: Material) -> None:
    # Below theta_trans (315 K for Table 3) the flow stress does not depend on T, so
    # T(eps_p) = T0 + beta/(rho cp) (A eps_p + B eps_p^(n+1)/(n+1)) in closed form; E(T) then
    # moves the elastic strain (~4 % of strain at eps_p = 1: the effect checked).
    jc, T0 = table3.johnson_cook, 296.0
    curve = uniaxial_curve(table3, T0, 0.005, strain_path(1.0, 2000), "adiabatic")
    ep = curve.plastic_strain[curve.plastic_strain > 0]
    T_cf = T0 + 0.9 / (950 * 2300) * (jc.A_Pa * ep + jc.B_Pa * ep ** (jc.n + 1) / (jc.n + 1))
    assert T_cf.max() < 315.0
    np.testing.assert_allclose(curve.temperature_K[curve.plastic_strain > 0], T_cf, rtol=1e-7)
    tau = jc.A_Pa + jc.B_Pa * ep**jc.n
    E = np.array([youngs_modulus(table3.packed(), t) for t in T_cf])
    np.testing.assert_allclose(curve.strain[curve.plastic_strain > 0], ep + tau / E, rtol=1e-6)


def test_loading_at_high_rate_reaches_the_rate_dependent_flow_stress(table7) -> None:
    T = 296.0
    curve = uniaxial_curve(table7, T, 0.1, strain_path(0.6, 1200))
    p = table7.packed()
    # Kirchhoff = flow stress at the plastic strain rate d eps_p / dt of the last step.
    d_ep = curve.plastic_strain[-1] - curve.plastic_strain[-2]
    dt = curve.time_s[-1] - curve.time_s[-2]
    sy = flow_stress(p, curve.plastic_strain[-1], d_ep / dt, T)[0]
    assert sy > 1.3 * flow_stress(p, curve.plastic_strain[-1], 0.0, T)[0]  # rate term active
    J = np.exp(0.2 * sy / youngs_modulus(p, T))
    assert curve.stress_Pa[-1] == pytest.approx(sy / J, rel=1e-9)


def test_high_rate_overstress_relaxes_by_flow_when_unloading(table7) -> None:
    # With the rate term on the plastic strain rate, the stress above the static yield stress
    # is an overstress: on unloading the material keeps flowing until it is gone.
    curve = uniaxial_curve(table7, 296.0, 0.1, strain_path(0.6, 1200, unload_to=0.5))
    top = np.argmax(curve.strain)
    assert curve.plastic_strain[-1] > curve.plastic_strain[top] + 1e-3


def test_quasi_static_loading_reaches_flow_stress_and_unloads_with_slope_E(table7) -> None:
    rate, T = 0.005, 296.0  # below eps0: no overstress
    curve = uniaxial_curve(table7, T, rate, strain_path(0.6, 1200, unload_to=0.5))
    p = table7.packed()
    top = np.argmax(curve.strain)
    sy = flow_stress(p, curve.plastic_strain[top], 0.0, T)[0]
    J = np.exp(0.2 * sy / youngs_modulus(p, T))
    assert curve.stress_Pa[top] == pytest.approx(sy / J, rel=1e-9)
    # Unloading is elastic: plastic strain frozen, d tau / d eps = E exactly (Hencky).
    after = slice(top + 1, None)
    assert np.all(curve.plastic_strain[after] == curve.plastic_strain[top])
    J_all = np.exp(0.2 * (curve.strain - curve.plastic_strain))
    kirchhoff = curve.stress_Pa * J_all
    slope = np.diff(kirchhoff[top:]) / np.diff(curve.strain[top:])
    np.testing.assert_allclose(slope, youngs_modulus(p, T), rtol=1e-9)


def test_high_rate_curve_converges_first_order_in_the_step(table7: Material) -> None:
    # The plastic strain rate is backward Euler (d eps_p / dt): halving the step halves the
    # error of the stress at a fixed strain.
    def stress_at(steps: int) -> float:
        c = uniaxial_curve(table7, 296.0, 20.0, strain_path(0.8, steps))
        return c.stress_Pa[-1]

    s1, s2, s4, s8 = (stress_at(n) for n in (100, 200, 400, 800))
    order = np.log2((s2 - s1) / (s4 - s2))
    assert order == pytest.approx(1.0, abs=0.1)
    assert np.log2((s4 - s2) / (s8 - s4)) == pytest.approx(1.0, abs=0.1)


_PARITY_SCRIPT = """
import json, numpy as np
from material import params
from material.point import strain_path, uniaxial_curve
from material.return_map import update
m = params.load("table7").with_extension("rate_dependent_modulus", k_E=0.03)
c = uniaxial_curve(m, 300.0, 5.0, strain_path(0.5, 100), "adiabatic")
eps_e = np.diag([0.12, -0.05, -0.05]); deps = np.diag([1e-3, -4e-4, -5e-4])
tau, ee, ep, D = update(m.packed(), eps_e, 0.3, deps, 2e-4, 300.0)
print(json.dumps({"stress": c.stress_Pa.tolist(), "T": c.temperature_K.tolist(),
                  "tau": tau.tolist(), "D": D.ravel().tolist()}))
"""


def test_numba_and_pure_python_agree() -> None:
    runs = []
    for disable in ("0", "1"):
        env = {**os.environ, "NUMBA_DISABLE_JIT": disable}
        out = subprocess.run([sys.executable, "-c", _PARITY_SCRIPT], env=env, check=True,
                             capture_output=True, text=True)
        runs.append(json.loads(out.stdout))
    jit, py = runs
    for key in jit:
        # Same operations in the same order; only fused-multiply/libm differences remain.
        np.testing.assert_allclose(jit[key], py[key], rtol=1e-12, atol=1e-9)


# ------------------------------------------------------------ sensitivities of the driver

# Every value a diagnosis fits: Johnson–Cook's, each candidate's free coefficients, and the
# inelastic heat fraction (the self_heating candidate's), with their units in the keys.
_SENSITIVITY_SET = {"rate_dependent_modulus": {"k_E": 0.03},
                    "continuous_transition": {"depth": 0.2, "T_mid_K": 305.0},
                    "nonlinear_rate_sensitivity": {"C2": 0.1, "rate2_per_s": 1.0},
                    "yield_peak": {"peak": 0.25, "eps_soft": 0.03},
                    "temperature_dependent_hardening": {"k_B": 0.01, "T_ref_K": 300.0}}


def _moved(mat: Material, key: str, value: float) -> Material:
    """mat with one value replaced: a Johnson–Cook key, ``beta``, or ``extension.coef``."""
    from dataclasses import replace

    from material.params import with_jc_values
    if key == "beta":
        return replace(mat, thermal=replace(mat.thermal, beta=value))
    if "." in key:
        ext, coef = key.split(".")
        return mat.with_extension(ext, **{coef: value})
    return with_jc_values(mat, {key: value})


def _values(mat: Material) -> dict[str, float]:
    from calibration.fitting import JC_FREE
    from material.params import jc_values
    out = {k: v for k, v in jc_values(mat).items() if k in JC_FREE}
    out["beta"] = mat.thermal.beta
    out |= {f"{e}.{c}": v for e, coefs in mat.extensions.items() for c, v in coefs.items()}
    return out


def _directions(mat: Material, keys, step=1e-7):
    x = _values(mat)
    steps = np.array([step * max(1.0, abs(x[k])) for k in keys])
    p0 = mat.packed()
    return np.array([(_moved(mat, k, x[k] + h).packed() - p0) / h
                     for k, h in zip(keys, steps, strict=True)]), steps


@pytest.mark.parametrize(("thermal", "T", "rate", "path"), [
    ("isothermal", 296.15, 0.01, "pull"), ("isothermal", 313.15, 20.0, "pull"),
    ("adiabatic", 296.15, 0.01, "pull"), ("isothermal", 296.15, 1.0, "unload")])
def test_sensitivities_equal_central_differences_of_the_curve(table7, thermal, T, rate,
                                                              path) -> None:
    """d stress / d value along the whole path for every value a diagnosis fits, against
    central differences of whole curves (step 1e-5 of each value). Unloading turns the
    deviator's sign; 40 °C is above theta_trans (m and theta_trans act); the adiabatic pull
    moves the temperature (beta acts). Measured: 1e-9 to 6e-6 of each column's largest
    value, the largest T_mid_K's (the kernel's forward step in it, 3e-5 K, against the
    transition's 5 K width). Left out, the heating's dependence on beta or the modulus
    change in the lateral condition fails this (checked)."""
    mat = table7
    for ext, coefs in _SENSITIVITY_SET.items():
        mat = mat.with_extension(ext, **coefs)
    strain = strain_path(0.6, 300, unload_to=0.3 if path == "unload" else None)
    keys = list(_values(mat))
    directions, steps = _directions(mat, keys)
    curve = uniaxial_curve(mat, T, rate, strain, thermal, directions=directions,
                           steps=steps)
    plain = uniaxial_curve(mat, T, rate, strain, thermal)
    assert np.array_equal(curve.stress_Pa, plain.stress_Pa)  # the path is the same, bit for bit
    x = _values(mat)
    idle = []  # values the curve does not depend on
    for j, key in enumerate(keys):
        h = 1e-5 * max(1.0, abs(x[key]))
        up = uniaxial_curve(_moved(mat, key, x[key] + h), T, rate, strain, thermal).stress_Pa
        down = uniaxial_curve(_moved(mat, key, x[key] - h), T, rate, strain, thermal).stress_Pa
        fd = (up - down) / (2 * h)
        scale = np.abs(fd).max()
        if scale == 0.0:
            idle.append(key)
            assert np.all(curve.stress_sensitivity_Pa[:, j] == 0.0), key
            continue
        assert np.abs(curve.stress_sensitivity_Pa[:, j] - fd).max() <= 2e-5 * scale, key
    # below theta_trans (308 K) m and theta_trans do not act; without heating beta does not
    expected = {"m", "theta_trans_K"} if T < 308.0 else set()
    assert set(idle) == expected | ({"beta"} if thermal == "isothermal" else set())


def test_sensitivities_under_a_measured_temperature(table7) -> None:
    """thermal="prescribed" (a curve with its temperature logged, 40 to 62 °C over the
    pull, above theta_trans, where m and theta_trans act): T is data, so only the values
    move the stress. Against central differences as above; measured 1e-9 to 6e-6 of each
    column (T_mid_K the largest, as above)."""
    mat = table7.with_extension("continuous_transition", depth=0.2, T_mid_K=305.0)
    strain = strain_path(0.6, 300)
    history = (strain, np.linspace(313.15, 335.15, strain.size))
    keys = list(_values(mat))
    directions, steps = _directions(mat, keys)
    curve = uniaxial_curve(mat, 313.15, 0.1, strain, "prescribed", history,
                           directions=directions, steps=steps)
    x = _values(mat)
    for j, key in enumerate(keys):
        h = 1e-5 * max(1.0, abs(x[key]))
        up, down = (uniaxial_curve(_moved(mat, key, x[key] + sign * h), 313.15, 0.1, strain,
                                   "prescribed", history).stress_Pa for sign in (1, -1))
        fd = (up - down) / (2 * h)
        scale = np.abs(fd).max()
        assert (scale == 0.0) == (key == "beta"), key
        assert np.abs(curve.stress_sensitivity_Pa[:, j] - fd).max() <= 2e-5 * scale, key


def test_sensitivities_stop_where_the_path_alternates_across_the_rate_kink(table7) -> None:
    """At 60 °C and 0.01 1/s the plastic rate of Table 7 with a rate-dependent modulus
    settles near eps0 and its steps alternate across the rate term's kink: central
    differences of the curve there change by orders of magnitude with their step, so the
    sensitivities stop (NaN from there on), and are finite and right before it."""
    mat = table7.with_extension("rate_dependent_modulus", k_E=0.03)
    strain = strain_path(1.0, 1000)
    directions, steps = _directions(mat, ["A_MPa"])
    curve = uniaxial_curve(mat, 333.15, 0.01, strain, directions=directions, steps=steps)
    d = curve.stress_sensitivity_Pa[:, 0]
    stop = int(np.argmax(np.isnan(d)))
    assert 0 < stop < strain.size - 1 and np.all(np.isnan(d[stop:]))
    x = table7.johnson_cook.A_Pa / 1e6
    fd = {}
    for h in (1e-4, 1e-6):
        up = uniaxial_curve(_moved(mat, "A_MPa", x + h), 333.15, 0.01, strain).stress_Pa
        down = uniaxial_curve(_moved(mat, "A_MPa", x - h), 333.15, 0.01, strain).stress_Pa
        fd[h] = (up - down) / (2 * h)
    before = slice(1, stop)
    assert np.abs(d[before] - fd[1e-6][before]).max() <= 1e-5 * np.abs(fd[1e-6]).max()
    after = slice(stop + 50, None)  # past it the differences disagree with themselves
    assert np.abs(fd[1e-4][after] - fd[1e-6][after]).max() > np.abs(fd[1e-6][before]).max()


def test_sensitivities_refuse_a_network(table7) -> None:
    from material import params
    net = params.load("table7_network")
    directions = np.zeros((1, net.packed().size))
    directions[0, 0] = 1e6
    with pytest.raises(ValueError, match="network"):
        uniaxial_curve(net, 296.15, 0.01, strain_path(0.5, 50), directions=directions,
                       steps=np.array([1e-7]))
