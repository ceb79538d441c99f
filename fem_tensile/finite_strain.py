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
from material.return_map import update

_EQUAL_EIG = 1e-10  # relative gap below which two eigenvalues are treated as equal


@njit(cache=True)
def log_derivative(lam, vecs):
    """d ln(b) / d b (3, 3, 3, 3) for symmetric b = sum lam_a n_a n_a (vecs[:, a] = n_a)."""
    theta = np.empty((3, 3))
    for a in range(3):
        for b in range(3):
            gap = lam[a] - lam[b]
            if abs(gap) <= _EQUAL_EIG * max(lam[a], lam[b]):
                theta[a, b] = 2.0 / (lam[a] + lam[b])
            else:
                theta[a, b] = (np.log(lam[a]) - np.log(lam[b])) / gap
    L = np.zeros((3, 3, 3, 3))
    for a in range(3):
        for b in range(3):
            t = theta[a, b]
            na, nb = vecs[:, a], vecs[:, b]
            for i in range(3):
                for j in range(3):
                    tij = t * na[i] * nb[j]
                    for k in range(3):
                        for m in range(3):
                            L[i, j, k, m] += tij * 0.5 * (na[k] * nb[m] + nb[k] * na[m])
    return L


@njit(cache=True)
def _spectral(values, vecs):
    """sum_a values[a] n_a (x) n_a"""
    out = np.zeros((3, 3))
    for a in range(3):
        for i in range(3):
            for j in range(3):
                out[i, j] += values[a] * vecs[i, a] * vecs[j, a]
    return out


@njit(cache=True)
def point_update(p, F, cp_inv, eps_e_old, eps_p_old, dt, T, with_tangent):
    """One quadrature point. Returns P (3, 3), dP/dF (3, 3, 3, 3) (a (1, 1, 1, 1) zero
    unless asked), new Cp^-1, new elastic log strain, new plastic strain and the Kirchhoff
    stress."""
    Fc = linalg3.mul(F, cp_inv)
    lam, vecs = linalg3.sym_eig(linalg3.mul_abt(Fc, F))
    half_log = 0.5 * np.log(lam)
    eps_tr = _spectral(half_log, vecs)
    tau, eps_e, eps_p, D = update(p, eps_e_old, eps_p_old, eps_tr - eps_e_old, dt, T,
                                  with_tangent)
    # eps_e is coaxial with eps_tr (radial return): exponentiate in the same eigenbasis.
    ee_principal = np.empty(3)
    for a in range(3):
        acc = 0.0
        for i in range(3):
            for j in range(3):
                acc += vecs[i, a] * eps_e[i, j] * vecs[j, a]
        ee_principal[a] = np.exp(2.0 * acc)
    be = _spectral(ee_principal, vecs)
    F_inv = linalg3.inv(F)
    cp_inv_new = linalg3.mul_abt(linalg3.mul(F_inv, be), F_inv)
    P = linalg3.mul_abt(tau, F_inv)
    A = np.zeros((3, 3, 3, 3) if with_tangent else (1, 1, 1, 1))
    if with_tangent:
        L = log_derivative(lam, vecs)
        # dE_mn/dF_kl = sum_q L_mnkq (F Cp^-1)_ql
        dE = np.zeros((3, 3, 3, 3))
        for m in range(3):
            for n in range(3):
                for k in range(3):
                    for l in range(3):
                        acc = 0.0
                        for q in range(3):
                            acc += L[m, n, k, q] * Fc[q, l]
                        dE[m, n, k, l] = acc
        dtau = np.zeros((3, 3, 3, 3))
        for i in range(3):
            for j in range(3):
                for m in range(3):
                    for n in range(3):
                        d = D[i, j, m, n]
                        if d != 0.0:
                            for k in range(3):
                                for l in range(3):
                                    dtau[i, j, k, l] += d * dE[m, n, k, l]
        # P_ij = tau_im Finv_jm:  dP_ij/dF_kl = dtau_im/dF_kl Finv_jm - tau_im Finv_jk Finv_lm
        for i in range(3):
            for j in range(3):
                for k in range(3):
                    for l in range(3):
                        acc = 0.0
                        for m in range(3):
                            acc += (dtau[i, m, k, l] * F_inv[j, m]
                                    - tau[i, m] * F_inv[j, k] * F_inv[l, m])
                        A[i, j, k, l] = acc
    return P, A, cp_inv_new, eps_e, eps_p, tau
