"""Conservation. The discrete equations conserve momentum pair by pair and
energy between momentum and energy equations exactly (semi-discretely); a run conserves them
to its time-discretisation error; contact exchanges momentum with the rigid sphere exactly."""



from sph_impact import paper_test_case, run_case


def test_test1_perforation_conserves_energy_at_coarse_resolution(tmp_path) -> None:
    """Paper test 1 (1.93 km/s, 2 mm, Table 7, rigid sphere) at 0.25 mm: energy within 1 %.
    A 6 mm plate: v_out is the same as on 12 or 16 mm to 1e-6 (docs/sph.md, Plate size)."""
    # to 6.44 us, 3 (t + d) / v + 1: the projectile clear of the plate (not the long run)
    case = paper_test_case(1.93, 2.0, 1.5, spacing_mm=0.25, plate_mm=6.0, end_us=6.44)
    result = run_case(case, tmp_path, progress=False)
    assert result["perforated"]
    en = result["energy"]
    lost = 0.5 * 4.92e-6 * (1930.0**2 - (1e3 * result["v_out_km_s"]) ** 2)
    assert lost > 0.05 * en["initial_total_J"]  # real exchange, not a fly-through
    assert abs(en["balance_error_percent"]) < 1.0  # the brief's 1 %; measured 0.10 %
    assert en["friction_heat_J"] > 0.0
