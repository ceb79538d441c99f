"""Material-point driver: uniaxial stress at constant true strain rate (data-format §2).

The axial log strain follows a prescribed path; the lateral strains are found by Newton on
the consistent tangent so that the lateral Kirchhoff stress vanishes. The reported stress is
the Cauchy stress tau / J with J = exp(tr eps_e) (plastic flow is isochoric).

Thermal modes:
- ``isothermal``: T stays at the initial temperature;
- ``adiabatic``: rho cp dT = beta tau d eps_p, the work integrated by the trapezoidal rule and
  the step repeated at the updated temperature until it stops changing (second order),
  starting from the last step's heating (not from no heating: one or two repeats a step
  fewer, a 1000-step curve in 5.1 ms against 7.6; the curve moves within the iteration's
  own tolerance, 2.5e-10 of its peak stress);
- ``prescribed``: T follows a measured history T(strain), linearly interpolated.

With a transient network (material/network.py, G_ref > 0) the point carries its conformation
B beside the Johnson–Cook state: over each step B follows the step's stretch
diag(d11, x, x) / dt (relaxing at the step's temperature), its Cauchy deviator G_N dev(B) adds
to tau / J, and the lateral condition is on the sum. The network's dissipation does not heat
the point: over a monotonic pull the work done on the network is at most the stored energy
of its unrelaxed stretch, G_N / 2 (tr B - 3 - ln det B), 1.6 MJ/m3 at strain 1 and 23 °C,
under 1 K, against the 10 K of Johnson–Cook's plastic work in the fast tests.
Without a network the arithmetic is the Johnson–Cook point's, bit for bit.

Given directions in the packed parameters, the driver also carries the stress's forward
sensitivities through each converged step (docs/material.md, "Sensitivities"); the path
itself is the same, bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from material import layout, network
from material.elasticity import MODULUS_SLOTS, moduli
from material.fileio import fmt_float
from material.johnson_cook import flow_stress
from material.params import Material
from material.return_map import update_into
from material.units import KELVIN, MPA

THERMAL_MODES = ("isothermal", "adiabatic", "prescribed")
MAX_STEP = 1e-3  # largest model strain step along a measured curve: converged to 0.05 %
_ISOTHERMAL, _ADIABATIC, _PRESCRIBED = range(3)


@dataclass(frozen=True)
class PointCurve:
    """A uniaxial-stress response; strain is true (log) strain, stress Cauchy [Pa]."""

    strain: np.ndarray
    stress_Pa: np.ndarray
    plastic_strain: np.ndarray
    temperature_K: np.ndarray
    time_s: np.ndarray
    # d stress / d value [Pa per unit of the value], (points, directions), when asked for
    stress_sensitivity_Pa: np.ndarray | None = None  # noqa: N815


# The step's state in the sensitivity arrays: elastic log strain (axial, lateral), plastic
# strain, temperature [K], von Mises stress [Pa] (the adiabatic heating's last term)
_S_EE_AXIAL, _S_EE_LATERAL, _S_EPS_P, _S_T, _S_Q = range(5)
_N_STATE = 5
_FD_STEP = 1e-7  # relative step of the constitutive functions' differences in T
_MODULUS_INDEX = np.array(MODULUS_SLOTS)  # the slots moduli() reads, as an index


@njit(cache=True)
def _solve3(a, b):
    """The solution of the 3 x 3 system a y = b (Cramer: no LAPACK call per step)."""
    c00 = a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1]
    c01 = a[1, 2] * a[2, 0] - a[1, 0] * a[2, 2]
    c02 = a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0]
    det = a[0, 0] * c00 + a[0, 1] * c01 + a[0, 2] * c02
    y0 = (b[0] * c00 + a[0, 1] * (a[1, 2] * b[2] - b[1] * a[2, 2])
          + a[0, 2] * (b[1] * a[2, 1] - a[1, 1] * b[2])) / det
    y1 = (a[0, 0] * (b[1] * a[2, 2] - a[1, 2] * b[2]) + b[0] * c01
          + a[0, 2] * (a[1, 0] * b[2] - b[1] * a[2, 0])) / det
    y2 = (a[0, 0] * (a[1, 1] * b[2] - b[1] * a[2, 1])
          + a[0, 1] * (b[1] * a[2, 0] - a[1, 0] * b[2]) + b[0] * c02) / det
    return y0, y1, y2


@njit(cache=True)
def _step_sensitivity(p, s, d11, dt, x, dg, T_new, adiabatic, directions, steps,
                      on_moduli, dS, dstress_k, p_j, A, b):
    """Forward sensitivities through one converged step of ``_uniaxial_path``: the
    tangent-linear step, by the implicit function theorem on the three conditions the step
    solves (lateral Kirchhoff stress zero, consistency q = sigma_y or dg = 0 on an elastic
    step, the heating) for its unknowns (lateral strain x, plastic increment dg, T_new).

    On diag(d11, x, x) the step of ``update_into`` is scalar: with the deviatoric trial
    strain e0 = 2/3 (ee_axial - ee_lateral + d11 - x) and m = |e0| - dg, tau_lateral =
    -G sign(e0) m + K vol, q = 3 G m, the new elastic strain sign(e0) m + vol / 3 (axial),
    -sign(e0) m / 2 + vol / 3 (lateral). The derivatives are analytic but the constitutive
    functions' in T and in the parameters, which are forward differences of
    ``flow_stress`` and ``moduli``: in T on a heating step only (elsewhere T does not move),
    ``moduli`` only along the directions that move its slots (on_moduli[j]).

    s: the state before the step (_S_*); dS (n_dir, _N_STATE): d state / d value before the
    step, updated in place; dstress_k: d Cauchy stress / d value after it. Direction j
    moves the packed parameters by directions[j] per unit of value j, steps[j] its
    difference step. p_j (a copy of p), A (3, 3), b (3): the caller's scratch arrays.
    Returns False where a sensitivity is not finite."""
    elastic = dg <= 0.0
    a_rate = d11 - x
    rate = 2.0 / 3.0 * abs(a_rate) / dt
    K, G, dlnE_dr = moduli(p, T_new, rate)
    h_T = _FD_STEP * T_new
    dlnE_dT = (moduli(p, T_new + h_T, rate)[1] - G) / (G * h_T) if adiabatic else 0.0
    vol = s[_S_EE_AXIAL] + 2.0 * s[_S_EE_LATERAL] + d11 + 2.0 * x
    e0 = 2.0 / 3.0 * (s[_S_EE_AXIAL] - s[_S_EE_LATERAL] + d11 - x)
    sgn = 1.0 if e0 >= 0.0 else -1.0
    m = abs(e0) - dg
    sy, dsde, dsdr, dsdT = 0.0, 0.0, 0.0, 0.0
    if not elastic:
        sy, dsde, dsdr = flow_stress(p, s[_S_EPS_P] + dg, dg / dt, T_new)
        if adiabatic:
            dsdT = (flow_stress(p, s[_S_EPS_P] + dg, dg / dt, T_new + h_T)[0] - sy) / h_T
    heat = p[layout.BETA] / (p[layout.RHO] * p[layout.CP])
    q = 3.0 * G * m
    # the unknowns' coefficients, (dx, ddg, dT): the same for every direction
    dm_u = (-2.0 / 3.0 * sgn, 0.0 if elastic else -1.0, 0.0)
    dlnG_u = (-2.0 / 3.0 * (1.0 if a_rate >= 0.0 else -1.0) / dt * dlnE_dr, 0.0, dlnE_dT)
    dvol_u = (2.0, 0.0, 0.0)
    dsy_u = (0.0, dsde + dsdr / dt, dsdT)
    for i in range(3):
        dGm = G * (dlnG_u[i] * m + dm_u[i])  # d(G m)
        A[0, i] = -sgn * dGm + K * (dlnG_u[i] * vol + dvol_u[i])
        A[1, i] = (1.0 if i == 1 else 0.0) if elastic else 3.0 * dGm - dsy_u[i]
        A[2, i] = 1.0 if i == 2 else 0.0
        if adiabatic:
            A[2, i] -= 0.5 * heat * (3.0 * dGm * dg + (s[_S_Q] + q) * (i == 1))
    tau0 = 2.0 * G * sgn * m + K * vol  # the axial Kirchhoff stress after the step
    ok = True
    for j in range(steps.size):
        h = steps[j]
        touches_heat = False
        for r in range(p.size):
            if directions[j, r] != 0.0:
                p_j[r] = p[r] + h * directions[j, r]
                touches_heat |= r == layout.BETA or r == layout.RHO or r == layout.CP
        # the known parts: the state's and the parameters' changes
        d_s = dS[j]
        dlnG = (moduli(p_j, T_new, rate)[1] - G) / (G * h) if on_moduli[j] else 0.0
        dm = 2.0 / 3.0 * sgn * (d_s[_S_EE_AXIAL] - d_s[_S_EE_LATERAL])
        dvol = d_s[_S_EE_AXIAL] + 2.0 * d_s[_S_EE_LATERAL]
        dGm = G * (dlnG * m + dm)
        b[0] = -sgn * dGm + K * (dlnG * vol + dvol)
        b[1] = 0.0
        if not elastic:
            dsy = (flow_stress(p_j, s[_S_EPS_P] + dg, dg / dt, T_new)[0] - sy) / h
            b[1] = 3.0 * dGm - dsy - dsde * d_s[_S_EPS_P]
        b[2] = -d_s[_S_T]
        if adiabatic:
            dheat = 0.0
            if touches_heat:
                dheat = (p_j[layout.BETA] / (p_j[layout.RHO] * p_j[layout.CP]) - heat) / h
            b[2] -= 0.5 * (dheat * (s[_S_Q] + q) * dg + heat * (d_s[_S_Q] + 3.0 * dGm) * dg)
        for r in range(p.size):  # p_j back to p
            if directions[j, r] != 0.0:
                p_j[r] = p[r]
        b[0], b[1], b[2] = -b[0], -b[1], -b[2]
        dx, ddg, dT = _solve3(A, b)
        # the outputs
        dlnG += dlnG_u[0] * dx + dlnG_u[2] * dT
        dm += dm_u[0] * dx + dm_u[1] * ddg
        dvol += 2.0 * dx
        dGm = G * (dlnG * m + dm)
        dtau0 = 2.0 * sgn * dGm + K * (dlnG * vol + dvol)
        d_s[_S_EE_AXIAL] = sgn * dm + dvol / 3.0
        d_s[_S_EE_LATERAL] = -0.5 * sgn * dm + dvol / 3.0
        d_s[_S_EPS_P] += ddg
        d_s[_S_T] = dT
        d_s[_S_Q] = 3.0 * dGm
        dstress_k[j] = (dtau0 - tau0 * dvol) * np.exp(-vol)
        for r in range(_N_STATE):
            ok &= np.isfinite(d_s[r])
    return ok


@njit(cache=True, nogil=True)  # nogil: fits evaluate curves on parallel threads
def _uniaxial_path(p, strain, dt, T0, mode, hist_strain, hist_T, directions, steps,
                   on_moduli):
    """The response along the path; with directions (n_dir, packed size) and their steps
    (n_dir), also d stress / d value for each (no network: its conformation is not in the
    tangent-linear step); n_dir = 0 for none. on_moduli[j]: whether direction j moves a
    slot that ``moduli`` reads."""
    n = strain.size
    n_dir = steps.size
    dstress = np.zeros((n, n_dir))
    dS = np.zeros((n_dir, _N_STATE))
    s, p_j, A, b = np.empty(_N_STATE), p.copy(), np.empty((3, 3)), np.empty(3)
    # The sensitivities stop (NaN from there on) where the path stops depending smoothly
    # on its values: a sensitivity not finite, or the plastic rate crossing eps0, the rate
    # term's kink, a third time. A pull crosses it once as the flow sets in; a path whose
    # steps alternate across it (the plastic rate pinned near eps0: 60 °C at 0.01 1/s)
    # has forward differences that change by orders of magnitude with their step, and
    # tangent-linear sensitivities that grow without bound.
    smooth, crossings, above = True, 0, False
    stress = np.zeros(n)
    eps_p_out = np.zeros(n)
    T_out = np.full(n, T0)
    if mode == _PRESCRIBED:
        T_out[0] = np.interp(strain[0], hist_strain, hist_T)
    eps_e = np.zeros((3, 3))
    eps_p, T, q_old = 0.0, T_out[0], 0.0
    ratio = -p[layout.NU]
    heat = p[layout.BETA] / (p[layout.RHO] * p[layout.CP])
    deps = np.zeros((3, 3))
    # the update's outputs, made once: new arrays per call were ~15 % of a curve's time
    tau, ee, D = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3, 3, 3))
    dT_last = 0.0  # the last step's heating: the adiabatic iteration's first guess
    dg = 0.0  # the last evaluation's plastic increment
    has_net = network.active(p)
    B, B_new, L = np.eye(3), np.eye(3), np.zeros((3, 3))
    s_net, work = np.zeros((3, 3)), np.empty((4, 3, 3))
    J = 1.0
    for k in range(1, n):
        d11 = strain[k] - strain[k - 1]
        T_new = T + dT_last if mode == _ADIABATIC else T
        if mode == _PRESCRIBED:
            T_new = np.interp(strain[k], hist_strain, hist_T)
        for _ in range(20 if mode == _ADIABATIC else 1):
            x = ratio * d11
            for _ in range(50):
                deps[0, 0], deps[1, 1], deps[2, 2] = d11, x, x
                ep = update_into(p, eps_e, eps_p, deps, dt[k], T_new, tau, ee, D, True, dg)
                dg = ep - eps_p  # the next evaluation's first guess (-17 % at 22.7 1/s)
                lateral, axial, slope = tau[1, 1], tau[0, 0], D[1, 1, 1, 1] + D[1, 1, 2, 2]
                if has_net:  # the network's Kirchhoff stress J s_N beside tau
                    J = np.exp(ee[0, 0] + ee[1, 1] + ee[2, 2])
                    L[0, 0], L[1, 1], L[2, 2] = d11 / dt[k], x / dt[k], x / dt[k]
                    network.update_conformation(p, B, L, dt[k], T_new, B_new, work)
                    network.stress_into(p, B_new, T_new, s_net)
                    lateral += J * s_net[1, 1]
                    axial += J * s_net[0, 0]
                    # s_N11 = G (B11 - B00) / 3 and dB11/dx = 2 (B11 - 1 + h), h the half
                    # step's relaxation factor, taken as 1 (a Newton slope, not the answer)
                    slope += J * network.modulus(p, T_new) * 2.0 / 3.0 * B_new[1, 1]
                if abs(lateral) <= 1e-12 * max(abs(axial), 1.0):
                    break
                x -= lateral / slope
            if mode != _ADIABATIC:
                break
            q_new = abs(tau[0, 0] - tau[1, 1])
            T_next = T + heat * 0.5 * (q_old + q_new) * (ep - eps_p)
            converged = abs(T_next - T_new) <= 1e-11 * T_next
            T_new = T_next
            if converged:
                break
        if n_dir > 0 and smooth and ep > eps_p:
            now_above = (ep - eps_p) / dt[k] > p[layout.EPS0]
            crossings += now_above != above
            above = now_above
            smooth = crossings <= 2
        if n_dir > 0 and smooth:
            s[_S_EE_AXIAL], s[_S_EE_LATERAL] = eps_e[0, 0], eps_e[1, 1]
            s[_S_EPS_P], s[_S_T], s[_S_Q] = eps_p, T, q_old
            smooth = _step_sensitivity(p, s, d11, dt[k], x, ep - eps_p, T_new,
                                       mode == _ADIABATIC, directions, steps,
                                       on_moduli, dS, dstress[k], p_j, A, b)
        if n_dir > 0 and not smooth:
            dstress[k:, :] = np.nan
            n_dir = 0
        ratio = x / d11
        dT_last = T_new - T
        eps_e[:] = ee
        eps_p, T = ep, T_new
        q_old = abs(tau[0, 0] - tau[1, 1])
        J = np.exp(eps_e[0, 0] + eps_e[1, 1] + eps_e[2, 2])
        stress[k] = tau[0, 0] / J
        if has_net:
            B[:] = B_new
            stress[k] += s_net[0, 0]
        eps_p_out[k] = eps_p
        T_out[k] = T
    return stress, eps_p_out, T_out, dstress


def curve_csv(curve: PointCurve) -> str:
    """The curve as CSV: strain, stress_MPa, plastic_strain, temperature_C (shortest floats
    that read back exactly)."""
    rows = ["strain,stress_MPa,plastic_strain,temperature_C"]
    rows += [",".join(map(fmt_float, (e, s / MPA, p, t - KELVIN))) for e, s, p, t in
             zip(curve.strain, curve.stress_Pa, curve.plastic_strain, curve.temperature_K,
                 strict=True)]
    return "\n".join(rows) + "\n"


def strain_path(max_strain: float, n_steps: int = 1000, unload_to: float | None = None
                ) -> np.ndarray:
    """Axial log strain from 0 to max_strain in n_steps, optionally back down to unload_to."""
    if not max_strain > 0:
        raise ValueError(f"max_strain: expected > 0, got {max_strain}")
    if isinstance(n_steps, bool) or not isinstance(n_steps, int | np.integer) or n_steps < 1:
        raise ValueError(f"steps: expected an integer >= 1, got {n_steps}")
    path = np.linspace(0.0, max_strain, n_steps + 1)
    if unload_to is not None:
        if not 0 <= unload_to < max_strain:
            raise ValueError(f"unload_to: expected in [0, max_strain), got {unload_to}")
        down = np.linspace(max_strain, unload_to, max(2, n_steps // 4))
        path = np.concatenate([path, down[1:]])
    return path


def uniaxial_curve(
    material: Material,
    temperature_K: float,
    strain_rate_per_s: float,
    strain: np.ndarray,
    thermal: str = "isothermal",
    temperature_history: tuple[np.ndarray, np.ndarray] | None = None,
    time_s: np.ndarray | None = None,
    directions: np.ndarray | None = None,
    steps: np.ndarray | None = None,
) -> PointCurve:
    """Uniaxial-stress curve along an axial log-strain path at a constant |true strain rate|.

    temperature_history: (strain, T_K) for ``thermal="prescribed"``. time_s: the times of the
    path's points, for a rate that varies (then strain_rate_per_s is not used).
    directions: (n_dir, packed size), the packed parameters' change per unit of each of n_dir
    values, with steps (n_dir) the finite-difference step in each value: the curve then
    carries d stress / d value along the path (forward sensitivities through each converged
    step, docs/material.md "Sensitivities"). Not with a transient network.
    """
    if thermal not in THERMAL_MODES:
        raise ValueError(f"thermal: expected one of {THERMAL_MODES}, got {thermal!r}")
    if not strain_rate_per_s > 0:
        raise ValueError(f"strain_rate_per_s: expected > 0, got {strain_rate_per_s}")
    if not temperature_K > 0:
        raise ValueError(f"temperature: expected above absolute zero, got {temperature_K} K")
    # contiguous: a strided view would compile the kernel a second time, for that layout
    strain = np.ascontiguousarray(strain, dtype=float)
    increments = np.diff(strain)
    if np.any(increments == 0):
        raise ValueError("strain path: consecutive strains must differ")
    if time_s is None:
        dt = np.concatenate([[0.0], np.abs(increments) / strain_rate_per_s])
    else:
        dt = np.concatenate([[0.0], np.diff(np.asarray(time_s, dtype=float))])
        if dt.size != strain.size or np.any(dt[1:] <= 0):
            raise ValueError("time_s: expected increasing times, one per strain point")
    mode = THERMAL_MODES.index(thermal)
    if mode == _PRESCRIBED:
        if temperature_history is None:
            raise ValueError("thermal='prescribed' needs temperature_history=(strain, T_K)")
        hist_strain, hist_T = (np.ascontiguousarray(a, dtype=float) for a in temperature_history)
    else:
        hist_strain, hist_T = np.zeros(1), np.zeros(1)
    p = material.packed()
    if directions is None:
        directions, steps = np.zeros((0, p.size)), np.zeros(0)
    else:
        directions = np.ascontiguousarray(directions, dtype=float)
        steps = np.ascontiguousarray(steps, dtype=float)
        if directions.shape != (steps.size, p.size) or not np.all(steps != 0):
            raise ValueError(f"directions: expected ({steps.size}, {p.size}) with nonzero "
                             f"steps, got {directions.shape}")
        if network.active(p):
            raise ValueError("directions: no sensitivities with a transient network")
    on_moduli = np.any(directions[:, _MODULUS_INDEX] != 0.0, axis=1)
    stress, eps_p, T, dstress = _uniaxial_path(
        p, strain, dt, float(temperature_K), mode, hist_strain, hist_T, directions, steps,
        on_moduli
    )
    return PointCurve(strain, stress, eps_p, T, np.cumsum(dt),
                      dstress if steps.size else None)


def cut_path(strain: np.ndarray, max_step: float = MAX_STEP) -> tuple[np.ndarray, np.ndarray]:
    """A model strain path through a curve's strains, each interval cut into steps of at
    most ``max_step``, from zero; and the path index of each of the curve's points (repeated
    strains share one)."""
    unique, index = np.unique(strain, return_inverse=True)
    if unique[0] > 0.0:  # the model starts stress-free: give it the origin the curve left out
        unique, index = np.concatenate([[0.0], unique]), index + 1
    # 1e-9: 0.005 / 0.001 is 5.000000000000001 in floating point, and must give 5 steps
    cuts = np.maximum(1, np.ceil(np.diff(unique) / max_step - 1e-9).astype(int))
    pieces = [np.linspace(a, b, k + 1)[:-1] for a, b, k in zip(unique[:-1], unique[1:], cuts,
                                                                 strict=True)]
    at = np.concatenate([[0], np.cumsum(cuts)])
    return np.concatenate([*pieces, unique[-1:]]), at[index]


@dataclass(frozen=True, eq=False)  # eq=False: generated __eq__ on arrays would raise
class CurvePath:
    """The material point along a measured curve: the model path through the curve's true
    (log) strains, cut by :func:`cut_path`, and the path index of each data point.

    time_s: the times of the path's points when the rate is not constant (a dog-bone pulled
    at constant crosshead speed), else None.
    """

    strain: np.ndarray  # the data points' true strains
    path: np.ndarray
    pick: np.ndarray
    time_s: np.ndarray | None = None

    @classmethod
    def through(cls, strain: np.ndarray, max_step: float = MAX_STEP) -> CurvePath:
        strain = np.asarray(strain, dtype=float)
        return cls(strain, *cut_path(strain, max_step))

    def run(self, material: Material, temperature_K: float, strain_rate_per_s: float,
            thermal: str = "isothermal", measured_T_K: np.ndarray | None = None,
            directions: np.ndarray | None = None, steps: np.ndarray | None = None
            ) -> PointCurve:
        """The response at the data points. measured_T_K: the specimen temperature measured
        at each data point; when given it drives the temperature (``thermal`` is then
        "prescribed"). directions, steps: sensitivities, as in :func:`uniaxial_curve`."""
        history = None
        if measured_T_K is not None:
            thermal, history = "prescribed", (self.strain, measured_T_K)
        res = uniaxial_curve(material, temperature_K, strain_rate_per_s, self.path, thermal,
                             history, time_s=self.time_s, directions=directions, steps=steps)
        k = self.pick
        sens = None if res.stress_sensitivity_Pa is None else res.stress_sensitivity_Pa[k]
        return PointCurve(res.strain[k], res.stress_Pa[k], res.plastic_strain[k],
                          res.temperature_K[k], res.time_s[k], sens)
