"""Finite-strain wrapper of the shared material update (multiplicative plasticity, log strain).

Per quadrature point, with the plastic metric Cp^-1 stored (de Souza Neto et al. 2008, ch. 14):

    b_trial = F Cp^-1 F^T,  eps_trial = 1/2 ln b_trial          (Hencky trial strain)
    tau, eps_e = material.return_map.update(..., eps_trial - eps_e_old, ...)
    Cp^-1_new = F^-1 exp(2 eps_e) F^-T,   P = tau F^-T

and the consistent tangent dP/dF = D : dE/dF chained with d(F^-T)/dF, where
dE/dF uses the derivative of the symmetric tensor logarithm in the eigenbasis of b_trial
(Daleckii–Krein: theta_ab = (ln l_a - ln l_b) / (l_a - l_b), 1 / l_a when l_a = l_b).
"""

import numpy as np
from numba import njit

from material import linalg3
from material.return_map import update_into

_EQUAL_EIG = 1e-10  # relative gap below which two eigenvalues are treated as equal

# Scratch of one point update: WORK_3x3 3 x 3 matrices and WORK_3x3x3x3 fourth-order tensors,
# made once per block of elements by the caller (a new small array per point cost ~40 % of a
# residual evaluation).
WORK_3x3 = 6
WORK_3x3x3x3 = 4


@njit(cache=True)
def log_derivative_into(lam, vecs, L):
    """L (3, 3, 3, 3) = d ln(b) / d b for symmetric b = sum lam_a n_a n_a (vecs[:, a] = n_a)."""
    L[:] = 0.0
    for a in range(3):
        for b in range(3):
            gap = lam[a] - lam[b]
            if abs(gap) <= _EQUAL_EIG * max(lam[a], lam[b]):
                t = 2.0 / (lam[a] + lam[b])
            else:
                t = (np.log(lam[a]) - np.log(lam[b])) / gap
            na, nb = vecs[:, a], vecs[:, b]
            for i in range(3):
                for j in range(3):
                    tij = t * na[i] * nb[j]
                    for k in range(3):
                        for m in range(3):
                            L[i, j, k, m] += tij * 0.5 * (na[k] * nb[m] + nb[k] * na[m])


@njit(cache=True)
def log_derivative(lam, vecs):
    """d ln(b) / d b (3, 3, 3, 3), as :func:`log_derivative_into`."""
    L = np.empty((3, 3, 3, 3))
    log_derivative_into(lam, vecs, L)
    return L


@njit(cache=True)
def _spectral_into(values, vecs, out):
    """out = sum_a values[a] n_a (x) n_a"""
    for i in range(3):
        for j in range(3):
            out[i, j] = (values[0] * vecs[i, 0] * vecs[j, 0] + values[1] * vecs[i, 1] * vecs[j, 1]
                         + values[2] * vecs[i, 2] * vecs[j, 2])


@njit(cache=True)
def point_update_into(p, F, cp_inv, eps_e_old, eps_p_old, dt, T, with_tangent, w33, w3333,
                      P, A, cp_inv_new, eps_e_new, tau):
    """One quadrature point into the caller's arrays: P (3, 3), dP/dF A (3, 3, 3, 3; not
    touched unless with_tangent), new Cp^-1, new elastic log strain and the Kirchhoff stress;
    returns the new plastic strain. w33 (WORK_3x3, 3, 3), w3333 (WORK_3x3x3x3, 3, 3, 3, 3):
    scratch."""
    Fc, b, vecs, m, F_inv, lam3 = w33[0], w33[1], w33[2], w33[3], w33[4], w33[5]
    lam, values = lam3[0], lam3[1]
    linalg3.mul_into(F, cp_inv, Fc)
    linalg3.mul_abt_into(Fc, F, b)
    linalg3.sym_eig_into(b, lam, vecs, m)
    for a in range(3):
        values[a] = 0.5 * np.log(lam[a])
    deps = b  # the trial strain increment eps_tr - eps_e_old (b_trial no longer needed)
    _spectral_into(values, vecs, deps)
    for i in range(3):
        for j in range(3):
            deps[i, j] -= eps_e_old[i, j]
    D = w3333[3]
    eps_p = update_into(p, eps_e_old, eps_p_old, deps, dt, T, tau, eps_e_new, D, with_tangent)
    # eps_e is coaxial with eps_tr (radial return): exponentiate in the same eigenbasis.
    for a in range(3):
        acc = 0.0
        for i in range(3):
            for j in range(3):
                acc += vecs[i, a] * eps_e_new[i, j] * vecs[j, a]
        values[a] = np.exp(2.0 * acc)
    be = m
    _spectral_into(values, vecs, be)
    linalg3.inv_into(F, F_inv)
    linalg3.mul_into(F_inv, be, deps)  # deps is spent: F^-1 b_e
    linalg3.mul_abt_into(deps, F_inv, cp_inv_new)
    linalg3.mul_abt_into(tau, F_inv, P)
    if not with_tangent:
        return eps_p
    L, dE, dtau = w3333[0], w3333[1], w3333[2]
    log_derivative_into(lam, vecs, L)
    # dE_mn/dF_kl = sum_q L_mnkq (F Cp^-1)_ql
    for m_ in range(3):
        for n in range(3):
            for k in range(3):
                for l in range(3):
                    acc = 0.0
                    for q in range(3):
                        acc += L[m_, n, k, q] * Fc[q, l]
                    dE[m_, n, k, l] = acc
    dtau[:] = 0.0
    for i in range(3):
        for j in range(3):
            for m_ in range(3):
                for n in range(3):
                    d = D[i, j, m_, n]
                    if d != 0.0:
                        for k in range(3):
                            for l in range(3):
                                dtau[i, j, k, l] += d * dE[m_, n, k, l]
    # P_ij = tau_im Finv_jm:  dP_ij/dF_kl = dtau_im/dF_kl Finv_jm - tau_im Finv_jk Finv_lm
    for i in range(3):
        for j in range(3):
            for k in range(3):
                for l in range(3):
                    acc = 0.0
                    for m_ in range(3):
                        acc += (dtau[i, m_, k, l] * F_inv[j, m_]
                                - tau[i, m_] * F_inv[j, k] * F_inv[l, m_])
                    A[i, j, k, l] = acc
    return eps_p


@njit(cache=True)
def point_update(p, F, cp_inv, eps_e_old, eps_p_old, dt, T, with_tangent):
    """One quadrature point. Returns P (3, 3), dP/dF (3, 3, 3, 3) (a (1, 1, 1, 1) zero
    unless asked), new Cp^-1, new elastic log strain, new plastic strain and the Kirchhoff
    stress."""
    P, cp_inv_new, eps_e_new, tau = (np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3)),
                                     np.empty((3, 3)))
    A = np.zeros((3, 3, 3, 3) if with_tangent else (1, 1, 1, 1))
    eps_p = point_update_into(p, F, cp_inv, eps_e_old, eps_p_old, dt, T, with_tangent,
                              np.empty((WORK_3x3, 3, 3)), np.empty((WORK_3x3x3x3, 3, 3, 3, 3)),
                              P, A, cp_inv_new, eps_e_new, tau)
    return P, A, cp_inv_new, eps_e_new, eps_p, tau
