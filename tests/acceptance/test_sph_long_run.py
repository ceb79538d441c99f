"""The long run's cheapening measured both ways: test 1 over the same window with the departed
debris and projectile taken out and with them kept; the plate's result is the same within
the time-stepping error (the removal lets the step grow: halving the step moves the throat
by up to 0.2 mm in this window)."""

import dataclasses

import numpy as np
import pytest

from sph_impact import closure
from sph_impact.case import paper_test_case
from sph_impact.run import CLOSURE, load_checkpoint, run_case

SPACING_MM = 0.5
END_US = 40.0
BASE = paper_test_case(1.93, 2.0, 1.5, spacing_mm=SPACING_MM, end_us=END_US, name="test1")


def _run(tmp_path, departure_every_us: float):
    nc = dataclasses.replace(BASE.numerics, departure_every_us=departure_every_us,
                             settle_window_us=0.0)  # the whole window, both ways
    out = tmp_path / f"departure_{departure_every_us:g}"
    result = run_case(dataclasses.replace(BASE, numerics=nc), out, progress=False)
    state, meta = load_checkpoint(out / "checkpoint.npz")
    return result, state, np.array(meta["closure"])


def _held_plate(state):
    sel = np.flatnonzero(state.body == 0)
    held = closure.held_by_plate(state.x[sel], state.dx, state.hold[sel].any(axis=1))
    keep = sel[held]
    return keep[np.argsort(state.pid[keep])]


@pytest.fixture(scope="module")
def both_ways(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("long_run")
    return _run(tmp, 0.0), _run(tmp, 1.0)


def test_taking_out_the_departed_keeps_the_plates_result(both_ways) -> None:
    (r_kept, s_kept, c_kept), (r_out, s_out, c_out) = both_ways
    assert r_kept["removed_particles"] == 0 and r_out["removed_particles"] > 0
    assert not s_out.sphere.active and s_kept.sphere.active
    # the point of it: fewer steps for the same window (measured 501 against 1114)
    assert r_out["steps"] < 0.6 * r_kept["steps"]
    # both energy balances close with the removed energy booked (measured -1.07, -0.98 %)
    for r in (r_kept, r_out):
        assert abs(r["energy"]["balance_error_percent"]) < 1.5
    # the held plate: the same particles, the same motion and energy
    a, b = _held_plate(s_kept), _held_plate(s_out)
    assert np.array_equal(s_kept.pid[a], s_out.pid[b])
    moved = np.linalg.norm(s_kept.x[a] - s_out.x[b], axis=1)
    assert np.median(moved) < 0.02 * s_kept.dx  # measured 0.005 dx
    assert moved.max() < 0.5 * s_kept.dx  # the hole's rim, where the step tells most

    def energy(state, idx):
        v = state.v[idx]
        return float(np.sum(state.m[idx] * (0.5 * np.sum(v * v, axis=1) + state.e[idx])))

    assert energy(s_out, b) == pytest.approx(energy(s_kept, a), rel=0.01)  # measured 0.33 %
    # the closure history: the throat within a quarter spacing (measured 0.064 mm; halving
    # the step moves it by up to 0.2 mm), the verdict and the mass lost the same
    t = CLOSURE.index("time_us")
    throat = CLOSURE.index("throat_radius_mm")
    interp = np.interp(c_kept[:, t], c_out[:, t], c_out[:, throat])
    assert np.max(np.abs(interp - c_kept[:, throat])) < 0.25 * SPACING_MM
    assert r_out["healed"] == r_kept["healed"]
    assert r_out["plate_mass_lost_mg"] == pytest.approx(r_kept["plate_mass_lost_mg"])
