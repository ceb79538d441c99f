"""Quasi-static load stepping: BFGS-corrected Newton on the consistent tangent with adaptive
step cutting.

The crosshead displacement is the load parameter. Each step predicts the displacement field by
extrapolating the last converged increment (a travelling neck moves smoothly), then iterates
quasi-Newton (see :meth:`LoadStepper._newton`). A step that does not converge within
``max_newton`` factorizations or ``max_iterations`` iterations, stalls, diverges, or inverts an
element is halved; a step whose predictor yields more than ``max_new_yield`` of the points at
once (the yield corner) is cut to the largest of a few probed steps whose predictor does not
(:meth:`LoadStepper._calm_step`). After ``max_cuts`` halvings in a row, or ``max_steps`` steps
tried, the run stops with :class:`ConvergenceError`, keeping everything computed so far; so
does a start at a temperature where the material has no strength (Johnson–Cook is zero from
theta_melt up: no load can be carried, and with inertia the strengthless specimen would
creep on in ever smaller steps instead of failing). Steps grow again by ``grow``
after easy convergence, but only ``hold_after_cut`` steps after the last cut.

Inertia (``inertia=True``, the default): each step is a backward-Euler step in time,
M (u - u_n - dt v_n) / dt^2 + f_int(u) = 0 with the lumped mass M (rho0 times the element
volume, an eighth to each node) and v = (u - u_n) / dt afterwards. Why: at 500 mm/s the
thermally softening neck snaps back (the load falls faster than the rest of the specimen can
unload elastically), so past ~150 % there is no quasi-static equilibrium near the last one
and no step cutting finds one; the real specimen passes it dynamically. M / dt^2 grows as the
step is cut, so a cut step always converges in the end. Backward Euler damps the elastic
ringing that the snap starts (periods of 0.1-1 ms against load steps of ms to s), and where the
motion is steady, as in the whole test at 10-500 mm/min, the inertia force is M a ~ 0: the
500 mm/s curve moves by 3e-6 relative up to 140 % (default mesh; tested to 2e-5 on the coarse
one, tests/test_fem_tensile.py). The first step is quasi-static and gives the initial
velocity field.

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
from threadpoolctl import threadpool_limits

from fem_tensile.discretization import Discretization
from fem_tensile.fbar import element_system
from fem_tensile.reduced import factorize, reduced_pattern
from fem_tensile.specimen import Specimen
from material import layout
from material.johnson_cook import flow_stress

_YIELD_CORNER = "yield corner"  # _newton's answer for a step rejected on its predictor


class ConvergenceError(RuntimeError):
    """Newton would not converge even after step cutting."""

    def __init__(self, message: str, strain_reached: float):
        super().__init__(message)
        self.strain_reached = strain_reached


@dataclass(frozen=True)
class SolverOptions:
    first_step_strain: float = 0.004  # engineering strain of the first increment
    max_step_strain: float = 0.05  # 0.02 changes the curve by < 0.4 % (docs/fem_tensile.md)
    max_newton: int = 8  # tangent factorizations per step
    max_iterations: int = 40  # quasi-Newton iterations (residual evaluations + solves) per step
    bfgs_memory: int = 20
    refactor_ratio: float = 0.5  # refactorize after an iteration reducing the residual less
    max_cuts: int = 10
    max_steps: int = 5000  # steps tried, converged or cut (runs of this project take 40-250)
    grow: float = 1.5
    easy_iterations: int = 10  # grow the step after converging in at most this many
    easy_factorizations: int = 3  # ... with at most this many tangent factorizations
    stall_iterations: int = 4  # factorizations: give up when the residual has not fallen 10x
    # ... or not halved after this many: 2 cut steps at the yield corner that converged with
    # a third or fourth (default mesh, 10 mm/min to 200 %: 140 -> 122 factorizations)
    quit_factorizations: int = 3
    min_alpha: float = 1.0 / 16.0  # smallest line-search fraction
    # start each step on the last step's factorization: measured slower (a stale tangent
    # needs ~2 BFGS iterations per decade of residual, 765 against 517 residual evaluations
    # to 35 % strain), so off
    reuse_factorization: bool = False
    max_new_yield: float = 0.2  # share of points newly yielding in a step's predictor ...
    new_yield_min_step: float = 1e-4  # ... above which a step larger than this is cut
    corner_probes: int = 4  # predictor evaluations that choose the cut step (_calm_step)
    max_heating_K: float = 1.0  # most heating of any point in one step
    hold_after_cut: int = 3  # converged steps at the cut size before growing again
    inertia: bool = True  # backward-Euler inertia (module docstring); False: quasi-static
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
    F: np.ndarray  # the F-bar of the step (the network's convection from it), (nel, nq, 3, 3)
    B: np.ndarray  # the network's conformation (I throughout without one), (nel, nq, 3, 3)

    @classmethod
    def initial(cls, nel: int, nq: int, T0: float) -> PointState:
        eye = np.broadcast_to(np.eye(3), (nel, nq, 3, 3))
        return cls(eye.copy(), np.zeros((nel, nq, 3, 3)), np.zeros((nel, nq)),
                   np.full((nel, nq), T0), np.zeros((nel, nq)), eye.copy(), eye.copy())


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
    F: np.ndarray
    B: np.ndarray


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
    factorizations: int = 0

    def _lumped_mass(self) -> np.ndarray:
        """Per-dof lumped mass [kg]: rho0 times each element's volume, an eighth per node."""
        disc = self.disc
        node_mass = np.bincount(disc.mesh.t.ravel(order="F"),
                                weights=np.repeat(disc.w.sum(axis=1) / 8.0, 8),
                                minlength=disc.mesh.p.shape[1]) * self.packed[layout.RHO]
        return np.repeat(node_mass, 3)

    def _free(self) -> np.ndarray:
        mask = np.ones(self.disc.n_dofs, bool)
        mask[self.specimen.fixed_dofs] = False
        return np.flatnonzero(mask)

    def run(self, max_strain: float, T0_K: float, on_step: Callable[[StepRecord], None]
            ) -> None:
        """Load to max_strain; on_step is called with each converged step.

        Counts steps and Newton iterations; raises ConvergenceError with the strain reached.
        BLAS runs on one thread meanwhile: the parallel work is the Numba element kernel's,
        and OpenBLAS threads left spinning after each SuperLU call took the cores from it
        (default mesh, 23 C, 10 mm/min to 0.3, 2 cores: with them the element kernel takes
        136 ms per tangent and 49 per residual, without them 89 and 30 ms).
        """
        with threadpool_limits(limits=1, user_api="blas"):
            self._run(max_strain, T0_K, on_step)

    def _run(self, max_strain: float, T0_K: float, on_step: Callable[[StepRecord], None]
             ) -> None:
        opt, disc, spec = self.options, self.disc, self.specimen
        nel, nq = disc.w.shape
        free = self._free()
        self._pattern = reduced_pattern(disc, free)
        u = np.zeros(disc.n_dofs)
        state = PointState.initial(nel, nq, T0_K)
        if self.temperature_at is not None:
            state.T[:] = self.temperature_at(0.0)
        T_start = float(state.T.flat[0])
        if not flow_stress(self.packed, 0.0, 0.0, T_start)[0] > 0.0:
            raise ConvergenceError(
                f"no strength at {T_start:.2f} K: the flow stress is zero from theta_melt = "
                f"{self.packed[layout.THETA_MELT]:.2f} K up, so the specimen cannot carry the "
                f"pull (engineering strain reached 0)", 0.0)
        tried = 0
        delta, last_du, last_step = 0.0, np.zeros(disc.n_dofs), 0.0
        target = max_strain * spec.travel_per_strain_m
        step = opt.first_step_strain * spec.travel_per_strain_m
        self.steps = self.newton_iterations = self.factorizations = cuts = 0
        calm = 0  # steps to hold the step size after a cut: re-growing at once fails again
        lu = None  # the factorized tangent the last converged step ended with
        mass = self._lumped_mass() if opt.inertia else None
        self._dynamics = None  # (mass, u_n, v_n): set once the first step gave a velocity
        self._flowing = np.zeros((nel, nq), bool)  # points that flowed in the last step
        while delta < target * (1 - 1e-12):
            tried += 1
            if tried > opt.max_steps:
                raise ConvergenceError(
                    f"Newton did not converge to the end: {opt.max_steps} steps tried "
                    f"(max_steps) by engineering strain {delta / spec.travel_per_strain_m:.4f}",
                    delta / spec.travel_per_strain_m)
            step = min(step, opt.max_step_strain * spec.travel_per_strain_m)
            if target - delta < 1.5 * step:
                # the rest in one step or two equal ones, never a sliver: a tiny last step
                # shifts the last stress point by up to 0.2 % (rate from a short increment)
                step = target - delta if target - delta <= step else 0.5 * (target - delta)
            def predictor(s: float, u=u, last_du=last_du, last_step=last_step, delta=delta):
                guess = u + (last_du * (s / last_step) if last_step > 0 else 0.0)
                guess[spec.pulled_dofs] = delta + s
                return guess

            result = self._newton(predictor(step), state, step, free,
                                  lu if opt.reuse_factorization else None)
            if result is _YIELD_CORNER:  # rejected before any iteration; no cut counted: the
                # step floor new_yield_min_step bounds these
                step = self._calm_step(predictor, state, step, free)
                calm = opt.hold_after_cut
                continue
            if result is None:
                cuts += 1
                if cuts > opt.max_cuts:
                    raise ConvergenceError(
                        f"Newton did not converge after {opt.max_cuts} step cuts at engineering "
                        f"strain {delta / spec.travel_per_strain_m:.4f} (step "
                        f"{step / spec.travel_per_strain_m:.2e})", delta / spec.travel_per_strain_m)
                step *= 0.5
                calm = opt.hold_after_cut
                continue
            u_new, new_state, force, iters, facts, lu = result
            if mass is not None:
                self._dynamics = (mass, u_new, (u_new - u) / (step / self.speed_m_per_s))
            self._flowing = new_state.eps_p > state.eps_p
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
            elif (iters <= opt.easy_iterations and facts <= opt.easy_factorizations
                  and calm < 0):
                step *= min(opt.grow, opt.max_heating_K / max(heating, 1e-12))

    def _newton(self, u: np.ndarray, state: PointState, step: float, free: np.ndarray,
                lu=None):
        """Quasi-Newton (BFGS on a factorized consistent tangent) with a backtracking line
        search on the residual norm. Returns (u, state, force, iterations, factorizations,
        factorization) or None.

        A factorization costs about 6-7 cheap iterations (0.17 s SuperLU + 0.09 s tangent
        against 0.03 s residual + 0.01 s triangular solves, default mesh), so the tangent is
        factorized once and corrected by BFGS updates (Matthies & Strang 1979); it is
        refactorized at the current point when an iteration reduces the residual by less than
        ``refactor_ratio`` or the line search fails. At the onset of necking the equilibrium
        path turns; full steps then overshoot, which halving the correction (to 1/16) cures.
        """
        opt, spec = self.options, self.specimen
        dt = step / self.speed_m_per_s
        T_step = self._step_temperature(u, state)
        ev = self._evaluate(u.copy(), state, dt, T_step, free, lu is None)
        if ev is None:
            return None
        # The yield corner: near 11.7 % at 10 mm/min the whole gauge turns plastic within
        # 1e-4 strain, at the rate kink (plastic rate ~ eps0). A step whose predictor yields
        # a large share of the points at once never converged there (measured: >= 24 % of the
        # points failed, <= 12 % converged) and costs 6-40 evaluations to find that out; one
        # evaluation finds it here. Not below new_yield_min_step: a homogeneous bar yields all
        # its points at once at any step size.
        if (step > opt.new_yield_min_step * spec.travel_per_strain_m
                and self._new_yield(ev, state) > opt.max_new_yield):
            return _YIELD_CORNER
        res_first = ev.res
        pairs, factorizations = [], 0
        for it in range(1, opt.max_iterations + 1):
            if lu is None:
                if factorizations >= opt.max_newton:
                    return None
                if ev.K_e is None:
                    ev = self._evaluate(ev.u, state, dt, T_step, free, True)
                    if ev is None:
                        return None
                lu = self._factorize(ev, free, dt)
                if lu is None:
                    return None
                factorizations += 1
                self.factorizations += 1
                pairs = []
            du = self._direction(lu, pairs, ev.R[free])
            if du is None:
                return None
            alpha = 1.0
            while True:
                u_try = ev.u.copy()
                u_try[free] += alpha * du
                trial = self._evaluate(u_try, state, dt, T_step, free, False)
                if trial is not None and (trial.res < ev.res or trial.res <= trial.target):
                    break
                alpha *= 0.5
                if alpha < opt.min_alpha:
                    trial = None
                    break
            if trial is None:
                if pairs or ev.K_e is None:
                    lu = None  # a stale tangent misled the search: refactorize here
                    continue
                return None
            if trial.res <= trial.target:
                return (*self._commit(trial, state, T_step, dt, it), factorizations, lu)
            s = alpha * du
            y = trial.R[free] - ev.R[free]
            sy = float(s @ y)
            if sy > 1e-12 * np.linalg.norm(s) * np.linalg.norm(y):
                pairs.append((s, y, 1.0 / sy))
                if len(pairs) > opt.bfgs_memory:
                    pairs.pop(0)
            if trial.res > opt.refactor_ratio * ev.res:
                lu = None
            if (factorizations >= opt.stall_iterations and trial.res > 0.1 * res_first
                    or factorizations >= opt.quit_factorizations
                    and trial.res > 0.5 * res_first):
                # not converging: a smaller step is cheaper than more iterations (at the
                # yield corner a failing step hovers at its first residual; quit it early)
                return None
            ev = trial
        return None

    def _step_temperature(self, u: np.ndarray, state: PointState) -> np.ndarray:
        if self.temperature_at is None:
            return state.T
        strain = u[self.specimen.pulled_dofs[0]] / self.specimen.travel_per_strain_m
        return np.full_like(state.T, self.temperature_at(strain))

    def _new_yield(self, ev: _Evaluation, state: PointState) -> float:
        """Share of the points that flow at ev and did not flow in the last step."""
        return float(np.mean((ev.eps_p > state.eps_p) & ~self._flowing))

    def _calm_step(self, predictor, state: PointState, step: float, free: np.ndarray
                   ) -> float:
        """After a step rejected at the yield corner: the largest of step/2, 3/4, ... (a
        bisection, ``corner_probes`` deep) whose predictor yields at most max_new_yield of
        the points, each probe one residual evaluation without tangent. Halving alone
        approached the corner at 11.7 % in 6 converged steps of 6-9 evaluations each."""
        opt = self.options
        lo, hi = 0.0, step
        for _ in range(opt.corner_probes):
            mid = 0.5 * (lo + hi)
            u = predictor(mid)
            ev = self._evaluate(u, state, mid / self.speed_m_per_s,
                                self._step_temperature(u, state), free, False)
            if ev is None or self._new_yield(ev, state) > opt.max_new_yield:
                hi = mid
            else:
                lo = mid
        return lo if lo > 0.0 else 0.5 * hi

    @staticmethod
    def _direction(lu, pairs, R: np.ndarray) -> np.ndarray | None:
        """-H R with H the BFGS inverse (two-loop recursion) on the factorized tangent."""
        q = -R
        alphas = []
        for s, y, rho in reversed(pairs):
            a = rho * float(s @ q)
            q = q - a * y
            alphas.append(a)
        r = lu.solve(q)
        for (s, y, rho), a in zip(pairs, reversed(alphas), strict=True):
            r = r + s * (a - rho * float(y @ r))
        return r if np.all(np.isfinite(r)) else None

    def _evaluate(self, u, state, dt, T_step, free, with_tangent) -> _Evaluation | None:
        disc, spec = self.disc, self.specimen
        r_e, K_e, cp, ee, ep, tau, F, B, min_J = element_system(
            self.packed, disc.dN, disc.w, disc.gather(u), state.cp_inv, state.eps_e,
            state.eps_p, dt, T_step, with_tangent, state.F, state.B)
        if not (min_J > 0.0) or not np.all(np.isfinite(r_e)):
            return None  # an inverted element or a blown-up state: cut the step
        R = disc.assemble_vector(r_e)
        if self._dynamics is not None:
            mass, u_n, v_n = self._dynamics
            R += mass * ((u - u_n) / dt - v_n) / dt  # M a, backward Euler
        target = self.options.rtol * np.linalg.norm(R[spec.fixed_dofs]) + self.options.atol_N
        return _Evaluation(u, R, float(np.linalg.norm(R[free])), float(target),
                           K_e if with_tangent else None, cp, ee, ep, tau, F, B)

    def _factorize(self, ev: _Evaluation, free: np.ndarray, dt: float):
        mass = None if self._dynamics is None else self._dynamics[0][free] / dt**2
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error", spla.MatrixRankWarning)
                return factorize(self._pattern, ev.K_e, mass)
        except (RuntimeError, spla.MatrixRankWarning):  # singular: no strength left
            return None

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
        return u, PointState(ev.cp_inv, ev.eps_e, ep, T.copy(), q, ev.F, ev.B), force, iters
