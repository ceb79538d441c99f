"""Cell-list neighbour search with particles sorted by cell, O(N), and half lists.

The particles' bounding box is cut into cubic cells half a list radius wide; particles are
counting-sorted by cell (so neighbours are near in memory) and each particle gathers from
the 5^3 surrounding cells the neighbours that come after it in the sorted order: a half list
(``offsets``, ``nbr``), each pair once, so that the sweeps evaluate a pair once and give it to
both particles. The list radius carries a Verlet skin: it is rebuilt only when some particle
has moved more than half the skin since the last build, so a list stays exact for every pair
inside the kernel support. A rebuild scans the stencil once, not twice (count, then store):
each particle stores into room sized by its count in the last build, and the rooms are
closed up in place (``_lists``); the lists' buffer is kept from build to build, so a rebuild
allocates no list memory (a build takes 17-18 ms on the bench case against 22-26 for count
then store, the marginal memory 800 B per particle against 956).

The sort runs layer by layer along the longest non-periodic axis; ``slabs`` cuts the sorted
order into runs of whole layers, each at least REACH layers deep. A pair (i, j) of a half list
then has j in i's slab or the next one, so the even slabs can scatter into their pairs in
parallel without two threads writing one particle, and then the odd ones (the spatial
decomposition by which molecular-dynamics codes use Newton's third law on several threads).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from sph_impact.kernels import SUPPORT
from sph_impact.state import State

SKIN = 0.15  # skin as a fraction of the kernel support: rebuild every few steps, not each
REACH = 2  # cells per list radius
# Slabs wanted per build: each phase (even, odd) has ~32, so a thread's share on a few cores
# is many slabs and the static split of a parallel loop stays balanced.
SLABS = 64
# Neighbour indices are unsigned: Numba wraps every signed array index for negative values
# (a sign test and an add per access, ~15 accesses per pair in each sweep), never an
# unsigned one.
NBR_DTYPE = np.uint32


@njit(cache=True)
def wrap(d, period):
    """Minimum-image component of a separation along an axis of period `period` (0: none).
    Positions are kept inside the periodic box, so |d| < period and one shift suffices."""
    if period > 0.0:
        if d > 0.5 * period:
            return d - period
        if d < -0.5 * period:
            return d + period
    return d


@njit(cache=True)
def _cells_around(c, reach, dim, period):
    """[lo, hi) of the cells within reach of cell c along an axis: clipped to the grid, or
    running past its ends on a periodic axis (the caller wraps them)."""
    if period > 0.0:
        return c - reach, c + reach + 1
    return max(c - reach, 0), min(c + reach + 1, dim)


@njit(cache=True)
def _scan(i, xs, ks, dims, start, r2max, reach, period, out, at, room):
    """Count the neighbours j > i of i in the (2 reach + 1)^3 cells around its own, and store
    the first `room` of them at out[at:]. Periodic axes wrap around."""
    k = ks[i]
    c0, c1, c2 = k % dims[0], (k // dims[0]) % dims[1], k // (dims[0] * dims[1])
    found = 0
    # the stencil's cell ranges (scalars: no arrays allocated per particle and scan)
    lo0, hi0 = _cells_around(c0, reach, dims[0], period[0])
    lo1, hi1 = _cells_around(c1, reach, dims[1], period[1])
    lo2, hi2 = _cells_around(c2, reach, dims[2], period[2])
    xi0, xi1, xi2 = xs[i, 0], xs[i, 1], xs[i, 2]
    p0, p1, p2 = period[0], period[1], period[2]  # scalars: out's writes cannot move them
    runs_x = hi0 - lo0 if p0 > 0.0 else 1  # periodic x: one run per cell
    for zz in range(lo2, hi2):
        z = zz % dims[2]
        for yy in range(lo1, hi1):
            y = yy % dims[1]
            row = (z * dims[1] + y) * dims[0]
            for run in range(runs_x):
                if p0 > 0.0:
                    x0 = (lo0 + run) % dims[0]
                    first, last = start[row + x0], start[row + x0 + 1]
                else:  # the cells of a row are contiguous in the sorted order: one run
                    first, last = start[row + lo0], start[row + hi0]
                for j in range(max(first, i + 1), last):  # half list: j after i
                    d0 = wrap(xs[j, 0] - xi0, p0)
                    d1 = wrap(xs[j, 1] - xi1, p1)
                    d2 = wrap(xs[j, 2] - xi2, p2)
                    if d0 * d0 + d1 * d1 + d2 * d2 < r2max:
                        if found < room:
                            out[at + found] = j
                        found += 1
    return found


@njit(cache=True)
def _slabs(start, layer_cells, layers, reach, target):
    """Sorted-index bounds of runs of whole layers, each >= reach layers and, where the layers
    allow, about `target` particles; a thin last run joins the one before it."""
    bounds = np.empty(layers + 1, np.int64)
    bounds[0] = 0
    count = 1
    first = 0
    for layer in range(1, layers + 1):
        at = start[layer * layer_cells]
        if layer - first >= reach and at - bounds[count - 1] >= target:
            bounds[count] = at
            count += 1
            first = layer
    if count > 1 and layers - first < reach:  # the last layers: too thin for a slab of their own
        count -= 1
    bounds[count] = start[layers * layer_cells]
    return bounds[: count + 1].copy()


@njit(cache=True)
def capacity(entries, n):
    """Length of a list buffer for `entries` entries of n particles: the rooms of a one-scan
    build from those counts (+1/16 and 2 a particle, see _lists) with 1/16 to spare."""
    return entries + (entries >> 3) + 2 * n


@njit(cache=True, parallel=True)
def _lists(xs, ks, dims, start, r2max, reach, per, order, hint, buf):
    """(nbr, offsets, buffer) of the sorted particles xs; nbr is buffer[:offsets[n]], in buf
    when buf is long enough (the lists' memory is reused from build to build, not allocated
    anew), else in a new buffer of :func:`capacity`.

    With hint (n,), each particle's count in the last build (in the unsorted order of x),
    one scan: each particle stores into room for its hint and a margin, the rooms are then
    closed up in place; a particle that found more than its room is scanned again into its
    closed-up place, and if the rooms together fall short anywhere the lists are built as
    without a hint. Without a hint (the first build, an empty hint): one scan to count, one
    to store. The same lists either way."""
    n = xs.shape[0]
    counts = np.zeros(n + 1, np.int64)
    if hint.shape[0] == n:
        room = np.empty(n + 1, np.int64)  # room[i]: where particle i's room starts
        room[0] = 0
        for i in range(n):
            c = hint[order[i]]
            room[i + 1] = room[i] + c + (c >> 4) + 2
        hinted = room[n] - 2 * n  # the hints and their 1/16: capacity(hinted, n) >= room[n]
        out = buf if buf.shape[0] >= room[n] else np.empty(capacity(hinted, n), NBR_DTYPE)
        for i in prange(n):
            counts[i + 1] = _scan(i, xs, ks, dims, start, r2max, reach, per, out, room[i],
                                  room[i + 1] - room[i])
        closes = True
        for i in range(n):
            counts[i + 1] += counts[i]
            closes = closes and counts[i + 1] <= room[i + 1]
        if closes:  # each closed-up list starts at or before its room
            for i in range(n):  # left to right: a list moves left, never onto one not moved
                found = counts[i + 1] - counts[i]
                if found <= room[i + 1] - room[i]:
                    for k in range(found):
                        out[counts[i] + k] = out[room[i] + k]
                else:  # more than its room: scan it again, into its place
                    _scan(i, xs, ks, dims, start, r2max, reach, per, out, counts[i], n)
            return out[: counts[n]], counts, out
        counts[:] = 0
    empty = np.empty(0, NBR_DTYPE)
    for i in prange(n):
        counts[i + 1] = _scan(i, xs, ks, dims, start, r2max, reach, per, empty, 0, 0)
    for i in range(n):
        counts[i + 1] += counts[i]
    out = buf if buf.shape[0] >= counts[n] else np.empty(capacity(counts[n], n), NBR_DTYPE)
    for i in prange(n):
        _scan(i, xs, ks, dims, start, r2max, reach, per, out, counts[i], n)
    return out[: counts[n]], counts, out


@njit(cache=True, parallel=True)
def sorted_lists(x, cell, r2max, reach, origin, period, slabs_wanted, hint, buf):
    """Sort x by cell and build the half neighbour lists (j > i) of the sorted particles.

    Along a periodic axis (period > 0) the cells tile [origin, origin + period) exactly and
    x must lie inside it. Returns (order, offsets, nbr, slabs, buffer): x[order] is the
    sorted set; the neighbours j > i of sorted particle i are nbr[offsets[i]:offsets[i + 1]],
    in cell order; slabs (see the module) has at most about slabs_wanted runs, fewer where
    the layers are too few; nbr = buffer[:offsets[-1]], in buf if it is long enough. hint:
    each particle's neighbour count in the last build, or empty (see _lists: a hint saves a
    scan, never changes the lists). The buffer only grows: it holds the longest lists of
    the run.
    """
    n = x.shape[0]
    # axes by role: [fast, middle, slow]; the slow one (the layers) is the longest
    # non-periodic axis, the fast one (contiguous runs of cells) the longest of the others
    xmin = np.empty(3)
    ext = np.empty(3)
    for d in range(3):
        xmin[d] = x[:, d].min()
        ext[d] = period[d] if period[d] > 0.0 else x[:, d].max() - xmin[d]
    axes = np.empty(3, np.int64)
    slow = -1
    for d in range(3):
        if period[d] <= 0.0 and (slow < 0 or ext[d] > ext[slow]):
            slow = d
    if slow < 0:  # every axis periodic: one slab, the sweeps run it on one thread
        slow = 2
    a1, a2 = (slow + 1) % 3, (slow + 2) % 3
    fast, mid = (a1, a2) if ext[a1] >= ext[a2] else (a2, a1)
    axes[0], axes[1], axes[2] = fast, mid, slow
    lo = np.empty(3)
    size = np.empty(3)
    dims = np.empty(3, np.int64)
    per = np.empty(3)
    for k in range(3):
        d = axes[k]
        per[k] = period[d]
        if period[d] > 0.0:
            lo[k] = origin[d]
            dims[k] = max(int(period[d] / cell), 1)
            size[k] = period[d] / dims[k]
        else:
            lo[k] = xmin[d]
            dims[k] = int(ext[d] / cell) + 1
            size[k] = cell
    ncell = dims[0] * dims[1] * dims[2]
    key = np.empty(n, np.int64)
    for i in prange(n):
        c0 = min(max(int((x[i, fast] - lo[0]) / size[0]), 0), dims[0] - 1)
        c1 = min(max(int((x[i, mid] - lo[1]) / size[1]), 0), dims[1] - 1)
        c2 = min(max(int((x[i, slow] - lo[2]) / size[2]), 0), dims[2] - 1)
        key[i] = (c2 * dims[1] + c1) * dims[0] + c0
    start = np.zeros(ncell + 1, np.int64)
    for i in range(n):
        start[key[i] + 1] += 1
    for c in range(ncell):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(n, np.int64)
    for i in range(n):  # stable: equal keys keep their previous order
        order[fill[key[i]]] = i
        fill[key[i]] += 1
    xs = np.empty((n, 3))  # sorted, axes by role (distances do not depend on the axes' order)
    ks = np.empty(n, np.int64)
    for i in prange(n):
        for k in range(3):
            xs[i, k] = x[order[i], axes[k]]
        ks[i] = key[order[i]]

    nbr, counts, buf = _lists(xs, ks, dims, start, r2max, reach, per, order, hint, buf)
    if period[slow] > 0.0:
        slabs = np.array([0, n], np.int64)
    else:
        slabs = _slabs(start, dims[0] * dims[1], dims[2], reach, max(n // slabs_wanted, 1))
    return order, counts, nbr, slabs, buf


def list_radius(h: float) -> float:
    return SUPPORT * h * (1.0 + SKIN)


def cell_size(x: np.ndarray, radius: float) -> float:
    """Half the list radius (a 5^3 stencil scans 42 % fewer candidates than 3^3 cells of the
    full radius), widened when the bounding box would need far more cells than particles
    (scattered debris); any cell >= radius / REACH keeps the stencil exact."""
    # per column: numpy reduces (n, 3) along axis 0 in 2.4 ms, three columns in 0.15
    extent = np.array([np.ptp(x[:, d]) for d in range(3)]) if x.shape[0] else np.zeros(3)
    cell = radius / REACH
    while np.prod(np.floor(extent / cell) + 1) > 8 * x.shape[0] + 4096:
        cell *= 1.5
    return cell


def update(state: State, force: bool = False) -> bool:
    """Rebuild the lists (and sort the particles) when the skin is used up or ``force``."""
    sc = state.scratch
    radius = list_radius(state.h)
    if not force and "nbr" in sc:
        if max_moved2(state.x, state.x_ref, state.period) < (0.5 * SKIN * SUPPORT * state.h) ** 2:
            return False
    period = state.period
    if np.any(period > 0) and np.any((period > 0) & (period < (2 * REACH + 1) * radius / REACH)):
        raise ValueError(f"periodic box {period} too small: each period must be at least "
                         f"{(2 * REACH + 1) * radius / REACH:.4g} m (2.5 list radii)")
    # The old counts size the new lists' rooms (one scan, not two), and the new lists go into
    # the old ones' buffer where it is long enough; the per-step scratch (G, A, ...) is
    # freed first: it is in the old particle order, and the step refills it.
    hint = np.diff(sc["offsets"]) if "offsets" in sc else np.empty(0, np.int64)
    buf = sc.pop("nbr_buffer", np.empty(0, NBR_DTYPE))
    for name in [k for k, v in sc.items() if isinstance(v, np.ndarray)]:
        del sc[name]
    order, offsets, nbr, slabs, buf = sorted_lists(state.x, cell_size(state.x, radius),
                                                   radius * radius, REACH, state.origin,
                                                   period, SLABS, hint, buf)
    state.permute(order)
    state.x_ref = state.x.copy()
    sc["offsets"], sc["nbr"], sc["slabs"], sc["nbr_buffer"] = offsets, nbr, slabs, buf
    sc["rebuilds"] = sc.get("rebuilds", 0) + 1  # diagnostics (bench)
    return True


@njit(cache=True)
def max_moved2(x, x_ref, period):
    """Largest squared displacement since the last build (minimum image on periodic axes),
    without the (n, 3) temporaries of the numpy expression."""
    out = 0.0
    for i in range(x.shape[0]):
        d0 = wrap(x[i, 0] - x_ref[i, 0], period[0])
        d1 = wrap(x[i, 1] - x_ref[i, 1], period[1])
        d2 = wrap(x[i, 2] - x_ref[i, 2], period[2])
        out = max(out, d0 * d0 + d1 * d1 + d2 * d2)
    return out


@njit(cache=True, parallel=True)
def count_within(offsets, nbr, x, r2max, period):
    """Number of ordered pairs (i, j) closer than sqrt(r2max) in the half lists: each listed
    pair counts twice, as (i, j) and (j, i)."""
    total = 0
    for i in prange(x.shape[0]):
        for k in range(offsets[i], offsets[i + 1]):
            j = nbr[k]
            d0 = wrap(x[j, 0] - x[i, 0], period[0])
            d1 = wrap(x[j, 1] - x[i, 1], period[1])
            d2 = wrap(x[j, 2] - x[i, 2], period[2])
            if d0 * d0 + d1 * d1 + d2 * d2 < r2max:
                total += 2
    return total
