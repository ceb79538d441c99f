"""The finite-strain point update and the F-bar Hex8 element, against derivatives
and exact solutions."""

import dataclasses

import numba
import numpy as np
import pytest
from skfem import MeshHex

from fem_tensile.discretization import discretize
from fem_tensile.fbar import BLOCK, element_system
from fem_tensile.finite_strain import point_update, trial_strain_derivative_into
from fem_tensile.reduced import BandFactor, Factor, factorize, is_symmetric, reduced_pattern
from material import linalg3, params

I3 = np.eye(3)  # F_old and B of a network at rest


def test_jacobi_eigensolver_matches_lapack() -> None:
    rng = np.random.default_rng(4)
    for _ in range(20):
        a = rng.standard_normal((3, 3))
        a = a @ a.T + 0.1 * np.eye(3)
        lam, vecs = linalg3.sym_eig(a)
        np.testing.assert_allclose(np.sort(lam), np.linalg.eigvalsh(a), rtol=1e-13)
        np.testing.assert_allclose(vecs @ np.diag(lam) @ vecs.T, a, atol=1e-13 * np.abs(a).max())


@pytest.mark.parametrize("lam", [(2.0, 2.0, 2.0), (1.0, 1.0 + 1e-9, 3.0), (-1.0, 0.5, 0.5)])
def test_jacobi_eigensolver_on_repeated_eigenvalues(lam) -> None:
    # the FE point at rest (b = I) and the SPH stress in uniaxial states have repeated ones
    q, _ = np.linalg.qr(np.random.default_rng(7).standard_normal((3, 3)))
    a = q @ np.diag(lam) @ q.T
    got, vecs = linalg3.sym_eig(a)
    np.testing.assert_allclose(np.sort(got), np.sort(lam), rtol=0, atol=1e-14 * max(map(abs, lam)))
    np.testing.assert_allclose(vecs.T @ vecs, np.eye(3), atol=1e-14)
    np.testing.assert_allclose(vecs @ np.diag(got) @ vecs.T, a, atol=1e-14 * np.abs(a).max())


def test_det_and_inverse() -> None:
    a = np.array([[2.0, 0.3, -0.1], [0.2, 1.5, 0.4], [0.0, -0.3, 0.9]])
    assert linalg3.det(a) == pytest.approx(np.linalg.det(a), rel=1e-14)
    inv = np.empty((3, 3))
    linalg3.inv_into(a, inv)
    np.testing.assert_allclose(inv, np.linalg.inv(a), rtol=1e-13)


@pytest.mark.parametrize("lam", [(1.3, 0.8, 1.1), (1.2, 1.2, 0.7), (1.0, 1.0, 1.0)])
@pytest.mark.parametrize("plastic", [False, True])
def test_trial_strain_derivative_equals_finite_differences(lam, plastic) -> None:
    # d/dF of eps_trial = 1/2 ln(F Cp^-1 F^T). Repeated eigenvalues of b take the limit
    # 1/lambda: the formula must stay exact there.
    rng = np.random.default_rng(1)
    q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    cp_inv = np.eye(3)
    if plastic:  # an SPD plastic metric, and F chosen so that b keeps the eigenvalues lam
        m = rng.standard_normal((3, 3)) * 0.2 + np.eye(3)
        cp_inv = m @ m.T
    c_half_inv = np.linalg.inv(np.linalg.cholesky(cp_inv)).T  # Cp^-1 = c c^T -> F c = q s
    F = q @ np.diag(np.sqrt(lam)) @ q.T @ c_half_inv
    b = F @ cp_inv @ F.T
    w, v = np.linalg.eigh(b)
    dE = np.empty((3, 3, 3, 3))
    scratch = [np.empty((3, 3)) for _ in range(3)]
    trial_strain_derivative_into(w, v, F @ cp_inv, dE, *scratch)

    def eps_trial(f):
        ww, vv = np.linalg.eigh(f @ cp_inv @ f.T)
        return 0.5 * vv @ np.diag(np.log(ww)) @ vv.T

    h = 1e-6
    for k in range(3):
        for m_ in range(3):
            d = np.zeros((3, 3))
            d[k, m_] = h
            fd = (eps_trial(F + d) - eps_trial(F - d)) / (2 * h)
            np.testing.assert_allclose(dE[:, :, k, m_], fd, atol=1e-8)


def _plastic_history(p):
    F0 = np.eye(3) + np.array([[0.15, 0.02, 0.0], [0.01, -0.06, 0.01], [0.0, 0.0, -0.07]])
    _, _, cp, ee, ep, _, _ = point_update(p, F0, np.eye(3), np.zeros((3, 3)), 0.0, 0.5,
                                          300.0, False, I3, I3)
    return cp, ee, ep


def _piola_differences(P_of, F, h=1e-7):
    """dP/dF (3, 3, 3, 3) by central differences of P_of(F) in each component of F."""
    fd = np.zeros((3, 3, 3, 3))
    for k in range(3):
        for m in range(3):
            d = np.zeros((3, 3))
            d[k, m] = h
            fd[:, :, k, m] = (P_of(F + d) - P_of(F - d)) / (2 * h)
    return fd


@pytest.mark.parametrize("dt", [1e-3, 10.0])  # rate term active / asleep
def test_first_piola_tangent_equals_central_differences(table7, dt) -> None:
    p = table7.packed()
    cp, ee, ep = _plastic_history(p)
    F = np.eye(3) + np.array([[0.3, 0.05, 0.02], [0.03, -0.1, 0.02], [0.0, 0.01, -0.12]])
    P, A, _, _, ep_new, *_ = point_update(p, F, cp, ee, ep, dt, 300.0, True, I3, I3)
    assert ep_new > ep  # the check runs on a plastic step
    fd = _piola_differences(lambda f: point_update(p, f, cp, ee, ep, dt, 300.0, False, I3,
                                                   I3)[0], F)
    np.testing.assert_allclose(A, fd, atol=1e-6 * np.abs(fd).max())


def _state(nel, nq, T=296.0):
    return (np.broadcast_to(np.eye(3), (nel, nq, 3, 3)).copy(), np.zeros((nel, nq, 3, 3)),
            np.zeros((nel, nq)), np.full((nel, nq), T))


def _identity(nel, nq):
    """The network's state from rest: F_old and B, (nel, nq, 3, 3) identities."""
    return np.broadcast_to(np.eye(3), (nel, nq, 3, 3)).copy()


def test_fbar_element_tangent_equals_finite_differences(table7) -> None:
    p = table7.packed()
    mesh = MeshHex.init_tensor(np.linspace(0, 2e-3, 3), [0, 1e-3], [0, 1e-3])
    mesh = MeshHex(mesh.p + 1e-4 * np.sin(7e3 * mesh.p[[1, 2, 0]]), mesh.t)  # distorted
    d = discretize(mesh)
    u = 2e-4 * np.random.default_rng(1).standard_normal(d.n_dofs)
    cp, ee, ep, T = _state(*d.w.shape)
    I = _identity(*d.w.shape)
    r, K, *_ = element_system(p, d.dN, d.w, d.gather(u), cp, ee, ep, 0.01, T, True, I, I)
    Kg = d.assemble(K).toarray()
    assert np.abs(Kg - Kg.T).max() <= 1e-12 * np.abs(Kg).max()  # variational F-bar: symmetric
    h = 1e-9
    fd = np.empty_like(Kg)
    for k in range(d.n_dofs):
        du = np.zeros(d.n_dofs)
        du[k] = h
        plus = element_system(p, d.dN, d.w, d.gather(u + du), cp, ee, ep, 0.01, T,
                              False, I, I)[0]
        minus = element_system(p, d.dN, d.w, d.gather(u - du), cp, ee, ep, 0.01, T,
                               False, I, I)[0]
        fd[:, k] = (d.assemble_vector(plus) - d.assemble_vector(minus)) / (2 * h)
    np.testing.assert_allclose(Kg, fd, atol=1e-6 * np.abs(fd).max())


def test_fbar_element_system_on_two_threads_equals_one_thread(table7, two_threads) -> None:
    """The element loop runs blocks of BLOCK elements on parallel threads, each writing only its
    own elements: 72 elements (three blocks) on two threads give one thread's arrays bit for
    bit, the trial states and tangents included."""
    p = table7.packed()
    mesh = MeshHex.init_tensor(np.linspace(0, 8e-3, 9), np.linspace(0, 3e-3, 4),
                               np.linspace(0, 3e-3, 4))
    d = discretize(mesh)
    assert d.w.shape[0] > 2 * BLOCK
    u = 1e-4 * np.random.default_rng(3).standard_normal(d.n_dofs)
    cp, ee, ep, T = _state(*d.w.shape)
    I = _identity(*d.w.shape)
    parallel = element_system(p, d.dN, d.w, d.gather(u), cp, ee, ep, 0.01, T, True, I, I)
    numba.set_num_threads(1)
    serial = element_system(p, d.dN, d.w, d.gather(u), cp, ee, ep, 0.01, T, True, I, I)
    assert parallel[-1] > 0 and parallel[4].max() > 0  # no element inverted; some yield
    for a, b in zip(parallel, serial, strict=True):
        np.testing.assert_array_equal(a, b)


def test_patch_of_distorted_elements_carries_a_homogeneous_stretch_exactly(table7) -> None:
    # Patch test: a linear displacement field on a distorted mesh gives the uniform stress
    # and zero residual at every interior node, elastic and plastic alike.
    p = table7.packed()
    mesh = MeshHex.init_tensor(*(np.linspace(0, 1e-3, 4),) * 3)
    interior = np.flatnonzero(np.all((mesh.p > 1e-9) & (mesh.p < 1e-3 - 1e-9), axis=0))
    x = mesh.p.copy()
    x[:, interior] += 8e-5 * np.random.default_rng(2).uniform(-1, 1, (3, interior.size))
    mesh = MeshHex(x, mesh.t)
    d = discretize(mesh)
    F = np.diag([1.4, 0.85, 0.86])
    u = ((F - np.eye(3)) @ mesh.p).T.ravel()
    cp, ee, ep, T = _state(*d.w.shape)
    I = _identity(*d.w.shape)
    r, _, _, _, ep_new, tau, *_ = element_system(p, d.dN, d.w, d.gather(u), cp, ee, ep,
                                                 1.0, T, False, I, I)
    assert ep_new.min() > 0.2  # plastic everywhere
    R = d.assemble_vector(r).reshape(-1, 3)
    scale = np.abs(R).max()
    assert np.abs(R[interior]).max() <= 1e-9 * scale
    np.testing.assert_allclose(tau, np.broadcast_to(tau[0, 0], tau.shape), rtol=1e-10,
                               atol=1e-6 * np.abs(tau).max())


def _reduced_system(table7, u_scale_m):
    """A small distorted block's element tangents (nel, 24, 24) at a random displacement of
    u_scale_m, its free dofs, their reduced pattern and a lumped mass for the diagonal."""
    p = table7.packed()
    mesh = MeshHex.init_tensor(np.linspace(0, 4e-3, 6), np.linspace(0, 1e-3, 3), [0, 1e-3])
    mesh = MeshHex(mesh.p + 5e-5 * np.sin(7e3 * mesh.p[[1, 2, 0]]), mesh.t)
    d = discretize(mesh)
    fixed = np.flatnonzero(np.repeat(mesh.p[0] < 1e-9, 3))
    free = np.setdiff1d(np.arange(d.n_dofs), fixed)
    u = u_scale_m * np.random.default_rng(3).standard_normal(d.n_dofs)
    u[fixed] = 0.0
    cp, ee, ep, T = _state(*d.w.shape)
    I = _identity(*d.w.shape)
    K = element_system(p, d.dN, d.w, d.gather(u), cp, ee, ep, 0.01, T, True, I, I)[1]
    mass = np.random.default_rng(4).uniform(1.0, 2.0, free.size) * 1e3
    return d, free, K, mass, reduced_pattern(d, free)


@pytest.mark.parametrize("case", ["spd", "indefinite", "unsymmetric"])
def test_reduced_tangent_solves_the_free_dof_system_of_the_full_assembly(table7, case) -> None:
    # The solver's tangent goes straight into a bandwidth-reducing order of the free dofs;
    # it must be the free-dof block of the assembled matrix, lumped mass on its diagonal.
    # Symmetric positive definite (small elastic strains): banded Cholesky; indefinite (the
    # tangent of random strains of ~10 %, negative eigenvalues) or unsymmetric (one element
    # matrix of the positive definite one skewed, which a Cholesky of its lower triangle
    # would take without complaint): the pivoted LU, the same solution.
    d, free, K, mass, pattern = _reduced_system(table7, 1e-4 if case == "indefinite" else 1e-8)
    assert not np.array_equal(pattern.order, np.arange(free.size))  # reordered
    assert is_symmetric(K)
    full = d.assemble(K).toarray()[np.ix_(free, free)] + np.diag(mass)
    assert (np.linalg.eigvalsh(full)[0] > 0) == (case != "indefinite")
    if case == "unsymmetric":
        K = K.copy()
        K[3, 0, 5] += 1e-3 * np.abs(K).max()
        assert not is_symmetric(K)
        full = d.assemble(K).toarray()[np.ix_(free, free)] + np.diag(mass)
    b = np.random.default_rng(5).standard_normal(free.size)
    factor = factorize(pattern, K, mass)
    assert isinstance(factor, BandFactor if case == "spd" else Factor)
    want = np.linalg.solve(full, b)
    np.testing.assert_allclose(factor.solve(b), want, rtol=1e-9,
                               atol=1e-12 * np.abs(want).max())


def _network_material(G_ref_MPa: float = 20.0):
    """table7_network with a network stiff enough beside Johnson–Cook for its part of the
    tangent to show in a finite-difference check."""
    mat = params.load("table7_network")
    return dataclasses.replace(mat, network=dataclasses.replace(
        mat.network, G_ref_Pa=G_ref_MPa * 1e6))


# solid, stretch kept (lambda ~ 60 s); molten, relaxing within the step (lambda ~ 3 ms)
@pytest.mark.parametrize(("T", "dt"), [(300.0, 1e-3), (500.0, 1e-3)])
def test_the_network_tangent_equals_central_differences(T, dt) -> None:
    p = _network_material().packed()
    cp, ee, ep = _plastic_history(p)
    F_old = np.eye(3) + np.array([[0.15, 0.02, 0.0], [0.01, -0.06, 0.01], [0.0, 0.0, -0.07]])
    B_old = np.array([[1.4, 0.1, 0.02], [0.1, 0.8, 0.03], [0.02, 0.03, 0.9]])
    F = np.eye(3) + np.array([[0.3, 0.05, 0.02], [0.03, -0.1, 0.02], [0.0, 0.01, -0.12]])
    P, A, _, _, _, tau, B_new = point_update(p, F, cp, ee, ep, dt, T, True, F_old, B_old)
    P_jc = point_update(p, F, cp, ee, ep, dt, T, False, F_old, I3)[0]
    off = params.load("table7").packed()
    assert not np.allclose(P, point_update(off, F, cp, ee, ep, dt, T, False, F_old, B_old)[0])
    assert np.all(np.linalg.eigvalsh(B_new) > 0)
    fd = _piola_differences(lambda f: point_update(p, f, cp, ee, ep, dt, T, False, F_old,
                                                   B_old)[0], F)
    np.testing.assert_allclose(A, fd, atol=1e-6 * np.abs(fd).max())
    assert np.abs(P - P_jc).max() > 1e-3 * np.abs(P).max()  # the network's part counts


def test_without_a_modulus_the_element_is_johnson_cook_bit_for_bit(table7) -> None:
    mat = params.load("table7_network")
    off = dataclasses.replace(mat, network=dataclasses.replace(mat.network, G_ref_Pa=0.0))
    mesh = MeshHex.init_tensor(np.linspace(0, 2e-3, 3), [0, 1e-3], [0, 1e-3])
    d = discretize(mesh)
    u = 2e-4 * np.random.default_rng(1).standard_normal(d.n_dofs)
    cp, ee, ep, T = _state(*d.w.shape)
    I = _identity(*d.w.shape)
    a = element_system(off.packed(), d.dN, d.w, d.gather(u), cp, ee, ep, 0.01, T, True, I, I)
    b = element_system(table7.packed(), d.dN, d.w, d.gather(u), cp, ee, ep, 0.01, T, True,
                       I, I)
    for x, y in zip(a[:6], b[:6], strict=True):
        assert np.array_equal(x, y)
    assert np.array_equal(a[7], I)  # B stays at rest


def test_fbar_element_tangent_with_the_network_equals_finite_differences() -> None:
    p = _network_material().packed()
    mesh = MeshHex.init_tensor(np.linspace(0, 2e-3, 3), [0, 1e-3], [0, 1e-3])
    mesh = MeshHex(mesh.p + 1e-4 * np.sin(7e3 * mesh.p[[1, 2, 0]]), mesh.t)
    d = discretize(mesh)
    u = 2e-4 * np.random.default_rng(1).standard_normal(d.n_dofs)
    cp, ee, ep, T = _state(*d.w.shape, T=400.0)  # molten: the network carries the deviator
    I = _identity(*d.w.shape)
    B = I.copy()
    B[..., 0, 0], B[..., 1, 1] = 1.3, 0.85
    r, K, *_ = element_system(p, d.dN, d.w, d.gather(u), cp, ee, ep, 0.01, T, True, I, B)
    Kg = d.assemble(K).toarray()
    h = 1e-9
    fd = np.empty_like(Kg)
    for k in range(d.n_dofs):
        du = np.zeros(d.n_dofs)
        du[k] = h
        plus = element_system(p, d.dN, d.w, d.gather(u + du), cp, ee, ep, 0.01, T, False,
                              I, B)[0]
        minus = element_system(p, d.dN, d.w, d.gather(u - du), cp, ee, ep, 0.01, T, False,
                               I, B)[0]
        fd[:, k] = (d.assemble_vector(plus) - d.assemble_vector(minus)) / (2 * h)
    np.testing.assert_allclose(Kg, fd, atol=1e-6 * np.abs(fd).max())
