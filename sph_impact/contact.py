"""Penalty contact of the particles with rigid surfaces: the sphere projectile and walls.

A particle is a ball of radius r_p = dx/2. Against a surface at gap g < 0 it feels
    F_n = k_i |g| n                              (potential k_i g^2 / 2, counted as contact energy)
    F_t = -min(mu F_n, m_i |v_t| / dt) v_t/|v_t|  (Coulomb, mu = 0.3 in the paper; the cap stops
                                                 sliding within a step instead of reversing it)
with v_t the tangential velocity relative to the surface. The friction power -F_t . v_t heats
the particle (the paper's contact with heat generation; all of it to the plate). The sphere gets
the reaction -sum F, of which only the component along its axis acts when it is constrained.
k_i = kappa m_i c_k^2 / (dx h): the layer of one particle compressed by |g| at the stiffness of
the target (c_k from its sound speed and the shock at the impact speed, :mod:`bodies`), so the
penetration stays a few percent of h at the shock pressure.
"""

import numpy as np
from numba import njit, prange

from sph_impact.state import State


@njit(cache=True, parallel=True)
def _surface(x, v, m, k, kind, point, normal, vel, radius, r_p, mu, dt, a, force, power,
             energy):
    """kind 0: sphere (point = centre, radius); kind 1: plane (point, unit normal)."""
    for i in prange(x.shape[0]):
        if k[i] <= 0.0:
            continue
        d0 = x[i, 0] - point[0]
        d1 = x[i, 1] - point[1]
        d2 = x[i, 2] - point[2]
        if kind == 0:
            dist = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            gap = dist - radius - r_p
            if gap >= 0.0 or dist == 0.0:
                continue
            n0, n1, n2 = d0 / dist, d1 / dist, d2 / dist
        else:
            gap = d0 * normal[0] + d1 * normal[1] + d2 * normal[2] - r_p
            if gap >= 0.0:
                continue
            n0, n1, n2 = normal[0], normal[1], normal[2]
        fn = -k[i] * gap
        u0 = v[i, 0] - vel[0]
        u1 = v[i, 1] - vel[1]
        u2 = v[i, 2] - vel[2]
        un = u0 * n0 + u1 * n1 + u2 * n2
        t0, t1, t2 = u0 - un * n0, u1 - un * n1, u2 - un * n2
        vt = np.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
        ft = 0.0
        if vt > 0.0 and mu > 0.0:
            ft = min(mu * fn, m[i] * vt / dt) / vt
        F0 = fn * n0 - ft * t0
        F1 = fn * n1 - ft * t1
        F2 = fn * n2 - ft * t2
        a[i, 0] += F0 / m[i]
        a[i, 1] += F1 / m[i]
        a[i, 2] += F2 / m[i]
        force[i, 0] += F0
        force[i, 1] += F1
        force[i, 2] += F2
        power[i] += ft * vt * vt
        energy[i] += 0.5 * k[i] * gap * gap


def apply(state: State, walls: np.ndarray, dt: float, friction: float, r_p: float) -> None:
    """Add the contact accelerations to state.a; update the sphere's acceleration, the
    contact energy and impulse, and heat the particles by friction over dt."""
    n = state.n
    force = np.zeros((n, 3))
    power = np.zeros(n)
    energy = np.zeros(n)
    sp = state.sphere
    if sp is not None and sp.active:
        _surface(state.x, state.v, state.m, state.k_contact, 0, sp.center, sp.center,
                 sp.velocity, sp.radius, r_p, friction, dt, state.a, force, power, energy)
        total = -force.sum(axis=0)
        if np.any(sp.axis):
            total = np.dot(total, sp.axis) * sp.axis
        sp.accel = total / sp.mass
    if sp is not None and not sp.active:
        sp.accel = np.zeros(3)
    for wall in walls:
        _surface(state.x, state.v, state.m, state.k_contact, 1, wall[:3], wall[3:], np.zeros(3),
                 0.0, r_p, friction, dt, state.a, force, power, energy)
    state.energy_contact = float(energy.sum())
    if np.any(power):
        dq = power * dt / state.m
        state.e += dq
        state.e_th += dq
        state.heat_friction += float(np.sum(power) * dt)
