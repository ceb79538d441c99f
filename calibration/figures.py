"""Figures (matplotlib, Agg backend: no display needed)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path


def point_curves(curves: dict, path: Path) -> Path:
    """True stress–strain of material-point curves, one line per label."""
    fig, ax = plt.subplots(figsize=(6, 4), dpi=120)
    for label, c in curves.items():
        ax.plot(c.strain, c.stress_Pa / 1e6, label=label)
    ax.set_xlabel("true strain [-]")
    ax.set_ylabel("true stress [MPa]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def tensile_curve(result, path: Path, title: str) -> Path:
    """Engineering and gauge-centre true stress–strain of an FE tensile run, and T."""
    fig, (ax, ax_t) = plt.subplots(1, 2, figsize=(10, 4), dpi=120)
    ax.plot(result.strain_eng, result.stress_eng_Pa / 1e6, label="engineering")
    ax.plot(result.strain_true, result.stress_true_Pa / 1e6, label="true, gauge centre")
    ax.set_xlabel("strain [-]")
    ax.set_ylabel("stress [MPa]")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax_t.plot(result.strain_eng, result.temperature_K - 273.15, label="gauge mean")
    ax_t.plot(result.strain_eng, result.temperature_max_K - 273.15, "--", label="gauge max")
    ax_t.set_xlabel("engineering strain [-]")
    ax_t.set_ylabel("temperature [°C]")
    ax_t.grid(alpha=0.3)
    ax_t.legend(fontsize=8)
    return _save(fig, path)


def data_vs_model(panels: list[tuple[str, object, object]], path: Path, xlabel: str,
                  ylabel: str) -> Path:
    """Curves as measured (points) against the model (line): (label, curve, model_MPa)."""
    fig, ax = plt.subplots(figsize=(6.5, 4.5), dpi=120)
    for i, (label, curve, model) in enumerate(panels):
        color = f"C{i}"
        ax.plot(curve.strain, curve.stress_MPa, ".", ms=2, color=color, alpha=0.5)
        ax.plot(curve.strain, model, "-", color=color, label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, title="dots: data, lines: model", title_fontsize=8)
    return _save(fig, path)
