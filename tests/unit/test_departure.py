"""What has left the plate for good, on a built test-1 state with pieces moved by hand; and
that taking them out keeps the energy, mass and momentum accounts."""

import numpy as np
import pytest

from sph_impact import analysis, departure
from sph_impact.bodies import build_state
from sph_impact.case import paper_test_case
from sph_impact.kernels import SUPPORT
from sph_impact.state import remove, retire_sphere

CASE = paper_test_case(1.93, 2.0, 1.5, spacing_mm=0.5, end_us=1.0, plate_mm=6.0)
PLATE = 0
HALF_WIDTH = 3.0e-3


def _state():
    st = build_state(CASE)
    st.dt_prev = 0.0  # velocities at the step are the stored ones
    return st


def _clump(st, n_side: int = 2):
    """Indices of a small block of plate particles around the axis, at the entry face."""
    plate = np.flatnonzero(st.body == PLATE)
    x = st.x[plate]
    near = (np.abs(x[:, 0]) < 0.5 * n_side * st.dx) & (np.abs(x[:, 1]) < 0.5 * n_side * st.dx)
    near &= x[:, 2] > x[:, 2].max() - n_side * st.dx
    return plate[near]


def _departed(st):
    return departure.departed(st, PLATE, (0.0, 0.0), HALF_WIDTH)


def test_nothing_departs_from_the_state_as_built() -> None:
    st = _state()
    gone, sphere = _departed(st)
    assert not gone.any() and not sphere  # the sphere is above, coming down


@pytest.mark.parametrize(("dz_mm", "vz_m_s", "clear_of_plate", "departs"), [
    (-6.0, -800.0, True, True),  # below the exit face, flying on
    (-6.0, 800.0, True, False),  # below, coming back
    (-3.5, -800.0, False, False),  # below, within two kernel supports (2.6 mm) of the face
    (4.0, 800.0, True, True),  # above the entry face, flying off (a back spray)
    (4.0, 0.0, True, False),  # above, at rest: the plate's motion could reach it
])
def test_a_free_clump_departs_when_clear_of_the_plate_and_moving_away(
        dz_mm, vz_m_s, clear_of_plate, departs) -> None:
    st = _state()
    clump = _clump(st)
    assert clump.size == 8
    st.x[clump, 2] += dz_mm * 1e-3
    st.v[clump] = (0.0, 0.0, vz_m_s)
    clear = departure.GAP * SUPPORT * st.h
    z_plate = st.x[st.body == PLATE, 2]
    z_plate = z_plate[~np.isin(np.flatnonzero(st.body == PLATE), clump)]
    gap = (z_plate.min() - st.x[clump, 2].max()) if dz_mm < 0 else \
        (st.x[clump, 2].min() - z_plate.max())
    assert (gap > clear) == clear_of_plate
    gone, _ = _departed(st)
    assert gone[clump].all() == departs and gone.sum() == (clump.size if departs else 0)


def test_the_sphere_departs_once_beyond_the_exit_face_and_moving_on() -> None:
    st = _state()
    sp = st.sphere
    z_exit = st.x[st.body == PLATE, 2].min()
    clear = departure.GAP * SUPPORT * st.h + sp.radius + st.r_contact
    sp.center = np.array([0.0, 0.0, z_exit - clear - 1e-4])
    assert _departed(st)[1]
    sp.center = np.array([0.0, 0.0, z_exit - clear + 1e-4])  # a tenth of a mm short
    assert not _departed(st)[1]


def test_removal_keeps_the_energy_mass_and_momentum_accounts() -> None:
    st = _state()
    clump = _clump(st, 3)
    st.v[clump] = (10.0, -20.0, -900.0)
    st.e[clump] = 5e4
    before = analysis.total_energy_J(analysis.energies(st))
    mass, n = st.m.sum(), st.n
    momentum = st.m @ st.v
    gone = np.zeros(st.n, bool)
    gone[clump] = True
    remove(st, gone)
    assert st.n == n - clump.size and st.scratch["force_rebuild"]
    after = analysis.total_energy_J(analysis.energies(st))
    assert after == pytest.approx(before, rel=1e-14)
    assert st.m.sum() + st.mass_removed == pytest.approx(mass, rel=1e-14)
    np.testing.assert_allclose(st.m @ st.v + st.momentum_removed, momentum, rtol=1e-14)


def test_a_retired_sphere_keeps_its_energy_and_no_longer_limits_the_step() -> None:
    st = _state()
    before = analysis.total_energy_J(analysis.energies(st))
    assert st.omega_contact > 0
    retire_sphere(st)
    assert not st.sphere.active and st.omega_contact == 0.0  # no walls in this case
    assert analysis.total_energy_J(analysis.energies(st)) == pytest.approx(before, rel=1e-14)
