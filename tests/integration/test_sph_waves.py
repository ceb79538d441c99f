"""Wave propagation in uniaxial strain against closed forms.

A column periodic in x and y (every particle's lateral velocity held at zero, so the lateral
faces never exist) is driven at its top by a piston of held particles moving down at a
constant speed. In uniaxial strain the elastic front travels at the P-wave speed
sqrt((lambda + 2 mu) / rho) and a strong front at the Hugoniot's Us = c0 + s Up.
"""

import dataclasses
import math

import numpy as np
import pytest

from material.elasticity import lame_parameters
from material.params import EquationOfState
from sph_impact.bodies import build_state
from sph_impact.case import Body, ImpactCase, resolve_material
from sph_impact.integrator import time_step
from sph_impact.step import initialize, step

DX = 0.5e-3
NXY = 8  # the smallest periodic cross-section the neighbour search allows at h = 1.3 dx


def _column(material, length_cells: int, piston_speed: float) -> ImpactCase:
    w, L = NXY * DX, length_cells * DX
    col = Body("column", "box", material, center_m=(0, 0, -0.5 * L), size_m=(w, w, L),
               hold=("x", "y"), temperature_K=295.0)
    piston = Body("piston", "box", material, center_m=(0, 0, 2 * DX), size_m=(w, w, 4 * DX),
                  hold=("x", "y", "z"), velocity_m_s=(0, 0, -piston_speed),
                  temperature_K=295.0)
    span = (-0.5 * w, 0.5 * w)
    return ImpactCase("column", DX, 1.0, (col, piston), analysis="none",
                      periodic_m=(span, span, None))


def _crossing(t: np.ndarray, v: np.ndarray, level: float) -> float:
    k = int(np.argmax(v >= level))
    assert k > 0, "the front never arrived"
    return t[k - 1] + (level - v[k - 1]) * (t[k] - t[k - 1]) / (v[k] - v[k - 1])


def test_p_wave_speed_matches_lame_modulus() -> None:
    cu = resolve_material("ofhc_copper", None, "test", "material")
    lam, mu = lame_parameters(124e9, 0.34)
    rho = cu.elasticity.rho_kg_per_m3
    # EOS bulk speed consistent with E and nu, so EOS pressure + Eq. 4 shear = lambda + 2 mu
    cu = dataclasses.replace(cu, eos=EquationOfState(
        s=cu.eos.s, gamma0=cu.eos.gamma0, c0_m_per_s=math.sqrt((lam + 2 * mu / 3) / rho)))
    c_p = math.sqrt((lam + 2 * mu) / rho)
    vp = 0.05  # strain vp / c_p = 1e-5: elastic (yield strain A / E = 7e-4)
    case = _column(cu, 80, vp)
    st = build_state(case)
    initialize(st)
    z0 = np.empty(st.n)
    z0[st.pid] = st.x[:, 2]
    stations = [np.argmin(np.abs(z0 + k * DX) + 1e3 * (st.body[np.argsort(st.pid)] != 0))
                for k in (15.5, 55.5)]
    times, vel = [], []
    while st.t < 62 * DX / c_p:
        step(st, time_step(st, st.omega_contact))
        where = np.argsort(st.pid)[stations]
        times.append(st.t)
        vel.append(-st.v[where, 2])
    times, vel = np.array(times), np.array(vel)
    assert np.max(np.abs(st.eps_p)) == 0.0  # it stayed elastic
    t1, t2 = (_crossing(times, vel[:, k], 0.5 * vp) for k in range(2))
    c = 40 * DX / (t2 - t1)
    # the brief's 2 %; measured -1.9 % (-0.7 % with the corrected gradient before session
    # 12: the plain one carries the kernel's 0.7 % lattice error into both the strain rate
    # and the force). Pressure alone (no Eq. 4 shear) would be 18 % slow
    assert c == pytest.approx(c_p, rel=0.02)


def test_piston_shock_speed_follows_the_hugoniot() -> None:
    """Up = 500 m/s into copper without strength: Us = c0 + s Up = 4685 m/s."""
    cu = resolve_material("ofhc_copper", None, "test", "material").replace_jc(A_Pa=1e3,
                                                                             B_Pa=0.0)
    up = 500.0
    us = cu.c0_m_per_s + cu.eos.s * up
    length = 100
    case = _column(cu, length, up)
    st = build_state(case)
    initialize(st)
    front = []
    while st.t < 0.8 * length * DX / us:
        step(st, time_step(st, st.omega_contact))
        if st.t > 0.25 * length * DX / us and st.step % 4 == 0:
            m = st.body == 0
            z, v = st.x[m, 2], -st.v[m, 2]
            order = np.argsort(-z)
            z, v = z[order], v[order]
            k = int(np.argmin(v >= 0.5 * up))  # first particle below half speed, from the top
            front.append((st.t, z[k - 1] + (0.5 * up - v[k - 1]) * (z[k] - z[k - 1])
                          / (v[k] - v[k - 1])))
    t, z = np.array(front).T
    speed = -np.polyfit(t, z, 1)[0]
    # the brief's 3 %; measured 0.7 %. The acoustic speed c0 alone would be 16 % slow
    assert speed == pytest.approx(us, rel=0.03)
    behind = (st.body == 0) & (st.x[:, 2] > -0.3 * length * DX) & (st.x[:, 2] < -0.1 * length * DX)
    # Rankine-Hugoniot density rho0 Us / (Us - Up), within 1 % (the jump itself is 12 %)
    assert np.mean(st.rho[behind]) == pytest.approx(cu.elasticity.rho_kg_per_m3 * us / (us - up),
                                                    rel=0.01)
