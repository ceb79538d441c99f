"""Johnson–Cook fitted to engineering curves with the FE dog-bone model in the loop.

A least squares whose every residual evaluation is a set of FE runs would need hundreds of
runs per parameter set (one per parameter for each finite-difference Jacobian, per
iteration, per curve). Instead the FE model corrects a cheap model (output space mapping,
defect correction; Bandler et al. 2004, IEEE Trans. MTT 52:337; Echeverría & Hemker 2005,
Comput. Methods Appl. Math. 5:107):

    H_i(p)   the homogeneous bar: the material-point model (docs/data-formats.md §2) along the true
             strain ln(1 + e) at the crosshead's engineering rate, engineering stress
             sigma exp(-eps) (isochoric), adiabatic like the FE runs;
    F_i(p)   the FE dog-bone's engineering curve (fem_tensile.run_tensile);
    d_i      = F_i(p_k) - H_i(p_k), the defect at the current values p_k: necking, fillets,
             tabs, the crosshead strain over 22 mm;
    p_{k+1}  = argmin sum_i |(H_i(p) + d_i - y_i) / sigma_i|^2   (cheap: material point).

One outer iteration costs one FE run per curve, on Dask through the forward-run cache (a
killed calibration resumes). At a fixed point, H + d = F: the residuals are the FE model's.
The gradient condition there uses H's Jacobian, so the fixed point differs from the exact FE
least squares by a term of the size of (J_H - J_F)' r, which is at the noise level when the
model fits; recovery is measured on SYNTHETIC FE data (tests/test_fe_fit.py).

The values returned are those of the iteration with the lowest FE error (noise-weighted).
When an iteration raises the FE error by more than WOBBLE_TOLERANCE, the next one goes
halfway back towards the best values (at most MAX_HALVINGS times in a row; Anderson's
history is dropped); the iteration
stops when the values settle (every move below rtol, or below SE_FRACTION of its standard
error: the defect correction wobbles at the noise level, and a move a quarter of the
uncertainty does not change what the result says) or when the lowest FE error has fallen by
less than WOBBLE_TOLERANCE over the last STALL_WINDOW iterations (``stop`` says which).

Standard errors and the correlation matrix come from the corrected model's Jacobian (H with
the final defect), in the sandwich form of stage 1.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from calibration.data.conditions import crosshead_to_rate, rate_to_crosshead
from calibration.data.tensile import TensileCurve
from calibration.fitting import JC_FREE, jc_bounds, noise_scale_MPa, rms, sandwich_covariance
from calibration.forward import ForwardRunner, ForwardTask
from material import numba_cache
from material.params import Material, from_dict, jc_values, to_dict, with_jc_values
from material.point import MAX_STEP, CurvePath
from material.units import KELVIN, MPA

FE_MODEL_VERSION = f"fe-{numba_cache.SOURCE_HASH}"  # any kernel edit: new cache keys
SE_FRACTION = 0.25  # settled when every value moves less than this many standard errors
MAX_HALVINGS = 2  # steps back towards the best values when the FE error rises ...
WOBBLE_TOLERANCE = 0.05  # ... by more than this (relative chi-square): not for the wobble
# of FE runs at nearly equal values (+1.4 % on data/reference between Table 7 and a 0.1 %
# move; a neck that develops differently at 40 °C gave +36 % once); the overshoot of the
# theta_trans-m step there raised it by 17 %. A fall of the lowest FE error by less than this
# over the stall window is the same wobble, not progress: a fit whose chi-square wobbles
# within 10 % while its values move more than a quarter of a standard error an iteration
# would otherwise run to max_iterations (tests/integration/test_fe_fit.py)
STALL_WINDOW = 2 + MAX_HALVINGS  # iterations: two plain steps past the halvings


def fe_forward(material: dict, condition: dict, options: dict) -> dict:
    """One FE tensile run for the forward runner: JSON in, arrays out.

    material: a parameter set as ``material.params.to_dict`` gives it (extensions included);
    condition: temperature_C, crosshead_mm_per_min, max_strain, thermal; options: mesh.
    """
    from fem_tensile import TensileCondition, TensileOptions, run_tensile  # noqa: PLC0415

    history = condition.get("temperature_history")  # (engineering strains, °C)
    res = run_tensile(from_dict(material, "forward task"), TensileCondition(
        condition["temperature_C"], condition["crosshead_mm_per_min"],
        condition["max_strain"], condition.get("thermal", "adiabatic"),
        None if history is None else (tuple(history[0]), tuple(history[1]))),
        TensileOptions(mesh=options.get("mesh", "coarse"),
                       specimen=options.get("specimen", "dogbone")))
    return {"strain_eng": res.strain_eng, "stress_eng_MPa": res.stress_eng_Pa / MPA,
            "temperature_C": res.temperature_K - KELVIN, "completed": res.completed,
            "message": res.message, "steps": res.steps, "wall_s": res.wall_s}


def fe_task(material: Material, temperature_C: float, crosshead_mm_per_min: float,
            max_strain: float, thermal: str, mesh: str,
            temperature_history: tuple[list[float], list[float]] | None = None,
            specimen: str = "dogbone") -> ForwardTask:
    """The ForwardTask of one :func:`fe_forward` run (cache key: the whole parameter set,
    the condition, the mesh, the specimen and the kernel sources). temperature_history:
    (engineering strains, °C) for thermal = "prescribed"; specimen: "dogbone" (its symmetric
    part) or "half_dogbone" (fem_tensile.TensileOptions)."""
    condition = {"temperature_C": temperature_C, "crosshead_mm_per_min": crosshead_mm_per_min,
                 "max_strain": max_strain, "thermal": thermal}
    if temperature_history is not None:
        condition["temperature_history"] = [list(map(float, a)) for a in temperature_history]
    # the default specimen is left out of the options, so that its runs keep one cache key
    options = {"mesh": mesh} if specimen == "dogbone" else {"mesh": mesh, "specimen": specimen}
    return ForwardTask("calibration.fe_fit:fe_forward", {
        "material": to_dict(material), "condition": condition, "options": options},
        FE_MODEL_VERSION)


def curve_task(material: Material, curve: TensileCurve, thermal: str, mesh: str
               ) -> ForwardTask:
    """The FE run of a measured curve: to its last strain, at its crosshead speed, with its
    measured specimen temperature prescribed when it has one (else ``thermal``)."""
    if curve.temperature_history_C is not None:
        return fe_task(material, curve.temperature_C, crosshead_mm_per_min(curve),
                       float(curve.strain[-1]), "prescribed", mesh,
                       (curve.strain, curve.temperature_history_C))
    return fe_task(material, curve.temperature_C, crosshead_mm_per_min(curve),
                   float(curve.strain[-1]), thermal, mesh)


def crosshead_mm_per_min(curve: TensileCurve) -> float:
    return curve.crosshead_mm_per_min or rate_to_crosshead(curve.strain_rate_per_s)


@dataclass(frozen=True)
class BarPath:
    """The homogeneous bar along an engineering curve: the material point along the true
    strain ln(1 + e), at the times the crosshead reaches each strain."""

    curve: TensileCurve
    path: CurvePath

    @classmethod
    def of(cls, curve: TensileCurve, max_step: float = MAX_STEP) -> BarPath:
        path = CurvePath.through(np.log1p(np.asarray(curve.strain, float)), max_step)
        rate = crosshead_to_rate(crosshead_mm_per_min(curve))  # engineering, 1/s
        return cls(curve, dataclasses.replace(path, time_s=np.expm1(path.path) / rate))

    def stress_eng_MPa(self, material: Material, thermal: str = "adiabatic") -> np.ndarray:
        return self.run(material, thermal)[0]

    def run(self, material: Material, thermal: str = "adiabatic"
            ) -> tuple[np.ndarray, np.ndarray]:
        """Engineering stress [MPa] and plastic strain of the bar at the curve's points."""
        c = self.curve
        res = self.path.run(material, c.temperature_K, c.strain_rate_per_s, thermal,
                            c.measured_temperature_K)
        return res.stress_Pa * np.exp(-res.strain) / MPA, res.plastic_strain


@dataclass(frozen=True)
class FEFitOptions:
    mesh: str = "coarse"
    thermal: str = "adiabatic"  # of the FE runs and the bar, for curves without measured T
    max_iterations: int = 8
    rtol: float = 1e-3  # converged when every value moves less than this (relative) ...
    theta_tol_K: float = 0.05  # ... and theta_trans less than this
    free: tuple[str, ...] = JC_FREE
    anderson_memory: int = 3  # 0: plain fixed-point iteration


@dataclass
class FEFit:
    """The result: values (edge units), standard errors, correlation, and the history."""

    material: Material
    values: dict[str, float]
    std_errors: dict[str, float]
    correlation: np.ndarray
    names: tuple[str, ...]
    rmse_MPa: dict[str, float]  # noqa: N815 (per curve, FE at the final values)
    fe_runs: int
    iterations: list[dict]
    converged: bool  # stop is "converged" or "stalled"
    fe_curves: list[np.ndarray]  # FE stress [MPa] at the data strains, final values
    fe_reached: list[np.ndarray]  # per curve, the data points the final FE runs reached
    stop: str = "converged"  # converged (values settled), stalled, max_iterations
    best_iteration: int = -1  # the iteration whose values are returned (lowest FE error)


def fe_on_data(result: dict, curve: TensileCurve) -> tuple[np.ndarray, np.ndarray]:
    """FE engineering stress at the curve's strains, and the mask of points it reached."""
    reached = curve.strain <= result["strain_eng"][-1] * (1 + 1e-12)
    return (np.interp(curve.strain, result["strain_eng"], result["stress_eng_MPa"]),
            reached)


def fit_fe(curves: Sequence[TensileCurve], base: Material,
           runner: ForwardRunner, options: FEFitOptions = FEFitOptions(),
           start: dict[str, float] | None = None,
           progress: Callable[[str], None] | None = None) -> FEFit:
    """Joint least squares of ``options.free`` on engineering ``curves`` by defect
    correction (module docstring). base: everything not fitted; start: initial values
    (default: base's)."""
    say = progress or (lambda _: None)
    names = tuple(options.free)
    known = jc_values(base)
    x = np.array([(start or {}).get(k, known[k]) for k in names], float)
    lo, hi = np.array([jc_bounds(base, k) for k in names]).T
    bars = [BarPath.of(c) for c in curves]
    sigma = [noise_scale_MPa(c) for c in curves]
    history, fe_runs, converged, stalled = [], 0, False, False
    best = None  # (FE chi-square per point, iteration, x, FE on data, masks, defect)
    halvings = 0

    def material_at(xv: np.ndarray) -> Material:
        return with_jc_values(base, dict(zip(names, map(float, xv), strict=True)))

    def fe(xv: np.ndarray) -> list[dict]:
        mat = material_at(xv)
        return runner.map([curve_task(mat, c, options.thermal, options.mesh)
                           for c in curves])

    def bar(xv: np.ndarray) -> list[np.ndarray]:
        mat = material_at(xv)
        return [b.stress_eng_MPa(mat, options.thermal) for b in bars]

    def corrected(xv: np.ndarray, defect: list[np.ndarray], masks: list[np.ndarray]
                  ) -> np.ndarray:
        """Weighted residuals of the corrected model H(x) + defect on the reached points."""
        return np.concatenate([((h + d - c.stress_MPa) / s)[m] for h, d, c, s, m in
                               zip(bar(xv), defect, curves, sigma, masks, strict=True)])

    def standard_errors(xv: np.ndarray, defect: list[np.ndarray], masks: list[np.ndarray]
                        ) -> tuple[np.ndarray, np.ndarray]:
        """Standard errors and covariance from the corrected model's Jacobian (forward
        differences) in MPa, sandwich form as in stage 1."""
        base_r = corrected(xv, defect, masks)
        J = np.empty((base_r.size, xv.size))
        for j in range(xv.size):
            h = 1e-6 * max(abs(xv[j]), 1e-3)
            xp = xv.copy()
            xp[j] += h
            J[:, j] = (corrected(xp, defect, masks) - base_r) / h
        weight = np.concatenate([s[m] for s, m in zip(sigma, masks, strict=True)])
        J *= weight[:, None]
        r = base_r * weight
        cov, _ = sandwich_covariance(J, r)
        return np.sqrt(np.clip(np.diag(cov), 0.0, None)), cov

    accelerate = Anderson(np.maximum(np.abs(x), 1e-3), options.anderson_memory)
    for k in range(options.max_iterations + 1):
        results = fe(x)
        fe_runs += runner.computed
        on_data = [fe_on_data(r, c) for r, c in zip(results, curves, strict=True)]
        masks = [m for _, m in on_data]
        fe_rms = rms([(f - c.stress_MPa)[m] for (f, m), c in zip(on_data, curves,
                                                                  strict=True)])
        fe_chi2 = float(np.mean(np.concatenate(
            [(((f - c.stress_MPa) / s)[m]) ** 2 for (f, m), c, s in
             zip(on_data, curves, sigma, strict=True)])))
        history.append({"iteration": k, "values": dict(zip(names, map(float, x), strict=True)),
                        "fe_rmse_MPa": fe_rms, "fe_chi2_per_point": fe_chi2,
                        "fe_runs_computed": runner.computed})
        say(f"iteration {k}: FE rmse {fe_rms:.4f} MPa at "
            + ", ".join(f"{n}={v:.5g}" for n, v in zip(names, x, strict=True)))
        defect = [f - h for (f, _), h in zip(on_data, bar(x), strict=True)]
        improved = best is None or fe_chi2 < best[0]
        if improved:
            best = (fe_chi2, k, x, on_data, masks, defect)
        if converged or k == options.max_iterations:
            break
        if fe_chi2 > (1 + WOBBLE_TOLERANCE) * best[0] and halvings < MAX_HALVINGS:
            # The FE error rose: the corrected model's step was too long where the defect
            # itself moves with the values (theta_trans and m, whose thermal softening in the
            # hot neck the homogeneous bar does not see). Back off halfway towards the best
            # values and evaluate there, as a line search on the FE error.
            halvings += 1
            accelerate.reset()
            x = best[2] + 0.5 * (x - best[2])
            say(f"FE error rose: halfway back towards iteration {best[1]}")
            continue
        halvings = 0 if improved else halvings
        if stalled_at(np.minimum.accumulate([h["fe_chi2_per_point"] for h in history])):
            # The fixed point of the defect correction is not exactly the FE least squares
            # (module docstring): where the bar's Jacobian differs much from the FE one (the
            # yield knee of the dog-bone, whose fillets yield later) the iterates can creep
            # on while the FE error rises, or circle the fixed point at the wobble of the FE
            # runs (the joint fit from far). The best FE iterate is the answer then.
            stalled = True
            say(f"stopped: the lowest FE error fell by less than {WOBBLE_TOLERANCE:.0%} "
                f"over {STALL_WINDOW} iterations (best: iteration {best[1]})")
            break
        sol = least_squares(corrected, x, bounds=(lo, hi), args=(defect, masks),
                            x_scale="jac", diff_step=1e-6, xtol=1e-8, ftol=1e-8, gtol=1e-8)
        tol = np.where(np.array(names) == "theta_trans_K", options.theta_tol_K,
                       options.rtol * np.abs(x))
        tol = np.maximum(tol, SE_FRACTION * standard_errors(sol.x, defect, masks)[0])
        converged = bool(np.all(np.abs(sol.x - x) <= tol))
        x = np.clip(accelerate.next(x, sol.x), lo, hi) if not converged else sol.x
    _, best_k, x, on_data, masks, defect = best
    se, cov = standard_errors(x, defect, masks)
    safe = np.where(se > 0, se, 1.0)
    rmse = {c.curve_id: rms([(f - c.stress_MPa)[m]])
            for (f, m), c in zip(on_data, curves, strict=True)}
    material = dataclasses.replace(material_at(x), name=f"{base.name}-fe-joint")
    stop = "converged" if converged else "stalled" if stalled else "max_iterations"
    return FEFit(material, jc_values(material), dict(zip(names, map(float, se), strict=True)),
                 cov / np.outer(safe, safe), names, rmse, fe_runs, history,
                 stop != "max_iterations", [f for f, _ in on_data], masks, stop, best_k)


def stalled_at(lowest: Sequence[float]) -> bool:
    """The stall rule on the lowest FE chi-square up to each iteration so far: it fell by
    less than WOBBLE_TOLERANCE over the last STALL_WINDOW iterations."""
    k = len(lowest) - 1
    return k >= STALL_WINDOW and lowest[k] > (1 - WOBBLE_TOLERANCE) * lowest[k - STALL_WINDOW]


class Anderson:
    """Anderson acceleration of the fixed-point map x -> G(x) (Walker & Ni 2011, SIAM J.
    Numer. Anal. 49:1715), in coordinates scaled by ``scale``.

    Plain iteration of the defect correction converges, but the (B, n) pair alternates
    about the fixed point with a contraction of about -0.6 per FE iteration (measured on
    SYNTHETIC FE data; B and n are 98 % correlated); Anderson's least-squares mix of the
    last few steps removes that linear part.
    """

    MAX_STEP_RATIO = 3.0  # largest accelerated step, in plain steps |G(x) - x|

    def __init__(self, scale: np.ndarray, memory: int):
        self.scale, self.memory = scale, memory
        self.xs: list[np.ndarray] = []
        self.fs: list[np.ndarray] = []

    def reset(self) -> None:
        self.xs, self.fs = [], []

    def next(self, x: np.ndarray, gx: np.ndarray) -> np.ndarray:
        """The next iterate from x and G(x)."""
        if self.memory == 0:
            return gx
        u, f = x / self.scale, (gx - x) / self.scale
        self.xs.append(u)
        self.fs.append(f)
        self.xs, self.fs = self.xs[-self.memory - 1:], self.fs[-self.memory - 1:]
        if len(self.fs) == 1:
            return gx
        dF = np.diff(np.array(self.fs), axis=0).T
        dX = np.diff(np.array(self.xs), axis=0).T
        gamma = np.linalg.lstsq(dF, f, rcond=None)[0]
        mixed = u + f - (dX + dF) @ gamma
        if np.linalg.norm(mixed - u) > self.MAX_STEP_RATIO * np.linalg.norm(f):
            # an ill-conditioned mix (two nearly parallel steps) extrapolates far beyond
            # what the map itself suggests: take the plain step and start the history over
            self.reset()
            return gx
        return mixed * self.scale


def default_cache(out: Path) -> Path:
    return out / "forward-cache"
