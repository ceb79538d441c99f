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


def test_vapour_is_taken_out_with_its_energy_and_only_where_the_material_vaporizes() -> None:
    vap = paper_test_case(1.93, 2.0, 1.5, spacing_mm=0.5, end_us=1.0, plate_mm=6.0,
                          material="table7_vaporization")
    for case, vaporizes in ((vap, True), (CASE, False)):
        st = build_state(case)
        st.dt_prev = 0.0
        hot = _clump(st, 2)
        st.T[hot] = 720.0  # the end of table7_vaporization's range: gas
        st.T[_clump(st, 4)[:3]] = 719.0  # still taking up enthalpy: stays
        st.e[hot] = 2.5e6
        before = analysis.total_energy_J(analysis.energies(st))
        mass, n = st.m.sum(), st.n
        out = departure.remove_departed(st, PLATE, (0.0, 0.0), HALF_WIDTH)
        assert out.vapour_particles == (hot.size if vaporizes else 0)
        assert out.particles == out.vapour_particles and st.n == n - out.particles
        assert out.vapour_mass_kg == pytest.approx(mass - st.m.sum(), rel=1e-14)
        after = analysis.total_energy_J(analysis.energies(st))
        assert after == pytest.approx(before, rel=1e-14)


def test_a_deformable_projectile_taken_out_keeps_its_velocity_and_flies_on() -> None:
    """The exit speed and the perforation of a deformable sphere read its particles taken
    out too: part of it taken out, then all of it, then 2 us later it is 2 us further on."""
    case = paper_test_case(1.93, 2.0, 1.5, spacing_mm=0.5, end_us=1.0, plate_mm=6.0,
                           rigid_projectile=False)
    st = build_state(case)
    st.dt_prev = 0.0
    k = analysis.projectile_index(case)
    sphere = np.flatnonzero(st.body == k)
    rng = np.random.default_rng(3)
    st.v[sphere] += rng.normal(0.0, 50.0, (sphere.size, 3))  # a spread, as a broken sphere
    v0 = analysis.projectile_velocity(st, case)
    x0 = analysis.projectile_position(st, case)
    mean_v = (st.m[sphere] @ st.v[sphere]) / st.m[sphere].sum()
    first = np.zeros(st.n, bool)
    first[sphere[: sphere.size // 3]] = True
    remove(st, first)
    plate_bit = np.zeros(st.n, bool)
    plate_bit[_clump(st)] = True  # then a piece of the plate (body 0): the rows stay apart
    plate_mass = float(st.m[plate_bit].sum())
    remove(st, plate_bit)
    assert st.removed_by_body[PLATE, 0] == pytest.approx(plate_mass, rel=1e-14)
    st.t += 1e-6
    st.x[st.body == k] += 1e-6 * st.v[st.body == k]  # the rest flies on too
    remove(st, st.body == k)
    assert not (st.body == k).any()
    st.t += 2e-6
    assert analysis.projectile_velocity(st, case) == pytest.approx(v0, rel=1e-12)
    np.testing.assert_allclose(analysis.projectile_position(st, case), x0 + 3e-6 * mean_v,
                               rtol=0, atol=1e-12)


def test_a_retired_sphere_keeps_its_energy_and_no_longer_limits_the_step() -> None:
    st = _state()
    before = analysis.total_energy_J(analysis.energies(st))
    assert st.omega_contact > 0
    retire_sphere(st)
    assert not st.sphere.active and st.omega_contact == 0.0  # no walls in this case
    assert analysis.total_energy_J(analysis.energies(st)) == pytest.approx(before, rel=1e-14)
