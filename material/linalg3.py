"""3 x 3 linear algebra in plain loops, for the FE and SPH kernels alike: a BLAS/LAPACK call
costs more than the arithmetic at this size.

The products write into the caller's array (``_into``): the FE element kernel runs them at
every quadrature point, where a new 3 x 3 array (~24 ns on the CI host) costs as much as the
product itself. :func:`sym_eig` allocates and calls :func:`sym_eig_into`, for callers that
run it rarely (the SPH artificial stress's fallback).
"""

import numpy as np
from numba import njit


@njit(cache=True)
def mul_into(a, b, out):
    """out = a @ b (out must not be a or b)"""
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j]


@njit(cache=True)
def mul_abt_into(a, b, out):
    """out = a @ b.T (out must not be a or b)"""
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[j, 0] + a[i, 1] * b[j, 1] + a[i, 2] * b[j, 2]


@njit(cache=True)
def det(a):
    return (a[0, 0] * (a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1])
            - a[0, 1] * (a[1, 0] * a[2, 2] - a[1, 2] * a[2, 0])
            + a[0, 2] * (a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0]))


@njit(cache=True)
def inv_into(a, out):
    """out = a^-1 (out must not be a)"""
    d = det(a)
    out[0, 0] = (a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1]) / d
    out[0, 1] = (a[0, 2] * a[2, 1] - a[0, 1] * a[2, 2]) / d
    out[0, 2] = (a[0, 1] * a[1, 2] - a[0, 2] * a[1, 1]) / d
    out[1, 0] = (a[1, 2] * a[2, 0] - a[1, 0] * a[2, 2]) / d
    out[1, 1] = (a[0, 0] * a[2, 2] - a[0, 2] * a[2, 0]) / d
    out[1, 2] = (a[0, 2] * a[1, 0] - a[0, 0] * a[1, 2]) / d
    out[2, 0] = (a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0]) / d
    out[2, 1] = (a[0, 1] * a[2, 0] - a[0, 0] * a[2, 1]) / d
    out[2, 2] = (a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]) / d


@njit(cache=True)
def sym_eig(a):
    """Eigenvalues and eigenvectors (columns) of a symmetric 3 x 3 matrix: (lam, v)."""
    lam, v, m = np.empty(3), np.empty((3, 3)), np.empty((3, 3))
    sym_eig_into(a, lam, v, m)
    return lam, v


@njit(cache=True)
def sym_eig_into(a, lam, v, m):
    """Eigenvalues into lam (3,) and eigenvectors (columns) into v (3, 3) of a symmetric
    3 x 3 matrix a, by cyclic Jacobi; m (3, 3) is the working copy (not a itself).

    Converges quadratically; stops when the off-diagonal part is below 1e-15 of the norm.
    Each rotation updates only the entries it changes (Numerical Recipes' form: a_pp -= t a_pq,
    a_qq += t a_pq, a_pq = 0, the third row and column rotated).
    """
    scale2 = 0.0
    for i in range(3):
        for j in range(3):
            m[i, j] = 0.5 * (a[i, j] + a[j, i])
            scale2 += m[i, j] * m[i, j]
            v[i, j] = 1.0 if i == j else 0.0
    tol2 = 1e-30 * scale2  # (1e-15 * scale)^2
    for _ in range(30):
        if m[0, 1] ** 2 + m[0, 2] ** 2 + m[1, 2] ** 2 <= tol2:
            break
        for p, q, r in ((0, 1, 2), (0, 2, 1), (1, 2, 0)):
            apq = m[p, q]
            if apq == 0.0:
                continue
            theta = (m[q, q] - m[p, p]) / (2.0 * apq)
            t = (np.sign(theta) / (abs(theta) + np.sqrt(theta * theta + 1.0)) if theta != 0.0
                 else 1.0)
            c = 1.0 / np.sqrt(t * t + 1.0)
            s = t * c
            m[p, p] -= t * apq
            m[q, q] += t * apq
            m[p, q] = m[q, p] = 0.0
            arp, arq = m[r, p], m[r, q]
            m[r, p] = m[p, r] = c * arp - s * arq
            m[r, q] = m[q, r] = s * arp + c * arq
            for k in range(3):
                vkp, vkq = v[k, p], v[k, q]
                v[k, p], v[k, q] = c * vkp - s * vkq, s * vkp + c * vkq
    for i in range(3):
        lam[i] = m[i, i]
