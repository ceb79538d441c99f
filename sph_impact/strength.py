"""Constitutive update of every particle over one step: density, deviatoric stress, energy,
temperature, pressure, sound speed and artificial stress, from the sweep-1 rates.

- continuity: rho^{n+1} = rho^n - dt tr G;
- deviator: Jaumann rate with isotropic shear elasticity (paper Eq. 4),
    s_trial = s + dt (2 G dev D + W s - s W),   D = sym L, W = skew L, L = G / rho,
  G from E(T) and nu (:func:`material.elasticity.moduli`), then the shared J2/Johnson–Cook
  radial return :func:`material.return_map.radial_return`;
- energy: de/dt = sigma_mid : G / rho_mid^2 + viscous heat + artificial-stress work, with
  sigma_mid = (sigma^n + sigma^{n+1})/2. The Mie–Grüneisen pressure is affine in e, so
  the midpoint rule is solved exactly for e^{n+1} (:func:`material.eos.midpoint_energy`);
- heat: e_th gains beta x plastic work (beta from the material, 0.9) and the viscous heat
  (shock dissipation); T = temperature_from_energy(e_th) carries the latent heat of Table 5.
  The reversible compression energy stays in e but does not heat;
- network (a material with one, material/network.py): the conformation B follows L over the
  step, and its stress s_N = G_N(T) dev(B), kept apart from the Johnson–Cook deviator s
  (the return map must not yield it), joins s in the forces, the energy and the artificial
  stress. Its work goes into e, not into heat (its dissipation, G_N / (2 lambda) (tr B +
  tr B^-1 - 6), is a few kelvin at most: material.md).
Pressure and sound speed: :func:`material.eos.pressure` (Eqs. 5–6).
"""

import numpy as np
from numba import njit, prange

from material import layout, network
from material.elasticity import moduli
from material.eos import midpoint_energy, pressure
from material.return_map import equivalent_rate, radial_return
from material.thermal import temperature_from_energy
from sph_impact import numerics as nm
from sph_impact.viscosity import artificial_stress, artificial_stress_into

# Particles per scratch allocation in :func:`update`: the update's 3 x 3 temporaries are
# allocated once per chunk, not per particle (each is a heap allocation, ~40 ns here).
CHUNK = 256


@njit(cache=True)
def _contract(a, b):
    """a : b of two 3 x 3 arrays."""
    acc = 0.0
    for i in range(3):
        for j in range(3):
            acc += a[i, j] * b[i, j]
    return acc


# (3, 3) scratch arrays a particle update needs: three for the deviator, two and
# network.update_conformation's four for the network
SCRATCH = 9


@njit(cache=True)
def _update_one(p, i, rho, s, eps_p, e, e_th, w_p, pr, T, cs, R, G, heat, work_as, dt, as_eps,
                B, s_net, work):
    """Particle i from t^n to t^{n+1}, in place; work (SCRATCH, 3, 3) is the caller's
    scratch."""
    D, Ws, s1 = work[0], work[1], work[2]
    Gi, s0 = G[i], s[i]
    rho0, e0, p0, T0 = rho[i], e[i], pr[i], T[i]
    ir0 = 1.0 / rho0  # L = G / rho0
    trG = Gi[0, 0] + Gi[1, 1] + Gi[2, 2]
    rho1 = rho0 - dt * trG
    rho_m = 0.5 * (rho0 + rho1)
    for a in range(3):  # deviatoric rate of deformation
        for b in range(3):
            D[a, b] = 0.5 * (Gi[a, b] * ir0 + Gi[b, a] * ir0)
    trD = (D[0, 0] + D[1, 1] + D[2, 2]) / 3.0
    for a in range(3):
        D[a, a] -= trD
    rate = equivalent_rate(D, 1.0)  # D is a rate already: no D dt temporary
    _, Gm, _ = moduli(p, T0, rate)
    for a in range(3):  # W s with the spin W = skew L
        for b in range(3):
            Ws[a, b] = (0.5 * (Gi[a, 0] * ir0 - Gi[0, a] * ir0) * s0[0, b]
                        + 0.5 * (Gi[a, 1] * ir0 - Gi[1, a] * ir0) * s0[1, b]
                        + 0.5 * (Gi[a, 2] * ir0 - Gi[2, a] * ir0) * s0[2, b])
    for a in range(3):  # Jaumann: s W = -(W s)^T for symmetric s
        for b in range(3):
            s1[a, b] = s0[a, b] + dt * (2.0 * Gm * D[a, b] + Ws[a, b] + Ws[b, a])
    eps_p[i], dg = radial_return(p, s1, eps_p[i], dt, T0, Gm, rate * dt)
    ss = 0.0
    sg = 0.0
    for a in range(3):
        for b in range(3):
            ss += s1[a, b] * s1[a, b]
            sg += (s0[a, b] + s1[a, b]) * Gi[a, b]
    dwp = np.sqrt(1.5 * ss) * dg / rho_m  # plastic work per mass
    with_network = network.active(p)
    if with_network:
        # B over the step at T^n, and s_N^{n+1} = G_N(T^n) dev(B^{n+1}): the stress work of
        # the step takes the mean of s_N at its two ends, as it does for s (the forces of
        # t^{n+1} use the same s_N^{n+1}, so the energy account closes)
        L, B1 = work[3], work[4]
        for a in range(3):
            for b in range(3):
                L[a, b] = Gi[a, b] * ir0
        network.update_conformation(p, B[i], L, dt, T0, B1, work[5:])
        sg += _contract(s_net[i], Gi)
        B[i] = B1
        network.stress_into(p, B1, T0, s_net[i])
        sg += _contract(s_net[i], Gi)
    sg *= 0.5

    irm2 = 1.0 / (rho_m * rho_m)
    e1 = midpoint_energy(p, rho1, e0 + dt * irm2 * sg + dt * (heat[i] + work_as[i]), p0, e0,
                         dt * irm2 * trG)  # d(1/rho) = dt tr G / rho_m^2
    e_th[i] = e_th[i] + p[layout.BETA] * dwp + dt * heat[i]  # this order: as before, bitwise
    T1 = temperature_from_energy(p, e_th[i])
    p1, c2 = pressure(p, rho1, e1)
    _, G1, _ = moduli(p, T1, 0.0)
    for a in range(3):
        for b in range(3):
            s0[a, b] = s1[a, b]
    if with_network:  # the total deviator, for the artificial stress; c with G + G_N
        G1 += network.modulus(p, T1)
        for a in range(3):
            for b in range(3):
                s1[a, b] += s_net[i, a, b]
    for k in range(3):  # s1 is free now: the total stress there
        s1[k, k] -= p1
    artificial_stress_into(R[i], s1, rho1, as_eps)
    rho[i], e[i], pr[i], T[i] = rho1, e1, p1, T1
    cs[i] = np.sqrt(c2 + 4.0 * G1 / (3.0 * rho1))
    w_p[i] += dwp


@njit(cache=True, parallel=True)
def update(materials, mat, rho, s, eps_p, e, e_th, w_p, p, T, cs, R, G, heat, work_as, dt,
           num, B, s_net):
    """Advance every particle's material state by dt (in place). B, s_net (n, 3, 3): the
    network's conformation and stress, untouched for a material without a network."""
    as_eps = num[nm.AS_EPS]
    n = rho.shape[0]
    for c in prange((n + CHUNK - 1) // CHUNK):
        work = np.empty((SCRATCH, 3, 3))
        for i in range(c * CHUNK, min((c + 1) * CHUNK, n)):
            _update_one(materials[mat[i]], i, rho, s, eps_p, e, e_th, w_p, p, T, cs, R, G,
                        heat, work_as, dt, as_eps, B, s_net, work)


@njit(cache=True, parallel=True)
def initial_state(materials, mat, rho, e, s, T, p, cs, R, num, B, s_net):
    """Pressure, sound speed, network stress and artificial stress of the initial state."""
    for i in prange(rho.shape[0]):
        pm = materials[mat[i]]
        pr, c2 = pressure(pm, rho[i], e[i])
        p[i] = pr
        _, G1, _ = moduli(pm, T[i], 0.0)
        sigma = s[i].copy()
        if network.active(pm):
            network.stress_into(pm, B[i], T[i], s_net[i])
            G1 += network.modulus(pm, T[i])
            sigma += s_net[i]
        cs[i] = np.sqrt(c2 + 4.0 * G1 / (3.0 * rho[i]))
        for k in range(3):
            sigma[k, k] -= pr
        R[i] = artificial_stress(sigma, rho[i], num[nm.AS_EPS])
