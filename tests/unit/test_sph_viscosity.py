"""Material-point tier: the Balsara switch and the artificial stress against closed forms."""

import numpy as np

from sph_impact import viscosity
from sph_impact.viscosity import artificial_stress, artificial_stress_into, balsara

RHO = np.array([2000.0, 2000.0, 2000.0])
CS = np.array([3000.0, 3000.0, 3000.0])
H = 1e-3


def test_balsara_is_one_in_compression_and_zero_in_rotation() -> None:
    """f = |div v| / (|div v| + |curl v| + 1e-4 c / h) with L = G / rho: a pure compression
    L = -a I gives 3a / (3a + 1e-4 c/h), a rigid rotation (div 0) gives 0, a simple shear
    L = g e_x (x) e_y gives 0 (div 0, curl g)."""
    a, g = 5e4, 7e4
    G = np.zeros((3, 3, 3))
    G[0] = -a * np.eye(3) * RHO[0]
    G[1, 0, 1], G[1, 1, 0] = -g * RHO[1], g * RHO[1]
    G[2, 0, 1] = g * RHO[2]
    out = np.full(3, np.nan)
    balsara(out, G, RHO, CS, H)
    eps = 1e-4 * CS[0] / H
    np.testing.assert_allclose(out, [3 * a / (3 * a + eps), 0.0, 0.0], rtol=1e-14, atol=0)


def test_artificial_stress_acts_on_the_tensile_principal_stress_only() -> None:
    """R / rho^2 = -eps sigma_k / rho^2 e_k (x) e_k for each principal sigma_k > 0, zero for
    compressive ones; the in-place form overwrites what was in its output."""
    q, _ = np.linalg.qr(np.array([[1.0, 2.0, 0.5], [0.3, -1.0, 2.0], [1.5, 0.2, 1.0]]))
    lam = np.array([3e8, -1e8, 5e7])
    sigma = q @ np.diag(lam) @ q.T
    want = q @ np.diag(-0.3 * np.maximum(lam, 0.0) / RHO[0] ** 2) @ q.T
    out = np.full((3, 3), np.nan)
    artificial_stress_into(out, sigma, RHO[0], 0.3)
    np.testing.assert_allclose(out, want, rtol=0, atol=1e-12 * np.abs(want).max())
    np.testing.assert_array_equal(artificial_stress(sigma, RHO[0], 0.3), out)
    artificial_stress_into(out, -np.abs(sigma) - np.eye(3) * 1e9, RHO[0], 0.3)
    np.testing.assert_array_equal(out, np.zeros((3, 3)))


def _tensile_part_by_eigh(sigma):
    lam, vec = np.linalg.eigh(sigma)
    return (vec * np.maximum(lam, 0.0)) @ vec.T


def test_closed_form_tensile_part_equals_the_eigendecomposition() -> None:
    """tensile_part_into against numpy's eigh: random stresses to 1e-14 of |sigma|, and
    the states where the angle formula is weakest (two or three equal principal values,
    one barely tensile), each rotated at random, to the size of their small principal
    values (1e-12 here) plus round-off; artificial_stress_into is -eps / rho^2 times it."""
    rng = np.random.default_rng(11)
    out = np.empty((3, 3))

    def check(sigma, tol):
        scale = np.abs(sigma).max() + 1.0
        want = _tensile_part_by_eigh(sigma)
        assert viscosity.tensile_part_into(out, sigma)
        np.testing.assert_allclose(out, want, rtol=0, atol=tol * scale)
        viscosity.artificial_stress_into(out, sigma, RHO[0], 0.3)
        np.testing.assert_allclose(out, -0.3 / RHO[0] ** 2 * want, rtol=0,
                                   atol=tol * 0.3 / RHO[0] ** 2 * scale)

    for a in rng.normal(size=(2000, 3, 3)) * 1e8:
        check(0.5 * (a + a.T), 1e-14)
    for lam in ([-1, 0, 0], [1, 0, 0], [1, 1, -2], [-1, -1, 2], [1, 1, 1], [-1, -1, -1],
                [0, 0, 0], [1, 1e-9, -1], [2, 1 + 1e-12, 1], [1e-12, 0, -1],
                [3, -1e-13, -1e-13], [1e-13, 1e-13, -3]):
        for _ in range(100):
            q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
            check(q @ np.diag(np.array(lam, float) * 1e8) @ q.T, 3e-12)


def test_a_stress_the_closed_form_declines_goes_to_jacobi() -> None:
    """With a NaN principal value every cross product is not finite: tensile_part_into
    declines, and artificial_stress_into takes Jacobi's answer instead, as before the closed
    form (the finite tensile value 1e8 along e_x; the NaN stays in sigma, where the run's
    fault checks look)."""
    sigma = np.diag([1e8, -3e8, np.nan])
    out = np.zeros((3, 3))
    assert not viscosity.tensile_part_into(out, sigma)
    viscosity.artificial_stress_into(out, sigma, RHO[0], 0.3)
    want = np.zeros((3, 3))
    want[0, 0] = -0.3 * 1e8 / RHO[0] ** 2
    np.testing.assert_array_equal(out, want)
