"""The SPH copper Taylor bar at D/8 (8 particles across, ~1400 particles; Johnson & Cook 1983
constants, wall friction 0.3 as sph_impact.case.TAYLOR_WALL_FRICTION).

Three kinds of check, named as what they are:
- physics that must hold whatever the accuracy: the plastic work is part of the energy the
  bar took; a faster bar shortens and spreads more; SPH at this resolution is shorter than
  the converged continuum answer of the same model (sph_impact.axisym_fe), and close to it;
- regression guards on the numbers this code produces against Johnson & Cook's experiments
  (Lf +4.2 to +5.1 %, foot -4.6 to +4.5 % at D/8): they catch a change of behaviour, they do
  not validate the model, whose own bias is +6 to +9 % on this copper (docs/validation.md,
  where the comparison with experiment is made with its command).
"""

import pytest

from sph_impact import axisym_fe, run_case, taylor_case

EXPERIMENT = {190.0: (16.21, 13.56), 130.0: (19.56, 9.91)}  # Lf, foot diameter [mm]
# Regression guards around what D/8 gives: Lf +4.2 % and +5.1 %, foot +4.5 % and -4.6 %
LENGTH_GUARD = 0.07
FOOT_GUARD = 0.065
SPACING_MM = 7.62 / 8


@pytest.fixture(scope="module")
def bars(tmp_path_factory):
    return {v: run_case(taylor_case(v, SPACING_MM), tmp_path_factory.mktemp(f"bar{v:g}"),
                        progress=False) for v in EXPERIMENT}


@pytest.mark.parametrize("velocity", sorted(EXPERIMENT))
def test_regression_guard_taylor_bar_final_length_and_foot_at_d8(bars, velocity: float) -> None:
    r = bars[velocity]
    lf, foot = EXPERIMENT[velocity]
    assert r["final_length_mm"] == pytest.approx(lf, rel=LENGTH_GUARD)
    assert r["foot_diameter_mm"] == pytest.approx(foot, rel=FOOT_GUARD)
    assert r["bar_velocity_m_s"] > -1.0  # the bar has stopped (or rebounds): deformation over
    assert abs(r["energy"]["balance_error_percent"]) < 0.5


@pytest.mark.parametrize("velocity", sorted(EXPERIMENT))
def test_taylor_bar_plastic_work_is_part_of_the_energy_it_took(bars, velocity: float) -> None:
    """The plastic work cannot exceed the work done on the bar (its kinetic energy less what
    is left and the friction heat at the wall); the rest is viscous heat and elastic energy.
    Measured 86 % and 83 % at 130 and 190 m/s; a corrected gradient in the constitutive
    update alone gives 111.5 % at 130 m/s, which this check refuses (docs/sph.md)."""
    en = bars[velocity]["energy"]
    taken = en["initial_total_J"] - en["kinetic_J"] - en["friction_heat_J"]
    assert 0.7 * taken < en["plastic_work_J"] < taken


def test_taylor_bar_shortens_and_spreads_more_when_faster(bars) -> None:
    slow, fast = bars[130.0], bars[190.0]
    # experiment: 3.35 mm shorter and 3.65 mm wider at 190 m/s; the model must get the trend
    # with at least half of each change
    assert slow["final_length_mm"] - fast["final_length_mm"] > 0.5 * (19.56 - 16.21)
    assert fast["foot_diameter_mm"] - slow["foot_diameter_mm"] > 0.5 * (13.56 - 9.91)


# SPH at D/8 below the continuum answer of the same model (sph_impact/axisym_fe.py): measured
# 1.8 % and 3.1 %; D/16 and D/24 close the gap at first order (docs/sph.md)
CONTINUUM_GAP = {130.0: 0.025, 190.0: 0.04}


@pytest.mark.parametrize("velocity", sorted(EXPERIMENT))
def test_taylor_bar_is_a_little_shorter_than_the_continuum_answer(bars, velocity: float
                                                                  ) -> None:
    """The same bar, material and wall friction by axisymmetric Lagrangian FE (4 cells across
    the radius: within 0.1 % of 24 cells): SPH's softening at this resolution is a shorter
    bar, by less than CONTINUUM_GAP."""
    fe = axisym_fe.solve(velocity, 4)  # the same wall friction as taylor_case's
    gap = 1.0 - bars[velocity]["final_length_mm"] / fe["final_length_mm"]
    assert 0.0 < gap < CONTINUUM_GAP[velocity]
