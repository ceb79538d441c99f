"""Calibration figures (matplotlib, Agg backend: no display needed): material-point curves,
measured curves against a model."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def save(fig, path: Path) -> Path:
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
    return save(fig, path)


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
    return save(fig, path)
