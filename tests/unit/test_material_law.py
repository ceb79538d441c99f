"""The material law against closed forms (paper Eqs. 1, 2, 5, 6, 7)."""

import dataclasses
import math

import numpy as np
import pytest

from material import eos, layout, thermal
from material.elasticity import MODULUS_SLOTS, moduli, youngs_modulus
from material.johnson_cook import flow_stress
from material.params import Material

MPA = 1e6


def test_c0_from_eq7_matches_table7(table7: Material) -> None:
    # Table 7 lists 703.4755 m/s; Eq. 7 with E(296 K) = 219.396 MPa, nu = 0.4, rho = 950.
    assert table7.c0_eq7_m_per_s == pytest.approx(703.4755, rel=1e-6)


def test_youngs_modulus_is_table2_interpolated_and_clamped(table7: Material) -> None:
    p = table7.packed()
    assert youngs_modulus(p, 250.0) == 219.396 * MPA
    assert youngs_modulus(p, 313.0) == pytest.approx(146.036 * MPA, rel=1e-15)
    assert youngs_modulus(p, 323.0) == pytest.approx(0.5 * (146.036 + 12.719) * MPA, rel=1e-14)
    assert youngs_modulus(p, 400.0) == 12.719 * MPA


# Hand-computed Table 7 flow stresses (A=16.5237, B=38.7692, n=2.0875, C=0.1367, m=0.4835,
# theta_trans=308, theta_melt=367, eps0=0.00776); each line writes Eq. 1 out in numbers.
HARD_05 = 16.5237 + 38.7692 * 0.5**2.0875
JC_CASES = [
    # eps_p, rate, T, expected [MPa]
    (0.5, 0.001, 296.0, HARD_05),  # below theta_trans, below eps0: rate term 1
    (0.5, 1.0, 296.0, HARD_05 * (1 + 0.1367 * math.log(1.0 / 0.00776))),  # above eps0
    (0.5, 0.001, 330.0, HARD_05 * (1 - ((330 - 308) / (367 - 308)) ** 0.4835)),  # inside
    (0.5, 1.0, 370.0, 0.0),  # above theta_melt: no strength
    (0.0, 0.00776, 308.0, 16.5237),  # at both thresholds exactly
]


@pytest.mark.parametrize(("eps_p", "rate", "T", "expected"), JC_CASES)
def test_johnson_cook_at_hand_computed_points(table7, eps_p, rate, T, expected) -> None:
    sigma, _, _ = flow_stress(table7.packed(), eps_p, rate, T)
    assert sigma / MPA == pytest.approx(expected, rel=1e-12, abs=1e-12)


def test_johnson_cook_derivatives_match_finite_differences(table7: Material) -> None:
    p = table7.packed()
    _, d_eps, d_rate = flow_stress(p, 0.4, 0.5, 320.0)
    h = 1e-6
    fd_eps = (flow_stress(p, 0.4 + h, 0.5, 320.0)[0] - flow_stress(p, 0.4 - h, 0.5, 320.0)[0])
    fd_rate = (flow_stress(p, 0.4, 0.5 + h, 320.0)[0] - flow_stress(p, 0.4, 0.5 - h, 320.0)[0])
    assert d_eps == pytest.approx(fd_eps / (2 * h), rel=1e-7)
    assert d_rate == pytest.approx(fd_rate / (2 * h), rel=1e-7)


def test_moduli_from_e_and_nu(table7: Material) -> None:
    K, G, dln = moduli(table7.packed(), 296.0, 1.0)
    assert K == pytest.approx(219.396 * MPA / (3 * 0.2), rel=1e-14)
    assert G == pytest.approx(219.396 * MPA / 2.8, rel=1e-14)
    assert dln == 0.0  # no rate-dependent modulus in Table 7


def test_mie_gruneisen_zero_pressure_at_reference_state(table7: Material) -> None:
    p = table7.packed()
    pres, c2 = eos.pressure(p, 950.0, 0.0)
    assert pres == 0.0
    assert math.sqrt(c2) == pytest.approx(table7.c0_m_per_s, rel=1e-12)


@pytest.mark.parametrize("up", [50.0, 300.0, 1000.0])
def test_mie_gruneisen_on_hugoniot_gives_rho0_us_up(table7: Material, up: float) -> None:
    # Rankine–Hugoniot: the state behind a shock of particle speed up has p = rho0 Us Up.
    p = table7.packed()
    c0, s = table7.c0_m_per_s, table7.eos.s
    rho, e, p_h = eos.hugoniot_state(950.0, c0, s, up)
    assert p_h == pytest.approx(950.0 * (c0 + s * up) * up, rel=1e-14)
    assert eos.pressure(p, rho, e)[0] == pytest.approx(p_h, rel=1e-12)


def test_mie_gruneisen_tension_branch_is_linear(table7: Material) -> None:
    p = table7.packed()
    rho = 950.0 / 1.01  # eta = 1 - 1.01 = -0.01
    expected = 950.0 * table7.c0_m_per_s**2 * (-0.01)
    assert eos.pressure(p, rho, 0.0)[0] == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("rho, dv", [(1100.0, -2e-5), (900.0, 3e-5)])
def test_midpoint_energy_solves_the_midpoint_rule_exactly(table7: Material, rho, dv) -> None:
    """e1 = e_known - (p0 + p(rho1, e1)) / 2 dv, in compression and in expansion."""
    p = table7.packed()
    e_known, p0 = 4.0e4, 2.0e7
    e1 = eos.midpoint_energy(p, rho, e_known, p0, 3.0e4, dv)
    p1 = eos.pressure(p, rho, e1)[0]
    assert e1 == pytest.approx(e_known - 0.5 * (p0 + p1) * dv, rel=1e-13)


def test_energy_temperature_inverse_and_latent_heat(table7: Material) -> None:
    p = table7.packed()
    for T in (250.0, 296.0, 310.0, 366.9, 367.0, 500.0):
        e = thermal.energy_from_temperature(p, T)
        assert thermal.temperature_from_energy(p, e) == pytest.approx(T, rel=1e-14)
    # Table 5: crossing solidus to liquidus costs cp dT plus the whole latent heat.
    de = thermal.energy_from_temperature(p, 367.0) - thermal.energy_from_temperature(p, 296.0)
    assert de == pytest.approx(2300.0 * 71.0 + 20800.0, rel=1e-14)
    assert thermal.melt_fraction(p, 331.5) == pytest.approx(0.5)


def _vaporizing(mat: Material, enthalpy_J_per_kg: float = 1e6) -> np.ndarray:
    return dataclasses.replace(mat, thermal=dataclasses.replace(
        mat.thermal, vaporization_enthalpy_J_per_kg=enthalpy_J_per_kg)).packed()


def test_vaporization_takes_up_its_enthalpy_over_its_range(table7: Material) -> None:
    p, p0 = _vaporizing(table7), table7.packed()
    # below the range the energy and its inverse are the melting model's, bit for bit
    for T in (250.0, 296.0, 331.5, 367.0, 500.0, 620.0):
        e = thermal.energy_from_temperature(p, T)
        assert e == thermal.energy_from_temperature(p0, T)
        assert thermal.temperature_from_energy(p, e) == thermal.temperature_from_energy(p0, e)
    # across it: cp dT plus the whole enthalpy, uniformly; past it cp alone; exact inverse
    de = thermal.energy_from_temperature(p, 720.0) - thermal.energy_from_temperature(p, 620.0)
    assert de == pytest.approx(2300.0 * 100.0 + 1e6, rel=1e-14)
    half = thermal.energy_from_temperature(p, 670.0) - thermal.energy_from_temperature(p, 620.0)
    assert half == pytest.approx(0.5 * de, rel=1e-14)
    assert thermal.vapour_fraction(p, 670.0) == 0.5 and thermal.vapour_fraction(p0, 800.0) == 0
    past = thermal.energy_from_temperature(p, 900.0) - thermal.energy_from_temperature(p, 720.0)
    assert past == pytest.approx(2300.0 * 180.0, rel=1e-14)
    for T in (620.0, 621.0, 670.0, 719.9, 720.0, 900.0):
        e = thermal.energy_from_temperature(p, T)
        assert thermal.temperature_from_energy(p, e) == pytest.approx(T, rel=1e-14)


def test_packed_layout_carries_the_dataclass_values(table7: Material) -> None:
    p = table7.packed()
    assert p[layout.A] == 16.5237 * MPA
    assert p[layout.THETA_TRANS] == 308.0
    assert p[layout.EOS_C0] == 703.4755
    assert p[layout.N_E_POINTS] == 3
    assert np.all(np.isfinite(p))


def test_moduli_read_only_their_slots(table7: Material) -> None:
    """elasticity.MODULUS_SLOTS: the material point's sensitivities skip ``moduli`` along a
    direction that moves none of them, so a slot it reads must be listed."""
    p = table7.with_extension("rate_dependent_modulus", k_E=0.03).packed()
    for r in set(range(p.size)) - set(MODULUS_SLOTS):
        moved = p.copy()
        moved[r] = p[r] * 1.01 + 0.5
        for T, rate in ((296.15, 1.0), (330.0, 0.001)):
            assert moduli(moved, T, rate) == moduli(p, T, rate), r
