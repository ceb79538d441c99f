"""The SPH particle update along uniaxial stress against the material point, with model
extensions switched on.

Every SPH step advances each particle's stress by :func:`sph_impact.strength.update` from its
velocity gradient. Here one particle is driven by the velocity gradient of uniaxial stress,
L = diag(rate, x, x), the lateral rate x found each step (secant) so that the lateral Cauchy
stress s_xx - p vanishes: the SPH solver's own constitutive path (Jaumann deviator, EOS
pressure, radial return, heating) along the material point's loading.

The two differ by construction in three parts that are not the strength law, and the test
material takes each out so that what remains is the law and its extensions:

- E(T) enters the SPH rate form (hypoelastic): a modulus that falls as the particle heats
  does not release the stored elastic strain, while the point's Hencky law does (at 10/s and
  strain 1 that moves the plastic strain by 0.05). E is held at Table 2's 23 °C value.
- The SPH's volume response is the equation of state; Table 7's Mie–Grüneisen c0 (paper
  Eq. 7, the P-wave speed) gives a bulk modulus of 470 MPa against the 366 MPa of E and nu.
  The EOS here is linear with the bulk modulus of E and nu.
- The SPH temperature carries Table 5's latent heat from 296 K on; the point's adiabatic law
  is rho cp dT = beta dW_p. The latent heat is set to zero.

One convention stays: the SPH applies the yield condition to the Cauchy stress, the material
point (and the FE model) to the Kirchhoff stress tau = J sigma. So the SPH's Cauchy stress is
compared with the point's Kirchhoff stress, J from the point's elastic volume change.
"""

import dataclasses
import math

import numpy as np
import pytest

from material import layout, params
from material.elasticity import moduli
from material.network import conformation_path, free_energy, relaxation_time
from material.network import modulus as network_modulus
from material.params import EquationOfState
from material.point import PointCurve, uniaxial_curve
from material.thermal import energy_from_temperature
from sph_impact import numerics as nm
from sph_impact.strength import update

T0_K = 296.15
STRAIN = np.linspace(0.0, 1.0, 1001)  # true strain, steps of 1e-3 as the point's MAX_STEP
LATERAL_TOL = 1e-10  # lateral stress relative to the axial one


def _comparable(extension: str | None) -> params.Material:
    """Table 7 with an extension, E constant, a linear EOS of E and nu, no latent heat."""
    mat = params.load("table7", [extension] if extension else [])
    el = mat.elasticity
    mat = dataclasses.replace(mat, elasticity=dataclasses.replace(
        el, E_Pa=(el.E_Pa[0],) * len(el.E_Pa)))
    K = moduli(mat.packed(), T0_K, 0.0)[0]
    return dataclasses.replace(
        mat, eos=EquationOfState(s=0.0, gamma0=0.0,
                                 c0_m_per_s=math.sqrt(K / el.rho_kg_per_m3)),
        thermal=dataclasses.replace(mat.thermal, latent_heat_J_per_kg=0.0))


@dataclasses.dataclass(frozen=True)
class SphCurve:
    stress_Pa: np.ndarray  # axial Cauchy stress
    temperature_K: np.ndarray
    lateral_rate_per_s: np.ndarray


def _sph_uniaxial(mat: params.Material, rate_per_s: float, strain: np.ndarray) -> SphCurve:
    """One SPH particle through strength.update along uniaxial stress at a constant true
    strain rate."""
    p = mat.packed()
    materials, which = p[None, :].copy(), np.zeros(1, np.int32)
    one = lambda v=0.0: np.full(1, float(v))  # noqa: E731
    state = dict(rho=one(p[layout.RHO]), s=np.zeros((1, 3, 3)), eps_p=one(), e=one(),
                 e_th=one(energy_from_temperature(p, T0_K)), w_p=one(), p=one(), T=one(T0_K),
                 cs=one(), R=np.zeros((1, 3, 3)))
    num = nm.pack(alpha=0.0, beta=0.0, eta=0.0, as_eps=0.0, as_n=4.0, w_dx=1.0, friction=0.0,
                  cfl=0.3, r_particle=1.0, av_switch=False)
    no_heat, no_work = one(), one()

    def advance(x: float, dt: float) -> tuple[dict, float, float]:
        trial = {k: v.copy() for k, v in state.items()}
        G = (np.diag([rate_per_s, x, x]) * trial["rho"][0])[None]  # G = rho L
        update(materials, which, trial["rho"], trial["s"], trial["eps_p"], trial["e"],
               trial["e_th"], trial["w_p"], trial["p"], trial["T"], trial["cs"], trial["R"],
               G, no_heat, no_work, dt, num, np.eye(3)[None].copy(), np.zeros((1, 3, 3)))
        axial = trial["s"][0, 0, 0] - trial["p"][0]
        return trial, trial["s"][0, 1, 1] - trial["p"][0], axial

    stress, temp, lateral = [0.0], [T0_K], [0.0]
    x = -p[layout.NU] * rate_per_s
    for k in range(1, strain.size):
        dt = (strain[k] - strain[k - 1]) / rate_per_s
        x0, (_, f0, _) = x, advance(x, dt)
        x1 = x + 1e-3 * rate_per_s
        trial, f1, axial = advance(x1, dt)
        for _ in range(30):
            if abs(f1) <= LATERAL_TOL * max(abs(axial), 1.0):
                break
            x0, x1, f0 = x1, x1 - f1 * (x1 - x0) / (f1 - f0), f1
            trial, f1, axial = advance(x1, dt)
        else:
            raise AssertionError(f"lateral stress did not vanish at step {k}: {f1} Pa")
        x, state = x1, trial
        stress.append(axial)
        temp.append(state["T"][0])
        lateral.append(x)
    return SphCurve(np.array(stress), np.array(temp), np.array(lateral))


def _kirchhoff(mat: params.Material, curve: PointCurve) -> np.ndarray:
    """The point's axial Kirchhoff stress tau = J sigma: with the lateral stress zero the
    mean stress is tau / 3, so ln J = tau / (3 K(T)); a fixed point (contraction tau / 3K,
    below 0.1 here)."""
    p = mat.packed()
    tau = np.empty_like(curve.stress_Pa)
    for k, (sigma, T) in enumerate(zip(curve.stress_Pa, curve.temperature_K, strict=True)):
        K, J = moduli(p, T, 0.0)[0], 1.0
        for _ in range(60):
            J = math.exp(sigma * J / (3.0 * K))
        tau[k] = sigma * J
    return tau


# The SPH's yield on Cauchy stress makes its plastic work per mass J times the point's
# (J - 1 ~ 2.5 % at strain 1): the particle ends 0.21 K hotter at 8.6 K of heating, a
# difference that does not shrink with the step (0.218, 0.214, 0.212 K at 500, 1000, 2000
# steps). Through the temperature-dependent extensions that is 0.26-0.33 % of the stress;
# through the others 0.03-0.08 %. 0.5 % is 30x below the smallest extension effect below.
RTOL = 5e-3


@pytest.mark.parametrize(("extension", "rate_per_s", "max_strain"), [
    (None, 0.01, 1.0),
    (None, 10.0, 0.6),  # to 0.6: the particle stays below theta_trans (308 K)
    ("continuous_transition:depth=0.3,T_mid_K=300,width_K=5", 0.01, 1.0),
    ("nonlinear_rate_sensitivity:C2=0.2,rate2_per_s=1", 10.0, 0.6),
    ("yield_peak:peak=0.3,eps_soft=0.05", 0.01, 1.0),
    ("temperature_dependent_hardening:k_B=0.05", 0.01, 1.0),
])
def test_sph_update_along_uniaxial_stress_follows_the_material_point(
        extension, rate_per_s, max_strain) -> None:
    # Above theta_trans the softening (1 - theta_hat^m, m = 0.48) is so steep that the
    # 0.2 K above turns into percent: the comparison stops below it.
    strain = STRAIN[STRAIN <= max_strain + 1e-12]
    mat = _comparable(extension)
    sph = _sph_uniaxial(mat, rate_per_s, strain)
    point = uniaxial_curve(mat, T0_K, rate_per_s, strain, "adiabatic")
    assert point.temperature_K.max() < mat.johnson_cook.theta_trans_K
    assert sph.temperature_K[-1] - T0_K > 5.0  # adiabatic heating is in the comparison
    tau = _kirchhoff(mat, point)
    np.testing.assert_allclose(sph.stress_Pa[1:], tau[1:], rtol=RTOL)
    if extension is not None:  # the extension changes the curve, so agreement means it ran
        plain = uniaxial_curve(_comparable(None), T0_K, rate_per_s, strain, "adiabatic")
        assert np.max(np.abs(point.stress_Pa[1:] / plain.stress_Pa[1:] - 1)) > 30 * RTOL


def test_sph_rate_dependent_modulus_scales_the_shear_modulus_not_the_eos() -> None:
    # In the SPH the volume response is the EOS, so a rate-dependent modulus acts on G alone:
    # the elastic uniaxial slope is 9 K G' / (3 K + G') with K the EOS's and G' the shear
    # modulus at the von Mises rate of the deviatoric rate of deformation, (2/3)(rate - x).
    rate, k_E = 10.0, 0.05
    mat = _comparable(f"rate_dependent_modulus:k_E={k_E}")
    strain = STRAIN[:6]  # to 0.005, elastic (yield near 0.075)
    sph = _sph_uniaxial(mat, rate, strain)
    p = mat.packed()
    K = mat.elasticity.rho_kg_per_m3 * mat.eos.c0_m_per_s**2
    eq_rate = 2.0 / 3.0 * (rate - sph.lateral_rate_per_s[-1])
    G = moduli(p, T0_K, eq_rate)[1]
    G_plain = moduli(p, T0_K, 0.0)[1]
    assert G / G_plain - 1 == pytest.approx(k_E * math.log(eq_rate / p[layout.EPS0]), rel=1e-12)
    slope = sph.stress_Pa[-1] / strain[-1]
    # 5e-4: the hypoelastic Cauchy stress and the EOS linear in rho / rho0 - 1 depart from a
    # slope times the log strain at second order in the strain (measured 7e-5 at 0.005)
    assert slope == pytest.approx(9 * K * G / (3 * K + G), rel=5e-4)
    plain = _sph_uniaxial(_comparable(None), rate, strain)
    # the term acts: G x 1.36, the slope x 1.32
    assert sph.stress_Pa[-1] / plain.stress_Pa[-1] - 1 > 0.2


# ------------------------------------------------------------------ the transient network


def test_a_molten_particle_carries_the_network_stress_and_books_its_energy() -> None:
    """One particle of table7_network above theta_melt (Johnson–Cook carries nothing there),
    sheared at Weissenberg number 1 through strength.update: its deviator is the network's
    of the material point (network.conformation_path, the same update), and its internal
    energy gains the stress work, which equals the network's stored energy plus its
    dissipation, (G_N / 2 lambda) (tr B + tr B^-1 - 6), to the splitting's O(dt^2)."""
    mat = params.load("table7_network")
    p = mat.packed()
    T_K = 500.0
    lam, G_N = relaxation_time(p, T_K), network_modulus(p, T_K)
    rate, steps = 1.0 / lam, 400
    dt = 2.0 * lam / steps
    L = np.zeros((3, 3))
    L[0, 1] = rate
    rho = p[layout.RHO]
    one = lambda v=0.0: np.full(1, float(v))  # noqa: E731
    st = dict(rho=one(rho), s=np.zeros((1, 3, 3)), eps_p=one(), e=one(),
              e_th=one(energy_from_temperature(p, T_K)), w_p=one(), p=one(), T=one(T_K),
              cs=one(), R=np.zeros((1, 3, 3)))
    B, s_net = np.eye(3)[None].copy(), np.zeros((1, 3, 3))
    num = nm.pack(alpha=0.0, beta=0.0, eta=0.0, as_eps=0.0, as_n=4.0, w_dx=1.0, friction=0.0,
                  cfl=0.3, r_particle=1.0, av_switch=False)
    e0 = st["e"][0]
    dissipated, last = 0.0, 0.0
    for _ in range(steps):
        update(p[None, :].copy(), np.zeros(1, np.int32), st["rho"], st["s"], st["eps_p"],
               st["e"], st["e_th"], st["w_p"], st["p"], st["T"], st["cs"], st["R"],
               (L * rho)[None], one(), one(), dt, num, B, s_net)
        Bk = B[0]
        rate_d = G_N / (2 * lam) * (np.trace(Bk) + np.trace(np.linalg.inv(Bk)) - 6.0)
        dissipated += 0.5 * dt * (last + rate_d)
        last = rate_d
    point_B, point_s = conformation_path(p, np.repeat(L[None], steps, axis=0), dt,
                                         np.full(steps, T_K), np.eye(3))
    assert st["T"][0] == T_K and np.all(st["s"] == 0.0)  # molten: no JC stress, no heat
    # the same update; L = (rho L) / rho differs from L in the last bit
    assert np.allclose(B[0], point_B[-1], rtol=1e-12, atol=1e-15)
    assert np.allclose(s_net[0], point_s[-1], rtol=1e-12, atol=1e-15 * G_N)
    stored = free_energy(p, B[0], T_K)
    work = (st["e"][0] - e0) * rho
    # tolerance: 1e-4 of the work, against the splitting's (dt / lambda)^2 = 2.5e-5
    assert work == pytest.approx(stored + dissipated, rel=1e-4)
    assert dissipated > 0.3 * work  # at Wi = 1 a good part is dissipated: the test has teeth
