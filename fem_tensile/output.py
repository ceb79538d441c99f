"""What ``ionoheal tensile`` writes of a run: the curve as CSV, the fields as VTU (ParaView),
the curves and gauge temperature as a PNG."""

from __future__ import annotations

from pathlib import Path

from fem_tensile.run import TensileResult
from material.fileio import atomic_path, atomic_write_text
from material.units import KELVIN, MPA

CURVE_COLUMNS = "strain_eng,stress_eng_MPa,strain_true,stress_true_MPa,temperature_C"


def curve_csv(result: TensileResult) -> str:
    """curve.csv: engineering and gauge-centre true curves, gauge mean temperature."""
    rows = [CURVE_COLUMNS]
    for e, s, et, st, T in zip(result.strain_eng, result.stress_eng_Pa, result.strain_true,
                               result.stress_true_Pa, result.temperature_K, strict=True):
        rows.append(f"{e:.8g},{s / MPA:.8g},{et:.8g},{st / MPA:.8g},{T - KELVIN:.6g}")
    return "\n".join(rows) + "\n"


def curve_png(result: TensileResult, path: Path, title: str) -> Path:
    """Engineering and gauge-centre true stress–strain of a run (left) and T (right)."""
    import matplotlib  # noqa: PLC0415 - plotting only when a figure is asked for

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    fig, (ax, ax_t) = plt.subplots(1, 2, figsize=(10, 4), dpi=120)
    ax.plot(result.strain_eng, result.stress_eng_Pa / MPA, label="engineering")
    ax.plot(result.strain_true, result.stress_true_Pa / MPA, label="true, gauge centre")
    ax.set_xlabel("strain [-]")
    ax.set_ylabel("stress [MPa]")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax_t.plot(result.strain_eng, result.temperature_K - KELVIN, label="gauge mean")
    ax_t.plot(result.strain_eng, result.temperature_max_K - KELVIN, "--", label="gauge max")
    ax_t.set_xlabel("engineering strain [-]")
    ax_t.set_ylabel("temperature [°C]")
    ax_t.grid(alpha=0.3)
    ax_t.legend(fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp)
    plt.close(fig)
    return path


def write_outputs(result: TensileResult, out: Path, title: str) -> list[Path]:
    """out/curve.csv, out/fields/strain_<e>.vtu for each kept field, out/curve.png."""
    out.mkdir(parents=True, exist_ok=True)
    written = [out / "curve.csv"]
    atomic_write_text(written[0], curve_csv(result))
    (out / "fields").mkdir(exist_ok=True)
    for strain, mesh in result.fields.items():
        path = out / "fields" / f"strain_{strain:.3f}.vtu"
        with atomic_path(path) as tmp:
            mesh.write(tmp)
        written.append(path)
    written.append(curve_png(result, out / "curve.png", title))
    return written
