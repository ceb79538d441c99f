"""Smoothing kernels against their defining integrals and their lattice sums
(the SPH density and gradient estimates rest on them)."""

import numpy as np
import pytest
from scipy.integrate import quad

from sph_impact import kernels
from sph_impact.bodies import lattice

KINDS = [kernels.CUBIC_SPLINE, kernels.WENDLAND_C2]


@pytest.mark.parametrize("kind", KINDS)
def test_kernel_integrates_to_one_over_its_support(kind: int) -> None:
    h = 0.7e-3
    total, _ = quad(lambda r: 4 * np.pi * r * r * kernels.w(r, h, kind), 0, 2 * h,
                    points=[h], epsabs=0, epsrel=1e-13)
    # quadrature error ~1e-13; a wrong normalisation constant (2-D's 10/7 pi, 1/pi h^2) is O(1)
    assert total == pytest.approx(1.0, abs=1e-10)
    assert kernels.w(2 * h, h, kind) == 0.0 and kernels.dwdr(2.0001 * h, h, kind) == 0.0


@pytest.mark.parametrize("kind", KINDS)
def test_kernel_derivative_is_the_slope_of_the_kernel(kind: int) -> None:
    h = 1.0
    for r in np.linspace(0.05, 1.95, 39):
        fd = (kernels.w(r + 1e-6, h, kind) - kernels.w(r - 1e-6, h, kind)) / 2e-6
        # central differences are accurate to ~1e-10 here; a wrong branch or sign is O(0.1)
        assert kernels.dwdr(r, h, kind) == pytest.approx(fd, rel=1e-6, abs=1e-9)


@pytest.mark.parametrize("kind", KINDS)
def test_kernel_second_moment_of_gradient_is_identity(kind: int) -> None:
    """int (x' - x) (x) grad W dV' = I: the identity the SPH gradient rests on. On the lattice
    of the solver (h = 1.3 dx) the discrete sum must be near it too."""
    h = 1.3
    m2, _ = quad(lambda r: -4 * np.pi / 3 * r**3 * kernels.dwdr(r, h, kind), 0, 2 * h, points=[h])
    assert m2 == pytest.approx(1.0, abs=1e-10)
    pts = lattice((9, 9, 9), 1.0, np.zeros(3))
    d = pts - 0.0  # neighbours relative to the centre particle at the origin
    r = np.linalg.norm(d, axis=1)
    keep = (r > 0) & (r < 2 * h)
    d, r = d[keep], r[keep]
    grad = -np.array([kernels.dwdr(ri, h, kind) for ri in r])[:, None] / r[:, None] * d
    B = np.einsum("ka,kb->ab", d, grad)  # volume 1 per particle
    # lattice quadrature error at 1.3 dx: 0.7 % (cubic spline), 2.1 % (Wendland C2); a wrong
    # sign or normalisation of the gradient is 100 %
    np.testing.assert_allclose(B, np.eye(3), atol=0.03)


def test_kernel_lattice_sum_is_near_one() -> None:
    """sum_j V_j W_ij = 1 to within the lattice quadrature error (the SPH density estimate)."""
    pts = lattice((9, 9, 9), 1.0, np.zeros(3))
    r = np.linalg.norm(pts, axis=1)
    for kind in KINDS:
        total = sum(kernels.w(ri, 1.3, kind) for ri in r)
        assert total == pytest.approx(1.0, abs=0.015)  # lattice error 0.3 % and 0.95 %
