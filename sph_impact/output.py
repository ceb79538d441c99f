"""Result files (written atomically), particle VTU, temperature sections and the measurements
of a run: hole and melt-zone diameters, the Taylor bar's length and foot.

Hole measurement (plate normal along z, shot axis through the sphere's start point): the plate
particles are projected onto the plane of the plate, each covering a disc of radius 0.75 dx (a
square lattice of spacing dx covers the plane fully from 0.71 dx); the open hole is the
uncovered region connected to the shot axis, on a grid of dx/4. Debris is left out: a particle
counts only while it has moved less than one plate thickness along z. The through-hole uses
all plate particles, the entry and exit holes only the particles that started in the two
lattice layers at that face (Lagrangian layers, so a bulging lip still counts as that face).
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

import numpy as np
from scipy import ndimage

from material.fileio import atomic_path, atomic_write_bytes
from sph_impact.state import State, velocity_at_step

COVER = 0.75  # disc radius of a particle in the coverage grid, in dx
GRID = 0.25  # grid cell, in dx


def write_json(path: Path, doc: dict) -> None:
    atomic_write_bytes(path, (json.dumps(doc, indent=2, sort_keys=False) + "\n").encode())


def write_csv(path: Path, header: list[str], rows: list[list[float]]) -> None:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for row in rows:
        w.writerow([f"{v:.10g}" for v in row])
    atomic_write_bytes(path, buf.getvalue().encode())


def write_vtu(path: Path, state: State) -> None:
    """Particles as VTK vertex cells, with the fields a ParaView user colours by."""
    import meshio

    n = state.n
    s = state.stress_deviator
    q = np.sqrt(1.5 * np.einsum("nij,nij->n", s, s))
    mesh = meshio.Mesh(
        points=state.x * 1e3,  # mm, as the case files
        cells=[("vertex", np.arange(n).reshape(-1, 1))],
        point_data={
            "velocity_m_s": velocity_at_step(state), "temperature_K": state.T,
            "pressure_MPa": state.p / 1e6, "von_mises_MPa": q / 1e6,
            "density_kg_m3": state.rho, "plastic_strain": state.eps_p,
            "body": state.body.astype(np.int32), "particle_id": state.pid.astype(np.int64),
            "network_stretch": np.sqrt(np.linalg.eigvalsh(state.B)[:, -1]),
        },
    )
    with atomic_path(path) as tmp:
        meshio.write(tmp, mesh, file_format="vtu")


def section_png(path: Path, state: State, title: str, axis_xy: tuple[float, float],
                t_max_K: float | None = None,
                window_m: tuple[float, float, float, float] | None = None) -> None:
    """Particles within dx of the plane y = y_axis (the two lattice rows that straddle it),
    coloured by temperature, like the paper's Figs. 8-9. window_m: (x_min, x_max, z_min,
    z_max) to frame, e.g. the plate around the hole; None: all the particles."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sel = np.abs(state.x[:, 1] - axis_xy[1]) < state.dx
    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=120)
    sc = ax.scatter(state.x[sel, 0] * 1e3, state.x[sel, 2] * 1e3, c=state.T[sel], s=4,
                    cmap="inferno", vmax=t_max_K, linewidths=0)
    sp = state.sphere
    if sp is not None:
        ax.add_patch(matplotlib.patches.Circle((sp.center[0] * 1e3, sp.center[2] * 1e3),
                                               sp.radius * 1e3, fill=False, color="tab:blue"))
    ax.set_aspect("equal")
    if window_m is not None:
        ax.set_xlim(window_m[0] * 1e3, window_m[1] * 1e3)
        ax.set_ylim(window_m[2] * 1e3, window_m[3] * 1e3)
        # each particle a disc of one spacing across, so the plate reads as material
        fig.canvas.draw()
        points_per_mm = ax.get_window_extent().width * 72.0 / fig.dpi / (
            (window_m[1] - window_m[0]) * 1e3)
        sc.set_sizes([(state.dx * 1e3 * points_per_mm) ** 2])
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("z [mm]")
    ax.set_title(f"{title}, t = {state.t * 1e6:.2f} us")
    fig.colorbar(sc, ax=ax, label="temperature [K]")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())


def open_area(xy: np.ndarray, axis_xy: tuple[float, float], dx: float, reach: float
              ) -> tuple[float, np.ndarray]:
    """Area [m^2] of the uncovered region connected to the axis, and the covered mask."""
    cell = GRID * dx
    nc = int(math.ceil(reach / cell))
    rel = (xy - np.asarray(axis_xy)) / cell
    keep = np.all(np.abs(rel) < nc + COVER / GRID + 1, axis=1)
    rel = rel[keep]
    covered = np.zeros((2 * nc + 1, 2 * nc + 1), bool)
    rad = COVER / GRID
    k = int(math.ceil(rad))
    offs = [(a, b) for a in range(-k, k + 1) for b in range(-k, k + 1) if a * a + b * b <= rad**2]
    base = np.rint(rel).astype(np.int64) + nc
    for a, b in offs:
        ix, iy = base[:, 0] + a, base[:, 1] + b
        ok = (ix >= 0) & (ix <= 2 * nc) & (iy >= 0) & (iy <= 2 * nc)
        covered[ix[ok], iy[ok]] = True
    if covered[nc, nc]:
        return 0.0, covered
    labels, _ = ndimage.label(~covered)
    return float(np.sum(labels == labels[nc, nc])) * cell * cell, covered


def equivalent_diameter(area: float) -> float:
    return 2.0 * math.sqrt(area / math.pi)


def animate_gif(path: Path, frames: list[Path], frame_s: float = 0.5) -> None:
    """The PNG frames as one animated GIF (Pillow, matplotlib's own image library)."""
    from PIL import Image

    images = []
    for frame in frames:
        with Image.open(frame) as image:  # closed here: convert() has read the pixels
            images.append(image.convert("RGB"))
    buf = io.BytesIO()
    images[0].save(buf, format="GIF", save_all=True, append_images=images[1:],
                   duration=int(1000 * frame_s), loop=0)
    atomic_write_bytes(path, buf.getvalue())
