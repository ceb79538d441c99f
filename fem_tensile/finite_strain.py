"""Finite-strain wrapper of the shared material update (multiplicative plasticity, log strain).

Per quadrature point, with the plastic metric Cp^-1 stored (de Souza Neto et al. 2008, ch. 14):

    b_trial = F Cp^-1 F^T,  eps_trial = 1/2 ln b_trial          (Hencky trial strain)
    tau, eps_e = material.return_map.update(..., eps_trial - eps_e_old, ...)
    Cp^-1_new = F^-1 exp(2 eps_e) F^-T,   P = tau F^-T

and the consistent tangent dP/dF = D : dE/dF chained with d(F^-T)/dF, where
dE/dF uses the derivative of the symmetric tensor logarithm in the eigenbasis of b_trial
(Daleckii–Krein: theta_ab = (ln l_a - ln l_b) / (l_a - l_b), 1 / l_a when l_a = l_b).

With a transient network (material/network.py) each point also carries its conformation B
and the deformation gradient of the last converged step, F_old: over the step B is convected
by F F_old^-1 and relaxed (network.convect_conformation), and the network's Kirchhoff stress
J G_N dev(B) adds to Johnson–Cook's in P and in the tangent, which differentiates the
convection exactly (the relaxation factor is fixed in a step: T is). The Kirchhoff stress
returned for the plastic heating stays Johnson–Cook's alone. Without a network B stays I and
the arithmetic is Johnson–Cook's, bit for bit.
"""

import numpy as np
from numba import njit

from material import linalg3, network
from material.return_map import update_into

_EQUAL_EIG = 1e-10  # relative gap below which two eigenvalues are treated as equal

# Scratch of one point update: WORK_3x3 3 x 3 matrices and WORK_3x3x3x3 fourth-order tensors,
# made once per block of elements by the caller (a new small array per point cost ~40 % of a
# residual evaluation).
WORK_3x3 = 17  # 9 for Johnson–Cook, 8 for the network
WORK_3x3x3x3 = 3


@njit(cache=True)
def _log_divided_difference(lam, a, b):
    """theta_ab = (ln l_a - ln l_b) / (l_a - l_b), its limit 1 / l_a for l_a = l_b."""
    gap = lam[a] - lam[b]
    if abs(gap) <= _EQUAL_EIG * max(lam[a], lam[b]):
        return 2.0 / (lam[a] + lam[b])
    return (np.log(lam[a]) - np.log(lam[b])) / gap


@njit(cache=True)
def trial_strain_derivative_into(lam, vecs, Fc, dE, u, S, X):
    """dE (3, 3, 3, 3) = d eps_trial_mn / dF_kl for eps_trial = 1/2 ln(b), b = Fc F^T with
    b = sum lam_a n_a n_a (vecs[:, a] = n_a) and Fc = F Cp^-1; u, S, X (3, 3): scratch.

    With d ln b / d b = sum_ab theta_ab n_a n_b (x) sym(n_a n_b) and db/dF through Fc,
    dE = sum_ab theta_ab n_a n_b (x) 1/2 (n_a u_b + n_b u_a) with u_a = Fc^T n_a; a pair
    (a, b) and its mirror share theta and the second factor, so the six pairs a <= b each
    add theta (n_a n_b + n_b n_a) (x) X_ab, X_ab = 1/2 (n_a u_b + n_b u_a), halved for
    a = b: 486 products where the full d ln b / d b and its contraction with Fc took ~5000."""
    for a in range(3):
        for l in range(3):
            u[l, a] = Fc[0, l] * vecs[0, a] + Fc[1, l] * vecs[1, a] + Fc[2, l] * vecs[2, a]
    dE[:] = 0.0
    for a in range(3):
        for b in range(a, 3):
            t = _log_divided_difference(lam, a, b) * (0.5 if a == b else 1.0)
            for i in range(3):
                for j in range(3):
                    S[i, j] = t * (vecs[i, a] * vecs[j, b] + vecs[i, b] * vecs[j, a])
                    X[i, j] = 0.5 * (vecs[i, a] * u[j, b] + vecs[i, b] * u[j, a])
            for m in range(3):
                for n in range(3):
                    smn = S[m, n]
                    for k in range(3):
                        for l in range(3):
                            dE[m, n, k, l] += smn * X[k, l]


@njit(cache=True)
def _spectral_into(values, vecs, out):
    """out = sum_a values[a] n_a (x) n_a"""
    for i in range(3):
        for j in range(3):
            out[i, j] = (values[0] * vecs[i, 0] * vecs[j, 0] + values[1] * vecs[i, 1] * vecs[j, 1]
                         + values[2] * vecs[i, 2] * vecs[j, 2])


@njit(cache=True)
def _network_into(p, F, F_old, B_old, dt, T, with_tangent, w, B_new, tau_net, dtau):
    """The network over the step to F: its new conformation into B_new, its Kirchhoff stress
    J G_N dev(B_new) into tau_net, and with_tangent its derivative in F added to dtau
    (3, 3, 3, 3). w: (8, 3, 3) scratch."""
    F_rel, M, FM, t = w[0], w[1], w[2], w[3]
    work = w[4:8]
    linalg3.inv_into(F_old, t)
    linalg3.mul_into(F, t, F_rel)
    network.convect_conformation(p, B_old, F_rel, dt, T, B_new, work)
    G = network.modulus(p, T)
    J = linalg3.det(F)
    GJ = G * J
    third = (B_new[0, 0] + B_new[1, 1] + B_new[2, 2]) / 3.0
    for i in range(3):
        for j in range(3):
            tau_net[i, j] = GJ * (B_new[i, j] - (third if i == j else 0.0))
    if not with_tangent:
        return
    # B_new = I + h (F M F^T - I) with M = F_old^-1 B1 F_old^-T, B1 the half-relaxed B_old:
    # dB_ij/dF_kl = h (d_ik (F M)_jl + (F M)_il d_jk), d tr B / dF_kl = 2 h (F M)_kl
    h = np.exp(-0.5 * dt / network.relaxation_time(p, T))
    linalg3.mul_into(t, work[0], FM)  # work[0]: B1, left there by convect_conformation
    linalg3.mul_abt_into(FM, t, M)
    linalg3.mul_into(F, M, FM)
    F_inv = w[3]
    linalg3.inv_into(F, F_inv)
    for i in range(3):
        for j in range(3):
            for k in range(3):
                for l in range(3):
                    dB = h * ((FM[j, l] if i == k else 0.0) + (FM[i, l] if j == k else 0.0))
                    if i == j:
                        dB -= 2.0 * h * FM[k, l] / 3.0
                    dtau[i, j, k, l] += tau_net[i, j] * F_inv[l, k] + GJ * dB


@njit(cache=True)
def point_update_into(p, F, cp_inv, eps_e_old, eps_p_old, dt, T, with_tangent, w33, w3333,
                      P, A, cp_inv_new, eps_e_new, tau, F_old, B_old, B_new):
    """One quadrature point into the caller's arrays: P (3, 3), dP/dF A (3, 3, 3, 3; not
    touched unless with_tangent), new Cp^-1, new elastic log strain, the Johnson–Cook
    Kirchhoff stress and the network's new conformation B_new (B_old copied without a
    network; F_old: the last converged step's F); returns the new plastic strain.
    w33 (WORK_3x3, 3, 3), w3333 (WORK_3x3x3x3, 3, 3, 3, 3): scratch."""
    Fc, b, vecs, m, F_inv, lam3 = w33[0], w33[1], w33[2], w33[3], w33[4], w33[5]
    lam, values = lam3[0], lam3[1]
    linalg3.mul_into(F, cp_inv, Fc)
    linalg3.mul_abt_into(Fc, F, b)
    linalg3.sym_eig_into(b, lam, vecs, m)
    for a in range(3):
        values[a] = 0.5 * np.log(lam[a])
    deps = b  # the trial strain increment eps_tr - eps_e_old (b_trial is not needed after this)
    _spectral_into(values, vecs, deps)
    for i in range(3):
        for j in range(3):
            deps[i, j] -= eps_e_old[i, j]
    D = w3333[2]
    eps_p = update_into(p, eps_e_old, eps_p_old, deps, dt, T, tau, eps_e_new, D, with_tangent,
                        0.0)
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
    dE, dtau = w3333[0], w3333[1]
    has_net = network.active(p)
    if has_net:
        tau_net = w33[6]  # free until the tangent's trial-strain derivative
        dtau[:] = 0.0
        _network_into(p, F, F_old, B_old, dt, T, with_tangent, w33[9:], B_new, tau_net,
                      dtau)
        for i in range(3):
            for j in range(3):
                tau_net[i, j] += tau[i, j]
        linalg3.mul_abt_into(tau_net, F_inv, P)
    else:
        B_new[:] = B_old
        linalg3.mul_abt_into(tau, F_inv, P)
    if not with_tangent:
        return eps_p
    trial_strain_derivative_into(lam, vecs, Fc, dE, w33[6], w33[7], w33[8])
    # dtau = D : dE; D and dE are symmetric in (m, n) and D in (i, j): six of nine pairs
    for i in range(3):
        for j in range(i, 3):
            d00, d11, d22 = D[i, j, 0, 0], D[i, j, 1, 1], D[i, j, 2, 2]
            d01, d02, d12 = 2.0 * D[i, j, 0, 1], 2.0 * D[i, j, 0, 2], 2.0 * D[i, j, 1, 2]
            for k in range(3):
                for l in range(3):
                    jc = (d00 * dE[0, 0, k, l] + d11 * dE[1, 1, k, l] + d22 * dE[2, 2, k, l]
                          + d01 * dE[0, 1, k, l] + d02 * dE[0, 2, k, l]
                          + d12 * dE[1, 2, k, l])
                    if has_net:  # the network's part is symmetric in (i, j) too
                        jc += dtau[i, j, k, l]
                    dtau[i, j, k, l] = dtau[j, i, k, l] = jc
    # P_ij = tau_im Finv_jm:  dP_ij/dF_kl = dtau_im/dF_kl Finv_jm - tau_im Finv_jk Finv_lm
    # and tau_im Finv_lm = P_il
    for i in range(3):
        for j in range(3):
            for k in range(3):
                for l in range(3):
                    acc = -P[i, l] * F_inv[j, k]
                    for m_ in range(3):
                        acc += dtau[i, m_, k, l] * F_inv[j, m_]
                    A[i, j, k, l] = acc
    return eps_p


@njit(cache=True)
def point_update(p, F, cp_inv, eps_e_old, eps_p_old, dt, T, with_tangent, F_old, B_old):
    """One quadrature point. Returns P (3, 3), dP/dF (3, 3, 3, 3) (a (1, 1, 1, 1) zero
    unless asked), new Cp^-1, new elastic log strain, new plastic strain, the Johnson–Cook
    Kirchhoff stress and the network's new conformation."""
    P, cp_inv_new, eps_e_new, tau = (np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3)),
                                     np.empty((3, 3)))
    B_new = np.empty((3, 3))
    A = np.zeros((3, 3, 3, 3) if with_tangent else (1, 1, 1, 1))
    eps_p = point_update_into(p, F, cp_inv, eps_e_old, eps_p_old, dt, T, with_tangent,
                              np.empty((WORK_3x3, 3, 3)), np.empty((WORK_3x3x3x3, 3, 3, 3, 3)),
                              P, A, cp_inv_new, eps_e_new, tau, F_old, B_old, B_new)
    return P, A, cp_inv_new, eps_e_new, eps_p, tau, B_new
