"""An independent continuum answer for the Taylor bar: axisymmetric explicit Lagrangian FE.

Run it through bench/taylor_axisym.py and bench/taylor_datasets.py (the command lines);
tests call :func:`solve`. It lives in sph_impact, whose code names the Numba cache, so an
edit here recompiles it.

Why it exists: the SPH bar ends 5-6 % longer than Johnson & Cook's 1983 copper tests at
every speed, a bias that survives refinement, viscosity off, another kernel and a smaller
CFL: the model's, not the SPH's. This solves the same problem -- the OFHC copper bar of
sph_impact/materials/ofhc_copper.toml on a rigid wall, frictionless or with Coulomb friction
-- with a method that shares none of SPH's numerics (no kernel, no neighbours, no artificial
stress, exact free surfaces) and all of its material: the Jaumann-rate deviator, the
Johnson–Cook radial return :func:`material.return_map.radial_return`, the Mie–Grüneisen
pressure and the temperature from plastic heat, called as sph_impact/strength.py calls them.
The converged answer here is the model's (docs/validation.md, Taylor bar).

Method (Belytschko, Liu & Moran, Nonlinear Finite Elements, 2000, ch. 4 and 6; Hughes 1980
for B-bar): 4-node quadrilaterals in (r, z) on the meridian plane, 2 x 2 Gauss points, the
volumetric rate at each point replaced by the element's mean (B-bar: no volumetric locking in
the isochoric plastic flow, no hourglass modes), one pressure per element; central-difference
time stepping with a lumped (row-sum) mass; a von Neumann-Richtmyer bulk viscosity in
compression (quadratic 1.5, linear 0.06, the usual explicit-code defaults) whose work heats;
the wall a kinematic constraint on the nodes (Coulomb friction on their radial velocity, or
none). Forces and kinematics at the current configuration (updated Lagrangian); the rate of
deformation at the midpoint configuration. Units SI inside; mm and m/s at the edges.

Output: final_length_mm (the bar's extent along the axis), foot_diameter_mm (the widest
section, the mushroom), wall_face_diameter_mm (the face that met the wall), energy balance
error in %, and the mesh per run.
"""

from __future__ import annotations

import time

import numpy as np
from numba import njit

from material import layout
from material.elasticity import moduli
from material.eos import midpoint_energy, pressure
from material.return_map import equivalent_rate, radial_return
from material.thermal import energy_from_temperature, temperature_from_energy
from sph_impact.case import (
    TAYLOR_D0_MM,
    TAYLOR_END_US,
    TAYLOR_L0_MM,
    TAYLOR_T0_K,
    TAYLOR_WALL_FRICTION,
    resolve_material,
)

# the bar, its temperature and end time: the SPH Taylor case's (docs/validation.md)
D0_MM, L0_MM, T0_K, END_US = TAYLOR_D0_MM, TAYLOR_L0_MM, TAYLOR_T0_K, TAYLOR_END_US
CFL = 0.3
Q_QUAD, Q_LIN = 1.5, 0.06
GAUSS = np.array([-1.0, 1.0]) / np.sqrt(3.0)
SX = np.array([-1.0, 1.0, 1.0, -1.0])  # the corners in (xi, eta)
SE = np.array([-1.0, -1.0, 1.0, 1.0])


def mesh(cells_radial: int, radius: float, length: float) -> tuple[np.ndarray, np.ndarray]:
    """Nodes (n, 2) as (r, z) and quads (ne, 4) counter-clockwise in (r, z); the axial cells
    as square as the bar allows."""
    nz = max(1, round(cells_radial * length / radius))
    r = np.linspace(0.0, radius, cells_radial + 1)
    z = np.linspace(0.0, length, nz + 1)
    rr, zz = np.meshgrid(r, z)
    nodes = np.column_stack([rr.ravel(), zz.ravel()])
    w = cells_radial + 1
    quads = [(j * w + i, j * w + i + 1, (j + 1) * w + i + 1, (j + 1) * w + i)
             for j in range(nz) for i in range(cells_radial)]
    return nodes, np.array(quads, dtype=np.int64)


@njit(cache=True)
def _shape(x, quad, xi, eta, out_dn):
    """Shape values N (a 4-tuple), derivatives d N / d(r, z) into out_dn (4, 2), radius and det J at
    (xi, eta) of the quad in configuration x."""
    sx, se = SX, SE
    N = (0.25 * (1.0 - xi) * (1.0 - eta), 0.25 * (1.0 + xi) * (1.0 - eta),
         0.25 * (1.0 + xi) * (1.0 + eta), 0.25 * (1.0 - xi) * (1.0 + eta))
    j00 = j01 = j10 = j11 = 0.0
    r = 0.0
    for a in range(4):
        dxi = 0.25 * sx[a] * (1.0 + se[a] * eta)
        deta = 0.25 * se[a] * (1.0 + sx[a] * xi)
        xr, xz = x[quad[a], 0], x[quad[a], 1]
        j00 += dxi * xr
        j01 += dxi * xz
        j10 += deta * xr
        j11 += deta * xz
        r += N[a] * xr
    det = j00 * j11 - j01 * j10
    for a in range(4):
        dxi = 0.25 * sx[a] * (1.0 + se[a] * eta)
        deta = 0.25 * se[a] * (1.0 + sx[a] * xi)
        out_dn[a, 0] = (j11 * dxi - j01 * deta) / det
        out_dn[a, 1] = (-j10 * dxi + j00 * deta) / det
    return N, r, det


@njit(cache=True)
def _volume(x, quad, gauss, dn):
    """2 pi int r dA of the quad."""
    v = 0.0
    for gi in range(2):
        for gj in range(2):
            _, r, det = _shape(x, quad, gauss[gi], gauss[gj], dn)
            v += 2.0 * np.pi * r * det
    return v


@njit(cache=True)
def lumped_mass(x, quads, rho0, gauss):
    """Row-sum nodal masses rho0 int N_a 2 pi r dA and element masses."""
    m = np.zeros(x.shape[0])
    me = np.zeros(quads.shape[0])
    dn = np.empty((4, 2))
    for e in range(quads.shape[0]):
        for gi in range(2):
            for gj in range(2):
                N, r, det = _shape(x, quads[e], gauss[gi], gauss[gj], dn)
                w = rho0 * 2.0 * np.pi * r * det
                me[e] += w
                for a in range(4):
                    m[quads[e, a]] += N[a] * w
    return m, me


@njit(cache=True)
def _element_update(p, e, quad, x_mid, x_new, v, vol_old, me, s, eps_p, e_th, T, e_int, pr, q,
                    dt, gauss, heat_out, f, dn, Lg, D, s1, wts, geo):
    """Element e over dt: B-bar rate of deformation at x_mid, Jaumann deviator and the shared
    radial return per Gauss point, density from the new volume, energy and the Mie–Grüneisen
    pressure as sph_impact/strength.py does them; then its nodal forces at x_new from the new
    stress, added to f (f = - sum_g B^T sigma 2 pi r det J, the hoop stress through N_a / r).
    Returns the new volume. Lg, D, s1, wts, dn and geo (4, 4, 4: per Gauss point N, d N / dr,
    d N / dz and (r, det J)) are the caller's scratch: no heap allocation per element."""
    Lg[:] = 0.0
    area = 0.0
    vol_rate = 0.0
    g = 0
    for gi in range(2):
        for gj in range(2):
            N, r, det = _shape(x_mid, quad, gauss[gi], gauss[gj], dn)
            L = Lg[g]
            hoop = 0.0
            for a in range(4):
                u, w = v[quad[a], 0], v[quad[a], 1]
                L[0, 0] += dn[a, 0] * u   # d v_r / d r
                L[0, 1] += dn[a, 1] * u   # d v_r / d z
                L[1, 0] += dn[a, 0] * w
                L[1, 1] += dn[a, 1] * w
                hoop += N[a] * u
            L[2, 2] = hoop / r
            wts[g] = r * det
            area += det
            vol_rate += r * det * (L[0, 0] + L[1, 1] + L[2, 2])
            g += 1
    wsum = wts[0] + wts[1] + wts[2] + wts[3]
    vol_rate /= wsum  # the element's mean volumetric rate (B-bar)
    vol_new = 0.0  # and the new configuration's shape functions, kept for the forces
    g = 0
    for gi in range(2):
        for gj in range(2):
            N, r, det = _shape(x_new, quad, gauss[gi], gauss[gj], dn)
            for a in range(4):
                geo[g, 0, a], geo[g, 1, a], geo[g, 2, a] = N[a], dn[a, 0], dn[a, 1]
            geo[g, 3, 0], geo[g, 3, 1] = r, det
            vol_new += 2.0 * np.pi * r * det
            g += 1
    rho1 = me / vol_new
    rho0_step = me / vol_old
    rho_m = 0.5 * (rho0_step + rho1)
    # bulk viscosity (compression only), length scale sqrt of the meridian area
    ell = np.sqrt(area)
    c_old = np.sqrt(max(pressure(p, rho0_step, e_int[e])[1], 1.0))
    q_new = 0.0
    if vol_rate < 0.0:
        q_new = rho1 * (Q_QUAD * Q_QUAD * ell * ell * vol_rate * vol_rate
                        - Q_LIN * ell * c_old * vol_rate)
    work_dev = 0.0
    heat = 0.0
    for g in range(4):
        L = Lg[g]
        for a in range(3):
            for b in range(3):
                D[a, b] = 0.5 * (L[a, b] + L[b, a])
        tr = (L[0, 0] + L[1, 1] + L[2, 2]) / 3.0
        for a in range(3):
            D[a, a] -= tr  # the deviator: B-bar changes only the volumetric part
        rate = equivalent_rate(D, 1.0)
        s0 = s[e, g]
        _, Gm, _ = moduli(p, T[e, g], rate)
        w01 = 0.5 * (L[0, 1] - L[1, 0])  # the meridian spin
        for a in range(3):
            for b in range(3):
                ws = 0.0
                if a == 0:
                    ws = w01 * s0[1, b]
                elif a == 1:
                    ws = -w01 * s0[0, b]
                sw = 0.0
                if b == 1:
                    sw = s0[a, 0] * w01
                elif b == 0:
                    sw = -s0[a, 1] * w01
                s1[a, b] = s0[a, b] + dt * (2.0 * Gm * D[a, b] + ws - sw)
        eps_p[e, g], dg = radial_return(p, s1, eps_p[e, g], dt, T[e, g], Gm, rate * dt)
        ss = 0.0
        sd = 0.0
        for a in range(3):
            for b in range(3):
                ss += s1[a, b] * s1[a, b]
                sd += 0.5 * (s0[a, b] + s1[a, b]) * D[a, b]
                s0[a, b] = s1[a, b]
        dwp = np.sqrt(1.5 * ss) * dg / rho_m
        q_heat = 0.5 * (q[e] + q_new) * (-vol_rate) * dt / rho_m
        e_th[e, g] += p[layout.BETA] * dwp + q_heat
        T[e, g] = temperature_from_energy(p, e_th[e, g])
        wg = wts[g] / wsum
        work_dev += wg * sd * dt / rho_m
        heat += wg * q_heat
    # energy: e1 = e0 + deviatoric work - (p_mid + q_mid) dV / M, the shared midpoint solve
    dv_m = (vol_new - vol_old) / me
    e1 = midpoint_energy(p, rho1, e_int[e] + work_dev - 0.5 * (q[e] + q_new) * dv_m, pr[e],
                         e_int[e], dv_m)
    e_int[e] = e1
    pr[e] = pressure(p, rho1, e1)[0]
    q[e] = q_new
    heat_out[0] += heat * me
    pq = pr[e] + q_new
    for g in range(4):
        sg = s[e, g]
        srr, szz, stt, srz = sg[0, 0] - pq, sg[1, 1] - pq, sg[2, 2] - pq, sg[0, 1]
        r, det = geo[g, 3, 0], geo[g, 3, 1]
        w = 2.0 * np.pi * r * det
        for a in range(4):
            Na, dr, dz = geo[g, 0, a], geo[g, 1, a], geo[g, 2, a]
            f[quad[a], 0] -= w * (dr * srr + dz * srz + Na / r * stt)
            f[quad[a], 1] -= w * (dr * srz + dz * szz)
    return vol_new


@njit(cache=True)
def _min_length(x, quads):
    """Shortest altitude-like length of the quads: area over the longer diagonal."""
    lmin = np.inf
    for e in range(quads.shape[0]):
        a, b, c, d = quads[e]
        d1 = np.hypot(x[c, 0] - x[a, 0], x[c, 1] - x[a, 1])
        d2 = np.hypot(x[d, 0] - x[b, 0], x[d, 1] - x[b, 1])
        area = 0.5 * abs((x[c, 0] - x[a, 0]) * (x[d, 1] - x[b, 1])
                         - (x[d, 0] - x[b, 0]) * (x[c, 1] - x[a, 1]))
        lmin = min(lmin, area / max(d1, d2))
    return lmin


@njit(cache=True)
def run_kernel(p, x, quads, v, m, me, s, eps_p, e_th, T, e_int, pr, q, t_end, cfl, gauss,
               c_max, mu):
    """Central differences to t_end; the wall z = 0 holds the nodes out, with Coulomb friction
    mu on the radial velocity of the nodes it holds (the friction impulse at most mu times
    the normal one; its heat leaves the bar, as sph_impact gives it to the wall).
    Returns (steps, time reached, bulk-viscosity heat [J], wall impulse [N s], kinetic energy
    taken by the wall constraint [J])."""
    n = x.shape[0]
    f = np.zeros((n, 2))
    vol = np.empty(quads.shape[0])
    dn = np.empty((4, 2))
    for e in range(quads.shape[0]):
        vol[e] = _volume(x, quads[e], gauss, dn)
    x_mid = np.empty_like(x)
    x_new = np.empty_like(x)
    heat = np.zeros(1)
    Lg = np.empty((4, 3, 3))
    D = np.empty((3, 3))
    s1 = np.empty((3, 3))
    wts = np.empty(4)
    geo = np.empty((4, 4, 4))
    # f = 0 at t = 0: the bar starts unstressed; each step's element loop refills it
    t = 0.0
    steps = 0
    impulse = 0.0
    loss = 0.0  # kinetic energy the wall constraint takes (a node stopped in one step)
    dt_prev = 0.0  # v starts at t = 0, not at -dt/2
    while t < t_end:
        vmax = 0.0
        for k in range(n):
            vmax = max(vmax, np.hypot(v[k, 0], v[k, 1]))
        dt = min(cfl * _min_length(x, quads) / (c_max + vmax), t_end - t)
        dtk = 0.5 * (dt_prev + dt)  # the kick spans half of each neighbouring step
        # v^{n+1/2}, then the constraints: the axis and the wall
        for k in range(n):
            w_prev = v[k, 1]
            v[k, 0] += dtk * f[k, 0] / m[k]
            v[k, 1] += dtk * f[k, 1] / m[k]
            if x[k, 0] == 0.0:
                v[k, 0] = 0.0
            if x[k, 1] + dt * v[k, 1] < 0.0:
                w_new = -x[k, 1] / dt
                impulse += m[k] * (w_new - v[k, 1])
                # the kinetic energy a node brings to the wall is lost there (inelastic node
                # impact); a node resting on it (w_prev = w_new = 0) loses nothing
                loss += 0.5 * m[k] * max(w_prev * w_prev - w_new * w_new, 0.0)
                du = mu * (w_new - v[k, 1])  # friction velocity change, at most |u|
                u = v[k, 0]
                u_new = u - min(du, u) if u > 0.0 else u + min(du, -u)
                # friction work: the friction impulse times the slip velocity it leaves
                # (a node held fast does no work; one sliding does m |du| |u| per step)
                loss += m[k] * abs(u - u_new) * abs(u_new)
                v[k, 0] = u_new
                v[k, 1] = w_new
        for k in range(n):
            for c in range(2):
                x_mid[k, c] = x[k, c] + 0.5 * dt * v[k, c]
                x_new[k, c] = x[k, c] + dt * v[k, c]
        f[:] = 0.0
        for e in range(quads.shape[0]):
            vol[e] = _element_update(p, e, quads[e], x_mid, x_new, v, vol[e], me[e], s, eps_p,
                                     e_th, T, e_int, pr, q, dt, gauss, heat, f, dn, Lg, D, s1,
                                     wts, geo)
        x[:] = x_new
        t += dt
        dt_prev = dt
        steps += 1
    return steps, t, heat[0], impulse, loss


def solve(velocity_m_s: float, cells_radial: int, end_us: float = END_US,
          friction: float = TAYLOR_WALL_FRICTION, material: str = "ofhc_copper",
          keep_fields: bool = False, diameter_mm: float = D0_MM, length_mm: float = L0_MM,
          temperature_K: float = T0_K) -> dict:
    """The bar at velocity_m_s [m/s] with cells_radial cells across the radius, on a wall
    with Coulomb friction `friction` (0: frictionless; the default is the SPH Taylor case's).
    The bar is docs/validation.md's unless diameter_mm, length_mm and temperature_K say
    otherwise (bench/taylor_datasets.py runs the other published tests).
    keep_fields: add "fields" (nodes, quads, velocities, masses, the deviator and plastic
    strain per Gauss point, the pressure per element) for tests."""
    mat = resolve_material(material, None, "taylor_axisym", "material")
    p = mat.packed()
    rho0 = p[layout.RHO]
    T0 = temperature_K
    x, quads = mesh(cells_radial, 0.5 * diameter_mm * 1e-3, length_mm * 1e-3)
    ne = quads.shape[0]
    m, me = lumped_mass(x, quads, rho0, GAUSS)
    v = np.zeros_like(x)
    v[:, 1] = -velocity_m_s
    s = np.zeros((ne, 4, 3, 3))
    eps_p = np.zeros((ne, 4))
    e_th = np.full((ne, 4), energy_from_temperature(p, T0))
    T = np.full((ne, 4), T0)
    e_int = np.zeros(ne)
    pr = np.zeros(ne)
    q = np.zeros(ne)
    K, G, _ = moduli(p, T0, 0.0)
    c_max = float(np.sqrt((K + 4.0 * G / 3.0) / rho0)) * 1.2  # headroom for compression
    ke0 = 0.5 * float(m.sum()) * velocity_m_s ** 2
    t0 = time.perf_counter()
    steps, t, heat_q, impulse, wall_loss = run_kernel(
        p, x, quads, v, m, me, s, eps_p, e_th, T, e_int, pr, q, end_us * 1e-6, CFL, GAUSS,
        c_max, friction)
    wall_s = time.perf_counter() - t0
    ke = 0.5 * float(np.sum(m[:, None] * v * v))
    internal = float(np.sum(me * e_int))
    bottom = slice(0, cells_radial + 1)  # the nodes that started on the wall
    out = {
        "velocity_m_s": velocity_m_s, "cells_radial": cells_radial, "elements": ne,
        "diameter_mm": diameter_mm, "length_mm": length_mm, "temperature_K": T0,
        "wall_friction": friction,
        "steps": int(steps), "end_us": t * 1e6, "wall_s": wall_s,
        "final_length_mm": float(x[:, 1].max() - x[:, 1].min()) * 1e3,
        # the mushroom: the widest section, which with wall friction is not the face on the
        # wall but a bulge just above it (0.5 mm up at 130 m/s, friction 0.3)
        "foot_diameter_mm": 2.0 * float(x[:, 0].max()) * 1e3,
        "wall_face_diameter_mm": 2.0 * float(x[bottom, 0].max()) * 1e3,
        "max_plastic_strain": float(eps_p.max()),
        "max_temperature_K": float(T.max()),
        "kinetic_J": ke, "internal_J": internal, "kinetic0_J": ke0,
        "wall_constraint_loss_J": wall_loss,
        "energy_balance_error_pct": 100.0 * (ke + internal + wall_loss - ke0) / ke0,
        "bulk_viscosity_heat_J": heat_q,
        "residual_velocity_m_s": float(np.sum(m * v[:, 1]) / m.sum()),
        "wall_impulse_N_s": impulse,
    }
    if keep_fields:
        out["fields"] = {"x": x, "quads": quads, "v": v, "m": m, "s": s, "eps_p": eps_p,
                         "pressure": pr}
    return out
