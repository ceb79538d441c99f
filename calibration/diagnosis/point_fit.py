"""Joint least squares of Johnson–Cook, with or without extensions, on material-point curves.

All free parameters are fitted to all given curves at once, with the material-point model of
data-format §2 (:func:`material.point.uniaxial_curve`) as the fitting function, each residual
divided by the noise of its point and whitened along its curve (calibration/noise.py: floor,
relative part and correlation estimated from the data), so the sum of squares is a
chi-square that the diagnosis can test with. Curves are evaluated on parallel threads (the
Numba kernel releases the GIL).

Free Johnson–Cook values: A, B, n, C, m, theta_trans. E(T), nu, theta_melt and eps0 come from
the base parameter set (the paper took E from its tests and eps0 from the slowest speed).
Units: MPa at the edges (values, residuals), Pa inside the material.

The fits' Jacobian comes from the material point's forward sensitivities (one run of each
curve, ``material.point.uniaxial_curve`` with directions) rather than from a finite
difference per free value (one run of every curve per value): docs/diagnose.md, "Cost".
A curve whose path does not depend smoothly on its values (the kernel returns NaN) falls
back to forward differences, and so do paths without ``run_directions`` (the FE
baseline's) and a base set with a transient network.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from calibration.data.tensile import TensileCurve
from calibration.diagnosis.candidates import CANDIDATES, SELF_HEATING, coefficient
from calibration.fitting import JC_BOUNDS, JC_FREE, jc_bounds
from calibration.noise import NoiseModel, of_curves
from material import network
from material.params import Material, jc_values, with_jc_values
from material.point import MAX_STEP, CurvePath
from material.units import MPA

# The step of each value in the sensitivities' differences of the packed parameters and of
# the constitutive functions (relative, at least 1e-7 absolute): the functions are smooth
# to rounding (1e-16), so a step of 1e-7 leaves the derivative good to about 1e-7 and 1e-9.
SENSITIVITY_STEP = 1e-7


@dataclass(frozen=True)
class PointPath:
    """The material point along a true curve (``material.point.CurvePath``)."""

    curve: TensileCurve
    path: CurvePath

    @classmethod
    def of(cls, curve: TensileCurve, max_step: float = MAX_STEP) -> PointPath:
        return cls(curve, CurvePath.through(curve.strain, max_step))

    def material_run(self, material: Material, heating: tuple[float, float] | None
                     ) -> tuple[Material, str]:
        """The material and thermal mode this curve runs: heating = (beta, rate_th) of the
        self_heating candidate heats the specimen by beta / (1 + rate_th / rate) of the
        plastic work, unless its T was measured."""
        if heating is None:
            return material, "isothermal"
        beta, rate_th = heating
        return dataclasses.replace(material, thermal=dataclasses.replace(
            material.thermal, beta=beta / (1.0 + rate_th / self.curve.strain_rate_per_s))
        ), "adiabatic"

    def run(self, material: Material, heating: tuple[float, float] | None = None
            ) -> tuple[np.ndarray, np.ndarray]:
        """Model Cauchy stress [MPa] and plastic strain at the curve's points (heating as
        in :meth:`material_run`)."""
        c = self.curve
        material, thermal = self.material_run(material, heating)
        res = self.path.run(material, c.temperature_K, c.strain_rate_per_s, thermal,
                            c.measured_temperature_K)
        return res.stress_Pa / MPA, res.plastic_strain

    def run_sensitivity(self, materials: Sequence[Material], steps: np.ndarray,
                        heating: Sequence[tuple[float, float] | None]
                        ) -> tuple[np.ndarray, np.ndarray]:
        """Stress [MPa] at materials[0] and d stress / d value [MPa per unit], (points,
        len(steps)): value j moved by steps[j] gives materials[1 + j] (with heating[1 + j]);
        NaN columns from where the path stops depending smoothly on the values."""
        base, _ = self.material_run(materials[0], heating[0])
        p0 = base.packed()
        directions = np.array([(self.material_run(m, h)[0].packed() - p0) / step for m, h,
                               step in zip(materials[1:], heating[1:], steps, strict=True)])
        return self.run_directions(materials[0], heating[0], directions, steps)

    def run_directions(self, material: Material, heating: tuple[float, float] | None,
                       directions: np.ndarray, steps: np.ndarray
                       ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`run_sensitivity` with the packed directions of this curve's runs given."""
        c = self.curve
        material, thermal = self.material_run(material, heating)
        res = self.path.run(material, c.temperature_K, c.strain_rate_per_s, thermal,
                            c.measured_temperature_K, directions, steps)
        return res.stress_Pa / MPA, res.stress_sensitivity_Pa / MPA


@dataclass(frozen=True)
class ModelSpec:
    """Johnson–Cook plus a set of candidates (calibration.diagnosis.candidates; their coefficients
    marked free are fitted)."""

    extensions: tuple[str, ...] = ()

    @property
    def name(self) -> str:
        return "+".join(("johnson_cook", *self.extensions))

    def with_extension(self, name: str) -> ModelSpec:
        return ModelSpec(tuple(sorted((*self.extensions, name))))

    def heating(self, x: Sequence[float]) -> tuple[float, float] | None:
        """(beta, rate_th) of the self_heating candidate at values x, or None."""
        if SELF_HEATING.name not in self.extensions:
            return None
        values = dict(zip(self.keys(), map(float, x), strict=True))
        return values["self_heating.beta"], values["self_heating.rate_th_per_s"]

    def keys(self) -> tuple[str, ...]:
        ext = (f"{e}.{c.name}" for e in self.extensions
               for c in CANDIDATES[e].coefficients if c.free)
        return (*JC_FREE, *ext)

    def bounds(self, base: Material) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = [], []
        for key in self.keys():
            if key in JC_BOUNDS:
                a, b = jc_bounds(base, key)
            else:
                c = coefficient(*key.split("."))
                a, b = c.lower, c.upper
            lo.append(a)
            hi.append(b)
        return np.array(lo), np.array(hi)

    def start(self, base: Material) -> np.ndarray:
        """Initial values: the base set's Johnson–Cook values; for an extension, its default,
        or a small step off zero for the leading coefficient (zero is a saddle of some)."""
        jc = jc_values(base)
        out = []
        for key in self.keys():
            if key in jc:
                out.append(jc[key])
                continue
            ext, coef = key.split(".")
            spec = CANDIDATES[ext]
            c = coefficient(ext, coef)
            value = base.extensions.get(ext, {}).get(coef, c.default)
            if c is spec.leading and value == 0.0:
                value = 0.02 * (c.upper - c.lower) if c.lower >= 0 else 0.01 * c.upper
            out.append(value)
        lo, hi = self.bounds(base)
        return np.clip(np.array(out, float), lo, hi)

    def material(self, base: Material, x: Sequence[float]) -> Material:
        values = dict(zip(self.keys(), map(float, x), strict=True))
        mat = with_jc_values(base, {k: v for k, v in values.items() if k in JC_BOUNDS})
        for ext in self.extensions:
            coefs = {k.split(".")[1]: v for k, v in values.items() if k.startswith(ext + ".")}
            if ext != SELF_HEATING.name:  # a test effect: see heating()
                mat = mat.with_extension(ext, **coefs)
        return dataclasses.replace(mat, name=f"{base.name}:{self.name}")


@dataclass(frozen=True)
class PointFit:
    """A fitted model: its values (keys of ModelSpec.keys), the material, and chi-square."""

    spec: ModelSpec
    x: np.ndarray
    material: Material
    chi2: float
    n_points: int
    nfev: int

    @property
    def values(self) -> dict[str, float]:
        return dict(zip(self.spec.keys(), map(float, self.x), strict=True))

    @property
    def heating(self) -> tuple[float, float] | None:
        return self.spec.heating(self.x)


class PointModel:
    """The curves of a dataset, their paths and noise, and a thread pool to run them on."""

    def __init__(self, curves: Sequence[TensileCurve], threads: int | None = None,
                 paths: Sequence | None = None, sensitivities: bool = True):
        """paths: one model path per curve, anything with PointPath's ``run`` (default:
        PointPath, the material point on true curves); sensitivities=False: the fits'
        Jacobians by forward differences even where the paths give sensitivities (the
        benchmark's comparison)."""
        self.curves = tuple(curves)
        self.paths = list(paths) if paths is not None else [PointPath.of(c)
                                                             for c in self.curves]
        self.noise: list[NoiseModel] = of_curves(self.curves)
        self.sigma = [n.sigma_MPa(c.stress_MPa) for n, c in zip(self.noise, self.curves,
                                                                 strict=True)]
        self.sensitivities = sensitivities
        self.threads = threads or os.cpu_count() or 1
        self.pool = ThreadPoolExecutor(max_workers=self.threads)
        self.evaluations = 0  # curve runs, those with sensitivities among them
        self.sensitivity_runs = 0
        self.fallback_runs = 0  # curve runs of the forward differences where sensitivities
        # were NaN

    def run(self, material: Material, which: Sequence[int],
            heating: tuple[float, float] | None = None) -> list[tuple[np.ndarray, np.ndarray]]:
        """(stress [MPa], plastic strain) of each curve in ``which``."""
        self.evaluations += len(which)
        return list(self.pool.map(lambda i: self.paths[i].run(material, heating), which))

    def weighted_residuals(self, material: Material, which: Sequence[int],
                           heating: tuple[float, float] | None = None) -> np.ndarray:
        out = self.run(material, which, heating)
        return np.concatenate([self.standardized(i, s - self.curves[i].stress_MPa)
                               for i, (s, _) in zip(which, out, strict=True)])

    def standardized(self, i: int, residual_MPa: np.ndarray) -> np.ndarray:
        """Curve i's residuals over their noise, whitened along the curve: independent
        with unit variance when the model is right."""
        return self.noise[i].whiten(residual_MPa / self.sigma[i])

    def has_sensitivities(self, base: Material) -> bool:
        """Whether the paths give forward sensitivities for this base set."""
        return (self.sensitivities
                and all(hasattr(path, "run_directions") for path in self.paths)
                and not network.active(base.packed()))

    def with_jacobian(self, spec: ModelSpec, base: Material, x: np.ndarray,
                      which: Sequence[int], bounds: tuple[np.ndarray, np.ndarray]
                      ) -> tuple[np.ndarray, np.ndarray]:
        """The weighted residuals of the curves ``which`` at x (those of
        :meth:`weighted_residuals`, to the bit) and their Jacobian d / d x, (points,
        len(x)), from each curve's forward sensitivities; a curve with NaN in them by
        forward differences."""
        lo, hi = bounds
        steps = SENSITIVITY_STEP * np.maximum(1.0, np.abs(x))
        steps = np.where(x + steps > hi, -steps, steps)  # the step stays inside the bounds
        xs = [x] + [x + step * e for step, e in zip(steps, np.eye(x.size), strict=True)]
        materials = [spec.material(base, v) for v in xs]
        heating = [spec.heating(v) for v in xs]
        self.evaluations += len(which)
        self.sensitivity_runs += len(which)
        if heating[0] is None:  # every curve runs the same sets: their directions once
            p0 = materials[0].packed()
            directions = np.array([(m.packed() - p0) / step for m, step
                                   in zip(materials[1:], steps, strict=True)])
            out = list(self.pool.map(lambda i: self.paths[i].run_directions(
                materials[0], None, directions, steps), which))
        else:
            out = list(self.pool.map(
                lambda i: self.paths[i].run_sensitivity(materials, steps, heating), which))
        residuals, blocks = [], []
        for i, (stress, d_stress) in zip(which, out, strict=True):
            if not np.all(np.isfinite(d_stress)):
                self.evaluations += x.size
                self.fallback_runs += x.size
                d_stress = np.column_stack([
                    (self.paths[i].run(m, h)[0] - stress) / step for m, h, step
                    in zip(materials[1:], heating[1:], steps, strict=True)])
            residuals.append(self.standardized(i, stress - self.curves[i].stress_MPa))
            blocks.append(self.noise[i].whiten(d_stress / self.sigma[i][:, None]))
        return np.concatenate(residuals), np.concatenate(blocks)

    def fit(self, spec: ModelSpec, base: Material, which: Sequence[int] | None = None,
            x0: np.ndarray | None = None, max_nfev: int | None = None,
            tol: float = 1e-8) -> PointFit:
        """Least squares of ``spec`` on the curves ``which`` (default all), from x0; tol is
        scipy's ftol and xtol (relative change of the cost and of the values)."""
        which = list(range(len(self.curves))) if which is None else list(which)
        lo, hi = spec.bounds(base)
        start = spec.start(base) if x0 is None else np.clip(x0, lo, hi)

        sensitivities = self.has_sensitivities(base)
        last: dict[str, np.ndarray] = {}

        def fun(x: np.ndarray) -> np.ndarray:
            if not sensitivities:
                return self.weighted_residuals(spec.material(base, x), which,
                                               spec.heating(x))
            # trf asks for the Jacobian at nearly every point it evaluates (the accepted
            # steps): one run of each curve with sensitivities gives both, where a run for
            # the residuals and another for the Jacobian cost half as much again (a run
            # with sensitivities costs about two without: docs/material.md)
            residuals, last["jac"] = self.with_jacobian(spec, base, x, which, (lo, hi))
            last["x"] = x.copy()
            return residuals

        def jac(x: np.ndarray) -> np.ndarray:
            if not np.array_equal(last.get("x"), x):
                last["jac"] = self.with_jacobian(spec, base, x, which, (lo, hi))[1]
            return last["jac"]

        # Without sensitivities, diff_step 1e-6: the return map converges to ~1e-12, so
        # forward differences of 1e-6 keep six good digits. trf with x_scale='jac' copes
        # with unidentified values (m and theta_trans when no curve is above theta_trans:
        # their columns vanish).
        res = least_squares(fun, start, jac=jac if sensitivities else "2-point",
                            bounds=(lo, hi), x_scale="jac", diff_step=1e-6, xtol=tol,
                            ftol=tol, gtol=tol, max_nfev=max_nfev)
        mat = spec.material(base, res.x)
        return PointFit(spec, res.x, mat, float(res.fun @ res.fun), int(res.fun.size),
                        int(res.nfev))
