"""Diagnosis figures: one per finding, and the residual structure along each covariate."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from calibration.figures import plt, save
from calibration.fitting import rms


def finding(d, f, picks: list[int], path: Path) -> Path:
    """One diagnosis finding: residual against its covariate (left) and data, baseline and
    extended model on the curves that show it best (right); predictions are held out."""
    fig, (ax_r, ax_c) = plt.subplots(1, 2, figsize=(11, 4.2), dpi=120)
    base = d.baseline.heldout_MPa
    ext = (f.evaluated or d.extended).heldout_MPa
    label_ext = (f.evaluated or d.extended).fit.spec.name.replace("johnson_cook+", "JC + ")
    if f.covariate in ("strain_rate", "temperature"):
        x = [c.strain_rate_per_s if f.covariate == "strain_rate" else c.temperature_C
             for c in d.curves]
        ax_r.plot(x, [rms([r]) for r in base], "o", label="baseline JC")
        ax_r.plot(x, [rms([r]) for r in ext], "s", mfc="none", label=label_ext)
        ax_r.set_ylabel("held-out RMS residual per curve [MPa]")
        if f.covariate == "strain_rate":
            ax_r.set_xscale("log")
            ax_r.set_xlabel("nominal strain rate [1/s]")
        else:
            ax_r.set_xlabel("initial temperature [°C]")
    else:
        for k, i in enumerate(picks):
            c, ep = d.curves[i], d.baseline.eps_p[i]
            x = ep if f.covariate == "plastic_strain" else _true(d, c.strain) - ep
            keep = ep > 0.002 if f.covariate == "plastic_strain" else ep <= 0.002
            ax_r.plot(x[keep], base[i][keep], ".", ms=3, color=f"C{k}",
                      label=f"baseline, {c.curve_id}")
            ax_r.plot(x[keep], ext[i][keep], "x", ms=3, color=f"C{k}", alpha=0.5,
                      label=f"{label_ext}, {c.curve_id}")
        ax_r.axhline(0.0, color="k", lw=0.5)
        ax_r.set_xlabel(f.covariate.replace("_", " ") + " [-]")
        ax_r.set_ylabel("held-out residual, model - data [MPa]")
    ax_r.grid(alpha=0.3)
    ax_r.legend(fontsize=7)
    for k, i in enumerate(picks):
        c = d.curves[i]
        ax_c.plot(c.strain, c.stress_MPa, ".", ms=2, color=f"C{k}", alpha=0.4)
        ax_c.plot(c.strain, c.stress_MPa + base[i], "--", color=f"C{k}", lw=1,
                  label=f"{c.curve_id}: baseline")
        ax_c.plot(c.strain, c.stress_MPa + ext[i], "-", color=f"C{k}", lw=1,
                  label=f"{c.curve_id}: {label_ext}")
    ax_c.set_xlabel(f"{d.measure} strain [-]")
    ax_c.set_ylabel(f"{d.measure} stress [MPa]")
    ax_c.grid(alpha=0.3)
    ax_c.legend(fontsize=7, title="dots: data; lines: held-out predictions",
                title_fontsize=7)
    fig.suptitle(f"{f.effect} (covariate: {f.covariate})", fontsize=10)
    return save(fig, path)


def residual_structure(d, path: Path) -> Path:
    """The baseline's and the final model's standardized residuals, cell means along each
    covariate of the structure tests, with the +-2 band that noise alone stays inside."""
    fig, axes = plt.subplots(1, 4, figsize=(14, 3.6), dpi=110)
    models = [("baseline JC", d.baseline, "o")]
    if d.extended is not d.baseline:
        models.append((d.extended.fit.spec.name.replace("johnson_cook+", "JC + "), d.extended,
                       "s"))
    for ax, key in zip(axes, ("strain_rate", "temperature", "plastic_strain",
                              "elastic_strain"), strict=True):
        for label, ev, marker in models:
            s = ev.structure[key]
            x = np.array([c[0] for c in s.cells])
            z = np.array([c[1] * np.sqrt(c[2]) for c in s.cells])  # N(0, 1) on noise
            ax.plot(x, z, marker, ms=3, mfc="none" if marker == "s" else None,
                    label=f"{label}: chi2 {s.chi2:.0f} / {s.dof} cells, p {s.p_value:.1e}")
        ax.axhspan(-2.0, 2.0, color="0.9", zorder=0)
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_xscale("log" if key == "strain_rate" else "linear")
        ax.set_xlabel({"strain_rate": "nominal strain rate [1/s]",
                       "temperature": "initial temperature [°C]"}.get(
                           key, key.replace("_", " ") + " [-]"))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    axes[0].set_ylabel("cell mean residual x sqrt(points) [noise sd]")
    fig.suptitle("Residual structure (grey: +-2, where noise alone stays 95 % of the time)",
                 fontsize=10)
    return save(fig, path)


def _true(d, strain: np.ndarray) -> np.ndarray:
    return np.log1p(strain) if d.measure == "engineering" else strain
