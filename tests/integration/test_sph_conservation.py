"""Conservation. The discrete equations conserve momentum pair by pair and
energy between momentum and energy equations exactly (semi-discretely); a run conserves them
to its time-discretisation error; contact exchanges momentum with the rigid sphere exactly."""

import dataclasses

import numpy as np
import pytest

from material import params
from material.network import free_energy
from sph_impact import paper_test_case, run_case
from sph_impact.bodies import build_state
from sph_impact.case import Body, ImpactCase, Numerics, resolve_material
from sph_impact.integrator import time_step
from sph_impact.state import sphere_velocity_at_step, velocity_at_step
from sph_impact.step import initialize, internal_forces, step, velocity_gradient
from sph_impact.viscosity import artificial_stress


def _blob(seed: int = 0, spacing_m: float = 1e-3, kernel: str = "cubic_spline"):
    """A small aluminium block with random velocities and stresses (tension included)."""
    al = resolve_material("al2024_t351", None, "test", "material")
    case = ImpactCase("blob", spacing_m, 1e-6, (Body("b", "box", al, size_m=(6e-3, 5e-3, 4e-3)),),
                      analysis="none", numerics=Numerics(kernel=kernel))
    st = build_state(case)
    initialize(st)
    rng = np.random.default_rng(seed)
    n = st.n
    st.v = rng.normal(scale=50.0, size=(n, 3))
    st.x += rng.normal(scale=0.05e-3, size=(n, 3))
    st.rho *= 1 + rng.normal(scale=0.02, size=n)
    s = rng.normal(scale=1e8, size=(n, 3, 3))
    s = 0.5 * (s + s.transpose(0, 2, 1))
    st.s = s - np.trace(s, axis1=1, axis2=2)[:, None, None] / 3 * np.eye(3)
    st.p = rng.normal(scale=1e8, size=n)
    sig = st.s - st.p[:, None, None] * np.eye(3)
    st.R = np.stack([artificial_stress(sig[i], st.rho[i], 0.3) for i in range(n)])
    from sph_impact import neighbours

    neighbours.update(st, force=True)
    return st


def test_internal_forces_conserve_linear_momentum() -> None:
    st = _blob()
    internal_forces(st)
    total = np.sum(st.m[:, None] * st.a, axis=0)
    scale = np.sum(np.abs(st.m[:, None] * st.a))
    # pairwise antisymmetry leaves round-off only (~1e-16 x scale); a one-sided term is O(1)
    assert np.all(np.abs(total) < 1e-12 * scale)


def test_energy_equation_is_the_partner_of_the_momentum_equation() -> None:
    """sum m_i (v_i . a_i + de_i/dt) = 0 at one configuration: the power of the internal
    forces (stress, viscosity, artificial stress) reappears exactly as internal energy."""
    st = _blob(1)
    internal_forces(st)
    velocity_gradient(st)
    sc = st.scratch
    sigma = st.s - st.p[:, None, None] * np.eye(3)
    de = (np.einsum("nij,nij->n", sigma, sc["G"]) / st.rho**2 + sc["heat"] + sc["work_as"])
    power = np.sum(st.m * np.sum(st.v * st.a, axis=1))
    gain = np.sum(st.m * de)
    scale = np.sum(np.abs(st.m * np.sum(st.v * st.a, axis=1)))
    assert np.sum(st.m * sc["heat"]) > 0  # viscosity does dissipate here
    assert abs(power + gain) < 1e-11 * scale  # round-off; a mismatched term is O(0.1)


def _dense_sweeps(st):
    """The sums of sweeps 1 and 2 (equations.py) over every ordered pair inside the support,
    from a k-d tree and numpy: the reference for the half lists' scatter."""
    from scipy.spatial import cKDTree

    from sph_impact import numerics as nm
    from sph_impact.kernels import CUBIC_SPLINE, WENDLAND_C2

    h, num = st.h, st.num
    p = cKDTree(st.x).query_pairs(2.0 * h, output_type="ndarray")
    i, j = np.concatenate([p[:, 0], p[:, 1]]), np.concatenate([p[:, 1], p[:, 0]])
    d = st.x[j] - st.x[i]
    r2 = np.sum(d * d, axis=1)
    r = np.sqrt(r2)
    q = r / h
    if st.kernel == CUBIC_SPLINE:
        sig = 1.0 / (np.pi * h**3)
        f = 0.25 * (2 - q) ** 3 - np.maximum(1 - q, 0) ** 3
        df = -0.75 * (2 - q) ** 2 + 3 * np.maximum(1 - q, 0) ** 2
    else:
        assert st.kernel == WENDLAND_C2
        sig = 21.0 / (16.0 * np.pi * h**3)
        f = (1 - q / 2) ** 4 * (2 * q + 1)
        df = -5.0 * q * (1 - q / 2) ** 3
    g = (-sig / h * df / r)[:, None] * d  # grad_i W_ij
    mg = st.m[j, None] * g
    u = st.v[j] - st.v[i]
    vdotx = np.sum(u * d, axis=1)
    mu = h * np.minimum(vdotx, 0) / (r2 + (num[nm.ETA] * h) ** 2)
    pi = ((-num[nm.ALPHA] * 0.5 * (st.cs[i] + st.cs[j]) * mu + num[nm.BETA] * mu**2)
          / (0.5 * (st.rho[i] + st.rho[j])) * 0.5 * (st.av_switch[i] + st.av_switch[j]))
    fn = (sig * f / num[nm.W_DX]) ** int(num[nm.AS_N])

    def total(values):
        out = np.zeros((st.n,) + values.shape[1:])
        np.add.at(out, i, values)
        return out

    G = total(u[:, :, None] * mg[:, None, :])
    heat = total(-0.5 * pi * np.sum(u * mg, axis=1))
    work_as = total(fn * np.einsum("pa,pab,pb->p", u, st.R[i], mg))
    mu_max = np.zeros(st.n)
    np.maximum.at(mu_max, i, -mu)
    sigma = st.s - st.p[:, None, None] * np.eye(3)
    A = sigma / st.rho[:, None, None] ** 2
    T = A[i] + A[j] + fn[:, None, None] * (st.R[i] + st.R[j]) - pi[:, None, None] * np.eye(3)
    a = total(np.einsum("pab,pb->pa", T, mg))
    return G, heat, work_as, mu_max, a


@pytest.mark.parametrize("kernel", ["cubic_spline", "wendland_c2"])
def test_sweeps_over_half_lists_equal_the_sums_over_every_pair(kernel, two_threads) -> None:
    """Each pair is evaluated once and given to both particles, slab by slab on two threads:
    the result is the plain sum over all ordered pairs, to round-off, with either kernel (the
    sweeps' vectorised pair terms call the kernel's shape)."""
    st = _blob(3, spacing_m=0.4e-3, kernel=kernel)
    assert len(st.scratch["slabs"]) - 1 >= 4  # the blob has slabs to run in parallel
    G, heat, work_as, mu_max, a = _dense_sweeps(st)
    velocity_gradient(st)
    sc = st.scratch

    def close(got, want):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.abs(want).max())

    close(sc["G"], G)
    close(sc["heat"], heat)
    close(sc["work_as"], work_as)
    close(st.mu_max, mu_max)
    assert np.abs(work_as).max() > 0 and heat.max() > 0  # the terms are really there
    internal_forces(st)
    close(st.a, a)


def test_coincident_particles_give_non_finite_rates_not_an_exception() -> None:
    """Two particles on one point (r = 0): the pair terms run under the numpy error model
    (equations._pair_terms, vectorised), so the division gives NaN in both particles' rates,
    which the run's fault checks name; the one-stage loops raised ZeroDivisionError from
    inside the compiled loop, a traceback instead of a fault message. Every other particle's
    rates stay finite."""
    from sph_impact import neighbours

    st = _blob(5, spacing_m=0.8e-3)
    st.x[1] = st.x[0]
    pair = sorted(st.pid[:2])
    neighbours.update(st, force=True)
    velocity_gradient(st)
    bad = ~np.isfinite(st.scratch["G"]).all(axis=(1, 2))
    assert sorted(st.pid[bad]) == pair


def test_velocity_gradient_of_a_linear_field_in_the_bulk() -> None:
    """L = G / rho, the plain SPH gradient: on the even lattice, away from the surfaces, a
    linear field's gradient to within the kernel's lattice quadrature error (0.7 % at
    h = 1.3 dx, test_sph_kernels); a wrong sign or mass weighting is 100 %."""
    al = resolve_material("al2024_t351", None, "test", "material")
    size = np.array([8e-3, 8e-3, 8e-3])
    case = ImpactCase("block", 0.5e-3, 1e-6, (Body("b", "box", al, size_m=tuple(size)),),
                      analysis="none")
    st = build_state(case)
    initialize(st)
    L0 = np.array([[0.3, -1.2, 0.5], [2.0, 0.1, -0.7], [0.4, 0.9, -0.2]]) * 1e4
    st.v = st.x @ L0.T + [3.0, -1.0, 2.0]
    velocity_gradient(st)
    L = st.scratch["G"] / st.rho[:, None, None]
    bulk = np.all(np.abs(st.x) < 0.5 * size - 2.0 * st.h, axis=1)
    assert bulk.sum() > 50
    np.testing.assert_allclose(L[bulk], np.broadcast_to(L0, L[bulk].shape), rtol=0,
                               atol=0.01 * np.abs(L0).max())


def _collision_case(spacing_mm: float) -> ImpactCase:
    """Two copper blocks meeting head-on at 2 x 150 m/s: plastic flow, shocks, rebound."""
    cu = resolve_material("ofhc_copper", None, "test", "material")
    a = Body("a", "box", cu, center_m=(0, 0, 2.0e-3), size_m=(4e-3, 4e-3, 4e-3),
             velocity_m_s=(0, 0, -150.0), temperature_K=295.0)
    b = Body("b", "box", cu, center_m=(0, 0, -2.0e-3), size_m=(4e-3, 4e-3, 4e-3),
             velocity_m_s=(0, 0, 150.0), temperature_K=295.0)
    return ImpactCase("collision", spacing_mm * 1e-3, 3e-6, (a, b), analysis="none")


def test_collision_conserves_momentum_and_energy(tmp_path) -> None:
    result = run_case(_collision_case(0.5), tmp_path, progress=False)
    en = result["energy"]
    assert en["plastic_work_J"] > 0.02 * en["initial_total_J"]  # the test is not elastic
    # measured 0.08 % (0.06 % at half the time step); a viscous force lagging by half a step
    # gave 0.9 %, a missing heat term is several %
    assert abs(en["balance_error_percent"]) < 0.3
    from sph_impact.run import load_checkpoint

    st, _ = load_checkpoint(tmp_path / "checkpoint.npz")
    p = np.sum(st.m[:, None] * velocity_at_step(st), axis=0)
    p_scale = np.sum(st.m) * 150.0
    assert np.all(np.abs(p) < 1e-10 * p_scale)  # symmetric start: zero momentum stays zero


def test_rigid_sphere_contact_exchanges_momentum_exactly(tmp_path) -> None:
    """Before the waves reach the clamp, what the sphere loses along the shot the plate gains;
    after, the clamp's reaction closes the balance. Both to round-off."""
    case = paper_test_case(1.93, 2.0, 1.5, spacing_mm=0.4, end_us=1.0, plate_mm=6.0)
    st = build_state(case)
    initialize(st)
    m_s, v_s0 = st.sphere.mass, st.sphere.velocity.copy()
    p_plate0 = np.sum(st.m[:, None] * st.v, axis=0)
    while st.t < case.end_time_s:
        step(st, time_step(st, st.omega_contact))
    # half-step velocities of both sides: the kicks that changed them used the same forces
    dp_sphere = m_s * (st.sphere.velocity - v_s0)
    dp_plate = np.sum(st.m[:, None] * st.v, axis=0) - p_plate0
    assert dp_sphere[2] > 0.01 * m_s * 1930  # the sphere was really braked
    assert abs(st.impulse_held[2]) > 1e-3 * abs(dp_sphere[2])  # and the clamp took some
    # plate + sphere + clamp reaction = 0 along the constrained axis
    assert abs(dp_plate[2] + dp_sphere[2] - st.impulse_held[2]) < 1e-9 * abs(dp_sphere[2])
    assert np.allclose(st.impulse_contact, dp_sphere, rtol=1e-9, atol=1e-15)
    assert sphere_velocity_at_step(st)[2] < 0  # still moving on


def test_table7_is_loadable_with_pe_hugoniot() -> None:
    pe = resolve_material("table7_pe_hugoniot", None, "test", "material")
    t7 = params.load("table7")
    assert pe.c0_m_per_s == 2901.0 and pe.eos.s == 1.481 and pe.eos.gamma0 == 1.644
    assert dataclasses.replace(pe, eos=t7.eos, name=t7.name) == t7


def test_table7_is_loadable_with_vaporization() -> None:
    vap = resolve_material("table7_vaporization", None, "test", "material")
    t7 = params.load("table7")
    assert vap.thermal.vaporization_enthalpy_J_per_kg == 1e6
    assert (vap.thermal.vaporization_onset_K, vap.thermal.vaporization_end_K) == (620.0, 720.0)
    assert dataclasses.replace(vap, thermal=t7.thermal, name=t7.name) == t7


def test_the_extended_model_is_loadable_with_vaporization() -> None:
    """table7_network_vaporization is table7_network with table7_vaporization's thermal
    values, nothing else."""
    both = resolve_material("table7_network_vaporization", None, "test", "material")
    net = params.load("table7_network")
    vap = resolve_material("table7_vaporization", None, "test", "material")
    assert both.thermal == vap.thermal and both.thermal.vaporizes
    assert dataclasses.replace(both, thermal=net.thermal, name=net.name) == net


def test_the_extended_model_is_loadable_with_pe_hugoniot() -> None:
    """table7_network_pe_hugoniot is table7_network with table7_pe_hugoniot's EOS, nothing
    else."""
    both = resolve_material("table7_network_pe_hugoniot", None, "test", "material")
    net = params.load("table7_network")
    pe = resolve_material("table7_pe_hugoniot", None, "test", "material")
    assert both.eos == pe.eos and both.c0_m_per_s == 2901.0 and both.network == net.network
    assert dataclasses.replace(both, eos=net.eos, name=net.name) == net


def test_a_vaporizing_plate_loses_its_gas_and_keeps_the_energy_balance(tmp_path) -> None:
    """Test 4 (3.9 km/s) at 0.5 mm to 1.2 us: the shocked plate under the sphere passes
    720 K within the first microsecond. With table7_vaporization that gas is taken out at the
    first check, booked, and the balance closes as well as Table 7's run of the same."""
    out = {}
    for material in ("table7", "table7_vaporization"):
        case = paper_test_case(3.9, 2.0, 1.5, spacing_mm=0.5, end_us=1.2, plate_mm=6.0,
                               material=material)
        out[material] = run_case(case, tmp_path / material, progress=False)
    t7, vap = out["table7"], out["table7_vaporization"]
    assert t7["plate_mass_vaporized_mg"] == 0.0
    particle_mg = 950.0 * 0.5e-3 ** 3 * 1e6
    n_vapour = vap["plate_mass_vaporized_mg"] / particle_mg
    assert n_vapour == pytest.approx(round(n_vapour), abs=1e-9) and n_vapour >= 4
    assert vap["removed_particles"] >= round(n_vapour)
    assert vap["plate_mass_lost_mg"] >= vap["plate_mass_vaporized_mg"]
    assert vap["energy"]["removed_J"] > 0.0 == t7["energy"]["removed_J"]
    # the gas carries 28 % of the energy (10.7 of 37.4 J): unbooked, it would move the
    # balance by that much; booked, the two runs' balances (-1.02, -1.08 %) differ by 0.05 %
    err, err_t7 = (r["energy"]["balance_error_percent"] for r in (vap, t7))
    assert abs(err - err_t7) < 0.25, (err, err_t7)


def _sheared_melt(material: str) -> tuple[float, float, float, float]:
    """A free 4 mm block of ``material`` at 450 K sheared at 5000 1/s for 30 us at 0.5 mm:
    (kinetic energy at the start, at the end, the network's stored energy at the end, the
    change of kinetic plus internal energy) [J]."""
    mat = resolve_material(material, None, "test", "material")
    case = ImpactCase("shear", 0.5e-3, 30e-6, (Body("b", "box", mat, size_m=(4e-3, 4e-3, 4e-3),
                                                     temperature_K=450.0),), analysis="none")
    st = build_state(case)
    st.v[:, 0] = 5000.0 * st.x[:, 1]
    initialize(st)

    def energy() -> tuple[float, float]:
        v = velocity_at_step(st) if st.step else st.v
        kinetic = 0.5 * float(np.sum(st.m * np.sum(v * v, axis=1)))
        return kinetic, kinetic + float(st.m @ st.e)

    kinetic0, total0 = energy()
    while st.t < case.end_time_s:
        step(st, time_step(st, st.omega_contact))
    kinetic1, total1 = energy()
    p = mat.packed()
    stored = sum(m / r * free_energy(p, b, T) for m, r, b, T in zip(st.m, st.rho, st.B, st.T,
                                                                      strict=True))
    return kinetic0, kinetic1, stored, total1 - total0


def test_a_sheared_melt_with_a_network_stores_its_energy_and_conserves_the_total() -> None:
    """Above theta_melt Johnson–Cook carries nothing: without the network a sheared block
    keeps its kinetic energy; with it (table7_network) the network brakes the shear and
    stores about 30 % of it, and kinetic plus internal energy (the network's work booked in
    e) are conserved as well as without it."""
    k0, k1, stored, drift = _sheared_melt("table7_network")
    k0_jc, k1_jc, stored_jc, drift_jc = _sheared_melt("table7")
    assert stored_jc == 0.0 and k1_jc > 0.95 * k0_jc
    assert stored > 0.2 * k0 and k1 < 0.8 * k0  # the network acts
    # the scheme's drift, -0.17 % of the kinetic energy at 0.5 mm (-0.05 % at 0.25 mm) with
    # and without the network; the network changes it by 0.008 %, where a missing term in
    # its energy would change it by its 30 % share
    assert abs(drift) < 2.5e-3 * k0
    assert abs(drift / k0 - drift_jc / k0_jc) < 2e-4
