"""Synthetic tensile datasets from a parameter set: the tool that tests hide effects with.

Every dataset written here says SYNTHETIC in its manifest comment, with the parameter set,
extensions, thermal mode, noise and seed that made it, so it can be regenerated exactly.

Noise model (the one calibration/noise.py estimates): stress + sigma * u with
sigma = sqrt(floor^2 + (noise * stress)^2) and u Gaussian with unit variance, independent
between points (the default), or correlated: ``ar1`` (u_i = rho u_(i-1) + sqrt(1 - rho^2) w_i)
or ``ma`` (the sum of L consecutive white draws over sqrt(L), L = round(1 / (1 - rho)) >= 2,
whose lag-1 correlation (L - 1) / L is what the dataset's comment reports), drawn from
numpy's default_rng(seed). Without a floor it is stress * (1 + noise * u), the same draws.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from scipy.signal import lfilter

from calibration.data.conditions import Condition
from calibration.data.tensile import TensileCurve, write_tensile_dataset
from material.fileio import InputError
from material.params import Material
from material.point import strain_path, uniaxial_curve
from material.units import KELVIN

NOISE_PROCESSES = ("ar1", "ma")


def ma_window(correlation: float) -> int:
    """Length of the moving-average window whose lag-1 correlation is nearest ``correlation``."""
    return max(2, round(1.0 / (1.0 - correlation)))


def noise_draws(rng: np.random.Generator, n: int, correlation: float = 0.0,
                process: str = "ar1") -> np.ndarray:
    """n unit-variance Gaussian draws, white or correlated (module docstring)."""
    if correlation == 0.0:
        return rng.standard_normal(n)
    if process == "ar1":
        w = rng.standard_normal(n)
        # u_0 = w_0 (the stationary start: unit variance from the first point on), then the
        # recursion, with u_0 as the filter's initial state
        rest = lfilter([math.sqrt(1.0 - correlation**2)], [1.0, -correlation], w[1:],
                       zi=[correlation * w[0]])[0]
        return np.concatenate([w[:1], rest])
    window = ma_window(correlation)
    w = rng.standard_normal(n + window - 1)
    return np.convolve(w, np.ones(window), mode="valid") / math.sqrt(window)


def check_noise(noise: float, floor_MPa: float, correlation: float, process: str) -> None:
    if not 0 <= noise < 0.5:
        raise InputError(f"--noise: expected a fraction in [0, 0.5), got {noise}")
    if not floor_MPa >= 0:
        raise InputError(f"--noise-floor-mpa: expected >= 0, got {floor_MPa}")
    if not 0 <= correlation < 1:
        raise InputError(f"--noise-correlation: expected in [0, 1), got {correlation}")
    if process not in NOISE_PROCESSES:
        raise InputError(f"--noise-process: expected one of {', '.join(NOISE_PROCESSES)}, "
                         f"got {process!r}")


def add_noise(stress_MPa: np.ndarray, rng: np.random.Generator, noise: float,
              floor_MPa: float = 0.0, correlation: float = 0.0, process: str = "ar1"
              ) -> np.ndarray:
    u = noise_draws(rng, stress_MPa.size, correlation, process)
    if floor_MPa == 0.0:
        return stress_MPa * (1.0 + noise * u)
    return stress_MPa + np.hypot(floor_MPa, noise * stress_MPa) * u


def _fe_results(material: Material, conditions: Sequence[Condition], thermal: str,
                mesh: str, runner=None, specimen: str = "dogbone") -> list[dict]:
    """FE engineering curves of the conditions, on ``runner`` (a ForwardRunner: parallel,
    cached) or one after another here."""
    from calibration.fe_fit import fe_forward, fe_task  # noqa: PLC0415 (FE only when asked)

    tasks = [fe_task(material, c.temperature_C, c.speed_mm_per_min, c.max_strain, thermal,
                     mesh, specimen=specimen) for c in conditions]
    if runner is not None:
        return runner.map(tasks)
    return [fe_forward(**t.kwargs) for t in tasks]


def _resample(res: dict, cond: Condition, n_points: int, record_temperature: bool
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """An FE result on n_points + 1 equal engineering strains, up to where it got: a run
    that stopped early gives a curve that ends there, as a test ends at break (data-format
    §1); the dataset's comment says which and why (see synthesize's ``notes``)."""
    if res["strain_eng"][-1] < 0.05 * cond.max_strain:
        raise InputError(f"FE model failed for {cond.curve_id}: {res['message']}")
    strain = np.linspace(0.0, res["strain_eng"][-1], n_points + 1)
    stress = np.interp(strain, res["strain_eng"], res["stress_eng_MPa"])
    history = (np.interp(strain, res["strain_eng"], res["temperature_C"])
               if record_temperature else None)
    return strain, stress, history


def synthesize(
    material: Material,
    conditions: Sequence[Condition],
    thermal: str = "isothermal",
    noise: float = 0.01,
    seed: int = 0,
    n_points: int = 200,
    steps_per_point: int = 5,
    record_temperature: bool = False,
    model: str = "point",
    mesh: str = "default",
    runner=None,
    notes: list[str] | None = None,
    noise_floor_MPa: float = 0.0,
    noise_correlation: float = 0.0,
    noise_process: str = "ar1",
    specimen: str = "dogbone",
) -> list[TensileCurve]:
    """Curves for each condition, with noise: ``model="point"`` gives the material-point
    model's true curves (measure = true), ``model="fe"`` the FE dog-bone's engineering curves
    (measure = engineering; on ``runner``, a ForwardRunner, when given; ``specimen``: as
    fem_tensile.TensileOptions has it). noise: the relative
    part; noise_floor_MPa, noise_correlation, noise_process: module docstring."""
    if isinstance(n_points, bool) or not isinstance(n_points, int | np.integer) or n_points < 1:
        raise InputError(f"--points: expected an integer >= 1, got {n_points}")
    check_noise(noise, noise_floor_MPa, noise_correlation, noise_process)
    if model not in ("point", "fe"):
        raise InputError(f"--model: expected 'point' or 'fe', got {model!r}")
    rng = np.random.default_rng(seed)
    curves = []
    fe = (_fe_results(material, conditions, thermal, mesh, runner, specimen)
          if model == "fe" else None)
    for k, cond in enumerate(conditions):
        if fe is not None:
            strain, stress, history = _resample(fe[k], cond, n_points, record_temperature)
            if not fe[k]["completed"] and notes is not None:
                notes.append(f"{cond.curve_id} ends at engineering strain {strain[-1]:.4g}: "
                             f"{fe[k]['message']}")
            stress = add_noise(stress, rng, noise, noise_floor_MPa, noise_correlation,
                               noise_process)
            curves.append(TensileCurve(
                curve_id=cond.curve_id, temperature_C=cond.temperature_C,
                strain_rate_per_s=cond.strain_rate_per_s,
                crosshead_mm_per_min=cond.crosshead_mm_per_min, measure="engineering",
                strain=strain, stress_MPa=stress, temperature_history_C=history,
                file=f"curves/{cond.curve_id}.csv"))
            continue
        path = strain_path(cond.max_strain, n_points * steps_per_point)
        res = uniaxial_curve(material, cond.temperature_C + KELVIN, cond.strain_rate_per_s,
                             path, thermal)
        keep = slice(None, None, steps_per_point)
        stress = add_noise(res.stress_Pa[keep] / 1e6, rng, noise, noise_floor_MPa,
                           noise_correlation, noise_process)
        history = res.temperature_K[keep] - KELVIN if record_temperature else None
        curves.append(TensileCurve(
            curve_id=cond.curve_id, temperature_C=cond.temperature_C,
            strain_rate_per_s=cond.strain_rate_per_s,
            crosshead_mm_per_min=cond.crosshead_mm_per_min, measure="true",
            strain=res.strain[keep], stress_MPa=stress, temperature_history_C=history,
            file=f"curves/{cond.curve_id}.csv"))
    return curves


def describe_noise(noise: float, floor_MPa: float = 0.0, correlation: float = 0.0,
                   process: str = "ar1") -> str:
    """The noise as the manifest's comment states it."""
    out = f"noise={noise:g}"
    if floor_MPa:
        out += f" noise_floor_MPa={floor_MPa:g}"
    if correlation:
        lag1 = correlation if process == "ar1" else 1.0 - 1.0 / ma_window(correlation)
        out += f" noise_process={process} noise_lag1={lag1:.3g}"
        if process == "ma":
            out += f" ma_window={ma_window(correlation)}"
    return out


def describe(material: Material, thermal: str, noise: float, seed: int,
             model: str = "point", mesh: str = "default", noise_floor_MPa: float = 0.0,
             noise_correlation: float = 0.0, noise_process: str = "ar1") -> str:
    ext = ";".join(f"{k}({','.join(f'{c}={v:g}' for c, v in v.items())})"
                   for k, v in material.extensions.items()) or "none"
    # the half dog-bone is the model either way: its quarter (specimen "dogbone" on a mesh
    # with a mid-thickness plane) gives its curves to Newton's tolerance (fem_tensile.md)
    source = ("material-point model, data-format §2" if model == "point"
              else f"FE half dog-bone model, mesh {mesh}")
    return (f"SYNTHETIC data made by 'ionoheal synth' ({source}): params={material.name} "
            f"extensions={ext} thermal={thermal} "
            f"{describe_noise(noise, noise_floor_MPa, noise_correlation, noise_process)} "
            f"seed={seed}")


def write_synthetic(out: Path, material: Material, conditions: Sequence[Condition],
                    thermal: str, noise: float, seed: int, **kwargs) -> Path:
    notes: list[str] = []
    curves = synthesize(material, conditions, thermal, noise, seed, notes=notes, **kwargs)
    label = describe(material, thermal, noise, seed, kwargs.get("model", "point"),
                     kwargs.get("mesh", "default"), kwargs.get("noise_floor_MPa", 0.0),
                     kwargs.get("noise_correlation", 0.0), kwargs.get("noise_process", "ar1"))
    for line in notes:
        print(f"ionoheal synth: note: {line}")
    return write_tensile_dataset(out, curves, "\n".join([label, *notes]))
