"""The FE tensile model — homogeneous bar against the material point, small-strain
stiffness, mesh convergence, 200 % strain on the dog-bone, adiabatic self-heating, the
dog-bone's symmetric part against the whole half-width mesh."""

from types import SimpleNamespace

import numpy as np
import pytest
from skfem import MeshHex

from fem_tensile import SolverOptions, TensileCondition, TensileOptions, run_tensile, warmup
from fem_tensile.discretization import discretize
from fem_tensile.solver import LoadStepper
from fem_tensile.specimen import dogbone, mirror_to_whole
from material import params
from material.elasticity import youngs_modulus
from material.point import uniaxial_curve
from meshes.dogbone import LEVELS

BAR = TensileOptions(specimen="bar")
L_BAR = 22e-3


def _point_on_fe_steps(mat, result, speed_mm_per_min, thermal):
    """The material-point curve on the FE's own strain-time points: the homogeneous bar's
    true strain rate v / L(t) decays at constant crosshead speed."""
    strain = result.strain_true
    time = L_BAR * (np.exp(strain) - 1) / (speed_mm_per_min * 1e-3 / 60)
    return uniaxial_curve(mat, 296.15, 1.0, strain, thermal, time_s=time)


@pytest.mark.parametrize(("thermal", "speed", "rtol", "extension"), [
    # Isothermal: same law, same increments -> only solver tolerances remain.
    ("isothermal", 10.0, 1e-6, None),
    # Adiabatic: the FE lags T by one step (the point driver iterates it), ~0.1 %.
    ("adiabatic", 500 * 60.0, 5e-3, None),
    # A model extension switched on reaches the FE element through the shared kernel: the
    # same agreement as Johnson–Cook alone, with a rate-dependent modulus (500 mm/min is
    # 50x eps0, so the term acts: E x 1.2) and with a transition softening at 23 °C.
    ("isothermal", 500.0, 1e-6, "rate_dependent_modulus:k_E=0.05"),
    ("isothermal", 10.0, 1e-6, "continuous_transition:depth=0.3,T_mid_K=300,width_K=5"),
])
def test_prismatic_bar_reproduces_material_point_curve(table7, thermal, speed, rtol,
                                                       extension) -> None:
    mat = table7 if extension is None else params.load("table7", [extension])
    r = run_tensile(mat, TensileCondition(23.0, speed, np.e - 1.0, thermal), BAR)
    assert r.completed, r.message
    assert r.strain_true[-1] == pytest.approx(1.0, rel=1e-9)  # homogeneous: ln(L/L0)
    ref = _point_on_fe_steps(mat, r, speed, thermal)
    if extension is not None:  # the extension changes the curve, so agreement means it ran
        plain = _point_on_fe_steps(table7, r, speed, thermal)
        assert np.max(np.abs(ref.stress_Pa[1:] / plain.stress_Pa[1:] - 1)) > 100 * rtol
    np.testing.assert_allclose(r.stress_true_Pa[1:], ref.stress_Pa[1:], rtol=rtol)
    if thermal == "adiabatic":
        assert r.temperature_K[-1] - 296.15 > 10.0  # the effect is there: > 10 K of heating
        np.testing.assert_allclose(r.temperature_K, ref.temperature_K, atol=0.05)


# The transient network in the FE element and in the point: at 23 °C, 500 mm/min it keeps
# its stretch over the test (lambda ~ 65 s against 2.6 s); at 60 °C, 10 mm/min it relaxes
# (lambda ~ 4 s against 100 s). Same law, same increments. The 60 °C pull stops at 0.8:
# from about 0.9 its hardening falls below the stress (Considère), and the bar may neck.
@pytest.mark.parametrize(("temperature_C", "speed", "strain"), [(23.0, 500.0, 1.0),
                                                                (60.0, 10.0, 0.8)])
def test_prismatic_bar_with_the_network_reproduces_the_material_point(
        table7, temperature_C, speed, strain) -> None:
    mat = params.load("table7_network")
    r = run_tensile(mat, TensileCondition(temperature_C, speed, np.exp(strain) - 1.0,
                                          "isothermal"), BAR)
    assert r.completed, r.message
    assert r.strain_true[-1] == pytest.approx(strain, rel=1e-9)  # homogeneous
    strain = r.strain_true
    time = L_BAR * (np.exp(strain) - 1) / (speed * 1e-3 / 60)
    T = temperature_C + 273.15
    ref = uniaxial_curve(mat, T, 1.0, strain, "isothermal", time_s=time)
    plain = uniaxial_curve(table7, T, 1.0, strain, "isothermal", time_s=time)
    # the network moves the curve by far more than the agreement asked (0.7 % at 60 °C)
    assert np.max(np.abs(ref.stress_Pa[1:] - plain.stress_Pa[1:])) > 1e-3 * np.max(
        plain.stress_Pa)
    np.testing.assert_allclose(r.stress_true_Pa[1:], ref.stress_Pa[1:], rtol=1e-6)


def test_prismatic_bar_with_small_steps_converges_to_the_fine_point_curve(table7) -> None:
    # Independent of the step: FE with 0.25 % steps against a 4000-step point curve.
    opts = TensileOptions(specimen="bar", solver=SolverOptions(first_step_strain=0.0025,
                                                               max_step_strain=0.0025))
    r = run_tensile(table7, TensileCondition(23.0, 500 * 60.0, 1.0, "adiabatic"), opts)
    eps = np.linspace(0, np.log(2.0), 4001)
    time = L_BAR * (np.exp(eps) - 1) / (500e-3)
    ref = uniaxial_curve(table7, 296.15, 1.0, eps, "adiabatic", time_s=time)
    stress = np.interp(r.strain_true[1:], ref.strain, ref.stress_Pa)
    np.testing.assert_allclose(r.stress_true_Pa[1:], stress, rtol=5e-3)


def test_small_strain_force_equals_EA_delta_over_L(table7) -> None:
    strain = 0.002  # well below yield (A / E = 7.5 %)
    opts = TensileOptions(specimen="bar", solver=SolverOptions(first_step_strain=strain))
    r = run_tensile(table7, TensileCondition(23.0, 10.0, strain, "isothermal"), opts)
    E = youngs_modulus(table7.packed(), 296.15)
    force = r.stress_eng_Pa[-1] * 4.8e-3 * 2e-3
    assert force == pytest.approx(E * 4.8e-3 * 2e-3 * strain, rel=1e-2)
    # the 1 % allows the finite-strain terms: Hencky gives E ln(1 + e) / (1 + e) ~ E e (1 - 1.5 e)
    assert force == pytest.approx(E * 9.6e-6 * np.log1p(strain) / (1 + strain), rel=1e-6)


def _observed_order(h: tuple[float, float, float], f: tuple[float, float, float]) -> float:
    """Observed order of convergence from three meshes, h and f from coarse to fine, for
    refinement ratios that differ (Celik et al. 2008, J. Fluids Eng. 130:078001, Eqs. 3-5):
    p = |ln|e32 / e21| + ln((r21^p - s) / (r32^p - s))| / ln r21 by fixed point."""
    (h3, h2, h1), (f3, f2, f1) = h, f
    r21, r32 = h2 / h1, h3 / h2
    e21, e32 = f2 - f1, f3 - f2
    s = np.sign(e32 / e21)
    p = 1.0
    for _ in range(200):
        p = abs(np.log(abs(e32 / e21)) + np.log((r21**p - s) / (r32**p - s))) / np.log(r21)
    return p


def test_dogbone_elastic_stiffness_converges_at_second_order(table7) -> None:
    # The force at a small elastic strain is twice the strain energy over the displacement, so
    # its error is the energy error: O(h^2) for trilinear hexahedra (and for the straight-sided
    # cut of the fillet arcs). The committed meshes do not refine every direction by one ratio
    # (width 6, 10, 14; gauge 52, 80, 110; layers 2, 3, 4), so h is (volume / elements)^(1/3)
    # and the band is 2 +- 0.4: apart from order 1 (a locking or a wrong element) and 3.
    # Measured 1.84; the default mesh is 3e-4 stiffer than the fine one.
    strain = 0.002
    opts = lambda mesh: TensileOptions(  # noqa: E731
        mesh=mesh, solver=SolverOptions(first_step_strain=strain))
    meshes = ("coarse", "default", "fine")
    runs = [run_tensile(table7, TensileCondition(23.0, 10.0, strain, "isothermal"), opts(m))
            for m in meshes]
    assert all(r.completed for r in runs)
    stress = tuple(float(r.stress_eng_Pa[-1]) for r in runs)
    h = tuple(LEVELS[m].n_hex() ** (-1.0 / 3.0) for m in meshes)
    assert stress[0] > stress[1] > stress[2]  # monotone: the stiffness falls as h falls
    assert 1.6 < _observed_order(h, stress) < 2.4


def test_a_run_out_of_steps_stops_and_keeps_the_steps_it_made(table7) -> None:
    opts = TensileOptions(specimen="bar", solver=SolverOptions(max_steps=3))
    r = run_tensile(table7, TensileCondition(23.0, 10.0, 0.5, "isothermal"), opts)
    assert not r.completed
    assert "3 steps tried (max_steps)" in r.message
    assert r.strain_eng.size == 4 and r.strain_eng[-1] > 0.0  # the origin and three steps
    assert f"engineering strain {r.strain_eng[-1]:.4f}" in r.message


def test_a_step_rejected_at_the_yield_corner_is_cut_to_the_largest_calm_probe() -> None:
    # Bisection on predictor probes: with a predictor yielding too many points above 0.3 of
    # the rejected step, four probes (0.5, 0.25, 0.375, 0.3125) choose 0.25; none calm: a
    # half of the smallest probe.
    probes = []

    def stepper_with(calm_below: float) -> LoadStepper:
        st = LoadStepper(None, None, None, 1.0, "isothermal", SolverOptions(corner_probes=4))
        st._evaluate = lambda u, *args: probes.append(u) or u
        st._new_yield = lambda ev, state: 0.0 if ev <= calm_below else 1.0
        return st

    state = SimpleNamespace(T=None)
    assert stepper_with(0.3)._calm_step(lambda s: s, state, 1.0, None) == 0.25
    assert probes == [0.5, 0.25, 0.375, 0.3125]
    assert stepper_with(0.01)._calm_step(lambda s: s, state, 1.0, None) == 0.5 * 0.0625


def test_the_symmetric_part_gives_the_elastic_curve_of_the_whole_half_width_mesh(
        table7) -> None:
    """The cheap sibling of the acceptance check (tests/acceptance/test_fem_tensile.py): the
    coarse dog-bone's quarter, x >= 0, z <= t/2, against the whole half-width mesh on the
    same five elastic load steps of 0.004 at 500 mm/s: a plane left free or a wrong force
    factor shows here; the share of the crosshead speed shows only where the rate acts, in
    flow, which the acceptance check reaches. Asserted 2e-6, twice Newton's tolerance (the
    residual converged to 1e-6 of the reaction force). The default mesh, which has no
    mid-thickness plane, is solved whole (fem_tensile/specimen.py)."""
    condition = TensileCondition(23.0, 30000.0, 0.02, "adiabatic")
    steps = SolverOptions(first_step_strain=0.004, max_step_strain=0.004, grow=1.0)
    half = run_tensile(table7, condition, TensileOptions(mesh="coarse",
                                                         specimen="half_dogbone", solver=steps))
    part = run_tensile(table7, condition, TensileOptions(mesh="coarse", solver=steps))
    assert half.completed and part.completed, (half.message, part.message)
    elements = {(mesh, cut): dogbone(mesh, symmetric_part=cut).mesh.t.shape[1]
                for mesh in ("coarse", "default") for cut in (True, False)}
    assert elements["coarse", True] * 4 == elements["coarse", False]
    assert elements["default", True] == elements["default", False]
    np.testing.assert_array_equal(part.strain_eng, half.strain_eng)
    for name in ("stress_eng_Pa", "stress_true_Pa"):
        np.testing.assert_allclose(getattr(part, name), getattr(half, name), rtol=2e-6,
                                   err_msg=name)


def test_the_fields_mirror_the_part_onto_the_whole_specimen() -> None:
    """Every symmetry plane reflected: twice the half-width mesh's volume, every element of
    the sense of the one it mirrors, nodes on a plane shared, and a vector field odd about
    the planes (the position from the centre) reflected onto itself."""
    part, half = dogbone("coarse"), dogbone("coarse", symmetric_part=False)
    centre = np.array([0.0, 0.0, 1e-3])  # on the planes x = 0, y = 0, z = t/2
    points, cells, nodes, elems = mirror_to_whole(
        part, part.mesh.p.T, {"from_centre_m": part.mesh.p.T - centre},
        {"element": np.arange(part.mesh.t.shape[1])})
    whole = MeshHex(np.ascontiguousarray(points.T), np.ascontiguousarray(cells.T))
    assert len(points) == 2 * half.mesh.p.shape[1] - np.count_nonzero(half.mesh.p[1] == 0.0)
    volume = discretize(whole).w.sum()
    assert volume == pytest.approx(2.0 * discretize(half.mesh).w.sum(), rel=1e-12)
    sense = np.sign(whole.mapping().detDF(np.full((3, 1), 0.5)).ravel())
    assert np.all(sense == sense[0])
    np.testing.assert_array_equal(nodes["from_centre_m"], points - centre)
    assert np.array_equal(elems["element"], np.tile(np.arange(part.mesh.t.shape[1]), 8))


def test_the_warmup_runs_the_fe_model_and_the_material_point() -> None:
    """What ``make test`` runs before the tests (fem_tensile/warmup.py): here on the kernels
    already compiled, so it checks that the warm-up runs; that it fills an empty cache is
    what a fresh clone's make test shows (docs/testing.md)."""
    assert warmup.compile_kernels() > 0.0
