"""The closure measure on constructed plates: a cubic lattice as the solver builds it, with
holes cut into it by hand."""

import math

import numpy as np
import pytest
from scipy import ndimage
from scipy.spatial import cKDTree

from sph_impact import closure
from sph_impact.bodies import lattice

DX = 0.25e-3
LAYERS = 8  # a 2 mm plate at 0.25 mm
REACH = 3.0e-3
AXIS = (0.0, 0.0)


def _plate(layers: int = LAYERS) -> np.ndarray:
    return lattice((30, 30, layers), DX, np.zeros(3))  # 7.5 mm square, centred on the axis


def _radius(x: np.ndarray) -> np.ndarray:
    return np.hypot(x[:, 0], x[:, 1])


def _brute_force_open_radius(x: np.ndarray, z: float) -> float:
    """The equivalent radius of the free region around the axis in the slice at height z,
    by distances to every particle on a fine grid: the definition, by another algorithm."""
    step = 0.05 * DX
    g = np.arange(-REACH, REACH, step) + 0.5 * step
    gx, gy = np.meshgrid(g, g, indexing="ij")
    pts = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, z)])
    far = cKDTree(x).query(pts)[0] > closure.SEAL * DX
    labels, _ = ndimage.label(far.reshape(gx.shape))
    centre = labels[g.size // 2, g.size // 2]
    assert centre > 0
    return math.sqrt(np.sum(labels == centre) * step * step / math.pi)


def test_an_intact_plate_is_closed() -> None:
    c = closure.measure(_plate(), AXIS, DX, REACH)
    assert c.healed and not c.open_path
    assert c.throat_radius_m == 0.0 and c.line_of_sight_area_m2 == 0.0
    assert c.debris_particles == 0


def test_a_stretched_intact_plate_is_closed() -> None:
    # 30 % in-plane stretch: the face diagonal grows from 0.71 to 0.92 dx, under SEAL
    x = _plate() * np.array([1.3, 1.3, 1.0])
    assert closure.measure(x, AXIS, DX, REACH).healed


def test_an_open_hole_is_open_with_its_throat() -> None:
    x = _plate()
    x = x[_radius(x) > 0.8e-3]
    c = closure.measure(x, AXIS, DX, REACH)
    assert c.open_path and not c.healed
    # a straight hole's throat is in the plane of a particle layer (between layers the free
    # region is wider: 0.707 against 0.666 mm here): the brute-force free radius there,
    # within half a cube of the leak test (measured 0.009 mm of the 0.031 allowed)
    expected = _brute_force_open_radius(x, 0.5 * DX)
    assert c.throat_radius_m == pytest.approx(expected, abs=0.5 * closure.GRID * DX)
    assert 0.4e-3 < c.throat_radius_m < 0.8e-3  # the particle-free core less SEAL
    assert c.line_of_sight_area_m2 > math.pi * c.throat_radius_m**2  # cover 0.75 < SEAL


def test_a_hole_closed_only_at_mid_depth_is_closed() -> None:
    x = _plate()
    z = x[:, 2]
    middle = np.abs(z) < DX  # the two middle layers
    x = x[(_radius(x) > 0.8e-3) | middle]
    c = closure.measure(x, AXIS, DX, REACH)
    assert c.healed and c.throat_radius_m == 0.0


def test_a_slanted_channel_with_no_line_of_sight_is_open() -> None:
    x = _plate()
    top, bottom = x[:, 2].max(), x[:, 2].min()
    # a channel whose horizontal section is a disc of radius 0.55 mm, its centre moving from
    # x = -1.2 mm at the top layer to +1.2 mm at the bottom one (a 50 degree slant): the
    # ends are offset by more than the channel's width, so no line along z passes through
    s = (top - x[:, 2]) / (top - bottom)
    offset = np.column_stack([x[:, 0] - (-1.2e-3 + 2.4e-3 * s), x[:, 1]])
    x = x[np.hypot(offset[:, 0], offset[:, 1]) > 0.55e-3]
    c = closure.measure(x, AXIS, DX, REACH)
    assert c.line_of_sight_area_m2 == 0.0  # a light along the shot line sees no hole
    assert c.open_path and c.throat_radius_m > 0.0


def test_loose_particles_in_an_open_hole_do_not_close_it() -> None:
    x = _plate()
    x = x[_radius(x) > 0.8e-3]
    bare = closure.measure(x, AXIS, DX, REACH)
    # a 2 x 2 x 2 clump and three single particles in the hole, each farther than LINK from
    # the wall and from each other: debris, held by nothing
    clump = lattice((2, 2, 2), DX, np.zeros(3))
    singles = np.array([[0.35e-3, 0.0, 0.6e-3], [-0.35e-3, 0.1e-3, -0.6e-3],
                        [0.0, -0.4e-3, 0.2e-3]])
    c = closure.measure(np.vstack([x, clump, singles]), AXIS, DX, REACH)
    assert c.debris_particles == 11
    assert c.open_path and c.throat_radius_m == bare.throat_radius_m
    assert c.line_of_sight_area_m2 == bare.line_of_sight_area_m2


def test_a_hole_sealed_by_one_layer_at_the_exit_face_is_closed() -> None:
    x = _plate()
    exit_layer = x[:, 2] < x[:, 2].min() + 0.5 * DX
    assert closure.measure(x[(_radius(x) > 0.8e-3) | exit_layer], AXIS, DX, REACH).healed


def test_debris_is_what_no_piece_ties_to_the_column_side() -> None:
    x = _plate()
    ring = x[_radius(x) > 1.5e-3]
    plug = x[_radius(x) < 1.0e-3]  # a plug 0.5 mm clear of the wall all round: not held
    x = np.vstack([ring, plug])
    held = closure.held_by_plate(x, DX, closure.side_band(x, AXIS, DX, REACH))
    assert held[:len(ring)].all() and not held[len(ring):].any()
    # with clamps, the clamped pieces hold: the ring's outermost particles clamped
    clamped = np.zeros((len(x), 3), bool)
    clamped[:len(ring)] = np.abs(ring[:, :2]).max(axis=1, keepdims=True) > 3.5e-3
    anchored = closure.anchors(x, clamped, AXIS, REACH, DX)
    assert np.array_equal(closure.held_by_plate(x, DX, anchored), held)
    # a clamped plate's debris far out at its side is not held: it touches no clamp
    far = np.array([[3.7e-3, 0.0, 5e-3]])
    x = np.vstack([x, far])
    anchored = closure.anchors(x, np.vstack([clamped, [[False] * 3]]), AXIS, REACH, DX)
    assert not closure.held_by_plate(x, DX, anchored)[-1]


def test_a_column_with_no_plate_left_is_open_across_it() -> None:
    x = _plate()
    c = closure.measure(x[_radius(x) > 5.0e-3], AXIS, DX, REACH)
    assert c.open_path and c.plate_particles == 0
    assert math.pi * c.throat_radius_m**2 == pytest.approx((2 * REACH) ** 2)


def test_a_column_narrower_than_four_spacings_is_refused() -> None:
    with pytest.raises(ValueError, match="reach: expected more than 4 particle spacings"):
        closure.measure(_plate(), AXIS, DX, 3 * DX)


WINDOW = 20e-6
T = np.arange(0.0, 60.5e-6, 1e-6)  # a reading every microsecond


def test_the_stop_rule_waits_for_a_whole_window() -> None:
    shut = np.zeros(T.size, bool)
    assert closure.settled(T[:15], shut[:15], np.zeros(15), np.zeros(15), WINDOW, 0.02) is None


def test_a_hole_closed_over_the_whole_window_has_healed() -> None:
    open_path = T < 35e-6  # closed from 35 us, the window 40-60 us all closed
    throat = np.where(open_path, 0.5e-3, 0.0)
    assert closure.settled(T, open_path, throat, throat, WINDOW, 0.02) == "healed"
    assert closure.closure_time_s(T, open_path) == pytest.approx(35e-6)


def test_a_hole_that_reopens_inside_the_window_has_not_settled() -> None:
    open_path = (T < 30e-6) | ((T > 45e-6) & (T < 48e-6))  # the breathing hole
    throat = np.where(open_path, 0.3e-3, 0.0)
    assert closure.settled(T, open_path, throat, throat, WINDOW, 0.02) is None
    assert closure.closure_time_s(T, open_path) == pytest.approx(48e-6)


def test_an_open_hole_settles_when_its_measures_stop_changing() -> None:
    open_path = np.ones(T.size, bool)
    throat = 0.6e-3 + 0.2e-3 * np.exp(-T / 5e-6)  # 40-60 us: it moves by 1e-4 of itself
    area = np.pi * throat**2
    assert closure.settled(T, open_path, throat, area, WINDOW, 0.02) == "settled open"
    assert closure.settled(T[:25], open_path[:25], throat[:25], area[:25], WINDOW,
                           0.02) is None  # 4-24 us: it shrinks by 13 %
    assert closure.closure_time_s(T, open_path) is None
