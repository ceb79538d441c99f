"""J2 return mapping with Johnson–Cook hardening: the one material-point update of the project.

The increment contract (after matmodlab2) is

    update(p, eps_e, eps_p, deps, dt, T) -> (tau, eps_e_new, eps_p_new, tangent)

on logarithmic (Hencky) elastic strain: tau = K tr(eps_e) 1 + 2 G dev(eps_e) is the Kirchhoff
stress, the return is the small-strain radial return applied in log space (Simo 1992; de Souza
Neto et al. 2008 ch. 14), exact for isotropic elasticity. The plastic multiplier is implicit in
the plastic strain rate (rate = d eps_p / dt), solved by bracketed Newton because the rate term
has a kink at eps0 and hardening slope may be infinite at eps_p = 0 (n < 1).

:func:`update_into` is the same update written into the caller's arrays: the FE model
(fem_tensile/finite_strain.py) and the material-point driver call it at every quadrature
point and step; :func:`update` allocates and calls it. The SPH solver calls
:func:`radial_return` per particle on its Jaumann-rotated trial deviator. All end in
:func:`plastic_increment`, so the solvers share one implementation of the law.
"""

import numpy as np
from numba import njit

from material.elasticity import moduli
from material.johnson_cook import flow_stress

_TOL = 1e-13  # relative residual of the consistency condition
_MAX_IT = 200  # bisection fallback needs at most ~60 halvings to reach _TOL


@njit(cache=True)
def plastic_increment(p, q_trial, G, eps_p, dt, T, dg_guess):
    """Solve q_trial - 3 G dg = sigma_y(eps_p + dg, dg / dt, T) for the multiplier dg >= 0.

    dg_guess: a first estimate (the equivalent deviatoric strain increment: in steady flow
    nearly all of it is plastic); <= 0 for none. It changes the iterations, not the answer.
    Returns (dg, sigma_y, H) where H = d sigma_y / d dg at the solution (hardening slope plus
    rate slope / dt). dg = 0 when the trial state is inside the yield surface.
    """
    sy0, dsde, dsdr = flow_stress(p, eps_p, 0.0, T)
    if q_trial <= sy0:
        return 0.0, sy0, dsde
    lo, hi = 0.0, q_trial / (3.0 * G)
    x = (q_trial - sy0) / (3.0 * G + dsde) if np.isfinite(dsde) else 0.5 * hi
    if dg_guess > 0.0:  # the rate-free estimate above overshoots by the whole rate term
        x = min(x, dg_guess)
    x = min(max(x, 1e-3 * hi), 0.999 * hi)
    sy, H = sy0, dsde
    for _ in range(_MAX_IT):
        sy, dsde, dsdr = flow_stress(p, eps_p + x, x / dt, T)
        H = dsde + dsdr / dt
        f = q_trial - 3.0 * G * x - sy
        if abs(f) <= _TOL * q_trial:
            break
        if f > 0.0:
            lo = x
        else:
            hi = x
        if dsdr / dt > 3.0 * G + dsde:
            # the rate term dominates: f is nearly linear in ln dg (C ln rate), so Newton in
            # ln dg (2-4 iterations where Newton in dg fell back to bisection 6-15 times)
            x_new = x * np.exp(min(f / (x * (3.0 * G + H)), 30.0))
        else:
            x_new = x + f / (3.0 * G + H)
        if not (lo < x_new < hi):
            x_new = 0.5 * (lo + hi)
        x = x_new
        if hi - lo <= 1e-16 * hi:
            break
    return x, sy, H


@njit(cache=True)
def equivalent_rate(deps, dt):
    """von Mises equivalent of the deviatoric strain increment divided by dt [1/s]."""
    tr = (deps[0, 0] + deps[1, 1] + deps[2, 2]) / 3.0
    acc = 0.0
    for i in range(3):
        for j in range(3):
            d = deps[i, j] - (tr if i == j else 0.0)
            acc += d * d
    return np.sqrt(2.0 / 3.0 * acc) / dt


@njit(cache=True)
def update(p, eps_e, eps_p, deps, dt, T, with_tangent=True):
    """One increment at one material point (Hencky elasticity, J2 return in log space).

    eps_e: (3, 3) elastic log strain at the start; eps_p: equivalent plastic strain; deps:
    (3, 3) log strain increment; dt [s]; T [K]. Returns Kirchhoff stress [Pa], new elastic log
    strain, new plastic strain and the consistent tangent d tau / d eps_e_trial, (3, 3, 3, 3)
    with minor symmetries; with_tangent=False: a (1, 1, 1, 1) zero in its place (the FE
    model's residual-only evaluations, four in five of a run's calls, need no tangent, and
    its 81 entries cost about as much as the rest of the update).
    """
    tau, eps_e_new = np.empty((3, 3)), np.empty((3, 3))
    D = np.empty((3, 3, 3, 3)) if with_tangent else np.zeros((1, 1, 1, 1))
    eps_p_new = update_into(p, eps_e, eps_p, deps, dt, T, tau, eps_e_new, D, with_tangent,
                            0.0)
    return tau, eps_e_new, eps_p_new, D


@njit(cache=True)
def update_into(p, eps_e, eps_p, deps, dt, T, tau, eps_e_new, D, with_tangent, dg_guess):
    """:func:`update` into the caller's tau, eps_e_new (3, 3) and, with_tangent, D
    (3, 3, 3, 3); returns the new plastic strain. The FE element kernel calls this form at
    every quadrature point: it makes no array (each costs about as much as the product
    that fills it). dg_guess: a first estimate of the plastic increment, as in
    :func:`plastic_increment` (a driver that repeats an increment passes the last one's);
    <= 0 for the equivalent deviatoric strain increment."""
    rate = equivalent_rate(deps, dt)
    K, G, dlnE = moduli(p, T, rate)
    vol = 0.0
    for i in range(3):
        vol += eps_e[i, i] + deps[i, i]
    e_tr = eps_e_new  # the deviatoric trial strain, until the last loop scales it
    acc = 0.0
    for i in range(3):
        for j in range(3):
            e_tr[i, j] = eps_e[i, j] + deps[i, j] - (vol / 3.0 if i == j else 0.0)
            acc += e_tr[i, j] * e_tr[i, j]
    eq_tr = np.sqrt(2.0 / 3.0 * acc)
    dg, sy, H = plastic_increment(p, 3.0 * G * eq_tr, G, eps_p, dt, T,
                                  dg_guess if dg_guess > 0.0 else rate * dt)
    scale = 1.0 - dg / eq_tr if dg > 0.0 else 1.0

    if with_tangent:
        # w = d ln E / d eps = w_scale dev(deps): the rate-dependent modulus makes K and G
        # depend on deps itself; n_w = tau - n_coef n_hat is what w multiplies.
        w_scale = 0.0
        if dlnE != 0.0 and rate > 0.0:
            w_scale = dlnE * (2.0 / 3.0) / (rate * dt * dt)
        tr3 = (deps[0, 0] + deps[1, 1] + deps[2, 2]) / 3.0
        inv_eq = 1.0 / eq_tr if eq_tr > 0.0 else 0.0
        c_nn, n_coef = 0.0, 0.0
        if dg > 0.0:
            c_nn = 4.0 * G * dg / (3.0 * eq_tr) - 4.0 * G * G / (3.0 * G + H)
            n_coef = 6.0 * G * G * (eq_tr - dg) / (3.0 * G + H)
        g2 = 2.0 * G * scale
        for i in range(3):
            for j in range(3):
                n_ij = e_tr[i, j] * inv_eq
                tau_ij = 2.0 * G * (scale * e_tr[i, j]) + (K * vol if i == j else 0.0)
                nw_ij = (tau_ij - n_coef * n_ij) * w_scale
                for k in range(3):
                    for m in range(3):
                        sym = 0.5 * ((i == k) * (j == m) + (i == m) * (j == k))
                        dev = sym - (i == j) * (k == m) / 3.0
                        D[i, j, k, m] = (
                            K * (i == j) * (k == m) + g2 * dev
                            + c_nn * n_ij * e_tr[k, m] * inv_eq
                            + nw_ij * (deps[k, m] - (tr3 if k == m else 0.0))
                        )
    for i in range(3):
        for j in range(3):
            dev = scale * e_tr[i, j]
            eps_e_new[i, j] = dev + (vol / 3.0 if i == j else 0.0)
            tau[i, j] = 2.0 * G * dev + (K * vol if i == j else 0.0)
    return eps_p + dg


@njit(cache=True)
def radial_return(p, s, eps_p, dt, T, G, dg_guess):
    """Radial return of the trial deviatoric stress s (3, 3) [Pa], in place, with shear
    modulus G; dg_guess as in :func:`plastic_increment` (dt times the equivalent deviatoric
    rate). Returns (eps_p_new, dg). The SPH particle update calls it on its Jaumann-rotated
    trial deviator s = s^n + dt ds/dt, in place because one small array per particle and
    step is a heap allocation."""
    acc = 0.0
    for a in range(3):
        for b in range(3):
            acc += s[a, b] * s[a, b]
    q_tr = np.sqrt(1.5 * acc)
    dg, sy, _ = plastic_increment(p, q_tr, G, eps_p, dt, T, dg_guess)
    if dg > 0.0:
        scale = sy / q_tr
        for a in range(3):
            for b in range(3):
                s[a, b] *= scale
    return eps_p + dg, dg


@njit(cache=True)
def deviatoric_return(p, s_trial, eps_p, dt, T, G, dg_guess):
    """:func:`radial_return` on a copy: returns (s, eps_p_new, dg), s_trial untouched."""
    s = s_trial.copy()
    eps_p_new, dg = radial_return(p, s, eps_p, dt, T, G, dg_guess)
    return s, eps_p_new, dg
