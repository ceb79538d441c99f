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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from material import layout, network
from material.fileio import fmt_float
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


@njit(cache=True, nogil=True)  # nogil: fits evaluate curves on parallel threads
def _uniaxial_path(p, strain, dt, T0, mode, hist_strain, hist_T):
    n = strain.size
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
    return stress, eps_p_out, T_out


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
) -> PointCurve:
    """Uniaxial-stress curve along an axial log-strain path at a constant |true strain rate|.

    temperature_history: (strain, T_K) for ``thermal="prescribed"``. time_s: the times of the
    path's points, for a rate that varies (then strain_rate_per_s is not used).
    """
    if thermal not in THERMAL_MODES:
        raise ValueError(f"thermal: expected one of {THERMAL_MODES}, got {thermal!r}")
    if not strain_rate_per_s > 0:
        raise ValueError(f"strain_rate_per_s: expected > 0, got {strain_rate_per_s}")
    if not temperature_K > 0:
        raise ValueError(f"temperature: expected above absolute zero, got {temperature_K} K")
    # contiguous: a strided view would compile the kernel a second time, for that layout
    strain = np.ascontiguousarray(strain, dtype=float)
    steps = np.diff(strain)
    if np.any(steps == 0):
        raise ValueError("strain path: consecutive strains must differ")
    if time_s is None:
        dt = np.concatenate([[0.0], np.abs(steps) / strain_rate_per_s])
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
    stress, eps_p, T = _uniaxial_path(
        material.packed(), strain, dt, float(temperature_K), mode, hist_strain, hist_T
    )
    return PointCurve(strain, stress, eps_p, T, np.cumsum(dt))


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
            thermal: str = "isothermal", measured_T_K: np.ndarray | None = None) -> PointCurve:
        """The response at the data points. measured_T_K: the specimen temperature measured
        at each data point; when given it drives the temperature (``thermal`` is then
        "prescribed")."""
        history = None
        if measured_T_K is not None:
            thermal, history = "prescribed", (self.strain, measured_T_K)
        res = uniaxial_curve(material, temperature_K, strain_rate_per_s, self.path, thermal,
                             history, time_s=self.time_s)
        k = self.pick
        return PointCurve(res.strain[k], res.stress_Pa[k], res.plastic_strain[k],
                          res.temperature_K[k], res.time_s[k])
