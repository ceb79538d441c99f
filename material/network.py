"""A transient network in parallel with Johnson–Cook: the elastic memory of the ionomer melt.

Johnson–Cook carries no stress once the material passes theta_melt, while the molten
ionomer stays viscoelastic (entanglements and ionic clusters that hop): a stretched melt
snaps back, which is how a puncture closes (paper §4; docs/material.md, "Transient
network"). The network is the upper-convected Maxwell fluid in conformation form (the
Green–Tobolsky / Vernerey–Long–Brighenti transient network with a constant detachment
rate 1/lambda), carried beside the Johnson–Cook state and added to its stress:

    dB/dt = L B + B L^T - (B - I) / lambda(T)        B: the network's conformation
    s_N   = G_N(T) dev(B)                             its deviatoric (Cauchy) stress
    psi   = G_N / 2 (tr B - 3 - ln det B)             its free energy per unit volume
    lambda(T) = lambda_ref exp(Ea / R (1/T - 1/T_ref))      Arrhenius shift
    G_N(T)    = G_ref T / T_ref g_m(T) g_d(T)               entropic, times g_m and g_d
    g_m(T)    = 0 below T_melt_onset, 1 above T_melt_end, a smoothstep between (melt window)
    g_d(T)    = 1 below T_onset, 0 above T_end, a smoothstep between (decomposition)

g_m is optional (T_melt_end = 0: g_m = 1 at every temperature). With it the network is the
melt's alone: below the melting range the load is carried by the crystallites, and Johnson–
Cook, fitted to measured curves that hold whatever network stress the solid has, already
describes it (docs/material.md, "Transient network").

B follows the total deformation, so Johnson–Cook plastic flow does not erase the stretch it
stores. The update over a step of constant velocity gradient L is split (Strang): relax half
a step exactly, B -> I + (B - I) exp(-dt / 2 lambda); convect exactly with F = exp(dt L),
B -> F B F^T; relax the other half. Second order in dt, and positive definite for any dt:
F B F^T is congruent to B, and each relaxation is a convex combination of B and I. A spin
rotates B without stretching it (objective). So the network adds no time-step limit of its
own: the exact relaxation needs none and the exact convection needs none for positivity;
its shear wave, sqrt(G_N / rho), is far below the bulk sound speed that sets the CFL step
(G_N ~ 1 MPa against K ~ 1 GPa). G_ref = 0 switches it off: the kernels below then return
zero stress and the solvers skip it.

Parameters: layout.NET_* slots, from :class:`material.params.Network` (TOML [network]).
"""

import numpy as np
from numba import njit

from material import layout
from material.linalg3 import det, mul_into

R_GAS = 8.314462618  # J/(mol K)

# exp(A): scaled to ||A|| <= 1/4, then the Taylor polynomial of the lowest degree k whose
# remainder bound x^(k+1) / (k+1)! is below rounding (2^-53): 10 at the bound, 5 at 1e-3,
# which most steps of a long run see (the SPH step keeps dt |L| small)
_EXPM_MAX_DEGREE = 10
_EXPM_NORM = 0.25
_EXPM_EPS = 2.0 ** -53


@njit(cache=True)
def active(p):
    """Whether the parameter set has a network (G_ref > 0)."""
    return p[layout.NET_G_REF] > 0.0


@njit(cache=True)
def decomposition_factor(p, T):
    """g_d(T): 1 up to the decomposition onset, 0 from its end, a smoothstep between."""
    onset, end = p[layout.NET_DECOMP_ONSET], p[layout.NET_DECOMP_END]
    if T <= onset:
        return 1.0
    if T >= end:
        return 0.0
    x = (T - onset) / (end - onset)
    return 1.0 - x * x * (3.0 - 2.0 * x)


@njit(cache=True)
def melt_factor(p, T):
    """g_m(T): 0 up to the melt window's onset, 1 from its end, a smoothstep between; 1 at
    every temperature when the window's end is 0 (no window)."""
    onset, end = p[layout.NET_MELT_ONSET], p[layout.NET_MELT_END]
    if T >= end:
        return 1.0
    if T <= onset:
        return 0.0
    x = (T - onset) / (end - onset)
    return x * x * (3.0 - 2.0 * x)


@njit(cache=True)
def modulus(p, T):
    """G_N(T) [Pa]: entropic (proportional to T), opened by the melt window, cut by
    decomposition."""
    return (p[layout.NET_G_REF] * T / p[layout.NET_T_REF] * melt_factor(p, T)
            * decomposition_factor(p, T))


@njit(cache=True)
def relaxation_time(p, T):
    """lambda(T) [s], Arrhenius about T_ref."""
    return p[layout.NET_RELAX_REF] * np.exp(
        p[layout.NET_EA] / R_GAS * (1.0 / T - 1.0 / p[layout.NET_T_REF]))


@njit(cache=True)
def expm_into(A, out, t1, t2):
    """exp(A) of a 3 x 3 matrix into out (scaling and squaring, Taylor); t1, t2 scratch."""
    norm = 0.0
    for i in range(3):
        norm = max(norm, abs(A[i, 0]) + abs(A[i, 1]) + abs(A[i, 2]))
    squarings = 0
    if norm > _EXPM_NORM:
        squarings = int(np.ceil(np.log2(norm / _EXPM_NORM)))
    scale = 0.5 ** squarings
    x = norm * scale
    degree, term = 1, x * x / 2.0
    while term > _EXPM_EPS and degree < _EXPM_MAX_DEGREE:
        degree += 1
        term *= x / (degree + 1)
    # Horner: out = I + X (I + X/2 (I + X/3 (...))), X = A scale
    for i in range(3):
        for j in range(3):
            out[i, j] = 1.0 if i == j else 0.0
    for k in range(degree, 0, -1):
        f = scale / k
        for i in range(3):
            for j in range(3):
                t1[i, j] = A[i, j] * f
        mul_into(t1, out, t2)
        for i in range(3):
            for j in range(3):
                out[i, j] = t2[i, j] + (1.0 if i == j else 0.0)
    for _ in range(squarings):
        mul_into(out, out, t2)
        out[:, :] = t2


@njit(cache=True)
def _relax(B, fraction, out):
    """out = I + (B - I) fraction."""
    for i in range(3):
        for j in range(3):
            delta = 1.0 if i == j else 0.0
            out[i, j] = delta + (B[i, j] - delta) * fraction


@njit(cache=True)
def update_conformation(p, B, L, dt, T, out, work):
    """B (3, 3) at t^n to out at t^(n+1) under the velocity gradient L (3, 3) [1/s], held
    over the step dt [s], at T [K] (module docstring: relax, convect, relax). work: (4, 3,
    3) scratch. out may not be B."""
    F, t1, t2 = work[1], work[2], work[3]
    for i in range(3):
        for j in range(3):
            t1[i, j] = dt * L[i, j]
    expm_into(t1, F, t2, out)
    convect_conformation(p, B, F, dt, T, out, work)


@njit(cache=True)
def convect_conformation(p, B, F, dt, T, out, work):
    """B (3, 3) at t^n to out at t^(n+1) given the step's relative deformation gradient F
    (3, 3; exp(dt L) for a velocity gradient L held over the step, F_new F_old^-1 in a
    Lagrangian solver), over dt [s] at T [K]: relax half, B -> F B F^T, relax half.
    work: (4, 3, 3) scratch; work[1] may hold F. out may not be B."""
    half = np.exp(-0.5 * dt / relaxation_time(p, T))
    B1, t1, t2 = work[0], work[2], work[3]
    _relax(B, half, B1)
    mul_into(F, B1, t1)
    for i in range(3):  # t2 = F B1 F^T, symmetric to the last bit (rounding is not)
        for j in range(i, 3):
            t2[i, j] = t1[i, 0] * F[j, 0] + t1[i, 1] * F[j, 1] + t1[i, 2] * F[j, 2]
    for i in range(3):
        for j in range(i):
            t2[i, j] = t2[j, i]
    _relax(t2, half, out)


@njit(cache=True)
def stress_into(p, B, T, out):
    """The network's deviatoric Cauchy stress G_N(T) dev(B) [Pa] into out (3, 3)."""
    G = modulus(p, T)
    third = (B[0, 0] + B[1, 1] + B[2, 2]) / 3.0
    for i in range(3):
        for j in range(3):
            out[i, j] = G * (B[i, j] - (third if i == j else 0.0))


@njit(cache=True)
def free_energy(p, B, T):
    """psi = G_N / 2 (tr B - 3 - ln det B) [J/m3]: zero at B = I, positive otherwise."""
    return 0.5 * modulus(p, T) * (B[0, 0] + B[1, 1] + B[2, 2] - 3.0 - np.log(det(B)))


@njit(cache=True)
def conformation_path(p, L, dt, T, B0):
    """The material point's network along a path of velocity gradients: L (k, 3, 3) [1/s],
    each held for dt [s], at temperatures T (k,) [K], from B0 (3, 3). Returns B (k + 1, 3,
    3) and the deviatoric stress (k + 1, 3, 3) [Pa] at each point (T of the step before)."""
    k = L.shape[0]
    B = np.empty((k + 1, 3, 3))
    s = np.empty((k + 1, 3, 3))
    work = np.empty((4, 3, 3))
    B[0] = B0
    stress_into(p, B0, T[0], s[0])
    for n in range(k):
        update_conformation(p, B[n], L[n], dt, T[n], B[n + 1], work)
        stress_into(p, B[n + 1], T[n], s[n + 1])
    return B, s


def uniaxial_recoil_strain(B: np.ndarray) -> float:
    """Log strain of free recovery in uniaxial stress: the axial strain that brings the
    stress of an axisymmetric conformation B (axis 0, B11 = B22 across it) to zero, with
    no time to relax. The recoil F = diag(a, a^-1/2, a^-1/2) makes F B F^T isotropic when
    a^3 = B_lateral / B_axial, so the strain recovered is ln(B_axial / B_lateral) / 3."""
    return float(np.log(B[0, 0] / B[1, 1]) / 3.0)
