"""The J2 return map and the material-point driver against closed forms."""


import numpy as np
import pytest

from material.params import Material
from material.return_map import (
    update,
)


def _uniaxial_plastic_state(mat: Material, rate: float, T: float):
    """A state well past yield, and a general (non-coaxial) increment with rate `rate`."""
    p = mat.packed()
    eps_e = np.diag([0.12, -0.05, -0.05])
    eps_e[0, 1] = eps_e[1, 0] = 0.01
    dt = 1e-3 / rate
    deps = np.array([[1e-3, 2e-4, 0.0], [2e-4, -4e-4, 1e-4], [0.0, 1e-4, -5e-4]])
    return p, eps_e, 0.3, deps, dt, T


def _fd_tangent(p, eps_e, eps_p, deps, dt, T, h=1e-7):
    """Central differences of tau with respect to symmetric perturbations of deps."""
    fd = np.zeros((3, 3, 3, 3))
    for k in range(3):
        for m in range(3):
            d = np.zeros((3, 3))
            d[k, m] = d[m, k] = h  # a symmetric perturbation moves both kl and lk
            plus = update(p, eps_e, eps_p, deps + d, dt, T)[0]
            minus = update(p, eps_e, eps_p, deps - d, dt, T)[0]
            fd[:, :, k, m] = (plus - minus) / (2 * h) / (1.0 if k == m else 2.0)
    return fd


def _sym_tangent(D):
    return 0.5 * (D + D.transpose(0, 1, 3, 2))


@pytest.mark.parametrize("case", ["elastic", "plastic_slow", "plastic_fast",
                                  "plastic_rate_modulus", "plastic_yield_peak"])
def test_consistent_tangent_equals_central_differences(table7: Material, case: str) -> None:
    mat = table7
    rate, T = (0.001, 296.0) if case == "plastic_slow" else (5.0, 300.0)
    if case == "plastic_rate_modulus":
        mat = table7.with_extension("rate_dependent_modulus", k_E=0.05)
    if case == "plastic_yield_peak":  # softening: a negative slope in the return
        mat = table7.with_extension("yield_peak", peak=0.3, eps_soft=0.2)
    p, eps_e, eps_p, deps, dt, T = _uniaxial_plastic_state(mat, rate, T)
    if case == "elastic":
        eps_e = eps_e * 0.1
    tau, _, eps_p_new, D = update(p, eps_e, eps_p, deps, dt, T)
    assert (eps_p_new > eps_p) == (case != "elastic")
    fd = _fd_tangent(p, eps_e, eps_p, deps, dt, T)
    scale = np.abs(fd).max()
    # 1e-6 of the largest entry: FD truncation is ~h^2 * third derivative, far below that.
    np.testing.assert_allclose(_sym_tangent(D), fd, rtol=0, atol=1e-6 * scale)
