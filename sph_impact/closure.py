"""Whether the plate's hole is open: a leak test through the plate at the particles'
resolution, the throat of the hole and the open line of sight.

The plate's normal is z and the shot line is the vertical through ``axis_xy`` (the sphere's
start point), as in :mod:`sph_impact.output`. Within a column of half-width ``reach`` around
the shot line:

1. **Plate and debris.** Plate particles are joined when closer than ``LINK`` dx (a cubic
   lattice's face and edge neighbours at dx and 1.41 dx, not its corner neighbours at
   1.73 dx). A connected piece that reaches the column's side (within 2 dx of it) is held
   by the plate outside the column: it is the plate. Every other piece is debris (a
   fragment, a droplet, loose particles floating in the hole) and closes nothing.
2. **Leak test.** Space is cut into cubes of ``GRID`` dx; a cube is sealed when its centre
   lies within ``SEAL`` dx of a plate particle. The hole is open when the unsealed cubes
   connect (through faces) the free space above the plate with the free space below it,
   inside the column. With SEAL = 1 dx an intact lattice stays sealed until a face diagonal
   stretches by 41 %, and a channel reads open when its particle-free core is wider than
   about 2 dx: the resolution of the particles, no finer.
3. **Throat.** The open area, in each slice normal to z, of the region that leaks; the throat
   radius is the equivalent radius sqrt(A / pi) of the narrowest slice (0 when closed). A
   path that winds (a slanted channel) counts: it needs no straight line of sight.
4. **Line of sight.** The projected open area of :func:`sph_impact.output.open_area` on the
   plate's particles alone (debris left out): a light shone along the shot line.

healed = no open path. The closure measures are functions of the particle positions only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from sph_impact import output

LINK = 1.5  # particles closer than this [dx] belong to one piece
SEAL = 1.0  # a point within this of a plate particle [dx] is sealed
GRID = 0.25  # cube edge of the leak test [dx]
SIDE = 2.0  # a piece within this of the column's side [dx] is held by the plate outside
_FACES = ndimage.generate_binary_structure(3, 1)  # connection through faces only


@dataclass(frozen=True)
class Closure:
    """The hole of one plate state; lengths in m, areas in m^2."""

    open_path: bool
    throat_radius_m: float
    line_of_sight_area_m2: float
    plate_particles: int  # in the column, held by the plate
    debris_particles: int  # in the column, not held

    @property
    def healed(self) -> bool:
        return not self.open_path


def held_by_plate(x: np.ndarray, axis_xy: tuple[float, float], dx: float, reach: float
                  ) -> np.ndarray:
    """Mask of the particles x (n, 3) that belong to a piece reaching the column's side,
    |x - axis| = reach in x or y (the plate beyond the column holds it)."""
    n = x.shape[0]
    if n == 0:
        return np.zeros(0, bool)
    pairs = cKDTree(x).query_pairs(LINK * dx, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, piece = connected_components(graph, directed=False)
    side = np.max(np.abs(x[:, :2] - np.asarray(axis_xy)), axis=1) >= reach - SIDE * dx
    return np.isin(piece, np.unique(piece[side]))


def _sealed(x: np.ndarray, origin: np.ndarray, shape: tuple[int, int, int], cell: float,
            radius: float) -> np.ndarray:
    """Cubes whose centre lies within radius of a particle of x."""
    sealed = np.zeros(shape, bool)
    k = int(math.ceil(radius / cell)) + 1
    rng = np.arange(-k, k + 1)
    offsets = np.stack(np.meshgrid(rng, rng, rng, indexing="ij"), axis=-1).reshape(-1, 3)
    # only the cubes whose nearest point can lie within radius of a point of the centre cube
    reach = np.linalg.norm(np.maximum(np.abs(offsets) - 1, 0), axis=1) * cell
    offsets = offsets[reach <= radius]
    base = np.floor((x - origin) / cell).astype(np.int64)  # the cube that holds the particle
    for off in offsets:
        idx = base + off
        centre = origin + (idx + 0.5) * cell
        near = np.sum((centre - x) ** 2, axis=1) <= radius * radius
        ok = near & np.all((idx >= 0) & (idx < np.asarray(shape)), axis=1)
        sealed[idx[ok, 0], idx[ok, 1], idx[ok, 2]] = True
    return sealed


def measure(x_plate: np.ndarray, axis_xy: tuple[float, float], dx: float, reach: float
            ) -> Closure:
    """The closure measures of the plate particles x_plate (n, 3) [m] around the shot line.

    reach: the column's half-width [m]; it must lie inside the plate, beyond the hole.
    """
    if not reach > 4.0 * dx:
        raise ValueError(f"reach: expected more than 4 particle spacings, got {reach / dx:g}")
    centre = np.asarray(axis_xy, float)
    # particles up to a seal and a link beyond the column: those outside seal its side
    rim = np.max(np.abs(x_plate[:, :2] - centre), axis=1)
    x = x_plate[rim < reach + (SEAL + LINK) * dx]
    held = held_by_plate(x, axis_xy, dx, reach)
    plate = x[held]
    counted = rim[rim < reach + (SEAL + LINK) * dx] < reach  # the counts: the column only
    los = output.open_area(plate[:, :2], axis_xy, dx, reach)[0]
    n_plate, n_debris = int(np.sum(held & counted)), int(np.sum(~held & counted))
    if len(plate) == 0:  # nothing of the plate in the column: the whole column is open
        return Closure(True, math.sqrt((2.0 * reach) ** 2 / math.pi), los, n_plate, n_debris)
    cell = GRID * dx
    pad = SEAL * dx + 2.0 * cell  # free space above and below the plate
    z_lo, z_hi = plate[:, 2].min() - pad, plate[:, 2].max() + pad
    n_xy = int(math.ceil(2.0 * reach / cell))
    origin = np.array([centre[0] - 0.5 * n_xy * cell, centre[1] - 0.5 * n_xy * cell, z_lo])
    shape = (n_xy, n_xy, int(math.ceil((z_hi - z_lo) / cell)))
    free = ~_sealed(plate, origin, shape, cell, SEAL * dx)
    labels, _ = ndimage.label(free, structure=_FACES)
    above, below = labels[:, :, -1], labels[:, :, 0]
    leaking = np.intersect1d(above[above > 0], below[below > 0])
    if leaking.size == 0:
        return Closure(False, 0.0, los, n_plate, n_debris)
    per_slice = np.sum(np.isin(labels, leaking), axis=(0, 1))
    throat = math.sqrt(per_slice.min() * cell * cell / math.pi)
    return Closure(True, throat, los, n_plate, n_debris)
