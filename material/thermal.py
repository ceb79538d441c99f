"""Specific internal energy and temperature, with the latent heat of paper Table 5 and an
optional enthalpy of vaporization.

e(T) = cp (T - T_ref) + L * clip((T - T_solidus) / (T_liquidus - T_solidus), 0, 1)
                      + L_v * clip((T - T_v,onset) / (T_v,end - T_v,onset), 0, 1)

Each latent heat is spread uniformly over its range, so e(T) is piecewise linear and has an
exact inverse. e = 0 at the reference temperature T_ref (23 °C for the tests). L_v = 0 (the
default of every set but the vaporization ones) leaves the melting model as it is, bit for
bit; with L_v > 0 a particle past T_v,end has taken up the whole enthalpy and is vapour, which
the SPH solver takes out of the run (sph_impact/departure.py). The ranges do not overlap
(params.validate: T_v,onset >= T_liquidus).
"""

from numba import njit

from material import layout


@njit(cache=True)
def energy_from_temperature(p, T):
    """Specific internal energy [J/kg] at temperature T [K]."""
    cp, L = p[layout.CP], p[layout.LATENT]
    t_sol, t_liq = p[layout.T_SOLIDUS], p[layout.T_LIQUIDUS]
    melt = min(max((T - t_sol) / (t_liq - t_sol), 0.0), 1.0)
    e = cp * (T - p[layout.T_REF]) + L * (melt - _melt_fraction_at_ref(p))
    if p[layout.VAP_LATENT] > 0.0:
        e += p[layout.VAP_LATENT] * (vapour_fraction(p, T) - vapour_fraction(p, p[layout.T_REF]))
    return e


@njit(cache=True)
def _melt_fraction_at_ref(p):
    t_sol, t_liq = p[layout.T_SOLIDUS], p[layout.T_LIQUIDUS]
    return min(max((p[layout.T_REF] - t_sol) / (t_liq - t_sol), 0.0), 1.0)


@njit(cache=True)
def temperature_from_energy(p, e):
    """Inverse of :func:`energy_from_temperature`: T [K] from e [J/kg]."""
    cp, L = p[layout.CP], p[layout.LATENT]
    t_sol, t_liq = p[layout.T_SOLIDUS], p[layout.T_LIQUIDUS]
    if p[layout.VAP_LATENT] > 0.0:
        t_on, t_end = p[layout.VAP_ONSET], p[layout.VAP_END]
        e_on = energy_from_temperature(p, t_on)
        e_end = energy_from_temperature(p, t_end)
        if e >= e_end:
            return t_end + (e - e_end) / cp
        if e > e_on:
            return t_on + (e - e_on) / (cp + p[layout.VAP_LATENT] / (t_end - t_on))
    e_sol = energy_from_temperature(p, t_sol)
    e_liq = energy_from_temperature(p, t_liq)
    if e <= e_sol:
        return t_sol + (e - e_sol) / cp
    if e >= e_liq:
        return t_liq + (e - e_liq) / cp
    return t_sol + (e - e_sol) / (cp + L / (t_liq - t_sol))


@njit(cache=True)
def melt_fraction(p, T):
    """Liquid fraction in [0, 1] at temperature T [K]."""
    t_sol, t_liq = p[layout.T_SOLIDUS], p[layout.T_LIQUIDUS]
    return min(max((T - t_sol) / (t_liq - t_sol), 0.0), 1.0)


@njit(cache=True)
def vapour_fraction(p, T):
    """Fraction of the enthalpy of vaporization taken up at temperature T [K], in [0, 1]
    (0 without vaporization)."""
    if p[layout.VAP_LATENT] <= 0.0:
        return 0.0
    t_on, t_end = p[layout.VAP_ONSET], p[layout.VAP_END]
    return min(max((T - t_on) / (t_end - t_on), 0.0), 1.0)


@njit(cache=True)
def adiabatic_temperature_rise(p, plastic_work_density):
    """data-format §2: rho cp dT = beta * (plastic work per volume) [J/m3] -> dT [K]."""
    return p[layout.BETA] * plastic_work_density / (p[layout.RHO] * p[layout.CP])
