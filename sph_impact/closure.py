"""Whether the plate's hole is open: a leak test through the plate at the particles'
resolution, the throat of the hole and the open line of sight.

The plate's normal is z and the shot line is the vertical through ``axis_xy`` (the sphere's
start point), as in :mod:`sph_impact.output`. Within a column of half-width ``reach`` around
the shot line:

1. **Plate and debris.** Plate particles are joined when closer than ``LINK`` dx (a cubic
   lattice's face and edge neighbours at dx and 1.41 dx, not its corner neighbours at
   1.73 dx). A connected piece that holds a clamped particle of the plate's edges is the
   plate; for a plate without clamps, a piece that reaches the column's side (within 2 dx
   of it) is, held by the plate outside the column. Every other piece is debris (a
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


def pieces(x: np.ndarray, dx: float) -> np.ndarray:
    """The piece (connected component of particles closer than LINK dx) of each particle."""
    n = x.shape[0]
    pairs = cKDTree(x).query_pairs(LINK * dx, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    return connected_components(graph, directed=False)[1]


def held_by_plate(x: np.ndarray, dx: float, anchored: np.ndarray) -> np.ndarray:
    """Mask of the particles x (n, 3) that belong to a piece (:func:`pieces`) holding at
    least one ``anchored`` particle: the plate's clamped edges, or the column's side
    (:func:`side_band`)."""
    if x.shape[0] == 0:
        return np.zeros(0, bool)
    piece = pieces(x, dx)
    return np.isin(piece, np.unique(piece[anchored]))


def side_band(x: np.ndarray, axis_xy: tuple[float, float], dx: float, reach: float
              ) -> np.ndarray:
    """The particles within SIDE dx inside the side of the column |x - axis| < reach (in x
    or y) and outside it: where the plate beyond the column holds what it touches."""
    rim = np.max(np.abs(x[:, :2] - np.asarray(axis_xy)), axis=1)
    return rim >= reach - SIDE * dx


def anchors(x: np.ndarray, hold: np.ndarray, center_xy: tuple[float, float],
            half_width: float, dx: float) -> np.ndarray:
    """What holds a plate of particles x (n, 3): its clamped particles (hold (n, 3), any
    component held), or, without clamps, the band along its edges at half_width from
    center_xy."""
    clamped = np.asarray(hold).any(axis=1)
    return clamped if clamped.any() else side_band(x, center_xy, dx, half_width)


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


def measure(x_plate: np.ndarray, axis_xy: tuple[float, float], dx: float, reach: float,
            anchored: np.ndarray | None = None) -> Closure:
    """The closure measures of the plate particles x_plate (n, 3) [m] around the shot line.

    reach: the column's half-width [m]; it must lie inside the plate, beyond the hole.
    anchored: mask of x_plate's clamped particles, when the plate has any: the pieces that
    hold one are the plate, found over the whole plate. Without, the pieces that reach the
    column's side are (:func:`side_band`), found in the column.
    """
    if not reach > 4.0 * dx:
        raise ValueError(f"reach: expected more than 4 particle spacings, got {reach / dx:g}")
    centre = np.asarray(axis_xy, float)
    rim = np.max(np.abs(x_plate[:, :2] - centre), axis=1)
    if anchored is not None:
        held_all = held_by_plate(x_plate, dx, anchored)
    # particles up to a seal and a link beyond the column: those outside seal its side
    near = rim < reach + (SEAL + LINK) * dx
    x = x_plate[near]
    if anchored is not None:
        held = held_all[near]
    else:
        held = held_by_plate(x, dx, side_band(x, axis_xy, dx, reach))
    plate = x[held]
    counted = rim[near] < reach  # the counts: the column only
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


def settled(time_s: np.ndarray, open_path: np.ndarray, throat_m: np.ndarray,
            area_m2: np.ndarray, window_s: float, fraction: float) -> str | None:
    """The stop rule on a closure history (evaluations after the projectile's passage):
    "healed" when the leak test read closed at every evaluation of the last window_s;
    "settled open" when it read open at every one and the throat radius and the line-of-sight
    area each stayed within ``fraction`` of their largest value over it; None otherwise, and
    while the history spans less than a window."""
    time_s = np.asarray(time_s, float)
    if window_s <= 0 or time_s.size < 2 or time_s[-1] - time_s[0] < window_s:
        return None
    last = time_s >= time_s[-1] - window_s * (1 + 1e-9)
    shut = ~np.asarray(open_path, bool)[last]
    if shut.all():
        return "healed"
    if shut.any():
        return None
    for series in (np.asarray(throat_m, float)[last], np.asarray(area_m2, float)[last]):
        top = series.max()
        if top - series.min() > fraction * top:
            return None
    return "settled open"


def closure_time_s(time_s: np.ndarray, open_path: np.ndarray) -> float | None:
    """Start of the last run of closed readings that lasts to the end; None when the last
    reading is open."""
    open_path = np.asarray(open_path, bool)
    if open_path.size == 0 or open_path[-1]:
        return None
    opened = np.flatnonzero(open_path)
    return float(time_s[opened[-1] + 1] if opened.size else time_s[0])
