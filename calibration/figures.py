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
