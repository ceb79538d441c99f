"""The FE tensile model — homogeneous bar against the material point, small-strain
stiffness, mesh convergence, 200 % strain on the dog-bone, adiabatic self-heating."""

from types import SimpleNamespace

import numpy as np
import pytest

from fem_tensile import SolverOptions, TensileCondition, TensileOptions, run_tensile
from fem_tensile.solver import LoadStepper
from material.elasticity import youngs_modulus


def test_small_strain_force_equals_EA_delta_over_L(table7) -> None:
    strain = 0.002  # well below yield (A / E = 7.5 %)
    opts = TensileOptions(specimen="bar", solver=SolverOptions(first_step_strain=strain))
    r = run_tensile(table7, TensileCondition(23.0, 10.0, strain, "isothermal"), opts)
    E = youngs_modulus(table7.packed(), 296.15)
    force = r.stress_eng_Pa[-1] * 4.8e-3 * 2e-3
    assert force == pytest.approx(E * 4.8e-3 * 2e-3 * strain, rel=1e-2)
    # the 1 % allows the finite-strain terms: Hencky gives E ln(1 + e) / (1 + e) ~ E e (1 - 1.5 e)
    assert force == pytest.approx(E * 9.6e-6 * np.log1p(strain) / (1 + strain), rel=1e-6)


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
