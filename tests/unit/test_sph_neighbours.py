"""The sorted cell-list neighbour search equals a brute-force (k-d tree) search,
also across periodic boundaries and with scattered particles; its half lists hold each pair
once, and a pair's partner lies in the particle's slab or the next (the race-free scatter)."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from sph_impact import neighbours

NO_HINT = np.empty(0, np.int64)  # no counts of an earlier build: the two-scan build
NO_BUFFER = np.empty(0, neighbours.NBR_DTYPE)  # no buffer to reuse: a new one

def _pairs(offsets, nbr):
    i = np.repeat(np.arange(len(offsets) - 1), np.diff(offsets))
    pairs = list(zip(i.tolist(), nbr.tolist(), strict=True))
    assert len(set(pairs)) == len(pairs)  # no pair twice
    return set(pairs)


def _brute(x, radius, boxsize=None):
    """Every pair once, as (i, j) with i < j."""
    tree = cKDTree(x, boxsize=boxsize)
    return set(map(tuple, tree.query_pairs(radius, output_type="ndarray").tolist()))


def _check_slabs(offsets, nbr, slabs, n):
    """The slabs tile [0, n) in order, and every listed partner of a particle of slab s lies
    in slab s or s + 1, so even (odd) slabs never write the same particle."""
    assert slabs[0] == 0 and slabs[-1] == n and np.all(np.diff(slabs) > 0)
    i = np.repeat(np.arange(n), np.diff(offsets))
    slab_of = np.searchsorted(slabs, np.arange(n), side="right") - 1
    step = slab_of[nbr] - slab_of[i]
    assert np.all((step == 0) | (step == 1))
    return len(slabs) - 1


@pytest.mark.parametrize("layout", ["random", "lattice", "scattered"])
def test_cell_list_equals_brute_force(layout: str) -> None:
    rng = np.random.default_rng(3)
    if layout == "random":
        x = rng.random((3000, 3)) * [1.0, 2.0, 0.5]
    elif layout == "lattice":
        g = np.arange(14) * 0.05
        x = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
        x += rng.normal(scale=1e-3, size=x.shape)  # break ties exactly at the radius
    else:  # a dense core and far debris: the grid must widen its cells
        x = np.concatenate([rng.random((2000, 3)) * 0.3, rng.random((50, 3)) * 400.0])
    radius = 0.11
    cell = neighbours.cell_size(x, radius)
    order, offsets, nbr, slabs, _ = neighbours.sorted_lists(
        x, cell, radius**2, neighbours.REACH, np.zeros(3), np.zeros(3), 16, NO_HINT, NO_BUFFER)
    assert sorted(order.tolist()) == list(range(len(x)))  # a permutation
    assert _pairs(offsets, nbr) == _brute(x[order], radius)
    nslab = _check_slabs(offsets, nbr, slabs, len(x))
    if layout != "scattered":  # (the debris widens the cells to a few layers)
        assert nslab >= 4  # the check above would be empty with one slab


def test_periodic_cell_list_equals_periodic_brute_force() -> None:
    rng = np.random.default_rng(4)
    box = np.array([0.6, 0.5, 0.0])
    x = rng.random((2500, 3)) * [0.6, 0.5, 1.0]
    radius = 0.1
    order, offsets, nbr, slabs, _ = neighbours.sorted_lists(
        x, radius / neighbours.REACH, radius**2, neighbours.REACH, np.zeros(3), box, 16,
        NO_HINT, NO_BUFFER)
    xs = x[order]
    assert _check_slabs(offsets, nbr, slabs, len(x)) >= 4  # along z, the open axis
    # cKDTree wants every axis periodic: give z a period far larger than the cloud
    brute = _brute(xs, radius, boxsize=[0.6, 0.5, 1e6])
    assert _pairs(offsets, nbr) == brute
    # some pairs really do cross the boundary (the test would be blind otherwise)
    i, j = np.array(sorted(brute)).T
    assert np.any(np.abs(xs[i, 0] - xs[j, 0]) > 0.5 * box[0])


def _room(hint):
    """Each particle's room in the one-scan build (neighbours._lists)."""
    return hint + (hint >> 4) + 2


@pytest.mark.parametrize("hint_kind", ["exact", "some_short", "all_short"])
def test_one_scan_build_from_a_hint_gives_the_same_lists(hint_kind: str) -> None:
    """The hint (last build's counts) changes how the lists are built, never what they are:
    rooms that fit, rooms some particles overflow (rescanned in place), and rooms too small
    for the lists to close up (the two-scan build instead); and a buffer long enough is
    reused, whatever it held."""
    rng = np.random.default_rng(5)
    x = rng.random((3000, 3)) * [1.0, 2.0, 0.5]
    radius = 0.11
    cell = neighbours.cell_size(x, radius)

    def build(hint, buf):
        return neighbours.sorted_lists(x, cell, radius**2, neighbours.REACH, np.zeros(3),
                                       np.zeros(3), 16, hint, buf)

    ref = build(NO_HINT, NO_BUFFER)
    order, offsets = ref[0], ref[1]
    assert len(ref[4]) == neighbours.capacity(offsets[-1], len(x))
    exact = np.empty(len(x), np.int64)
    exact[order] = np.diff(offsets)  # the hint is indexed like x, not like the sorted set
    hint = exact.copy()
    if hint_kind == "some_short":
        short = rng.random(len(x)) < 0.05
        hint[short] = np.maximum(hint[short] - 8, 0)
        assert np.any(exact > _room(hint))  # some particles do overflow their room
        assert np.all(np.cumsum(exact[order]) <= np.cumsum(_room(hint)[order]))  # closes up
    elif hint_kind == "all_short":
        hint[:] = 0
        assert np.any(np.cumsum(exact[order]) > np.cumsum(_room(hint)[order]))
    for buf in (NO_BUFFER, np.full(len(ref[4]), 7, neighbours.NBR_DTYPE)):
        got = build(hint, buf)
        for a, b in zip(got[:4], ref[:4], strict=True):
            assert a.dtype == b.dtype and np.array_equal(a, b)
        assert np.shares_memory(got[4], buf) == (len(buf) > 0)  # a long enough buffer is used


def test_a_rebuild_reuses_the_lists_buffer_and_gives_the_fresh_lists() -> None:
    """neighbours.update: the second build writes into the first one's buffer, from its
    counts, and yields exactly the lists a build from nothing gives."""
    from sph_impact import taylor_case
    from sph_impact.bodies import build_state

    state = build_state(taylor_case(130.0, 7.62 / 4))
    neighbours.update(state, force=True)
    buf = state.scratch["nbr_buffer"]
    state.x += np.random.default_rng(6).normal(scale=0.1 * state.dx, size=state.x.shape)
    radius = neighbours.list_radius(state.h)
    ref = neighbours.sorted_lists(state.x, neighbours.cell_size(state.x, radius), radius**2,
                                  neighbours.REACH, state.origin, state.period,
                                  neighbours.SLABS, NO_HINT, NO_BUFFER)
    pid = state.pid[ref[0]]
    neighbours.update(state, force=True)
    sc = state.scratch
    assert np.shares_memory(sc["nbr"], buf) and np.shares_memory(sc["nbr_buffer"], buf)
    assert np.array_equal(state.pid, pid)  # the same sort
    for got, want in zip((sc["offsets"], sc["nbr"], sc["slabs"]), ref[1:4], strict=True):
        assert np.array_equal(got, want)
