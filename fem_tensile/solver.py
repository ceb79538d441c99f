"""Quasi-static load stepping: Newton on the consistent tangent with adaptive step cutting.

The crosshead displacement is the load parameter. Each step predicts the displacement field by
extrapolating the last converged increment (a travelling neck moves smoothly), then iterates
Newton. A step that does not converge in ``max_newton`` iterations, diverges, or inverts an
element is halved; after ``max_cuts`` halvings in a row the run stops with
:class:`ConvergenceError`, keeping everything computed so far. Steps grow again by ``grow``
after easy convergence, but only ``hold_after_cut`` steps after the last cut.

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
    max_step_strain: float = 0.05  # 0.02 changes the curve by < 0.4 % (docs/fem_tensile.md)
    max_newton: int = 8  # converging steps take 2-5; more means a switch between regimes
    max_cuts: int = 10
    grow: float = 1.5
    easy_iterations: int = 4  # grow the step after converging in at most this many
    stall_iterations: int = 4  # give up when the residual has not fallen 10x by then
    max_heating_K: float = 1.0  # most heating of any point in one step
    hold_after_cut: int = 3  # converged steps at the cut size before growing again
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
class _Evaluation:
    """Residual (and tangent) at one trial displacement, with the trial point states."""

    u: np.ndarray
    R: np.ndarray
    res: float
    target: float
    K_e: np.ndarray | None
    cp_inv: np.ndarray
    eps_e: np.ndarray
    eps_p: np.ndarray
    tau: np.ndarray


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
        calm = 0  # steps to hold the step size after a cut: re-growing at once fails again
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
                calm = opt.hold_after_cut
                continue
            u_new, new_state, force, iters = result
            heating = float(np.max(new_state.T - state.T))
            self.steps += 1
            self.newton_iterations += iters
            last_du, last_step = u_new - u, step
            u, state, delta = u_new, new_state, delta + step
            cuts = 0
            on_step(StepRecord(delta, force, u, state, iters))
            calm -= 1
            if heating > opt.max_heating_K:
                # the return lags T by a step: keep each step's heating small where thermal
                # softening (theta > theta_trans) can localize the neck
                step *= max(0.25, opt.max_heating_K / heating)
            elif iters <= opt.easy_iterations and calm < 0:
                step *= min(opt.grow, opt.max_heating_K / max(heating, 1e-12))

    def _newton(self, u: np.ndarray, state: PointState, step: float, free: np.ndarray):
        """Newton with a backtracking line search on the residual norm.

        At the onset of necking the equilibrium path turns; full Newton steps then overshoot
        and oscillate, which halving the correction (up to 1/16) cures.
        """
        opt, spec = self.options, self.specimen
        dt = step / self.speed_m_per_s
        T_step = state.T
        if self.temperature_at is not None:
            T_step = np.full_like(state.T, self.temperature_at(
                (u[spec.pulled_dofs[0]]) / spec.gauge_length_m))
        ev = self._evaluate(u.copy(), state, dt, T_step, free, True)
        likely_done = False
        res_first = ev.res if ev is not None else np.inf
        for it in range(1, opt.max_newton + 1):
            if ev is None:
                return None
            du = self._solve(ev, free)
            if du is None:
                return None
            alpha = 1.0
            while True:
                u_try = ev.u.copy()
                u_try[free] += alpha * du
                # Near quadratic convergence the next residual is usually the last one: skip
                # the tangent (2/3 of the element cost) and compute it only if needed.
                trial = self._evaluate(u_try, state, dt, T_step, free,
                                       not (likely_done and alpha == 1.0))
                if trial is not None and (trial.res < ev.res or trial.res <= trial.target):
                    break
                alpha *= 0.5
                if alpha < 1.0 / 16.0:
                    return None
            if trial.res <= trial.target:
                return self._commit(trial, state, T_step, dt, it)
            if trial.K_e is None:
                trial = self._evaluate(u_try, state, dt, T_step, free, True)
                if trial is None:
                    return None
            likely_done = trial.res < 0.1 * ev.res and trial.res**2 / ev.res < trial.target
            if it >= opt.stall_iterations and trial.res > 0.1 * res_first:
                return None  # not converging: a smaller step is cheaper than more iterations
            ev = trial
        return None

    def _evaluate(self, u, state, dt, T_step, free, with_tangent) -> _Evaluation | None:
        disc, spec = self.disc, self.specimen
        r_e, K_e, cp, ee, ep, tau, min_J = element_system(
            self.packed, disc.dN, disc.w, disc.gather(u), state.cp_inv, state.eps_e,
            state.eps_p, dt, T_step, with_tangent)
        if not (min_J > 0.0) or not np.all(np.isfinite(r_e)):
            return None  # an inverted element or a blown-up state: cut the step
        R = disc.assemble_vector(r_e)
        target = self.options.rtol * np.linalg.norm(R[spec.fixed_dofs]) + self.options.atol_N
        return _Evaluation(u, R, float(np.linalg.norm(R[free])), float(target),
                           K_e if with_tangent else None, cp, ee, ep, tau)

    def _solve(self, ev: _Evaluation, free: np.ndarray) -> np.ndarray | None:
        K = self.disc.assemble(ev.K_e)[free][:, free]
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error", spla.MatrixRankWarning)
                du = spla.spsolve(K.tocsc(), -ev.R[free])
        except (RuntimeError, spla.MatrixRankWarning):  # singular: no strength left
            return None
        return du if np.all(np.isfinite(du)) else None

    def _commit(self, ev: _Evaluation, state: PointState, T_step, dt, iters):
        spec, u, ep, tau, R = self.specimen, ev.u, ev.eps_p, ev.tau, ev.R
        dev = tau - np.trace(tau, axis1=-2, axis2=-1)[..., None, None] / 3 * np.eye(3)
        q = np.sqrt(1.5 * np.sum(dev * dev, axis=(-2, -1)))
        T = T_step
        if self.thermal == "adiabatic":
            p = self.packed
            heat = p[layout.BETA] / (p[layout.RHO] * p[layout.CP])
            T = state.T + heat * 0.5 * (state.q + q) * (ep - state.eps_p)
        force = spec.symmetry_factor * float(R[spec.pulled_dofs].sum())
        return u, PointState(ev.cp_inv, ev.eps_e, ep, T.copy(), q), force, iters
