"""Isotropic elasticity: E(T) of paper Table 2, constant nu, and Eq. 7's sound speed."""

import numpy as np
from numba import njit

from material import layout
from material.extensions import MODULUS_EXTENSION_SLOTS, modulus_factor

# The packed slots :func:`moduli` reads (the material point's sensitivities skip it along a
# direction that moves none of them)
MODULUS_SLOTS = (layout.N_E_POINTS, *range(layout.E_T0, layout.E_E0 + layout.MAX_E_POINTS),
                 layout.NU, layout.EPS0, *MODULUS_EXTENSION_SLOTS)


@njit(cache=True)
def youngs_modulus(p, T):
    """E(T) [Pa]: linear between the table's points, held constant outside them."""
    n = int(p[layout.N_E_POINTS])
    T_pts = p[layout.E_T0 : layout.E_T0 + n]
    E_pts = p[layout.E_E0 : layout.E_E0 + n]
    if T <= T_pts[0]:
        return E_pts[0]
    if T >= T_pts[n - 1]:
        return E_pts[n - 1]
    i = np.searchsorted(T_pts, T) - 1
    w = (T - T_pts[i]) / (T_pts[i + 1] - T_pts[i])
    return (1.0 - w) * E_pts[i] + w * E_pts[i + 1]


@njit(cache=True)
def moduli(p, T, rate):
    """Bulk and shear moduli [Pa] at T [K] and total strain rate [1/s].

    Returns (K, G, dlnE/drate): both moduli scale with E since nu is constant, so one
    logarithmic derivative carries the rate dependence of both.
    """
    factor, dfactor = modulus_factor(p, rate)
    E = youngs_modulus(p, T) * factor
    nu = p[layout.NU]
    return E / (3.0 * (1.0 - 2.0 * nu)), E / (2.0 * (1.0 + nu)), dfactor / factor


def lame_parameters(E_Pa: float, nu: float) -> tuple[float, float]:
    """(lambda, mu) [Pa]."""
    return E_Pa * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)), E_Pa / (2.0 * (1.0 + nu))


def p_wave_speed(E_Pa: float, nu: float, rho_kg_per_m3: float) -> float:
    """Paper Eq. 7: c0 = sqrt((lambda + 2 mu) / rho) [m/s]."""
    lam, mu = lame_parameters(E_Pa, nu)
    return float(np.sqrt((lam + 2.0 * mu) / rho_kg_per_m3))
