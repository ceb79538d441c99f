"""Case files. A case file is the whole configuration of a run; errors are one
line naming the file and the key."""

from copy import copy
from pathlib import Path

import numpy as np
import pytest

from sph_impact import load_case, paper_test_case, taylor_case
from sph_impact.analysis import result
from sph_impact.bodies import MIN_PARTICLES_ACROSS, build_state, check_resolution

ROOT = Path(__file__).resolve().parents[2]

GOOD = """
name = "mini"
spacing_mm = 0.5
end_time_us = 2.0
friction = 0.3
[numerics]
kernel = "wendland_c2"
cfl = 0.25
[[body]]
name = "plate"
kind = "box"
material = "table7"
size_mm = [6, 6, 2]
center_mm = [0, 0, -1]
encastre = "edges"
[[body]]
name = "projectile"
kind = "rigid_sphere"
material = "al2024_t351"
diameter_mm = 1.5
center_mm = [0, 0, 0.8]
velocity_km_s = [0, 0, -1.93]
"""


def test_case_file_builds_the_bodies_it_describes(tmp_path) -> None:
    path = tmp_path / "mini.toml"
    path.write_text(GOOD)
    case = load_case(path)
    assert case.numerics.kernel == "wendland_c2" and case.numerics.cfl == 0.25
    st = build_state(case)
    assert st.n == 12 * 12 * 4  # 6 x 6 x 2 mm at 0.5 mm
    assert st.hold.all(axis=1).sum() == st.n - 6 * 6 * 4  # a clamp of 3 layers (2h = 2.6 dx)
    assert st.sphere.mass == pytest.approx(2785 * 3.14159265 / 6 * 1.5e-3**3, rel=1e-6)
    assert st.sphere.velocity[2] == -1930.0 and list(st.sphere.axis) == [0, 0, -1]


@pytest.mark.parametrize("edit, key", [
    (("spacing_mm = 0.5", "spacing_mm = -1"), "spacing_mm"),
    (('kernel = "wendland_c2"', 'kernel = "gauss"'), "numerics.kernel"),
    (('kind = "box"', 'kind = "cone"'), "body[0].kind"),
    (("size_mm = [6, 6, 2]", "size_mm = [6, 6]"), "body[0].size_mm"),
    (('material = "table7"', 'material = "unobtainium"'), "body[0].material"),
    (("diameter_mm = 1.5\n", ""), "body[1].diameter_mm"),
    (("end_time_us = 2.0", "end_time_us = 2.0\nspeed = 3"), "speed"),
    (('encastre = "edges"', 'encastre = "all"'), "body[0].encastre"),
    (("friction = 0.3", "friction = -0.3"), "friction"),
    (("friction = 0.3", "friction = nan"), "friction"),
])
def test_case_file_error_names_file_and_key(tmp_path, edit, key) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(GOOD.replace(*edit, 1))
    with pytest.raises(ValueError) as info:
        load_case(path)
    message = str(info.value)
    assert message.startswith(f"{path}: {key}:") and "\n" not in message


def test_paper_test_case_is_the_papers_model() -> None:
    case = paper_test_case(1.93, 2.0, 1.5)
    plate, proj = case.bodies
    assert proj.kind == "rigid_sphere" and proj.constrained and case.friction == 0.3
    assert plate.encastre == "edges" and plate.material.name == "table7"
    assert plate.size_m[2] == pytest.approx(2e-3) and plate.temperature_K == 296.0
    assert case.spacing_m == pytest.approx(0.1875e-3)  # eight across the sphere
    assert case.with_overrides(spacing_mm=0.4, end_us=3).spacing_m == pytest.approx(0.4e-3)



def test_the_paper_tests_shot_line_moves_with_its_offset() -> None:
    centred = paper_test_case(1.93, 2.0, 1.5, spacing_mm=0.4)
    moved = paper_test_case(1.93, 2.0, 1.5, spacing_mm=0.4, offset_mm=(0.13, 0.05))
    sphere, sphere0 = moved.bodies[1], centred.bodies[1]
    assert sphere.center_m[:2] == pytest.approx((0.13e-3, 0.05e-3), abs=1e-15)
    assert sphere.center_m[2] == sphere0.center_m[2] and moved.bodies[0] == centred.bodies[0]
    with pytest.raises(ValueError, match=r"offset_mm: expected within one spacing \(0.4 mm\)"):
        paper_test_case(1.93, 2.0, 1.5, spacing_mm=0.4, offset_mm=(0.5, 0.0))

def test_bench_and_taylor_cases_load() -> None:
    case = load_case(ROOT / "bench" / "cases" / "pysph_impact3d.toml")
    names = [b.material.name for b in case.bodies]
    assert names == ["pysph_aluminium", "pysph_steel"]
    st = build_state(case)
    assert 30_000 < st.n < 45_000  # PySPH's example has 36,962 particles
    tc = taylor_case(190.0)
    assert tc.walls and tc.analysis == "taylor"


def test_taylor_measures_do_not_change_when_the_bar_lifts_off_the_wall() -> None:
    # On the rebound the bar leaves the wall: its length is its own extent, not its top's
    # height above the wall, and the foot is its bottom layer wherever that is; the bar as
    # built measures L0 and D0.
    case = taylor_case(130.0, 7.62 / 4)
    initial = build_state(case)
    lifted = copy(initial)
    lifted.x = initial.x + np.array([0.0, 0.0, 0.3e-3])
    at_wall = result(case, initial, initial, {"e0": 1.0}, (0.0, 0.0))
    off_wall = result(case, lifted, initial, {"e0": 1.0}, (0.0, 0.0))
    assert at_wall["final_length_mm"] == pytest.approx(25.4, rel=1e-12)
    assert off_wall["final_length_mm"] == pytest.approx(25.4, rel=1e-12)
    assert off_wall["foot_diameter_mm"] == pytest.approx(at_wall["foot_diameter_mm"], rel=1e-12)
    # the foot follows the bottom layer's outermost particle: pushed out by 0.2 mm, the foot
    # grows by 0.4 mm; the same push one layer up leaves it as it was
    height = initial.x[:, 2] - initial.x[:, 2].min()
    radius = np.hypot(initial.x[:, 0], initial.x[:, 1])
    for layer, grows_mm in ((0.0, 0.4), (initial.dx, 0.0)):
        pushed = copy(initial)
        rim = np.flatnonzero(np.isclose(height, layer))
        k = rim[np.argmax(radius[rim])]
        pushed.x = initial.x.copy()
        pushed.x[k, :2] *= 1.0 + 0.2e-3 / radius[k]
        foot = result(case, pushed, initial, {"e0": 1.0}, (0.0, 0.0))["foot_diameter_mm"]
        assert foot == pytest.approx(at_wall["foot_diameter_mm"] + grows_mm, rel=1e-9)



@pytest.mark.parametrize("case, message", [
    (lambda: taylor_case(130.0, 60.0), "across the 7.62 mm diameter of body 'bar'"),  # 0 layers
    (lambda: taylor_case(130.0, 6.0), "across the 7.62 mm diameter of body 'bar'"),  # 1.2 across
    (lambda: paper_test_case(1.93, 2.0, 1.5, spacing_mm=1.4), "across the 2 mm z size"),
    # 6 layers across the 12 mm plate, 3 of them clamped at either face: nothing left free
    (lambda: paper_test_case(1.64, 5.0, 1.5, spacing_mm=2.0), "encastre edges of body 'plate'"),
])
def test_degenerate_resolution_is_refused_before_anything_runs(case, message) -> None:
    with pytest.raises(ValueError, match="spacing_mm: ") as info:
        build_state(case())
    assert message in str(info.value) and "\n" not in str(info.value)


def test_resolution_at_the_floor_builds() -> None:
    assert MIN_PARTICLES_ACROSS == 2
    bar = build_state(taylor_case(130.0, 5.0))  # 5 layers of 5.08 mm, 1.5 -> 2 across
    assert bar.n == 4 * 5
    thin = build_state(paper_test_case(1.93, 2.0, 1.5, spacing_mm=1.0))  # 2 through the plate
    assert thin.n == 12 * 12 * 2
    narrow = paper_test_case(1.64, 5.0, 1.5, spacing_mm=1.7)  # 7 layers: the middle one free
    check_resolution(narrow)
    assert (~build_state(narrow).hold.all(axis=1)).sum() == 1 * 1 * 3


def test_a_taylor_bar_of_another_test_is_built_to_its_own_size() -> None:
    # Wilkins & Guinan 1973's bar (sph_impact/data/taylor_ofhc_copper.csv): 23.47 mm long at
    # 294 K; D / 16 rounded to whole layers along it, the end time 80 us (not longer than
    # §C's 25.4 mm bar)
    case = taylor_case(153.0, diameter_mm=7.62, length_mm=23.47, temperature_K=294.0)
    bar = case.bodies[0]
    assert bar.length_m == pytest.approx(23.47e-3) and bar.temperature_K == 294.0
    assert case.spacing_m == pytest.approx(23.47e-3 / 49)  # round(23.47 / 0.47625) layers
    assert case.end_time_s == pytest.approx(80e-6)
    assert taylor_case(130.0, length_mm=76.2).end_time_s == pytest.approx(240e-6)
    state = build_state(taylor_case(153.0, 7.62 / 4, length_mm=23.47))
    measured = result(taylor_case(153.0, 7.62 / 4, length_mm=23.47), state, state,
                      {"e0": 1.0}, (0.0, 0.0))
    assert measured["final_length_mm"] == pytest.approx(23.47, rel=1e-12)
