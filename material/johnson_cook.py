"""Johnson–Cook flow stress, paper Eqs. 1–2, with the conventions of data-format §2.

    sigma_y = (A + B eps_p^n) (1 + C ln(rate / eps0)) (1 - theta_hat^m)

The rate term is 1 below eps0 (no strengthening is extrapolated to slow rates) and the rate is
the plastic strain rate. theta_hat is 0 below theta_trans, 1 above theta_melt, linear between.
Extension terms from :mod:`material.extensions` are composed in the last step.
"""

import numpy as np
from numba import njit

from material import layout
from material.extensions import flow_stress_with_extensions


@njit(cache=True)
def homologous_temperature(p, T):
    """theta_hat of Eq. 2 at temperature T [K]."""
    t_trans, t_melt = p[layout.THETA_TRANS], p[layout.THETA_MELT]
    if T <= t_trans:
        return 0.0
    if T >= t_melt:
        return 1.0
    return (T - t_trans) / (t_melt - t_trans)


@njit(cache=True)
def hardening(p, eps_p):
    """A + B eps_p^n [Pa] and its slope; the slope at eps_p = 0 is infinite for n < 1."""
    A, B, n = p[layout.A], p[layout.B], p[layout.N]
    if eps_p <= 0.0:
        if n > 1.0:
            return A, 0.0
        if n == 1.0:
            return A, B
        return A, np.inf
    power = eps_p**n
    return A + B * power, B * n * power / eps_p


@njit(cache=True)
def rate_factor(p, rate):
    """1 + C ln(rate/eps0) for rate >= eps0, else 1; and its derivative in rate [s]."""
    eps0 = p[layout.EPS0]
    if rate <= eps0:
        return 1.0, 0.0
    C = p[layout.C]
    return 1.0 + C * np.log(rate / eps0), C / rate


@njit(cache=True)
def thermal_factor(p, T):
    """1 - theta_hat^m."""
    theta = homologous_temperature(p, T)
    if theta <= 0.0:
        return 1.0
    return 1.0 - theta ** p[layout.M]


@njit(cache=True)
def flow_stress(p, eps_p, rate, T):
    """Flow stress [Pa] at plastic strain eps_p, plastic strain rate [1/s], temperature [K].

    Returns (sigma_y, d sigma_y / d eps_p, d sigma_y / d rate).
    """
    h, dh = hardening(p, eps_p)
    R, dR = rate_factor(p, rate)
    return flow_stress_with_extensions(p, eps_p, T, rate, h, dh, R, dR, thermal_factor(p, T))
