"""Quasi-static load stepping: Newton on the consistent tangent with adaptive step cutting.

The crosshead displacement is the load parameter. Each step predicts the displacement field by
extrapolating the last converged increment (a travelling neck moves smoothly), then iterates
Newton. A step that does not converge in ``max_newton`` iterations, diverges, or inverts an
element is halved; after ``max_cuts`` halvings in a row the run stops with
:class:`ConvergenceError`, keeping everything computed so far. Steps grow again by ``grow``
after easy convergence.

Temperature per quadrature point: ``isothermal``; ``adiabatic`` (rho cp dT = beta tau d eps_p,
trapezoidal plastic work, the return evaluated at the step's start temperature — lagged by one
step); ``prescribed`` (a measured history, uniform over the specimen).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse.linalg as spla

from fem_tensile.discretization import Discretization
from fem_tensile.fbar import element_system
from fem_tensile.specimen import Specimen
from material import layout


class ConvergenceError(RuntimeError):
    """Newton would not converge even after step cutting."""

    def __init__(self, message: str, strain_reached: float):
        super().__init__(message)
        self.strain_reached = strain_reached


@dataclass(frozen=True)
class SolverOptions:
    first_step_strain: float = 0.004  # engineering strain of the first increment
    max_step_strain: float = 0.02
    max_newton: int = 14
    max_cuts: int = 10
    grow: float = 1.5
    easy_iterations: int = 4  # grow the step after converging in at most this many
    rtol: float = 1e-6  # residual norm relative to the reaction-force norm
    atol_N: float = 1e-9


@dataclass
class PointState:
    """Quadrature-point history, arrays (nel, nq, ...)."""

    cp_inv: np.ndarray
    eps_e: np.ndarray
    eps_p: np.ndarray
    T: np.ndarray
    q: np.ndarray  # von Mises Kirchhoff stress [Pa], for the trapezoidal plastic work

    @classmethod
    def initial(cls, nel: int, nq: int, T0: float) -> PointState:
        return cls(np.broadcast_to(np.eye(3), (nel, nq, 3, 3)).copy(),
                   np.zeros((nel, nq, 3, 3)), np.zeros((nel, nq)), np.full((nel, nq), T0),
                   np.zeros((nel, nq)))


@dataclass
class StepRecord:
    delta_m: float
    force_N: float  # whole specimen, axial
    u: np.ndarray
    state: PointState
    newton_iterations: int


@dataclass
class LoadStepper:
    disc: Discretization
    specimen: Specimen
    packed: np.ndarray
    speed_m_per_s: float
    thermal: str
    options: SolverOptions = field(default_factory=SolverOptions)
    temperature_at: Callable[[float], float] | None = None  # prescribed: T(eng strain)
    steps: int = 0  # converged steps of the last run
    newton_iterations: int = 0

    def _free(self) -> np.ndarray:
        mask = np.ones(self.disc.n_dofs, bool)
        mask[self.specimen.fixed_dofs] = False
        return np.flatnonzero(mask)

    def run(self, max_strain: float, T0_K: float, on_step: Callable[[StepRecord], None]
            ) -> None:
        """Load to max_strain; on_step is called with each converged step.

        Counts steps and Newton iterations; raises ConvergenceError with the strain reached.
        """
        opt, disc, spec = self.options, self.disc, self.specimen
        nel, nq = disc.w.shape
        free = self._free()
        u = np.zeros(disc.n_dofs)
        state = PointState.initial(nel, nq, T0_K)
        if self.temperature_at is not None:
            state.T[:] = self.temperature_at(0.0)
        delta, last_du, last_step = 0.0, np.zeros(disc.n_dofs), 0.0
        target = max_strain * spec.gauge_length_m
        step = opt.first_step_strain * spec.gauge_length_m
        self.steps = self.newton_iterations = cuts = 0
        while delta < target * (1 - 1e-12):
            step = min(step, target - delta, opt.max_step_strain * spec.gauge_length_m)
            guess = u + (last_du * (step / last_step) if last_step > 0 else 0.0)
            guess[spec.pulled_dofs] = delta + step
            result = self._newton(guess, state, step, free)
            if result is None:
                cuts += 1
                if cuts > opt.max_cuts:
                    raise ConvergenceError(
                        f"Newton did not converge after {opt.max_cuts} step cuts at engineering "
                        f"strain {delta / spec.gauge_length_m:.4f} (step "
                        f"{step / spec.gauge_length_m:.2e})", delta / spec.gauge_length_m)
                step *= 0.5
                continue
            u_new, new_state, force, iters = result
            self.steps += 1
            self.newton_iterations += iters
            last_du, last_step = u_new - u, step
            u, state, delta = u_new, new_state, delta + step
            cuts = 0
            on_step(StepRecord(delta, force, u, state, iters))
            if iters <= opt.easy_iterations:
                step *= opt.grow

    def _newton(self, u: np.ndarray, state: PointState, step: float, free: np.ndarray):
        opt, disc, spec, p = self.options, self.disc, self.specimen, self.packed
        dt = step / self.speed_m_per_s
        T_step = state.T
        if self.temperature_at is not None:
            T_step = np.full_like(state.T, self.temperature_at(
                (u[spec.pulled_dofs[0]]) / spec.gauge_length_m))
        u = u.copy()
        for it in range(1, opt.max_newton + 1):
            r_e, K_e, cp, ee, ep, tau, min_J = element_system(
                p, disc.dN, disc.w, disc.gather(u), state.cp_inv, state.eps_e,
                state.eps_p, dt, T_step, True)
            if not (min_J > 0.0) or not np.all(np.isfinite(r_e)):
                return None
            R = disc.assemble_vector(r_e)
            reaction = np.linalg.norm(R[spec.fixed_dofs])
            res = np.linalg.norm(R[free])
            if res <= opt.rtol * reaction + opt.atol_N and it > 1:
                return self._commit(u, state, cp, ee, ep, tau, T_step, R, dt, it - 1)
            K = disc.assemble(K_e)[free][:, free]
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("error", spla.MatrixRankWarning)
                    du = spla.spsolve(K.tocsc(), -R[free])
            except (RuntimeError, spla.MatrixRankWarning):  # singular: no strength left
                return None
            if not np.all(np.isfinite(du)):
                return None
            u[free] += du
        return None

    def _commit(self, u, state, cp, ee, ep, tau, T_step, R, dt, iters):
        spec = self.specimen
        dev = tau - np.trace(tau, axis1=-2, axis2=-1)[..., None, None] / 3 * np.eye(3)
        q = np.sqrt(1.5 * np.sum(dev * dev, axis=(-2, -1)))
        T = T_step
        if self.thermal == "adiabatic":
            p = self.packed
            heat = p[layout.BETA] / (p[layout.RHO] * p[layout.CP])
            T = state.T + heat * 0.5 * (state.q + q) * (ep - state.eps_p)
        force = spec.symmetry_factor * float(R[spec.pulled_dofs].sum())
        return u, PointState(cp, ee, ep, T.copy(), q), force, iters
