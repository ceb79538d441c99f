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
from material.params import Material, jc_values, with_jc_values
from material.point import MAX_STEP, CurvePath
from material.units import MPA


@dataclass(frozen=True)
class PointPath:
    """The material point along a true curve (``material.point.CurvePath``)."""

    curve: TensileCurve
    path: CurvePath

    @classmethod
    def of(cls, curve: TensileCurve, max_step: float = MAX_STEP) -> PointPath:
        return cls(curve, CurvePath.through(curve.strain, max_step))

    def run(self, material: Material, heating: tuple[float, float] | None = None
            ) -> tuple[np.ndarray, np.ndarray]:
        """Model Cauchy stress [MPa] and plastic strain at the curve's points; heating =
        (beta, rate_th) of the self_heating candidate heats the specimen by
        beta / (1 + rate_th / rate) of the plastic work, unless its T was measured."""
        c = self.curve
        thermal = "isothermal"
        if heating is not None:
            beta, rate_th = heating
            thermal = "adiabatic"
            material = dataclasses.replace(material, thermal=dataclasses.replace(
                material.thermal, beta=beta / (1.0 + rate_th / c.strain_rate_per_s)))
        res = self.path.run(material, c.temperature_K, c.strain_rate_per_s, thermal,
                            c.measured_temperature_K)
        return res.stress_Pa / MPA, res.plastic_strain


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
                 paths: Sequence | None = None):
        """paths: one model path per curve, anything with PointPath's ``run`` (default:
        PointPath, the material point on true curves)."""
        self.curves = tuple(curves)
        self.paths = list(paths) if paths is not None else [PointPath.of(c)
                                                             for c in self.curves]
        self.noise: list[NoiseModel] = of_curves(self.curves)
        self.sigma = [n.sigma_MPa(c.stress_MPa) for n, c in zip(self.noise, self.curves,
                                                                 strict=True)]
        self.threads = threads or os.cpu_count() or 1
        self.pool = ThreadPoolExecutor(max_workers=self.threads)
        self.evaluations = 0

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

    def fit(self, spec: ModelSpec, base: Material, which: Sequence[int] | None = None,
            x0: np.ndarray | None = None, max_nfev: int | None = None,
            tol: float = 1e-8) -> PointFit:
        """Least squares of ``spec`` on the curves ``which`` (default all), from x0; tol is
        scipy's ftol and xtol (relative change of the cost and of the values)."""
        which = list(range(len(self.curves))) if which is None else list(which)
        lo, hi = spec.bounds(base)
        start = spec.start(base) if x0 is None else np.clip(x0, lo, hi)

        def fun(x: np.ndarray) -> np.ndarray:
            return self.weighted_residuals(spec.material(base, x), which, spec.heating(x))

        # diff_step 1e-6: the return map converges to ~1e-12, so forward differences of
        # 1e-6 keep six good digits; trf with x_scale='jac' copes with unidentified values
        # (m and theta_trans when no curve is above theta_trans: their columns vanish).
        res = least_squares(fun, start, bounds=(lo, hi), x_scale="jac", diff_step=1e-6,
                            xtol=tol, ftol=tol, gtol=tol, max_nfev=max_nfev)
        mat = spec.material(base, res.x)
        return PointFit(spec, res.x, mat, float(res.fun @ res.fun), int(res.fun.size),
                        int(res.nfev))
