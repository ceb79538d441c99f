"""The causes the explanation names follow from its numbers."""

import dataclasses

from sph_impact.explain import Explanation, with_causes

OPEN = Explanation(healed=False, throat_radius_mm=0.8, smallest_throat_mm=0.3,
                   smallest_throat_at_us=40.0, rim_particles=200, rim_molten_fraction=0.0,
                   rim_mean_temperature_K=320.0, rim_von_mises_MPa=20.0, spring_back_mm=0.3,
                   inward_speed_m_s=12.0, plate_mass_lost_mg=3.0, plug_mass_mg=4.0, causes=())


def _causes(**changes) -> str:
    return "\n".join(with_causes(dataclasses.replace(OPEN, **changes), False).causes)


def test_a_rim_with_elastic_strain_left_and_moving_in_is_still_closing() -> None:
    text = _causes()
    assert "the rim still moves inwards at 12.0 m/s" in text
    assert "no elastic recovery" not in text and "theta_melt" not in text


def test_a_molten_stalled_rim_with_no_spring_back_is_named_for_each() -> None:
    text = _causes(spring_back_mm=0.004, rim_molten_fraction=0.6, inward_speed_m_s=0.2,
                   rim_von_mises_MPa=0.01)
    assert "gives back 0.0040 mm, 0.5 % of the throat radius" in text
    assert "60 % of the rim is at or above theta_melt" in text
    assert "closure has stalled: the rim moves inwards at 0.20 m/s" in text


def test_a_closed_hole_is_reported_closed() -> None:
    text = _causes(healed=True)
    assert text.startswith("closed: no open path") and "inwards" not in text
