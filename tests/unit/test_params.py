"""Parameter sets: the paper's presets, TOML round trip, validation on load."""

import dataclasses
import math

import numpy as np
import pytest

from material import extensions, layout, params
from material.elasticity import moduli
from material.johnson_cook import flow_stress
from material.params import ParameterError

MPA = 1e6


def test_table7_preset_carries_the_papers_values(table7) -> None:
    jc = table7.johnson_cook
    assert (jc.A_Pa / MPA, jc.B_Pa / MPA, jc.n, jc.m, jc.C) == pytest.approx(
        (16.5237, 38.7692, 2.0875, 0.4835, 0.1367), rel=1e-15)
    assert (jc.theta_trans_K, jc.theta_melt_K, jc.eps0_per_s) == (308.0, 367.0, 0.00776)
    assert (table7.eos.s, table7.eos.gamma0, table7.eos.c0_m_per_s) == (1.8, 1.6, 703.4755)
    el, th = table7.elasticity, table7.thermal
    assert el.T_K == (296.0, 313.0, 333.0)
    assert [e / MPA for e in el.E_Pa] == pytest.approx([219.396, 146.036, 12.719], rel=1e-15)
    assert (el.nu, el.rho_kg_per_m3) == (0.4, 950.0)
    assert (th.beta, th.latent_heat_J_per_kg, th.T_solidus_K, th.T_liquidus_K) == (
        0.9, 20800.0, 296.0, 367.0)
    assert th.cp_J_per_kgK == 2300.0


def test_table3_preset_carries_the_papers_values(table3) -> None:
    jc = table3.johnson_cook
    assert (jc.A_Pa / MPA, jc.B_Pa / MPA, jc.n, jc.m, jc.C) == pytest.approx(
        (16.5237, 38.7629, 2.9348, 0.3913, 0.1367), rel=1e-15)
    assert (jc.theta_trans_K, jc.theta_melt_K, jc.eps0_per_s) == (315.0, 367.0, 0.0076)
    assert table3.eos.c0_m_per_s is None  # Table 3 has no EOS: c0 from Eq. 7
    assert table3.c0_m_per_s == pytest.approx(703.4755, rel=1e-6)


def test_toml_round_trip_is_exact(tmp_path, table7) -> None:
    mat = table7.with_extension("continuous_transition", depth=0.2)
    again = params.load(params.save(mat, tmp_path / "set.toml"))
    assert again == mat
    assert (again.packed() == mat.packed()).all()


def test_vaporization_round_trips_and_stays_out_of_sets_without_it(tmp_path, table7) -> None:
    vap = dataclasses.replace(table7, thermal=dataclasses.replace(
        table7.thermal, vaporization_enthalpy_J_per_kg=1e6))
    assert vap.thermal.vaporizes and not table7.thermal.vaporizes
    again = params.load(params.save(vap, tmp_path / "vap.toml"))
    assert again == vap and (again.packed() == vap.packed()).all()
    assert "vaporization_enthalpy_J_per_kg = 1000000.0" in params.dumps(vap)
    assert "vaporization" not in params.dumps(table7)  # the sets without it read as before
    off = np.r_[:layout.VAP_LATENT, layout.VAP_END + 1:len(vap.packed())]
    assert (vap.packed()[off] == table7.packed()[off]).all()


def test_derived_values_printed_with_the_set(table7) -> None:
    d = params.derived(table7)
    assert d["c0_m_per_s"] == pytest.approx(703.4755, rel=1e-6)
    assert d["shear_modulus_296K_MPa"] == pytest.approx(219.396 / 2.8, rel=1e-14)
    assert d["bulk_modulus_296K_MPa"] == pytest.approx(219.396 / 0.6, rel=1e-14)
    assert "[derived]" in params.dumps(table7)


def _write(tmp_path, text: str):
    base = (params.PRESET_DIR / "table7.toml").read_text()
    path = tmp_path / "bad.toml"
    path.write_text(text(base))
    return path


@pytest.mark.parametrize(("edit", "message"), [
    (lambda t: t.replace("A_MPa = 16.5237", "A_MPa = -1.0"), "johnson_cook.A_MPa: expected A > 0"),
    (lambda t: t.replace("theta_melt_K = 367.0", "theta_melt_K = 300.0"),
     "theta_melt > theta_trans"),
    (lambda t: t.replace("nu = 0.4", "nu = 0.5"), "elasticity.nu: expected nu in (0, 0.5)"),
    (lambda t: t.replace("beta = 0.9", "beta = 1.5"), "thermal.beta: expected in [0, 1]"),
    (lambda t: t.replace("A_MPa", "A_Mpa"), "johnson_cook.A_Mpa: expected one of"),
    (lambda t: t.replace("n = 2.0875\n", ""), "johnson_cook.n: missing"),
    (lambda t: t.replace("T_K = [296.0, 313.0, 333.0]", "T_K = [296.0, 290.0, 333.0]"),
     "strictly increasing"),
    (lambda t: t + "\n[extensions.yield_drop]\ndepth = 0.1\n", "extensions.yield_drop: expected"),
    (lambda t: t + "\n[extensions.continuous_transition]\ndepth = 2.0\n",
     "extensions.continuous_transition.depth: expected a number in [0.0, 0.9]"),
    (lambda t: t.replace("C = 0.1367", "C = 'x'"), "expected numbers"),
    (lambda t: t + "\n[oops\n", "not valid TOML"),
    (lambda t: t.replace("T_ref_K = 296.0", "T_ref_K = 296.0\n"
                         "vaporization_enthalpy_J_per_kg = -1.0"),
     "thermal.vaporization_enthalpy_J_per_kg: expected >= 0"),
    (lambda t: t.replace("T_ref_K = 296.0", "T_ref_K = 296.0\n"
                         "vaporization_enthalpy_J_per_kg = 1e6\nvaporization_onset_K = 350.0"),
     "thermal.vaporization_onset_K: expected >= T_liquidus_K = 367.0"),
    (lambda t: t.replace("T_ref_K = 296.0", "T_ref_K = 296.0\n"
                         "vaporization_enthalpy_J_per_kg = 1e6\nvaporization_end_K = 600.0"),
     "thermal.vaporization_end_K: expected > vaporization_onset_K = 620.0"),
])
def test_bad_parameter_files_name_file_and_key(tmp_path, edit, message) -> None:
    path = _write(tmp_path, edit)
    with pytest.raises(ParameterError) as err:
        params.load(path)
    assert message in str(err.value)
    assert str(path) in str(err.value)
    assert "\n" not in str(err.value)


def test_unknown_preset_lists_the_presets() -> None:
    with pytest.raises(ParameterError, match="table3, table7"):
        params.load("table9")


# Each extension reduces to Johnson–Cook at a zero leading coefficient and follows its own
# equation otherwise.
@pytest.mark.parametrize("name", sorted(extensions.REGISTRY))
def test_extension_off_is_johnson_cook_bit_for_bit(table7, name) -> None:
    off = table7.with_extension(name, **{extensions.REGISTRY[name].leading.name: 0.0})
    for state in ((0.3, 2.0, 300.0), (0.0, 0.001, 296.0), (1.0, 50.0, 320.0)):
        assert flow_stress(off.packed(), *state) == flow_stress(table7.packed(), *state)
    assert moduli(off.packed(), 300.0, 5.0) == moduli(table7.packed(), 300.0, 5.0)


def test_continuous_transition_follows_its_equation(table7) -> None:
    mat = table7.with_extension("continuous_transition", depth=0.3)
    for T in (296.0, 305.5, 315.0):
        ratio = flow_stress(mat.packed(), 0.2, 0.0, T)[0] / flow_stress(table7.packed(),
                                                                         0.2, 0.0, T)[0]
        assert ratio == pytest.approx(1 - 0.3 * 0.5 * (1 + math.tanh((T - 305.5) / 5.0)),
                                      rel=1e-14)


def test_nonlinear_rate_sensitivity_follows_its_equation(table7) -> None:
    mat = table7.with_extension("nonlinear_rate_sensitivity", C2=0.2, rate2_per_s=2.0)
    hard = 16.5237e6 + 38.7692e6 * 0.2**2.0875
    expected = hard * (1 + 0.1367 * math.log(10 / 0.00776) + 0.2 * math.log1p(10 / 2.0))
    assert flow_stress(mat.packed(), 0.2, 10.0, 296.0)[0] == pytest.approx(expected, rel=1e-12)


def test_rate_dependent_modulus_follows_its_equation(table7) -> None:
    mat = table7.with_extension("rate_dependent_modulus", k_E=0.04)
    K, G, _ = moduli(mat.packed(), 296.0, 1.0)
    assert G == pytest.approx(219.396e6 * (1 + 0.04 * math.log(1 / 0.00776)) / 2.8, rel=1e-13)
    assert moduli(mat.packed(), 296.0, 0.001)[1] == pytest.approx(219.396e6 / 2.8, rel=1e-14)


def test_yield_peak_follows_its_equation(table7) -> None:
    mat = table7.with_extension("yield_peak", peak=0.2, eps_soft=0.04)
    A, B, n = 16.5237e6, 38.7692e6, 2.0875
    for eps in (0.0, 0.04, 0.5):
        expected = A * (1 + 0.2 * math.exp(-eps / 0.04)) + B * eps**n
        sigma, slope, _ = flow_stress(mat.packed(), eps, 0.0, 296.0)
        assert sigma == pytest.approx(expected, rel=1e-13)
    # the slope is the derivative of that equation (central differences)
    h = 1e-7
    fd = (flow_stress(mat.packed(), 0.05 + h, 0.0, 296.0)[0]
          - flow_stress(mat.packed(), 0.05 - h, 0.0, 296.0)[0]) / (2 * h)
    assert flow_stress(mat.packed(), 0.05, 0.0, 296.0)[1] == pytest.approx(fd, rel=1e-6)


def test_temperature_dependent_hardening_follows_its_equation(table7) -> None:
    mat = table7.with_extension("temperature_dependent_hardening", k_B=0.02)
    A, B, n = 16.5237e6, 38.7692e6, 2.0875
    for T in (233.15, 296.15, 300.0):  # below theta_trans: no thermal factor
        expected = A + B * math.exp(-0.02 * (T - 296.15)) * 0.4**n
        assert flow_stress(mat.packed(), 0.4, 0.0, T)[0] == pytest.approx(expected, rel=1e-13)
    h = 1e-7
    fd = (flow_stress(mat.packed(), 0.4 + h, 0.0, 250.0)[0]
          - flow_stress(mat.packed(), 0.4 - h, 0.0, 250.0)[0]) / (2 * h)
    assert flow_stress(mat.packed(), 0.4, 0.0, 250.0)[1] == pytest.approx(fd, rel=1e-6)


def test_every_extension_documents_equation_reference_and_covariate() -> None:
    covariates = {"strain_rate", "temperature", "plastic_strain", "elastic_strain"}
    for ext in extensions.REGISTRY.values():
        assert ext.equation and ext.reference and ext.meaning
        assert ext.covariate in covariates
        assert ext.leading.default == 0.0  # off by default
