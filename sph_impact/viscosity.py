"""Monaghan artificial viscosity (Monaghan & Gingold 1983) and artificial stress
(Monaghan 2000, JCP 159:290; Gray, Monaghan & Swift 2001, CMAME 190:6641).

Viscosity, for approaching pairs (v_ij . x_ij < 0):
    mu_ij = h v_ij . x_ij / (r_ij^2 + eta^2 h^2),
    Pi_ij = f_ij (-alpha c_ij mu_ij + beta mu_ij^2) / rho_ij      (bars: pair means)
with the Balsara (1995) switch f_ij = (f_i + f_j)/2, f_i = |div v| / (|div v| + |curl v| +
1e-4 c_i / h): 1 in a shock, 0 in isochoric plastic flow, where the unswitched viscosity of a
solid (~rho alpha c h |grad v|) would rival the flow stress and stiffen the material (the
Taylor bar shortens 10-15 % too little without it).
Artificial stress: in the principal frame of the Cauchy stress, R' = -eps sigma' / rho^2 for
each tensile principal stress sigma' > 0 (zero otherwise), rotated back; a pair feels
(R_i + R_j) f_ij^n with f_ij = W(r_ij) / W(dx). It repels particles only where the material is
in tension, which is where SPH clumps (the tensile instability).
"""

import numpy as np
from numba import njit, prange

from material import linalg3


@njit(cache=True, error_model="numpy")  # no division test: the sweeps vectorise it
def monaghan_pi(vdotx, r2, h, c_mean, rho_mean, alpha, beta, eta):
    """(Pi_ij [m^5/(kg s^2)], mu_ij [m/s]); zero for receding pairs (written without a branch:
    mu = 0 there)."""
    mu = h * min(vdotx, 0.0) / (r2 + eta * eta * h * h)
    return (-alpha * c_mean * mu + beta * mu * mu) / rho_mean, mu


@njit(cache=True, parallel=True)
def balsara(out, G, rho, cs, h):
    """Balsara factor of every particle into out (n,), from the velocity gradient
    L = G / rho (G (n, 3, 3) of sweep 1)."""
    for i in prange(G.shape[0]):
        ir = 1.0 / rho[i]
        div = abs(G[i, 0, 0] * ir + G[i, 1, 1] * ir + G[i, 2, 2] * ir)
        c0 = G[i, 2, 1] * ir - G[i, 1, 2] * ir
        c1 = G[i, 0, 2] * ir - G[i, 2, 0] * ir
        c2 = G[i, 1, 0] * ir - G[i, 0, 1] * ir
        out[i] = div / (div + np.sqrt(c0 * c0 + c1 * c1 + c2 * c2) + 1e-4 * cs[i] / h)


@njit(cache=True)
def artificial_stress(sigma, rho, eps):
    """R / rho^2: the tensor added to sigma / rho^2 in the momentum equation."""
    out = np.empty((3, 3))
    artificial_stress_into(out, sigma, rho, eps)
    return out


@njit(cache=True)
def artificial_stress_into(out, sigma, rho, eps):
    """:func:`artificial_stress` written into out (3, 3): the particle update's form. It
    allocates nothing for particles with no tensile principal stress, and takes the tensile
    part in closed form (:func:`tensile_part_into`), the Jacobi eigensolver only where that
    cannot: once the waves have passed most particles carry some tension (65 % of the bench
    case's after 25 steps), and Jacobi cost ~590 ns a particle against ~180."""
    for a in range(3):
        for b in range(3):
            out[a, b] = 0.0
    if eps == 0.0:
        return
    # Gershgorin: no principal stress can be tensile -> nothing to do (the common case early)
    bound = -np.inf
    for a in range(3):
        bound = max(bound, sigma[a, a] + abs(sigma[a, (a + 1) % 3]) + abs(sigma[a, (a + 2) % 3]))
    if bound <= 0.0:
        return
    r = -eps / (rho * rho)
    if tensile_part_into(out, sigma):
        for a in range(3):
            for b in range(3):
                out[a, b] *= r
        return
    lam, vec = linalg3.sym_eig(sigma)  # the FE kernels' Jacobi: one 3 x 3 eigensolver
    for a in range(3):
        for b in range(3):
            out[a, b] = 0.0
    for k in range(3):
        if lam[k] > 0.0:
            for a in range(3):
                for b in range(3):
                    out[a, b] += r * lam[k] * vec[a, k] * vec[b, k]


@njit(cache=True)
def tensile_part_into(out, s):
    """out = sum over the tensile principal values sigma_k > 0 of the symmetric s (3, 3) of
    sigma_k e_k (x) e_k, in closed form; returns False (out undefined) in the rare state
    where it cannot be trusted, for which the caller solves the eigenproblem.

    Principal values by the angle formula (Smith 1961, CACM 4:168); then at most one
    eigenvector: one tensile value l1 > 0 >= l2 gives l1 e1 e1, one compressive value
    l3 <= 0 < l2 gives s - l3 e3 e3. The eigenvector is the longest cross product of two
    rows of s - l I, and its value is taken again as its Rayleigh quotient w, clipped to
    the value's sign (the angle formula keeps only ~sqrt(eps) of two nearly equal values).
    Where l1 (or l3) nearly equals l2, e is ill-determined, but then both are near zero,
    and w, which lies between the extreme principal values, is too: the error stays below
    the size of those small values plus round-off (measured: ~1e-15 of |s| in general,
    1.5e-12 of |s| with principal values 1e-12, 0, -1)."""
    a00, a11, a22 = s[0, 0], s[1, 1], s[2, 2]
    a01, a02, a12 = s[0, 1], s[0, 2], s[1, 2]
    for a in range(3):
        for b in range(3):
            out[a, b] = 0.0
    q = (a00 + a11 + a22) / 3.0
    d0, d1, d2 = a00 - q, a11 - q, a22 - q
    p2 = d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * (a01 * a01 + a02 * a02 + a12 * a12)
    if p2 == 0.0:  # s = q I
        for a in range(3):
            out[a, a] = max(q, 0.0)
        return True
    p = np.sqrt(p2 / 6.0)
    ip = 1.0 / p
    b00, b11, b22, b01, b02, b12 = d0 * ip, d1 * ip, d2 * ip, a01 * ip, a02 * ip, a12 * ip
    half_det = 0.5 * (b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02)
                      + b02 * (b01 * b12 - b11 * b02))
    phi = np.arccos(min(max(half_det, -1.0), 1.0)) / 3.0
    l1 = q + 2.0 * p * np.cos(phi)  # largest
    l3 = q + 2.0 * p * np.cos(phi + 2.0 * np.pi / 3.0)  # smallest
    l2 = 3.0 * q - l1 - l3
    if l1 <= 0.0:
        return True
    if l3 > 0.0:
        for a in range(3):
            for b in range(3):
                out[a, b] = s[a, b]
        return True
    tensile_one = l2 <= 0.0
    v0, v1, v2, ok = _eigenvector(a00, a01, a02, a11, a12, a22, l1 if tensile_one else l3)
    if not ok:
        return False
    v = (v0, v1, v2)
    ray = (v0 * (a00 * v0 + a01 * v1 + a02 * v2) + v1 * (a01 * v0 + a11 * v1 + a12 * v2)
           + v2 * (a02 * v0 + a12 * v1 + a22 * v2))
    if tensile_one:
        w = max(ray, 0.0)
        for a in range(3):
            for b in range(3):
                out[a, b] = w * v[a] * v[b]
    else:
        w = min(ray, 0.0)
        for a in range(3):
            for b in range(3):
                out[a, b] = s[a, b] - w * v[a] * v[b]
    return True


@njit(cache=True)
def _eigenvector(a00, a01, a02, a11, a12, a22, lam):
    """(v0, v1, v2, ok): the unit null vector of the symmetric s - lam I (lam a principal
    value of s) as the longest cross product of two of its rows; ok = False when every
    cross product is exactly zero (or not finite)."""
    r00, r11, r22 = a00 - lam, a11 - lam, a22 - lam
    c0 = (a01 * a12 - a02 * r11, a02 * a01 - r00 * a12, r00 * r11 - a01 * a01)  # row0 x row1
    c1 = (a01 * r22 - a02 * a12, a02 * a02 - r00 * r22, r00 * a12 - a01 * a02)  # row0 x row2
    c2 = (r11 * r22 - a12 * a12, a12 * a02 - a01 * r22, a01 * a12 - r11 * a02)  # row1 x row2
    n0 = c0[0] * c0[0] + c0[1] * c0[1] + c0[2] * c0[2]
    n1 = c1[0] * c1[0] + c1[1] * c1[1] + c1[2] * c1[2]
    n2 = c2[0] * c2[0] + c2[1] * c2[1] + c2[2] * c2[2]
    best, n_best = c0, n0
    if n1 > n_best:
        best, n_best = c1, n1
    if n2 > n_best:
        best, n_best = c2, n2
    if not (n_best > 0.0 and np.isfinite(n_best)):
        return 0.0, 0.0, 0.0, False
    inv = 1.0 / np.sqrt(n_best)
    return best[0] * inv, best[1] * inv, best[2] * inv, True
