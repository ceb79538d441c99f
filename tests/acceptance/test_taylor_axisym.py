"""The axisymmetric Lagrangian FE reference for the Taylor bar (sph_impact/axisym_fe.py, run by
bench/taylor_axisym.py): the independent continuum answer the SPH bar's length is compared
with (docs/validation.md).

Closed forms first (the impact face in uniaxial strain), then the bookkeeping that makes its
numbers trustworthy (energy and axial momentum balances, mesh convergence).
"""

from pathlib import Path

import pytest

from sph_impact import axisym_fe as axisym
from sph_impact.taylor_tests import PUBLISHED_TAYLOR_TESTS, read_taylor_tests, run_test

ROOT = Path(__file__).resolve().parents[2]
DATA = PUBLISHED_TAYLOR_TESTS

# sph_impact/materials/ofhc_copper.toml; the bulk modulus is the Hugoniot's rho c0^2 (the
# pressure comes from the Mie–Grüneisen EOS), not E / (3 (1 - 2 nu))
RHO, E, NU, C0 = 8920.0, 124e9, 0.34, 3940.0


@pytest.fixture(scope="module")
def bars():
    return {c: axisym.solve(130.0, c, friction=0.0) for c in (4, 8)}  # frictionless


def test_taylor_reference_balances_energy_and_axial_momentum(bars) -> None:
    for r in bars.values():
        # kinetic + internal + what the wall constraint took against the initial kinetic
        # energy: measured -0.01 % and -0.00 %
        assert abs(r["energy_balance_error_pct"]) < 0.1
        # the wall is the only external force along the axis
        mass = r["kinetic0_J"] * 2.0 / 130.0 ** 2
        change = mass * (r["residual_velocity_m_s"] + 130.0)
        assert r["wall_impulse_N_s"] == pytest.approx(change, rel=1e-9)
        assert r["residual_velocity_m_s"] > 0.0  # the bar has left the wall: deformation over


def test_taylor_reference_length_is_mesh_converged(bars) -> None:
    """4 and 8 cells across the radius: Lf 20.662 / 20.673 mm, foot 11.14 / 11.24 mm at
    130 m/s (16 and 24 cells in docs/validation.md)."""
    coarse, fine = bars[4], bars[8]
    assert coarse["final_length_mm"] == pytest.approx(fine["final_length_mm"], rel=0.002)
    assert coarse["foot_diameter_mm"] == pytest.approx(fine["foot_diameter_mm"], rel=0.015)


def test_regression_guard_the_model_against_two_published_coppers() -> None:
    """A regression guard, not a validation: the model's own differences from two published
    OFHC copper tests (sph_impact/data/taylor_ofhc_copper.csv) as this code computes
    them, +6.1 % on Johnson & Cook's bar at 130 m/s and -0.9 % on Wilkins & Guinan's 23.47 mm
    bar at 153 m/s, pinned to 0.1 point so that a change of the solver or the kernels shows.
    The comparison with experiment is docs/validation.md's (bench/taylor_datasets.py runs all
    47 tests)."""
    tests = {(t["source"], t["velocity_m_s"]): t for t in read_taylor_tests(DATA)}
    jc = run_test(tests["johnson_cook_1983", 130.0], 4, axisym.TAYLOR_WALL_FRICTION)
    wg = run_test(tests["wilkins_guinan_1973", 153.0], 4, axisym.TAYLOR_WALL_FRICTION)
    assert jc["difference_pct"] == pytest.approx(6.10, abs=0.1)
    assert wg["difference_pct"] == pytest.approx(-0.94, abs=0.1)
