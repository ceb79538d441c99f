"""Hex8 internal force and tangent with a mean-dilatation F-bar (variational form).

Linear hexahedra lock under isochoric plastic flow; F-bar replaces the dilatation at each
quadrature point by the element's mean one (de Souza Neto, Peric, Djordjevic & Owen 1996; the
mean J_bar = int J dV0 / V0 of Simo, Taylor & Pister 1985 rather than J at the centre, which
fails the patch test on distorted elements):

    Fbar = (J_bar / J)^(1/3) F,     r_A = sum_q w_q P(Fbar) : dFbar/du_A

Writing Fbar = exp(a) F with a = (ln J_bar - ln J) / 3 gives closed-form first and second
derivatives in the nodal dofs (A = node a, component i; g_a = F^-T dN_a):

    dFbar/du_A = exp(a) (a_A F + e_i (x) dN_a),   a_A = (d ln J_bar/du_A - g_a,i) / 3
    d2 ln J/du_A du_B = -g_b,i g_a,j,   dJ/du_A = J g_a,i

so the tangent K_AB = sum_q w_q [dFbar_A : dP/dF : dFbar_B + P : d2Fbar/du_A du_B] is exactly
consistent (and symmetric).
"""

import numpy as np
from numba import njit, prange

from fem_tensile.finite_strain import WORK_3x3, WORK_3x3x3x3, point_update_into
from material import linalg3

NODES = 8
NDOF = 3 * NODES
# Elements per block of the parallel loop: each block makes its scratch arrays once (a small
# array per point cost ~40 % of a residual evaluation), and 32 elements leave >= 30 blocks
# per thread on the coarse mesh.
BLOCK = 32


@njit(cache=True)
def _deformation_gradient_into(u, dN, F):
    """F = I + sum_a u_a (x) dN_a for one element's (8, 3) displacements and gradients."""
    for i in range(3):
        for j in range(3):
            F[i, j] = 1.0 if i == j else 0.0
    for a in range(NODES):
        for i in range(3):
            for j in range(3):
                F[i, j] += u[a, i] * dN[a, j]


@njit(cache=True)
def _rows_times_into(rows, m, out):
    for a in range(rows.shape[0]):
        for j in range(3):
            out[a, j] = rows[a, 0] * m[0, j] + rows[a, 1] * m[1, j] + rows[a, 2] * m[2, j]


@njit(cache=True)
def _accumulate_dilatation(dJbar, d2Jbar, g, wJ, with_tangent):
    """Add w J d(ln J)/du_A and w d2J/du_A du_B of one point (dJ/du_A = J g_a,i,
    d2J/du_A du_B = J (g_a,i g_b,j - g_b,i g_a,j))."""
    for a in range(NODES):
        for i in range(3):
            dJbar[3 * a + i] += wJ * g[a, i]
    if not with_tangent:
        return
    for a in range(NODES):
        for i in range(3):
            for b in range(NODES):
                for j in range(3):
                    d2Jbar[3 * a + i, 3 * b + j] += wJ * (g[a, i] * g[b, j] - g[b, i] * g[a, j])


@njit(cache=True)
def _add_tangent(Ke, A, F, dN, g, aA, PdN, PF, alpha, wq, AF, Y, U, V, gb, gj):
    """Ke += wq [dFbar_A : A : dFbar_B + P : d2Fbar/du_A du_B] of one point, less the
    d2 ln J_bar part that is the same at every point (element_system adds it once).

    Expanded, the point's part is  aA_A U_B + V_A aA_B + wq alpha^2 (A : dN_b) . dN_a
    + wq alpha PF / 3 g_b,i g_a,j  with U_B = wq (alpha^2 F : Y_B + alpha (PF aA_B + PdN_B))
    and V_A = wq alpha PdN_A: rank-one terms and one contraction per entry. AF (3, 3),
    Y (3, 3, 24), U, V (24,), gb (3, 24), gj (8, 24): the caller's scratch.
    """
    # AF = A : F;  Y_B = dP/dF : dFbar_B / alpha = a_B AF + A[:, :, j, :] dN_b
    for i in range(3):
        for j in range(3):
            acc = 0.0
            for k in range(3):
                for m in range(3):
                    acc += A[i, j, k, m] * F[k, m]
            AF[i, j] = acc
    a2w = alpha * alpha * wq
    # Y[i, k, B] (B last, so the entry loop below runs over contiguous rows), times wq alpha^2
    for b in range(NODES):
        for j in range(3):
            B_ = 3 * b + j
            fy = 0.0
            for i in range(3):
                for k in range(3):
                    acc = aA[B_] * AF[i, k]
                    for m in range(3):
                        acc += A[i, k, j, m] * dN[b, m]
                    Y[i, k, B_] = a2w * acc
                    fy += F[i, k] * acc
            U[B_] = a2w * fy + wq * alpha * (PF * aA[B_] + PdN[B_])
            V[B_] = wq * alpha * PdN[B_]
    c_g = wq * alpha * PF / 3.0
    for b in range(NODES):  # gb[i, 3 b + j] = g[b, i], gj[a, 3 b + j] = c_g g[a, j]
        for j in range(3):
            for i in range(3):
                gb[i, 3 * b + j] = g[b, i]
            for a in range(NODES):
                gj[a, 3 * b + j] = c_g * g[a, j]
    for a in range(NODES):
        d0, d1, d2 = dN[a, 0], dN[a, 1], dN[a, 2]
        for i in range(3):
            A_ = 3 * a + i
            ua, va = aA[A_], V[A_]
            row = Ke[A_]
            for B_ in range(NDOF):
                row[B_] += (ua * U[B_] + va * aA[B_] + Y[i, 0, B_] * d0 + Y[i, 1, B_] * d1
                            + Y[i, 2, B_] * d2 + gb[i, B_] * gj[a, B_])


@njit(cache=True, parallel=True)
def element_system(p, dN, w, u_e, cp_inv, eps_e, eps_p, dt, T, with_tangent, F_old, B):
    """Element residuals (nel, 24) and tangents (nel, 24, 24), and the trial states.

    dN (nel, nq, 8, 3) reference shape gradients [1/m];
    w (nel, nq) quadrature weights times |det J| [m3]; u_e (nel, 8, 3) nodal displacements [m];
    states per point: cp_inv, eps_e (nel, nq, 3, 3), eps_p, T (nel, nq), and the network's:
    the last converged F-bar F_old and conformation B (nel, nq, 3, 3). Returns r, K, the
    trial cp_inv, eps_e, eps_p, Kirchhoff stress, F-bar and B, and the smallest det(F) seen
    (<= 0 means an inverted element).
    """
    nel, nq = w.shape
    r = np.zeros((nel, NDOF))
    K = np.zeros((nel, NDOF, NDOF)) if with_tangent else np.zeros((1, NDOF, NDOF))
    cp_new = np.empty_like(cp_inv)
    ee_new = np.empty_like(eps_e)
    ep_new = np.empty_like(eps_p)
    tau_out = np.empty_like(eps_e)
    F_new = np.empty_like(F_old)
    B_new = np.empty_like(B)
    min_J = np.full(nel, np.inf)
    for blk in prange((nel + BLOCK - 1) // BLOCK):
        Fs = np.empty((nq, 3, 3))  # the block's scratch, reused element by element
        Js = np.empty(nq)
        gs = np.empty((nq, NODES, 3))
        dJbar, dlnJbar = np.empty(NDOF), np.empty(NDOF)
        d2Jbar = np.empty((NDOF, NDOF) if with_tangent else (1, 1))
        aA = np.empty(NDOF)
        PdN = np.empty(NDOF)  # P : (e_i (x) dN_a) = (P dN_a)_i
        F_inv, F_bar, P = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3))
        A = np.empty((3, 3, 3, 3) if with_tangent else (1, 1, 1, 1))
        w33, w3333 = np.empty((WORK_3x3, 3, 3)), np.empty((WORK_3x3x3x3, 3, 3, 3, 3))
        AF, Y, U, V = np.empty((3, 3)), np.empty((3, 3, NDOF)), np.empty(NDOF), np.empty(NDOF)
        gb, gj = np.empty((3, NDOF)), np.empty((NODES, NDOF))
        for e in range(blk * BLOCK, min(nel, (blk + 1) * BLOCK)):
            # pass 1: F, J and spatial gradients at each point; the mean dilatation and its
            # first and second derivatives in the element dofs
            vol_J = 0.0
            dJbar[:] = 0.0
            if with_tangent:
                d2Jbar[:] = 0.0
            for q in range(nq):
                _deformation_gradient_into(u_e[e], dN[e, q], Fs[q])
                Js[q] = linalg3.det(Fs[q])
                min_J[e] = min(min_J[e], Js[q])
                if Js[q] <= 0.0:
                    break
                linalg3.inv_into(Fs[q], F_inv)
                _rows_times_into(dN[e, q], F_inv, gs[q])
                wJ = w[e, q] * Js[q]
                vol_J += wJ
                _accumulate_dilatation(dJbar, d2Jbar, gs[q], wJ, with_tangent)
            if min_J[e] <= 0.0:
                continue
            # J_bar = vol_J / V0; d ln J_bar = dJbar / vol_J; d2 ln J_bar = d2Jbar/vol_J - d d
            for A_ in range(NDOF):
                dlnJbar[A_] = dJbar[A_] / vol_J
            vol0 = w[e].sum()
            geo_lnJ = 0.0  # sum over the points of wq alpha PF / 3
            for q in range(nq):
                F, g = Fs[q], gs[q]
                alpha = (vol_J / vol0 / Js[q]) ** (1.0 / 3.0)
                for i in range(3):
                    for j in range(3):
                        F_bar[i, j] = alpha * F[i, j]
                F_new[e, q] = F_bar
                ep_new[e, q] = point_update_into(
                    p, F_bar, cp_inv[e, q], eps_e[e, q], eps_p[e, q], dt, T[e, q],
                    with_tangent, w33, w3333, P, A, cp_new[e, q], ee_new[e, q], tau_out[e, q],
                    F_old[e, q], B[e, q], B_new[e, q])
                for a in range(NODES):
                    for i in range(3):
                        aA[3 * a + i] = (dlnJbar[3 * a + i] - g[a, i]) / 3.0
                        PdN[3 * a + i] = (P[i, 0] * dN[e, q, a, 0] + P[i, 1] * dN[e, q, a, 1]
                                          + P[i, 2] * dN[e, q, a, 2])
                PF = 0.0
                for i in range(3):
                    for j in range(3):
                        PF += P[i, j] * F[i, j]
                wq = w[e, q]
                for A_ in range(NDOF):
                    r[e, A_] += wq * alpha * (aA[A_] * PF + PdN[A_])
                if not with_tangent:
                    continue
                _add_tangent(K[e], A, F, dN[e, q], g, aA, PdN, PF, alpha, wq, AF, Y, U, V,
                             gb, gj)
                geo_lnJ += wq * alpha * PF / 3.0
            if with_tangent:  # P : d2Fbar via d2 ln J_bar = d2Jbar / vol_J - dlnJbar dlnJbar
                for A_ in range(NDOF):
                    for B_ in range(NDOF):
                        K[e, A_, B_] += geo_lnJ * (d2Jbar[A_, B_] / vol_J
                                                   - dlnJbar[A_] * dlnJbar[B_])
    return r, K, cp_new, ee_new, ep_new, tau_out, F_new, B_new, min_J.min()
