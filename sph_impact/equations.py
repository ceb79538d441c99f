"""The two particle sweeps of a step: rates from the velocity field, forces from the stress.

With grad_i W_ij = dW/dr (x_i - x_j)/r and V_j = m_j / rho_j:

sweep 1, at x^{n+1/2} with v^{n+1/2}:
    G_i   = sum_j m_j (v_j - v_i) (x) grad_i W_ij           (continuity: drho_i/dt = -tr G_i)
    L_i   = G_i / rho_i                                     (velocity gradient)
    q_i   = 1/2 sum_j m_j Pi_ij v_ij . grad_i W_ij           (viscous heating per mass)
    a_s,i = sum_j m_j f_ij^n (v_j - v_i) . R_i grad_i W_ij    (work of the artificial stress)
  The energy equation de_i/dt = sigma_i : G_i / rho_i^2 + q_i + a_s,i is the exact partner of
  the momentum equation below (their sum conserves energy pair by pair), and the
  constitutive update sees the same gradient, so the plastic work is part of the work the
  forces did.
  Why not the corrected gradient L = G B^-1, B_i = sum_j m_j (x_j - x_i) (x) grad_i W_ij
  (Randles & Libersky 1996): in the constitutive update alone it
  made the plastic work exceed all the work the forces had done (101 J in a Taylor bar that
  took 88 J, D/8 at 130 m/s), so beta times it heated the material beyond its energy; in the
  momentum equation too (Bonet & Lok 1999, consistent again) test 1 ran away at 0.25 mm
  (docs/sph.md, "Gradient").

sweep 2, at x^{n+1} with sigma^{n+1}:
    dv_i/dt = sum_j m_j (sigma_i/rho_i^2 + sigma_j/rho_j^2 + f_ij^n (R_i + R_j) - Pi_ij I)
              . grad_i W_ij
  antisymmetric in i, j, so momentum is conserved to round-off.
Both sweeps run over half lists (neighbours.py): a pair's term is computed once and given to
both particles, in slabs that no two threads write at once (no atomics).

Each particle's pairs go through three stages (sweep 1 31 % and sweep 2 35 % faster on the
bench case than one loop, 42 ns per pair-step on two threads against 57): _gather copies what
the pair needs from its neighbour into a column of a per-thread buffer, keeping the pairs inside the
support; _pair_terms does the arithmetic that reads no neighbour array (the square root,
the kernel, the divisions) on those columns, a loop that LLVM runs on SIMD lanes; the
sweep's own stage forms the tensor products and gives them to i and j. In one loop the
gathers and scatters kept the same arithmetic scalar.
"""

import numpy as np
from numba import njit, prange

from sph_impact import numerics as nm
from sph_impact.kernels import SUPPORT, shape, sigma
from sph_impact.neighbours import wrap
from sph_impact.viscosity import monaghan_pi

# The pair loops may fuse a * b + c into one FMA instruction (7 % off each sweep);
# no other fast-math licence: NaN and inf must survive to the fault checks (run.py).
CONTRACT = {'contract'}


@njit(cache=True)
def _art_power(ratio, n):
    """(W / W(dx))^n for the integer exponent n: repeated products, no pow() per pair."""
    out = 1.0
    for _ in range(n):
        out *= ratio
    return out


@njit(cache=True)
def _in_tension(R, i):
    """Whether particle i carries artificial stress (R_i != 0: a tensile principal stress).
    Particles in compression do not (39 % of the bench case's after 30 steps), and a pair
    with R_i = R_j = 0 adds exactly zero to either sweep's artificial-stress terms, so both
    pair loops skip them (bit-identical results; sweep 2 7 % and sweep 1 11 % faster on the
    bench case)."""
    return (R[i, 0, 0] != 0.0 or R[i, 1, 1] != 0.0 or R[i, 2, 2] != 0.0
            or R[i, 0, 1] != 0.0 or R[i, 0, 2] != 0.0 or R[i, 1, 2] != 0.0)


@njit(cache=True)
def _pair_constants(num, h, kernel):
    """What both pair loops need from the numerics: the viscosity's alpha, beta, eta; the
    artificial stress's exponent, whether it is on and 1 / W(dx); the kernel's norm, 1 / h,
    the gradient factor (dW/dr = gnorm f'(q)) and the squared support."""
    w_dx = num[nm.W_DX]
    norm = sigma(h, kernel)
    art = w_dx > 0.0
    return (num[nm.ALPHA], num[nm.BETA], num[nm.ETA], int(num[nm.AS_N]), norm, 1.0 / h,
            norm / h, art, 1.0 / w_dx if art else 0.0, (SUPPORT * h) ** 2)


@njit(cache=True)
def _separation(x, j, xi0, xi1, xi2, per):
    """x_j - x_i (minimum image on periodic axes) and its squared length; per: the periods
    as a 3-tuple, taken from the array before the pair loop (the loop writes to float arrays
    the compiler cannot tell from it, so it would reload the periods per pair: half the
    neighbour scan's time, neighbours.py)."""
    d0 = wrap(x[j, 0] - xi0, per[0])
    d1 = wrap(x[j, 1] - xi1, per[1])
    d2 = wrap(x[j, 2] - xi2, per[2])
    return d0, d1, d2, d0 * d0 + d1 * d1 + d2 * d2


# Rows of a sweep's pair buffer (one per thread, a column per pair of the particle at hand):
# what the gather stores, then what the pair terms make of it.
D0, D1, D2, R2, U0, U1, U2, VDOTX, C_SUM, RHO_SUM, AV_SUM = range(11)
G0, G1, G2, PV, MU, WR = range(11, 17)
PAIR_ROWS = 17


@njit(cache=True)
def _gather(i, offsets, nbr, x, v, cs, rho, av, per, r2s, jb, rows):
    """Stage 1: for each listed j of i inside the kernel support, j into jb and into a
    column of rows the separation x_j - x_i, r^2, u = v_j - v_i, u . (x_j - x_i) and the
    sums c_i + c_j, rho_i + rho_j, f_i + f_j; returns the number of columns. Every listed
    pair is stored, and the column is kept only inside the support (no branch to
    mispredict; a NaN distance is kept, as the one-stage loops did, so it reaches the
    sums and the fault checks)."""
    xi0, xi1, xi2 = x[i, 0], x[i, 1], x[i, 2]
    vi0, vi1, vi2 = v[i, 0], v[i, 1], v[i, 2]
    ci, rhoi, avi = cs[i], rho[i], av[i]
    c = 0
    for k in range(offsets[i], offsets[i + 1]):
        j = nbr[k]
        d0, d1, d2, r2 = _separation(x, j, xi0, xi1, xi2, per)
        u0, u1, u2 = v[j, 0] - vi0, v[j, 1] - vi1, v[j, 2] - vi2
        jb[c] = j
        rows[D0, c] = d0
        rows[D1, c] = d1
        rows[D2, c] = d2
        rows[R2, c] = r2
        rows[U0, c] = u0
        rows[U1, c] = u1
        rows[U2, c] = u2
        rows[VDOTX, c] = u0 * d0 + u1 * d1 + u2 * d2
        rows[C_SUM, c] = ci + cs[j]
        rows[RHO_SUM, c] = rhoi + rho[j]
        rows[AV_SUM, c] = avi + av[j]
        c += not r2 >= r2s
    return c


@njit(cache=True, fastmath=CONTRACT, error_model="numpy")
def _pair_terms(rows, c, consts, h, kernel):
    """Stage 2, on the gathered columns: grad_i W (G0-G2), the viscosity Pi_ij times the
    pair's Balsara factor (PV, zero for receding pairs), mu_ij (MU) and W / W(dx) (WR).
    No neighbour array is read, so the loop runs on SIMD lanes: the square root and the
    three divisions a pair needs are most of its arithmetic (the numpy error model lets a
    division by zero give inf or NaN, which the run's fault checks report, instead of a
    test and an exception per division that keep the loop scalar)."""
    alpha, beta, eta, as_n, norm, inv_h, gnorm, art, inv_wdx, r2s = consts
    for t in range(c):
        r2 = rows[R2, t]
        r = np.sqrt(r2)
        f, df = shape(r * inv_h, kernel)
        fac = -gnorm * df / r  # grad_i W = fac * (x_j - x_i)
        rows[G0, t] = fac * rows[D0, t]
        rows[G1, t] = fac * rows[D1, t]
        rows[G2, t] = fac * rows[D2, t]
        pi, mu = monaghan_pi(rows[VDOTX, t], r2, h, 0.5 * rows[C_SUM, t],
                             0.5 * rows[RHO_SUM, t], alpha, beta, eta)
        rows[PV, t] = pi * 0.5 * rows[AV_SUM, t]
        rows[MU, t] = mu
        rows[WR, t] = norm * f * inv_wdx


@njit(cache=True)
def _add_outer(M, w, a, b):
    """M += w a (x) b for 3-tuples a, b (the loops unroll)."""
    for p in range(3):
        wa = w * a[p]
        for q in range(3):
            M[p, q] += wa * b[q]


@njit(cache=True)
def _form(S, a, b):
    """a . S b for a symmetric 3 x 3 S (its upper triangle) and 3-tuples a, b."""
    return (a[0] * (S[0, 0] * b[0] + S[0, 1] * b[1] + S[0, 2] * b[2])
            + a[1] * (S[0, 1] * b[0] + S[1, 1] * b[1] + S[1, 2] * b[2])
            + a[2] * (S[0, 2] * b[0] + S[1, 2] * b[1] + S[2, 2] * b[2]))


@njit(cache=True, fastmath=CONTRACT)
def _rates_of(i, c, jb, rows, m, R, tense, art, as_n, G, heat, work_as, mu_max):
    """Stage 3 of sweep 1, the pairs (i, j > i) in the c columns of rows: each term once,
    added to i and to j (the terms are symmetric in i, j: m_j (v_j - v_i) (x) grad_i W_ij to
    G_i is m_i times the same tensor to G_j, and likewise for q and a_s, with R_j in j's).

    i's sums and R_i live in scalars, not in G[i] and R[i]: the compiler cannot prove that
    the G[j] written per pair is not G[i], so array sums were loaded and stored per pair."""
    q = 0.0
    was = 0.0
    g00 = g01 = g02 = g10 = g11 = g12 = g20 = g21 = g22 = 0.0
    mumax = mu_max[i]
    r00, r01, r02 = R[i, 0, 0], R[i, 0, 1], R[i, 0, 2]
    r11, r12, r22 = R[i, 1, 1], R[i, 1, 2], R[i, 2, 2]
    mi = m[i]
    art_i = art and tense[i]
    for t in range(c):
        j = jb[t]
        mj = m[j]
        g0, g1, g2 = rows[G0, t], rows[G1, t], rows[G2, t]
        u0, u1, u2 = rows[U0, t], rows[U1, t], rows[U2, t]
        # the pair's u (x) grad W, to i with m_j, to j with m_i
        w0, w1, w2 = mj * u0, mj * u1, mj * u2
        g00 += w0 * g0
        g01 += w0 * g1
        g02 += w0 * g2
        g10 += w1 * g0
        g11 += w1 * g1
        g12 += w1 * g2
        g20 += w2 * g0
        g21 += w2 * g1
        g22 += w2 * g2
        _add_outer(G[j], mi, (u0, u1, u2), (g0, g1, g2))
        mu = rows[MU, t]
        if mu < 0.0:  # approaching: receding pairs have Pi = mu = 0 exactly
            pw = -0.5 * rows[PV, t] * (u0 * g0 + u1 * g1 + u2 * g2)
            q += mj * pw
            heat[j] += mi * pw
            mumax = max(mumax, -mu)
            mu_max[j] = max(mu_max[j], -mu)
        if art_i or art and tense[j]:  # else both R are 0: both terms are exactly 0
            fn = _art_power(rows[WR, t], as_n)
            was += fn * mj * (u0 * (r00 * g0 + r01 * g1 + r02 * g2)
                              + u1 * (r01 * g0 + r11 * g1 + r12 * g2)
                              + u2 * (r02 * g0 + r12 * g1 + r22 * g2))
            work_as[j] += fn * mi * _form(R[j], (u0, u1, u2), (g0, g1, g2))
    G[i, 0, 0] += g00
    G[i, 0, 1] += g01
    G[i, 0, 2] += g02
    G[i, 1, 0] += g10
    G[i, 1, 1] += g11
    G[i, 1, 2] += g12
    G[i, 2, 0] += g20
    G[i, 2, 1] += g21
    G[i, 2, 2] += g22
    heat[i] += q
    work_as[i] += was
    mu_max[i] = mumax


@njit(cache=True)
def _longest(offsets):
    """The longest list: the columns a pair buffer needs."""
    out = 0
    for i in range(offsets.shape[0] - 1):
        out = max(out, offsets[i + 1] - offsets[i])
    return out


@njit(cache=True, parallel=True)
def rates(offsets, nbr, slabs, x, v, m, rho, cs, R, av, h, kernel, num, period, G, heat,
          work_as, mu_max):
    """Sweep 1: fills G, heat, work_as and mu_max (the largest |mu_ij|, for the time step);
    the velocity gradient is L = G / rho, formed where it is used (no (n, 3, 3) array for it).

    The pairs of the even slabs first, then those of the odd ones (neighbours.py):
    each slab's thread writes only its own slab and the next."""
    n = x.shape[0]
    tense = np.empty(n, np.bool_)
    for i in prange(n):
        tense[i] = _in_tension(R, i)
        for a in range(3):
            for b in range(3):
                G[i, a, b] = 0.0
        heat[i] = work_as[i] = mu_max[i] = 0.0
    consts = _pair_constants(num, h, kernel)
    art, as_n, r2s = consts[7], consts[3], consts[9]
    per = (period[0], period[1], period[2])
    longest = _longest(offsets)
    nslab = slabs.shape[0] - 1
    for phase in range(2):
        for k in prange((nslab - phase + 1) // 2):
            s = 2 * k + phase
            jb = np.empty(longest, nbr.dtype)
            rows = np.empty((PAIR_ROWS, longest))
            for i in range(slabs[s], slabs[s + 1]):
                c = _gather(i, offsets, nbr, x, v, cs, rho, av, per, r2s, jb, rows)
                _pair_terms(rows, c, consts, h, kernel)
                _rates_of(i, c, jb, rows, m, R, tense, art, as_n, G, heat, work_as, mu_max)


@njit(cache=True, fastmath=CONTRACT)
def _forces_of(i, c, jb, rows, m, R, tense, art, as_n, A, a):
    """Stage 3 of sweep 2, the pairs (i, j > i) in the c columns of rows: m_j T_ij .
    grad_i W_ij to a_i, the opposite m_i T_ij . grad_i W_ij to a_j (T_ij symmetric in i, j;
    grad_j W_ji = -grad_i W_ij)."""
    a00, a11, a22 = A[i, 0], A[i, 1], A[i, 2]
    a01, a02, a12 = A[i, 3], A[i, 4], A[i, 5]
    r00, r01, r02 = R[i, 0, 0], R[i, 0, 1], R[i, 0, 2]
    r11, r12, r22 = R[i, 1, 1], R[i, 1, 2], R[i, 2, 2]
    mi = m[i]
    art_i = art and tense[i]
    f0 = f1 = f2 = 0.0
    for t in range(c):
        j = jb[t]
        g0, g1, g2 = rows[G0, t], rows[G1, t], rows[G2, t]  # grad_i W
        pi = rows[PV, t]  # zero for receding pairs: no viscosity
        t00 = a00 + A[j, 0] - pi
        t11 = a11 + A[j, 1] - pi
        t22 = a22 + A[j, 2] - pi
        t01 = a01 + A[j, 3]
        t02 = a02 + A[j, 4]
        t12 = a12 + A[j, 5]
        if art_i or art and tense[j]:
            fn = _art_power(rows[WR, t], as_n)
            t00 += fn * (r00 + R[j, 0, 0])
            t11 += fn * (r11 + R[j, 1, 1])
            t22 += fn * (r22 + R[j, 2, 2])
            t01 += fn * (r01 + R[j, 0, 1])
            t02 += fn * (r02 + R[j, 0, 2])
            t12 += fn * (r12 + R[j, 1, 2])
        p0 = t00 * g0 + t01 * g1 + t02 * g2
        p1 = t01 * g0 + t11 * g1 + t12 * g2
        p2 = t02 * g0 + t12 * g1 + t22 * g2
        mj = m[j]
        f0 += mj * p0
        f1 += mj * p1
        f2 += mj * p2
        a[j, 0] -= mi * p0
        a[j, 1] -= mi * p1
        a[j, 2] -= mi * p2
    a[i, 0] += f0
    a[i, 1] += f1
    a[i, 2] += f2


@njit(cache=True, parallel=True)
def forces(offsets, nbr, slabs, x, v, m, rho, cs, s, p, R, av, h, kernel, num, period, A, a):
    """Sweep 2: acceleration from stress, artificial stress and viscosity into a.

    A (n, >= 6) is scratch for sigma / rho^2 (xx, yy, zz, xy, xz, yz in its first six
    columns), filled first so that the pair loop does no division per neighbour, with the
    particles that carry artificial stress flagged (:func:`_in_tension`). Slabs as in
    rates."""
    n = x.shape[0]
    tense = np.empty(n, np.bool_)
    for i in prange(n):
        tense[i] = _in_tension(R, i)
        irho2 = 1.0 / (rho[i] * rho[i])
        A[i, 0] = (s[i, 0, 0] - p[i]) * irho2
        A[i, 1] = (s[i, 1, 1] - p[i]) * irho2
        A[i, 2] = (s[i, 2, 2] - p[i]) * irho2
        A[i, 3] = s[i, 0, 1] * irho2
        A[i, 4] = s[i, 0, 2] * irho2
        A[i, 5] = s[i, 1, 2] * irho2
        a[i, 0] = a[i, 1] = a[i, 2] = 0.0
    consts = _pair_constants(num, h, kernel)
    art, as_n, r2s = consts[7], consts[3], consts[9]
    per = (period[0], period[1], period[2])
    longest = _longest(offsets)
    nslab = slabs.shape[0] - 1
    for phase in range(2):
        for k in prange((nslab - phase + 1) // 2):
            sl = 2 * k + phase
            jb = np.empty(longest, nbr.dtype)
            rows = np.empty((PAIR_ROWS, longest))
            for i in range(slabs[sl], slabs[sl + 1]):
                c = _gather(i, offsets, nbr, x, v, cs, rho, av, per, r2s, jb, rows)
                _pair_terms(rows, c, consts, h, kernel)
                _forces_of(i, c, jb, rows, m, R, tense, art, as_n, A, a)
