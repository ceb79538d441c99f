"""One time step: the algorithm, each line a call into one module."""

from __future__ import annotations

import numba
import numpy as np

from material import layout
from sph_impact import contact, equations, integrator, neighbours, strength, viscosity
from sph_impact import numerics as nm
from sph_impact.state import State

# Below this many particles a step runs on one thread: the ~8 parallel regions of a step cost
# more in start-up and barriers than they save (much more on a machine shared with other jobs).
PARALLEL_MIN = 5000


def step_threads(n: int) -> int:
    """The Numba threads a step of n particles runs on."""
    return 1 if n < PARALLEL_MIN else numba.get_num_threads()


def step(state: State, dt: float) -> None:
    """Advance the state from t^n to t^{n+1} = t^n + dt (leapfrog, see integrator)."""
    threads = numba.get_num_threads()
    numba.set_num_threads(step_threads(state.n))
    try:
        _step(state, dt)
    finally:
        numba.set_num_threads(threads)


def _step(state: State, dt: float) -> None:
    integrator.kick(state, dt)               # v^{n+1/2} from a^n
    integrator.drift(state, 0.5 * dt)        # x^{n+1/2}
    neighbours.update(state, force=state.scratch.pop("force_rebuild", False))
    velocity_gradient(state)                 # G (L = G / rho), viscous heat at n+1/2
    stress_update(state, dt)                 # rho, s (Jaumann + return), e, T, p at n+1
    av_next = viscosity_switch(state)        # Balsara factors for the next step's sweeps
    integrator.drift(state, 0.5 * dt)        # x^{n+1}
    internal_forces(state, integrator.predicted_velocity(state, dt))  # a^{n+1}
    contact.apply(state, state.walls, dt, state.friction, state.r_contact)
    if av_next is not None:
        state.av_switch[:] = av_next
    integrator.finish(state, dt)


def initialize(state: State) -> None:
    """Pressure, sound speed and a^0 of the initial state (before the first step)."""
    strength.initial_state(state.materials, state.mat, state.rho, state.e, state.s, state.T,
                           state.p, state.cs, state.R, state.num, state.B, state.s_net)
    neighbours.update(state, force=True)
    internal_forces(state)
    contact.apply(state, state.walls, 0.0, 0.0, state.r_contact)


def has_network(state: State) -> bool:
    """Whether a material of the run has a transient network (material/network.py)."""
    return bool(np.any(state.materials[:, layout.NET_G_REF] > 0.0))


def viscosity_switch(state: State) -> np.ndarray | None:
    """Balsara factors from this step's L = G / rho (G of sweep 1, rho and c of t^{n+1}), or
    None with the switch off. Taken before sweep 2 (which reuses G's memory) and put in place
    after it: both sweeps of the next step use the same ones, so viscous work and heating
    stay partners."""
    if state.num[nm.AV_SWITCH] <= 0:
        return None
    out = _scratch(state, "av_next", (state.n,))
    viscosity.balsara(out, state.scratch["G"], state.rho, state.cs, state.h)
    return out


def _scratch(state: State, name: str, shape: tuple[int, ...]) -> np.ndarray:
    arr = state.scratch.get(name)
    if arr is None or arr.shape != shape:
        arr = state.scratch[name] = np.zeros(shape)
    return arr


def velocity_gradient(state: State) -> None:
    n = state.n
    sc = state.scratch
    equations.rates(sc["offsets"], sc["nbr"], sc["slabs"], state.x, state.v, state.m, state.rho,
                    state.cs, state.R, state.av_switch, state.h, state.kernel, state.num,
                    state.period, _scratch(state, "G", (n, 3, 3)), _scratch(state, "heat", (n,)),
                    _scratch(state, "work_as", (n,)), state.mu_max)


def stress_update(state: State, dt: float) -> None:
    sc = state.scratch
    strength.update(state.materials, state.mat, state.rho, state.s, state.eps_p, state.e,
                    state.e_th, state.w_p, state.p, state.T, state.cs, state.R, sc["G"],
                    sc["heat"], sc["work_as"], dt, state.num, state.B, state.s_net)


def internal_forces(state: State, v: np.ndarray | None = None) -> None:
    """a from stress, artificial stress and viscosity; the viscosity sees v (default state.v).

    Its scratch for sigma / rho^2 is G's memory: G is dead from the stress update to the next
    step's sweep 1, which refills it (48 bytes a particle fewer at the peak)."""
    sc = state.scratch
    G = _scratch(state, "G", (state.n, 3, 3))
    s = state.s
    if has_network(state):  # the forces take the whole deviator: Johnson–Cook and network
        s = _scratch(state, "s_total", (state.n, 3, 3))
        np.add(state.s, state.s_net, out=s)
    equations.forces(sc["offsets"], sc["nbr"], sc["slabs"], state.x,
                     state.v if v is None else v, state.m, state.rho, state.cs,
                     s, state.p, state.R, state.av_switch, state.h, state.kernel,
                     state.num, state.period,
                     G.reshape(state.n, 9), state.a)
