"""Figures (matplotlib, Agg backend: no display needed)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def point_curves(curves: dict, path: Path) -> Path:
    """True stress–strain of material-point curves, one line per label."""
    fig, ax = plt.subplots(figsize=(6, 4), dpi=120)
    for label, c in curves.items():
        ax.plot(c.strain, c.stress_Pa / 1e6, label=label)
    ax.set_xlabel("true strain [-]")
    ax.set_ylabel("true stress [MPa]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path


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
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path
