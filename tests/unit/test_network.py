"""The transient network (material/network.py) against closed forms of the upper-convected
Maxwell fluid: step-strain relaxation, start-up of steady shear (with the convergence order
of the split update), uniaxial extension, relaxation at fixed stretch and free recovery; its
objectivity, positive definiteness and second law; the temperature laws; the parameter set."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

from material import layout
from material.network import (
    R_GAS,
    conformation_path,
    decomposition_factor,
    expm_into,
    free_energy,
    melt_factor,
    modulus,
    relaxation_time,
    uniaxial_recoil_strain,
)
from material.params import NETWORK_KEYS, Network, ParameterError, from_dict, load, to_dict
from material.point import strain_path, uniaxial_curve

LAMBDA_S = 1e-4  # relaxation time of the tests (at T_REF_K)
G_PA = 1e6
T_REF_K = 463.0


@pytest.fixture(scope="module")
def p() -> np.ndarray:
    mat = load("table7")
    net = Network(G_ref_Pa=G_PA, T_ref_K=T_REF_K, relaxation_time_ref_s=LAMBDA_S)
    return dataclasses.replace(mat, network=net).packed()


def _path(p, L: np.ndarray, steps: int, dt: float, B0=None):
    Ls = np.repeat(np.asarray(L, float)[None], steps, axis=0)
    T = np.full(steps, T_REF_K)
    return conformation_path(p, Ls, dt, T, np.eye(3) if B0 is None else B0)


# ------------------------------------------------------------------ closed forms


def test_exp_of_a_matrix_matches_its_eigen_decomposition() -> None:
    rng = np.random.default_rng(1)
    out, t1, t2 = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3))
    for scale in (1e-3, 0.3, 4.0):
        S = rng.normal(size=(3, 3))
        S = scale * (S + S.T)
        lam, V = np.linalg.eigh(S)
        expm_into(S, out, t1, t2)
        exact = V @ np.diag(np.exp(lam)) @ V.T
        assert np.allclose(out, exact, rtol=1e-13, atol=1e-13 * np.abs(exact).max())
    W = np.array([[0.0, -2.0, 0.0], [2.0, 0.0, 0.0], [0.0, 0.0, 0.0]])  # a rotation by 2 rad
    expm_into(W, out, t1, t2)
    c, s = np.cos(2.0), np.sin(2.0)
    assert np.allclose(out, [[c, -s, 0], [s, c, 0], [0, 0, 1]], atol=1e-14)


def test_a_step_strain_relaxes_exactly_exponentially(p) -> None:
    gamma = 2.0
    F = np.eye(3)
    F[0, 1] = gamma
    B, s = _path(p, np.zeros((3, 3)), 50, 0.1 * LAMBDA_S, F @ F.T)
    t = 0.1 * LAMBDA_S * np.arange(51)
    # the relaxation is integrated exactly: rounding only
    assert np.allclose(s[:, 0, 1], G_PA * gamma * np.exp(-t / LAMBDA_S), rtol=1e-12)
    assert np.allclose(s[:, 0, 0] - s[:, 1, 1], G_PA * gamma**2 * np.exp(-t / LAMBDA_S),
                       rtol=1e-12)


def _shear_startup(t: float, rate: float) -> tuple[float, float]:
    """B12 and B11 - 1 of start-up of steady shear, upper-convected Maxwell."""
    x = t / LAMBDA_S
    b12 = LAMBDA_S * rate * (1.0 - np.exp(-x))
    b11 = 2.0 * (LAMBDA_S * rate) ** 2 * (1.0 - np.exp(-x) * (1.0 + x))
    return b12, b11


def test_start_up_of_shear_converges_at_second_order_to_the_closed_form(p) -> None:
    rate = 3.0 / LAMBDA_S  # Weissenberg number 3: the normal stress is 18 G
    L = np.zeros((3, 3))
    L[0, 1] = rate
    errors = []
    for steps in (20, 40, 80, 160):
        B, _ = _path(p, L, steps, 2.0 * LAMBDA_S / steps)
        b12, b11 = _shear_startup(2.0 * LAMBDA_S, rate)
        errors.append(max(abs(B[-1, 0, 1] - b12), abs(B[-1, 0, 0] - 1.0 - b11)))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 1.9) & (orders < 2.1)), (errors, orders)


def test_steady_shear_gives_the_maxwell_viscosity_and_normal_stress(p) -> None:
    rate = 0.5 / LAMBDA_S
    L = np.zeros((3, 3))
    L[0, 1] = rate
    _, s = _path(p, L, 2000, 0.01 * LAMBDA_S)  # 20 relaxation times
    wi = LAMBDA_S * rate
    # eta0 = G lambda; N1 = 2 G Wi^2; N2 = 0. Tolerance: the splitting's steady error,
    # about (dt / lambda)^2 / 24 = 4e-6 of each
    assert s[-1, 0, 1] == pytest.approx(G_PA * wi, rel=1e-5)
    assert s[-1, 0, 0] - s[-1, 1, 1] == pytest.approx(2 * G_PA * wi**2, rel=1e-5)
    assert abs(s[-1, 1, 1] - s[-1, 2, 2]) < 1e-9 * G_PA


def _extension(t: float, rate: float) -> tuple[float, float]:
    """B_axial and B_lateral of start-up of uniaxial extension, upper-convected Maxwell."""
    a = 1.0 / LAMBDA_S - 2.0 * rate
    b = 1.0 / LAMBDA_S + rate
    axial = 1.0 / (LAMBDA_S * a) + (1.0 - 1.0 / (LAMBDA_S * a)) * np.exp(-a * t)
    lateral = 1.0 / (LAMBDA_S * b) + (1.0 - 1.0 / (LAMBDA_S * b)) * np.exp(-b * t)
    return axial, lateral


def test_uniaxial_extension_relaxation_and_free_recovery(p) -> None:
    rate = 0.3 / LAMBDA_S  # Wi = 0.3, below the coil-stretch limit 0.5
    L = rate * np.diag([1.0, -0.5, -0.5])
    steps, dt = 400, 0.01 * LAMBDA_S
    B, s = _path(p, L, steps, dt)
    axial, lateral = _extension(steps * dt, rate)
    assert B[-1, 0, 0] == pytest.approx(axial, rel=1e-5)  # the splitting's error: 2e-6
    assert B[-1, 1, 1] == pytest.approx(lateral, rel=1e-5)
    # tensile stress G (B_axial - B_lateral); at low rate eta_E -> 3 eta0 (Trouton)
    tensile = s[-1, 0, 0] - s[-1, 1, 1]
    assert tensile == pytest.approx(G_PA * (axial - lateral), rel=1e-5)
    # held at the stretch reached, the stress relaxes with lambda, exactly
    B2, s2 = _path(p, np.zeros((3, 3)), 10, 0.2 * LAMBDA_S, B[-1])
    held = s2[:, 0, 0] - s2[:, 1, 1]
    assert np.allclose(held, tensile * np.exp(-0.2 * np.arange(11)), rtol=1e-12)
    # released without time to relax, it recoils by ln(B_axial / B_lateral) / 3: driven
    # back in compression for that strain (lambda -> infinity), the stress is zero there
    recoil = uniaxial_recoil_strain(B[-1])
    frozen = p.copy()
    frozen[layout.NET_RELAX_REF] = 1e30
    k = 1000
    B3, s3 = _path(frozen, -np.diag([1.0, -0.5, -0.5]) * recoil / (k * dt), k, dt, B[-1])
    assert abs(s3[-1, 0, 0] - s3[-1, 1, 1]) < 1e-12 * G_PA
    assert np.all(np.diff(s3[:, 0, 0] - s3[:, 1, 1]) < 0)  # no overshoot on the way


def test_a_spin_rotates_the_stored_stretch_without_stretching_it(p) -> None:
    """Objectivity: under L = W (skew), B(t) = I + Q (B0 - I) Q^T exp(-t / lambda) with
    Q = exp(W t), to rounding (convection and relaxation commute for a rotation)."""
    F = np.diag([2.0, 0.7, 1 / 1.4])
    B0 = F @ F.T
    w = 5.0 / LAMBDA_S
    W = np.array([[0.0, -w, 0.0], [w, 0.0, 0.0], [0.0, 0.0, 0.0]])
    steps, dt = 37, 0.03 * LAMBDA_S
    B, _ = _path(p, W, steps, dt, B0)
    t = steps * dt
    c, s = np.cos(w * t), np.sin(w * t)
    Q = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    exact = np.eye(3) + Q @ (B0 - np.eye(3)) @ Q.T * np.exp(-t / LAMBDA_S)
    assert np.allclose(B[-1], exact, rtol=1e-12, atol=1e-12)


def test_the_conformation_stays_positive_definite_at_any_step(p) -> None:
    """Random velocity gradients with dt |L| of 2-10, each step undone by the next (so B
    stays bounded), where the explicit update B + dt (L B + B L^T) is not positive definite:
    the exact exponential keeps B symmetric positive definite at every point."""
    rng = np.random.default_rng(7)
    dt = 1e-2 * LAMBDA_S
    forward = rng.normal(size=(200, 3, 3)) * (1.5 / dt)
    L = np.stack([forward, -forward], axis=1).reshape(400, 3, 3)
    explicit = [np.linalg.eigvalsh(np.eye(3) + dt * (g + g.T)).min() for g in forward]
    assert min(explicit) < 0.0  # the explicit update would fail here
    B, _ = conformation_path(p, L, dt, np.full(400, T_REF_K), np.eye(3))
    assert np.all(np.linalg.eigvalsh(B) > 0.0)
    assert np.array_equal(B, np.transpose(B, (0, 2, 1)))
    assert np.abs(B).max() < 1e9


def test_relaxation_dissipates_the_stored_energy(p) -> None:
    F = np.diag([3.0, 1 / np.sqrt(3.0), 1 / np.sqrt(3.0)])
    B, _ = _path(p, np.zeros((3, 3)), 30, 0.1 * LAMBDA_S, F @ F.T)
    psi = np.array([free_energy(p, b, T_REF_K) for b in B])
    assert psi[0] == pytest.approx(0.5 * G_PA * (9 + 2 / 3 - 3), rel=1e-13)  # det B = 1
    assert np.all(np.diff(psi) < 0) and psi[-1] > 0


# ------------------------------------------------------------------ temperature laws


def test_the_relaxation_time_shifts_by_arrhenius_and_the_modulus_by_temperature() -> None:
    net = Network(G_ref_Pa=1e6)  # the preset's estimates: 10 ms at 463 K, 60 kJ/mol
    p = dataclasses.replace(load("table7"), network=net).packed()
    assert relaxation_time(p, 463.0) == pytest.approx(0.01, rel=1e-15)
    # 0.43 s at 373 K and 51 us at 700 K: the shift of a 60 kJ/mol melt
    assert relaxation_time(p, 373.0) == pytest.approx(0.01 * np.exp(
        60e3 / R_GAS * (1 / 373.0 - 1 / 463.0)), rel=1e-14)
    assert relaxation_time(p, 373.0) == pytest.approx(0.43, rel=0.01)
    assert relaxation_time(p, 700.0) == pytest.approx(51e-6, rel=0.02)
    assert modulus(p, 463.0) == pytest.approx(1e6)
    assert modulus(p, 400.0) == pytest.approx(1e6 * 400 / 463)
    # decomposition: full modulus to 620 K, none from 720 K, smooth and falling between
    T = np.linspace(600.0, 740.0, 141)
    g = np.array([decomposition_factor(p, x) for x in T])
    assert np.all(g[T <= 620] == 1.0) and np.all(g[T >= 720] == 0.0)
    assert np.all(np.diff(g) <= 0) and decomposition_factor(p, 670.0) == pytest.approx(0.5)
    assert modulus(p, 720.0) == 0.0


def test_the_melt_window_opens_the_modulus_smoothly_and_is_absent_by_default() -> None:
    base = load("table7")
    p = dataclasses.replace(base, network=Network(G_ref_Pa=1e6)).packed()
    assert p[layout.NET_MELT_END] == 0.0
    for T in (200.0, 296.0, 333.0, 463.0):  # no window: the modulus as before, exactly
        assert melt_factor(p, T) == 1.0
        assert modulus(p, T) == 1e6 * T / 463.0
    windowed = Network(G_ref_Pa=1e6, melt_onset_K=333.15, melt_end_K=367.0)
    q = dataclasses.replace(base, network=windowed).packed()
    T = np.linspace(320.0, 380.0, 121)
    g = np.array([melt_factor(q, x) for x in T])
    assert np.all(g[T <= 333.15] == 0.0) and np.all(g[T >= 367] == 1.0)
    assert np.all(np.diff(g) >= 0) and melt_factor(q, 350.075) == pytest.approx(0.5)
    # a smoothstep: its slope is zero at both ends of the window
    assert melt_factor(q, 333.15 + 1e-3) < 1e-8 and 1.0 - melt_factor(q, 367.0 - 1e-3) < 1e-8
    assert modulus(q, 333.15) == 0.0 and modulus(q, 400.0) == modulus(p, 400.0)


def test_below_its_melt_window_the_point_is_johnson_cook_bit_for_bit() -> None:
    """table7_melt_network carries no network stress at the tensile data's temperatures
    (23-60 °C, up to its window's onset at 333.15 K, 60 °C): there it is Table 7 to the last bit."""
    melt, t7 = load("table7_melt_network"), load("table7")
    assert melt.johnson_cook == t7.johnson_cook and melt.network.melt_onset_K == 333.15
    for T, rate, thermal in ((296.0, 1e-3, "isothermal"), (296.0, 1.0, "adiabatic"),
                             (313.0, 0.1, "isothermal"), (333.15, 10.0, "isothermal")):
        a = uniaxial_curve(melt, T, rate, strain_path(1.0, 400), thermal)
        b = uniaxial_curve(t7, T, rate, strain_path(1.0, 400), thermal)
        assert np.array_equal(a.stress_Pa, b.stress_Pa)
    # above theta_melt the network is on: the melt keeps a stress Johnson–Cook does not give
    a = uniaxial_curve(melt, 400.0, 10.0, strain_path(1.0, 400), "isothermal")
    b = uniaxial_curve(t7, 400.0, 10.0, strain_path(1.0, 400), "isothermal")
    assert a.stress_Pa[-1] - b.stress_Pa[-1] > 0.5e6


def test_the_melt_network_preset_names_a_source_for_every_value() -> None:
    mat = load("table7_melt_network")
    assert set(mat.network.sources) == set(NETWORK_KEYS)
    assert mat.network.melt_end_K == mat.johnson_cook.theta_melt_K
    # a copy of table7_network but for the window: every other value, each section's too
    unwindowed = dataclasses.replace(mat.network, melt_onset_K=0.0, melt_end_K=0.0)
    assert {k: v for k, v in mat.network.sources.items() if not k.startswith("melt_")} == load(
        "table7_network").network.sources
    assert dataclasses.replace(mat, name="table7_network", network=unwindowed) == load(
        "table7_network")
    back = from_dict(to_dict(mat), "round trip")
    assert back.network == mat.network and np.array_equal(back.packed(), mat.packed())
    assert "melt_onset_K" not in to_dict(load("table7_network"))["network"]


def test_without_a_modulus_the_network_carries_no_stress() -> None:
    p = load("table7").packed()
    assert p[layout.NET_G_REF] == 0.0
    F = np.diag([2.0, 0.5, 1.0])
    _, s = _path(p, np.eye(3), 5, 1e-6, F @ F.T)
    assert np.all(s == 0.0)


# ------------------------------------------------------------------ the parameter set


def test_the_preset_names_a_source_for_every_value() -> None:
    mat = load("table7_network")
    net = mat.network
    assert net.active and net.G_ref_Pa == 1e6 and net.activation_energy_J_per_mol == 60e3
    assert set(net.sources) == {"G_ref_MPa", "T_ref_K", "relaxation_time_ref_s",
                                "activation_energy_kJ_per_mol", "decomposition_onset_K",
                                "decomposition_end_K"}
    assert mat.johnson_cook == load("table7").johnson_cook
    back = from_dict(to_dict(mat), "round trip")
    assert back.network == net and back.network.sources == net.sources
    assert back.network.ranges == net.ranges
    for key, (low, high) in net.ranges.items():  # each range holds the set's own value
        attr, factor = NETWORK_KEYS[key]
        assert low < getattr(net, attr) / factor < high
    assert np.array_equal(back.packed(), mat.packed())
    assert "network" not in to_dict(load("table7"))


@pytest.mark.parametrize(("table", "message"), [
    ({"G_ref_MPa": -1.0}, "network.G_ref_MPa: expected >= 0"),
    ({"relaxation_time_ref_s": 0.0}, "network.relaxation_time_ref_s: expected > 0"),
    ({"decomposition_end_K": 600.0}, "network.decomposition_end_K: expected > decomposition"),
    ({"lambda_s": 1.0}, "network.lambda_s: expected one of"),
    ({"G_ref_MPa": "one"}, "network.G_ref_MPa: expected a number"),
    ({"sources": {"G_MPa": "a book"}}, "network.sources.G_MPa: expected a text"),
    ({"ranges": {"G_MPa": [0.5, 2.0]}}, "network.ranges.G_MPa: expected one of"),
    ({"ranges": {"G_ref_MPa": [2.0, 0.5]}}, "network.ranges.G_ref_MPa: expected [low, high]"),
    ({"ranges": {"G_ref_MPa": 2.0}}, "network.ranges.G_ref_MPa: expected [low, high]"),
    ({"melt_onset_K": 333.0}, "network.melt_end_K: expected > melt_onset_K = 333"),
    ({"melt_onset_K": 367.0, "melt_end_K": 333.0},
     "network.melt_end_K: expected > melt_onset_K = 367"),
    ({"melt_end_K": 367.0}, "network.melt_onset_K: expected > 0"),
    ({"melt_onset_K": 333.0, "melt_end_K": 700.0},
     "network.melt_end_K: expected <= decomposition_onset_K = 620"),
    ({"G_ref_MPa": 1.0, "ranges": {"G_ref_MPa": [1.5, 2.0]}},
     "network.ranges.G_ref_MPa: expected [low, high] around the set's value 1"),
])
def test_a_bad_network_table_is_refused_naming_the_key(table, message) -> None:
    doc = to_dict(load("table7"))
    doc["network"] = table
    with pytest.raises(ParameterError, match=re.escape(message)):
        from_dict(doc, "bad.toml")


# ------------------------------------------------------------- on the material point


def _melt_point_material(incompressible: bool = True):
    """table7_network with Johnson–Cook's bulk stiffened (nu -> 1/2): above theta_melt the
    point is then the network alone in an incompressible uniaxial extension."""
    mat = load("table7_network")
    if incompressible:
        mat = dataclasses.replace(mat, elasticity=dataclasses.replace(mat.elasticity,
                                                                      nu=0.4999995))
    return mat


def test_without_a_modulus_the_point_is_johnson_cook_bit_for_bit() -> None:
    mat = load("table7_network")
    off = dataclasses.replace(mat, network=dataclasses.replace(mat.network, G_ref_Pa=0.0))
    for T, rate, thermal in ((296.0, 1e-3, "isothermal"), (296.0, 20.0, "adiabatic"),
                             (400.0, 10.0, "isothermal")):
        a = uniaxial_curve(off, T, rate, strain_path(1.0, 400), thermal)
        b = uniaxial_curve(load("table7"), T, rate, strain_path(1.0, 400), thermal)
        assert np.array_equal(a.stress_Pa, b.stress_Pa)
        assert np.array_equal(a.temperature_K, b.temperature_K)


def _extension_stress(p, T: float, rate: float, t: np.ndarray) -> np.ndarray:
    """The upper-convected Maxwell network's axial stress in incompressible uniaxial
    extension at a constant Hencky rate from rest: G_N (B11 - B22) with
    B11 = a + (1 - a) exp((2 rate - 1/lambda) t), a = 1 / (1 - 2 Wi), and
    B22 = b + (1 - b) exp(-(rate + 1/lambda) t), b = 1 / (1 + Wi), Wi = rate lambda."""
    lam, G = relaxation_time(p, T), modulus(p, T)
    wi = rate * lam
    a, b = 1.0 / (1.0 - 2.0 * wi), 1.0 / (1.0 + wi)
    B11 = a + (1.0 - a) * np.exp((2.0 * rate - 1.0 / lam) * t)
    B22 = b + (1.0 - b) * np.exp(-(rate + 1.0 / lam) * t)
    return G * (B11 - B22)


def test_the_molten_point_follows_the_closed_form_extension_at_second_order() -> None:
    """Above theta_melt Johnson–Cook holds no deviator: the point is the network alone."""
    mat = _melt_point_material()
    p = mat.packed()
    T, rate, strain = 500.0, 100.0, 0.8
    assert 0.2 < rate * relaxation_time(p, T) < 0.5  # it relaxes as it stretches
    errors = []
    for steps in (50, 100, 200):
        c = uniaxial_curve(mat, T, rate, strain_path(strain, steps))
        exact = _extension_stress(p, T, rate, c.strain / rate)
        errors.append(np.max(np.abs(c.stress_Pa - exact)) / np.max(exact))
    order = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert errors[-1] < 2e-6  # 8e-7 measured
    assert np.all(order > 1.9), (errors, order)


def test_at_room_temperature_the_network_stress_adds_to_a_perfectly_plastic_yield() -> None:
    """At 23 °C, on a Johnson–Cook without hardening or rate term (so that the yield stress
    does not move with the plastic strain the network takes over), the curve with the
    network minus the curve without is the network's closed-form extension stress: the
    lateral condition is on the sum, and Johnson–Cook's deviator takes the rest."""
    base = _melt_point_material()
    plastic = dataclasses.replace(base, johnson_cook=dataclasses.replace(
        base.johnson_cook, B_Pa=0.0, C=0.0))
    off = dataclasses.replace(plastic, network=dataclasses.replace(plastic.network,
                                                                   G_ref_Pa=0.0))
    T, rate, strain = 296.0, 1.0, 0.5
    p = plastic.packed()
    assert relaxation_time(p, T) > 10.0  # a minute: the stretch is nearly all kept
    with_net = uniaxial_curve(plastic, T, rate, strain_path(strain, 400))
    without = uniaxial_curve(off, T, rate, strain_path(strain, 400))
    added = with_net.stress_Pa - without.stress_Pa
    yielded = without.plastic_strain > 0.05
    exact = _extension_stress(p, T, rate, with_net.strain / rate)
    assert np.max(np.abs(added - exact)[yielded]) < 1e-5 * np.max(exact)  # 1e-7 measured
