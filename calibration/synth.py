"""Synthetic tensile datasets from a parameter set: the tool that tests hide effects with.

Every dataset written here says SYNTHETIC in its manifest comment, with the parameter set,
extensions, thermal mode, noise and seed that made it, so it can be regenerated exactly.

Noise model: multiplicative Gaussian, stress * (1 + noise * N(0, 1)) per point, independent
between points, drawn from numpy's default_rng(seed).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from calibration.data.conditions import Condition
from calibration.data.tensile import TensileCurve, write_tensile_dataset
from material.fileio import InputError
from material.params import Material
from material.point import strain_path, uniaxial_curve
from material.units import KELVIN


def _fe_results(material: Material, conditions: Sequence[Condition], thermal: str,
                mesh: str, runner=None) -> list[dict]:
    """FE engineering curves of the conditions, on ``runner`` (a ForwardRunner: parallel,
    cached) or one after another here."""
    from calibration.fe_fit import fe_forward, fe_task  # noqa: PLC0415 (FE only when asked)

    tasks = [fe_task(material, c.temperature_C, c.speed_mm_per_min, c.max_strain, thermal,
                     mesh) for c in conditions]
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
) -> list[TensileCurve]:
    """Curves for each condition, with noise: ``model="point"`` gives the material-point
    model's true curves (measure = true), ``model="fe"`` the FE dog-bone's engineering curves
    (measure = engineering; on ``runner``, a ForwardRunner, when given)."""
    if isinstance(n_points, bool) or not isinstance(n_points, int | np.integer) or n_points < 1:
        raise InputError(f"--points: expected an integer >= 1, got {n_points}")
    if not 0 <= noise < 0.5:
        raise InputError(f"--noise: expected a fraction in [0, 0.5), got {noise}")
    if model not in ("point", "fe"):
        raise InputError(f"--model: expected 'point' or 'fe', got {model!r}")
    rng = np.random.default_rng(seed)
    curves = []
    fe = _fe_results(material, conditions, thermal, mesh, runner) if model == "fe" else None
    for k, cond in enumerate(conditions):
        if fe is not None:
            strain, stress, history = _resample(fe[k], cond, n_points, record_temperature)
            if not fe[k]["completed"] and notes is not None:
                notes.append(f"{cond.curve_id} ends at engineering strain {strain[-1]:.4g}: "
                             f"{fe[k]['message']}")
            stress = stress * (1.0 + noise * rng.standard_normal(stress.size))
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
        stress = res.stress_Pa[keep] / 1e6
        stress = stress * (1.0 + noise * rng.standard_normal(stress.size))
        history = res.temperature_K[keep] - KELVIN if record_temperature else None
        curves.append(TensileCurve(
            curve_id=cond.curve_id, temperature_C=cond.temperature_C,
            strain_rate_per_s=cond.strain_rate_per_s,
            crosshead_mm_per_min=cond.crosshead_mm_per_min, measure="true",
            strain=res.strain[keep], stress_MPa=stress, temperature_history_C=history,
            file=f"curves/{cond.curve_id}.csv"))
    return curves


def describe(material: Material, thermal: str, noise: float, seed: int,
             model: str = "point", mesh: str = "default") -> str:
    ext = ";".join(f"{k}({','.join(f'{c}={v:g}' for c, v in v.items())})"
                   for k, v in material.extensions.items()) or "none"
    source = ("material-point model, data-format §2" if model == "point"
              else f"FE half dog-bone model, mesh {mesh}")
    return (f"SYNTHETIC data made by 'ionoheal synth' ({source}): params={material.name} "
            f"extensions={ext} thermal={thermal} noise={noise:g} seed={seed}")


def write_synthetic(out: Path, material: Material, conditions: Sequence[Condition],
                    thermal: str, noise: float, seed: int, **kwargs) -> Path:
    notes: list[str] = []
    curves = synthesize(material, conditions, thermal, noise, seed, notes=notes, **kwargs)
    label = describe(material, thermal, noise, seed, kwargs.get("model", "point"),
                     kwargs.get("mesh", "default"))
    for line in notes:
        print(f"ionoheal synth: note: {line}")
    return write_tensile_dataset(out, curves, "\n".join([label, *notes]))
