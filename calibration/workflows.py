"""Calibrations from a dataset into an output folder: what ``ionoheal calibrate`` runs.

Each writes the parameter set it found (parameters.toml), the paper's table beside it
(table3.md or table7.md), a JSON record of the fit and a figure of data against model. The
first line of every table says where its data came from: the dataset's manifest comment,
which says SYNTHETIC for data this project made.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from calibration import figures
from calibration.data.conditions import crosshead_to_rate, rate_matches
from calibration.data.tensile import TensileDataset, read_tensile_dataset
from calibration.fe_fit import FEFitOptions, curve_task, fit_fe
from calibration.forward import ForwardRunner
from calibration.stage1 import fit_stage1, model_stress_Pa
from calibration.stage2 import fit_stage2, up_to_strain
from calibration.tables import material_values, table3_markdown, table7_markdown
from material import params
from material.fileio import InputError, atomic_write_text
from material.params import Material

FIGURE_SPEED_MM_PER_MIN = 10.0  # the paper's Fig. 6 compares the 10 mm/min curves
# The joint fit moves all six values at once: from a start 10-30 % off in each it settles
# at iteration 13 on four reference curves (docs/calibration.md), past the 8 that a one- or
# two-value step of stage 2 is given.
JOINT_MAX_ITERATIONS = 16


def provenance(dataset: TensileDataset) -> str:
    """One line: the dataset and what its manifest says of it (SYNTHETIC where it is)."""
    first = dataset.comment.splitlines()[0] if dataset.comment else "no manifest comment"
    return f"data: {dataset.root} ({first})"


def calibrate_stage1(data: str | Path, out: Path, base: str = "table3") -> str:
    """Stage 1 on true curves into out/: parameters.toml, table3.md, stage1.json,
    stage1_fits.png. Returns the table."""
    dataset = read_tensile_dataset(data)
    result = fit_stage1(dataset, params.load(base))
    out.mkdir(parents=True, exist_ok=True)
    params.save(result.material, out / "parameters.toml", provenance(dataset))
    table = table3_markdown(result.values)
    atomic_write_text(out / "table3.md", f"# Table 3 analog (stage 1)\n\n{provenance(dataset)}"
                      f"\n\n{table}")
    atomic_write_text(out / "stage1.json", json.dumps(
        {"dataset": str(data), "provenance": provenance(dataset), "values": result.values,
         "std_errors": result.std_errors, "rmse_MPa": result.rmse_MPa,
         "curves": result.curves}, indent=2) + "\n")
    by_id = {c.curve_id: c for c in dataset.curves}
    panels = [(f"{name}: {cid}", by_id[cid], model_stress_Pa(result.material, by_id[cid]) / 1e6)
              for name, ids in result.curves.items() for cid in ids]
    figures.data_vs_model(panels, out / "stage1_fits.png", "true strain [-]",
                          "true stress [MPa]")
    return table


def engineering_dataset(data: str | Path, what: str) -> TensileDataset:
    """The dataset, refused unless every curve is engineering (the FE dog-bone's output)."""
    dataset = read_tensile_dataset(data)
    wrong = [c.curve_id for c in dataset.curves if c.measure != "engineering"]
    if wrong:
        raise InputError(f"calibrate --stage {what}: curves {', '.join(wrong)}: expected "
                         "measure 'engineering' (the FE dog-bone's output)",
                         file=str(dataset.root))
    return dataset


def _write_table7(dataset: TensileDataset, out: Path, material: Material, status: str) -> str:
    params.save(material, out / "parameters.toml", provenance(dataset))
    table = table7_markdown(material_values(material))
    atomic_write_text(out / "table7.md", f"# Table 7 analog ({status})\n\n"
                      f"{provenance(dataset)}\n\n{table}")
    return table


def _fits_png(dataset: TensileDataset, fe_curves: dict, out: Path) -> None:
    """Like the paper's Fig. 6: data against the FE model on the 10 mm/min curves (all
    curves when there are none); fe_curves: curve_id -> FE stress at the data strains."""
    slow = crosshead_to_rate(FIGURE_SPEED_MM_PER_MIN)
    picks = [c for c in dataset.curves
             if rate_matches(c.strain_rate_per_s, slow)] or list(dataset.curves)
    figures.data_vs_model([(c.curve_id, c, fe_curves[c.curve_id]) for c in picks
                           if c.curve_id in fe_curves],
                          out / "fits.png", "engineering strain [-]",
                          "engineering stress [MPa]")


def check_max_strain(max_strain: float | None) -> None:
    """The joint fit's --max-strain: None (whole curves) or a positive engineering strain."""
    if max_strain is not None and not 0.0 < max_strain:
        raise InputError("calibrate --max-strain: expected a positive engineering strain, "
                         f"got {max_strain:g}")


def select_curves(dataset: TensileDataset, curve_ids: Sequence[str]) -> TensileDataset:
    """The dataset's curves of ``curve_ids``, in the dataset's order (none given: all)."""
    if not curve_ids:
        return dataset
    unknown = sorted(set(curve_ids) - {c.curve_id for c in dataset.curves})
    if unknown:
        raise InputError(f"curves {', '.join(unknown)}: not in the dataset",
                         file=str(dataset.root))
    return dataclasses.replace(dataset, curves=tuple(c for c in dataset.curves
                                                     if c.curve_id in set(curve_ids)))


def cut_at_strain(dataset: TensileDataset, max_strain: float | None) -> TensileDataset:
    """Every curve up to engineering strain max_strain (None: whole curves)."""
    check_max_strain(max_strain)
    if max_strain is None:
        return dataset
    return dataclasses.replace(dataset, curves=tuple(up_to_strain(c, max_strain)
                                                     for c in dataset.curves))


def calibrate_joint(data: str | Path, out: Path, base: str, runner: ForwardRunner,
                    mesh: str = "coarse", max_strain: float | None = None,
                    progress: Callable[[str], None] | None = None) -> str:
    """FE-in-the-loop joint fit on engineering curves into out/: parameters.toml, table7.md,
    joint.json (values, standard errors, correlation, iterations), fits.png."""
    dataset = cut_at_strain(engineering_dataset(data, "joint"), max_strain)
    start = params.load(base)
    out.mkdir(parents=True, exist_ok=True)
    fit = fit_fe(dataset.curves, start, runner,
                 FEFitOptions(mesh=mesh, max_iterations=JOINT_MAX_ITERATIONS), progress=progress)
    status = "converged" if fit.converged else "NOT converged"
    table = _write_table7(dataset, out, fit.material, f"FE joint fit, {status}")
    atomic_write_text(out / "joint.json", json.dumps({
        "dataset": str(data), "provenance": provenance(dataset), "mesh": mesh,
        "max_strain": max_strain, "converged": fit.converged,
        "stop": fit.stop, "best_iteration": fit.best_iteration,
        "values": fit.values, "std_errors": fit.std_errors,
        "correlation": {"names": list(fit.names), "matrix": fit.correlation.tolist()},
        "rmse_MPa": fit.rmse_MPa, "fe_runs": fit.fe_runs, "iterations": fit.iterations},
        indent=2) + "\n")
    _fits_png(dataset, {c.curve_id: f for c, f in zip(dataset.curves, fit.fe_curves,
                                                      strict=True)}, out)
    return table


def calibrate_stage2(data: str | Path, out: Path, start_params: str, runner: ForwardRunner,
                     mesh: str = "coarse", progress: Callable[[str], None] | None = None,
                     max_strain: float | None = None, curve_ids: Sequence[str] = (),
                     fe_iterations: int = FEFitOptions.max_iterations) -> str:
    """The paper's §2.4 FE tuning sequence from ``start_params`` (the stage-1 set) into
    out/: parameters.toml, table7.md, stage2.json (every step), fits.png. max_strain: fit
    every curve only up to this engineering strain (None: whole curves); curve_ids: only
    these curves (none given: all); fe_iterations: the most FE iterations of each step."""
    dataset = cut_at_strain(select_curves(engineering_dataset(data, "2"), curve_ids),
                            max_strain)
    start = params.load(start_params)
    out.mkdir(parents=True, exist_ok=True)
    options = FEFitOptions(mesh=mesh, max_iterations=fe_iterations)
    result = fit_stage2(dataset.curves, start, runner, options, progress=progress)
    slow = crosshead_to_rate(FIGURE_SPEED_MM_PER_MIN)
    picks = [c for c in dataset.curves if rate_matches(c.strain_rate_per_s, slow)]
    final = runner.map([curve_task(result.material, c, options.thermal, options.mesh)
                        for c in picks])
    unconverged = [r.step.name for r in result.steps if not r.converged]
    status = "FE stage 2, " + ("every step converged" if not unconverged else
                               "NOT converged: " + "; ".join(unconverged))
    table = _write_table7(dataset, out, result.material, status)
    atomic_write_text(out / "stage2.json", json.dumps({
        "dataset": str(data), "provenance": provenance(dataset), "mesh": mesh,
        "max_strain": max_strain, "curves": [c.curve_id for c in dataset.curves],
        "fe_iterations": fe_iterations, "start": start.name, "values": result.values,
        "fe_runs": result.fe_runs, "steps": [r.as_dict() for r in result.steps]}, indent=2) + "\n")
    _fits_png(dataset, {c.curve_id: np.interp(c.strain, r["strain_eng"], r["stress_eng_MPa"],
                                              right=np.nan)
                        for c, r in zip(picks, final, strict=True)}, out)
    return table
