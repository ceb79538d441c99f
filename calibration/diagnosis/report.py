"""Write a diagnosis: DIR/diagnosis.json (docs/data-formats.md §4), DIR/report.md, one figure per
finding, DIR/log.jsonl (every fit, held-out run and test)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from calibration.diagnosis import figures
from calibration.diagnosis.candidates import CANDIDATES
from calibration.diagnosis.model import ALPHA, Diagnosis, Evaluated, Finding
from calibration.diagnosis.text import (
    cause,
    effect_numbers,
    explain,
    model_of,
    where,
    worst_curves,
)
from calibration.noise import CORRELATION_REPORTED
from material.fileio import atomic_write_text


def _values_table(fit, keys=None) -> str:
    rows = ["| value | fitted |", "|---|---|"]
    for k, v in fit.values.items():
        if keys is None or k in keys:
            rows.append(f"| {k} | {v:.6g} |")
    return "\n".join(rows)


def _structure_table(ev: Evaluated) -> str:
    rows = ["| covariate | chi2 | cells | p-value |", "|---|---|---|---|"]
    for s in ev.structure.values():
        rows.append(f"| {s.covariate} | {s.chi2:.1f} | {s.dof} | {s.p_value:.2e} |")
    return "\n".join(rows)


def _finding_section(d: Diagnosis, k: int, f: Finding, figure: str) -> str:
    base = d.baseline.heldout_rmse_MPa
    if f.evaluated is None:
        return (f"### {k}. unexplained structure along {f.covariate}\n\n{explain(d, f)}\n\n"
                f"Held-out RMSE of the final model: {d.extended.heldout_rmse_MPa:.4f} MPa "
                f"(baseline {base:.4f} MPa).\n\n![{f.covariate}]({figure})\n")
    ext = CANDIDATES[f.effect]
    fit = model_of(d, f)
    coefs = [k2 for k2 in fit.values if k2.startswith(f.effect + ".")]
    return "\n".join([
        f"### {k}. {f.effect} (covariate: {f.covariate})", "",
        f"**What the baseline gets wrong.** {where(d, f)}", "",
        f"**Physical cause.** {cause(f)} ({ext.reference}).", "",
        f"**Extended model.** `{ext.equation}`, fitted with A, B, n, C, m, theta_trans "
        f"in `{fit.spec.name}`: {effect_numbers(d, f)}", "", _values_table(fit, coefs), "",
        f"**Gain on curves the fit did not see.** Held-out RMSE {base:.4f} MPa (baseline) -> "
        f"{f.evaluated.heldout_rmse_MPa:.4f} MPa with this extension alone: gain "
        f"{f.gain:.2f}; added to the findings before it, gain {f.marginal_gain:.2f}. "
        f"Likelihood-ratio p-value {f.p_value:.1e} (threshold "
        f"{ALPHA / len(d.candidates):.0e}).",
        "", f"![{f.effect}]({figure})", ""])


def noise_summary(d: Diagnosis) -> dict:
    """The noise model of every curve, and whether correlated noise was found (the median
    lag-1 correlation: the curves' shared value where they share one)."""
    models = d.noise
    lag1 = [n.lag1 for n in models]
    return {"model": "sigma^2 = floor^2 + (relative * stress)^2, correlated as AR(1) or a "
                     "moving average; whitened by AR(1) rho (calibration/noise.py)",
            "correlated": bool(np.median(lag1) >= CORRELATION_REPORTED),
            "lag1_median": round(float(np.median(lag1)), 3),
            "per_curve": [{"curve_id": c.curve_id, **n.as_dict()}
                          for c, n in zip(d.curves, models, strict=True)]}


def _noise_lines(d: Diagnosis) -> list[str]:
    summary = noise_summary(d)
    rows = ["| curve | floor [MPa] | relative | shape | lag-1 correlation | whitening rho |",
            "|---|---|---|---|---|---|"]
    rows += [f"| {c['curve_id']} | {c['floor_MPa']:.3g} | {c['relative']:.3g} | "
             + (f"moving average, {c['window']:.2f} points" if c["process"] == "ma"
                else "AR(1)")
             + f" | {c['lag1']:.2f} | {c['rho']:.2f} |" for c in summary["per_curve"]]
    rms = np.sqrt(np.mean(np.concatenate([s**2 for s in d.sigma])))
    if summary["correlated"]:
        verdict = (f"**Correlated noise found** (median lag-1 correlation "
                   f"{summary['lag1_median']:.2f}, at or above {CORRELATION_REPORTED:g}): "
                   "the residuals are whitened along each curve before every fit and test, "
                   "so the data count as fewer independent points.")
    else:
        verdict = (f"No correlated noise found (median lag-1 correlation "
                   f"{summary['lag1_median']:.2f}, below {CORRELATION_REPORTED:g}).")
    return ["## Noise", "",
            "Estimated from the data alone (second differences at several lags; "
            "docs/diagnose.md, \"Noise\"): floor and relative part per curve, one "
            f"correlation for the dataset; {rms:.4f} MPa rms over all points. {verdict}",
            "", *rows, ""]


def report_markdown(d: Diagnosis, figure_names: list[str], comment: str) -> str:
    base, final = d.baseline, d.extended
    lines = [
        f"# Diagnosis of {d.dataset}", "",
        f"{len(d.curves)} curves; {comment or 'no comment line in the manifest'}.", "",
        "## Baseline: Johnson–Cook fitted to all curves", "",
        f"In-sample RMSE {base.rmse_MPa:.4f} MPa; held-out RMSE {base.heldout_rmse_MPa:.4f} "
        f"MPa ({len(d.folds)} folds over test conditions).", "",
        _values_table(base.fit), "",
        "Residual structure of the baseline (standardized residuals; chi-square per cell, "
        "docs/data-formats.md §4 covariates):", "", _structure_table(base), "",
        "![residual structure](residual_structure.png)", "",
        *_noise_lines(d),
        "## Findings", "",
    ]
    if not d.findings:
        lines += ["No finding. No candidate extension lowers the chi-square significantly "
                  f"(likelihood ratio at {ALPHA:g} over the candidates, and the BIC) while "
                  "lowering the held-out error, and the baseline's residuals show no "
                  "structure beyond the noise along any covariate: Johnson–Cook describes "
                  "these data to within their noise.", ""]
    for k, (f, fig) in enumerate(zip(d.findings, figure_names, strict=True), start=1):
        lines.append(_finding_section(d, k, f, fig))
    if any(f.evaluated is not None for f in d.findings):
        lines += ["## Final model", "",
                  f"`{final.fit.spec.name}`: in-sample RMSE {final.rmse_MPa:.4f} MPa, held-out "
                  f"RMSE {final.heldout_rmse_MPa:.4f} MPa (gain "
                  f"{base.heldout_rmse_MPa / final.heldout_rmse_MPa:.2f} over the baseline).",
                  "", _values_table(final.fit), "", "What it leaves:", "",
                  _structure_table(final), ""]
    if d.fe:
        lines += _fe_section(d)
    model = ("Material-point model of docs/data-formats.md §2" if d.measure == "true" else
             "Homogeneous bar plus the FE defect held fixed "
             "(calibration/diagnosis/fe_baseline.py)")
    lines += ["## Method", "",
              f"{model}; least squares weighted by each point's "
              "noise, whitened along each curve (noise estimated from the data, above); "
              "forward selection over "
              f"the candidates {', '.join(d.candidates)} by likelihood ratio, "
              "BIC and held-out RMSE; `gain` = held-out RMSE of the baseline / held-out RMSE "
              "with the finding's extension. Details: docs/diagnose.md.", "",
              "Folds: " + "; ".join(", ".join(d.curves[i].curve_id for i in fold)
                                    for fold in d.folds), ""]
    return "\n".join(lines)


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" + ("" if n == 1 else "s")


def _cached(fe: dict) -> str:
    """How many of the fit's FE runs this run computed and how many came from the cache."""
    computed, cached = fe["fe_runs"], fe["fe_runs_total"] - fe["fe_runs"]
    if cached == 0:
        return "all computed by this run"
    if computed == 0:
        return "all from the cache"
    return f"{computed} computed by this run, {cached} from the cache"


def _fe_section(d: Diagnosis) -> list[str]:
    fe = d.fe
    lines = ["## FE baseline", "",
             f"Engineering curves: Johnson–Cook was fitted with the FE dog-bone model "
             f"(mesh {fe['mesh']}, {fe['thermal']}) in the loop by defect correction, "
             f"{_count(fe['iterations'], 'FE iteration')}, "
             f"{_count(fe['fe_runs_total'], 'FE run')} ({_cached(fe)}; stop: "
             f"{fe['stop']}, values of iteration {fe['best_iteration']}); FE RMSE at its values "
             f"{fe['fe_rmse_MPa']:.4f} MPa. Every model above is the homogeneous bar plus "
             "this fit's FE defect (necking, fillets, crosshead strain), held fixed.", ""]
    if fe["dropped_points"]:
        lines += ["Points past the end of the FE run (no defect there), left out: "
                  + ", ".join(f"{k}: {v}" for k, v in fe["dropped_points"].items()) + ".", ""]
    if "fe_check" in fe:
        check = fe["fe_check"]
        lines += [f"FE check (in sample): the FE model at the values of `{check['model']}` "
                  f"has RMSE {check['fe_rmse_MPa']:.4f} MPa against "
                  f"{fe['fe_rmse_MPa']:.4f} MPa at the baseline's.", ""]
    return lines


def to_json(d: Diagnosis, provenance: str = "") -> dict:
    """diagnosis.json in the schema of docs/data-formats.md §4 (plus tests, folds and p-values)."""
    def params(ev: Evaluated) -> dict[str, float]:
        return dict(ev.fit.values)

    base, ext = d.baseline, d.extended
    return {
        "dataset": d.dataset,
        "provenance": provenance,
        "baseline": {"model": "johnson_cook", "params": params(base),
                     "rmse_MPa": base.rmse_MPa, "heldout_rmse_MPa": base.heldout_rmse_MPa,
                     "per_curve": [{"curve_id": c.curve_id, "rmse_MPa": r}
                                   for c, r in zip(d.curves, base.per_curve_rmse_MPa,
                                                   strict=True)],
                     "residual_structure": [s.as_dict() for s in base.structure.values()]},
        "findings": [
            {"effect": f.effect, "covariate": f.covariate,
             "explanation": explain(d, f),
             "params": ({k: v for k, v in model_of(d, f).values.items()
                         if k.startswith(f.effect + ".")} if f.evaluated else {}),
             "heldout_rmse_MPa": {"baseline": base.heldout_rmse_MPa,
                                  "extended": (f.evaluated.heldout_rmse_MPa if f.evaluated
                                               else ext.heldout_rmse_MPa)},
             "gain": f.gain, "marginal_gain": f.marginal_gain, "p_value": f.p_value}
            for f in d.findings],
        "extended": {"model": ext.fit.spec.name, "params": params(ext),
                     "rmse_MPa": ext.rmse_MPa, "heldout_rmse_MPa": ext.heldout_rmse_MPa,
                     "residual_structure": [s.as_dict() for s in ext.structure.values()]},
        "noise": noise_summary(d),
        "method": {"folds": [[d.curves[i].curve_id for i in f] for f in d.folds],
                   "alpha": ALPHA, "candidates": d.candidates, "measure": d.measure,
                   **({"fe_baseline": d.fe} if d.fe else {})},
    }


def write_diagnosis(d: Diagnosis, out: Path, comment: str = "") -> list[Path]:
    """All outputs into ``out``; returns the paths written."""
    out.mkdir(parents=True, exist_ok=True)
    names = []
    for k, f in enumerate(d.findings, start=1):
        name = f"finding_{k}_{f.effect}.png"
        figures.finding(d, f, worst_curves(d, f, 3), out / name)
        names.append(name)
    figures.residual_structure(d, out / "residual_structure.png")
    source = comment.splitlines()[0] if comment else "no manifest comment"
    atomic_write_text(out / "diagnosis.json", json.dumps(to_json(d, source), indent=2) + "\n")
    atomic_write_text(out / "report.md", report_markdown(d, names, comment))
    atomic_write_text(out / "log.jsonl", "".join(json.dumps(e) + "\n" for e in d.log))
    return [out / "diagnosis.json", out / "report.md", out / "log.jsonl",
            out / "residual_structure.png", *(out / n for n in names)]
