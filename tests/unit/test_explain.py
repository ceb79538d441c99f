"""The causes the explanation names follow from its numbers."""

import dataclasses

from sph_impact.explain import Explanation, with_causes

OPEN = Explanation(healed=False, throat_radius_mm=0.8, smallest_throat_mm=0.3,
                   smallest_throat_at_us=40.0, rim_particles=200, rim_molten_fraction=0.0,
                   rim_mean_temperature_K=320.0, rim_max_temperature_K=400.0,
                   rim_von_mises_MPa=20.0, spring_back_mm=0.3,
                   inward_speed_m_s=12.0, plate_mass_lost_mg=3.0, plug_mass_mg=4.0, causes=())


def _causes(**changes) -> str:
    return "\n".join(with_causes(dataclasses.replace(OPEN, **changes), False).causes)


def test_a_rim_with_elastic_strain_left_and_moving_in_is_still_closing() -> None:
    text = _causes()
    assert "the rim still moves inwards at 12.0 m/s" in text
    assert "could give back 0.3000 mm, 37.5 % of the throat radius\n" in text + "\n"
    assert "cannot close it" not in text and "theta_melt" not in text


def test_a_molten_stalled_rim_with_no_spring_back_is_named_for_each() -> None:
    text = _causes(spring_back_mm=0.004, rim_molten_fraction=0.6, inward_speed_m_s=0.2,
                   rim_von_mises_MPa=0.01)
    assert "could give back 0.0040 mm, 0.5 % of the throat radius: elastic recovery " \
        "cannot close it" in text
    assert "60 % of the rim is at or above theta_melt" in text
    assert "closure has stalled: the rim moves inwards at 0.20 m/s" in text


def test_a_rim_moving_out_is_named_as_opening() -> None:
    assert "the rim moves outwards at 1.6 m/s: the hole is opening" in _causes(
        inward_speed_m_s=-1.6)


def test_a_closed_hole_is_reported_closed_from_its_closure_time() -> None:
    e = with_causes(dataclasses.replace(OPEN, healed=True), False, 33.6)
    assert e.causes[0] == "closed: no open path through the plate from 33.6 µs on to the end"
    assert not any("inwards" in c for c in e.causes)
