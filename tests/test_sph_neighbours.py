"""Tier 1 (SPH): the sorted cell-list neighbour search equals a brute-force (k-d tree) search,
also across periodic boundaries and with scattered particles; its half lists hold each pair
once, and a pair's partner lies in the particle's slab or the next (the race-free scatter)."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from sph_impact import neighbours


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
    order, offsets, nbr, slabs = neighbours.sorted_lists(x, cell, radius**2, neighbours.REACH,
                                                         np.zeros(3), np.zeros(3), 16)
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
    order, offsets, nbr, slabs = neighbours.sorted_lists(x, radius / neighbours.REACH,
                                                         radius**2, neighbours.REACH,
                                                         np.zeros(3), box, 16)
    xs = x[order]
    assert _check_slabs(offsets, nbr, slabs, len(x)) >= 4  # along z, the open axis
    # cKDTree wants every axis periodic: give z a period far larger than the cloud
    brute = _brute(xs, radius, boxsize=[0.6, 0.5, 1e6])
    assert _pairs(offsets, nbr) == brute
    # some pairs really do cross the boundary (the test would be blind otherwise)
    i, j = np.array(sorted(brute)).T
    assert np.any(np.abs(xs[i, 0] - xs[j, 0]) > 0.5 * box[0])
