"""The one-at-a-time design over the network's ranges and its verdict table, on the preset
and on constructed results (the runs themselves are bench/robustness.py's)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from material import layout
from material.fileio import InputError
from material.params import NETWORK_KEYS, load
from sph_impact import robustness
from sph_impact.paper_tests import PAPER_IMPACT_TESTS, read_impact_tests

MAT = load("table7_network")
TESTS = read_impact_tests(PAPER_IMPACT_TESTS)


def test_each_variant_moves_one_key_to_one_end_of_its_range(tmp_path) -> None:
    design = robustness.variants(MAT)
    assert design[0].name == robustness.BASE
    assert len(design) == 1 + 2 * len(MAT.network.ranges)
    base = dataclasses.asdict(MAT.network)
    paths = robustness.write_variants(MAT, tmp_path)
    assert set(paths) == {v.name for v in design}
    for v in design[1:]:
        moved = load(paths[v.name])  # the written file, read back as a run reads it
        attr, factor = NETWORK_KEYS[v.key]
        assert getattr(moved.network, attr) == pytest.approx(
            MAT.network.ranges[v.key][0 if v.end == "low" else 1] * factor, rel=1e-15)
        changed = {k for k, x in dataclasses.asdict(moved.network).items()
                   if k not in ("sources", "ranges") and x != base[k]}
        assert changed == {attr}
        assert moved.johnson_cook == MAT.johnson_cook
        outside = np.r_[:layout.NET_G_REF, layout.NET_DECOMP_END + 1:len(MAT.packed())]
        assert np.array_equal(moved.packed()[outside], MAT.packed()[outside])
    assert load(paths[robustness.BASE]).network == MAT.network


def _results(healed: dict[str, set[int]]) -> dict[str, dict[int, dict]]:
    """Constructed results: for each variant, the tests that heal (closure at 10 x test)."""
    return {name: {t.test: {"healed": t.test in tests, "perforated": True,
                            "closure_time_us": 10.0 * t.test if t.test in tests else None}
                   for t in TESTS} for name, tests in healed.items()}


def test_the_table_says_which_keys_turn_each_verdict(tmp_path) -> None:
    names = [v.name for v in robustness.variants(MAT)]
    base = {1, 2, 3, 5, 6}  # Table 6's outcome
    healed = {n: set(base) for n in names}
    healed["G_ref_MPa@low"] = base | {4}  # test 4 heals when the modulus is low
    healed["activation_energy_kJ_per_mol@high"] = base - {1}
    results = _results(healed)
    results["relaxation_time_ref_s@low"][2]["perforated"] = False  # stuck: matches nothing
    rows = {r["test"]: r for r in robustness.verdict_rows(MAT, TESTS, results)}
    assert all(r["base_matches"] for r in rows.values())
    assert rows[4]["turned_by"] == ["G_ref_MPa@low"]
    assert rows[1]["turned_by"] == ["activation_energy_kJ_per_mol@high"]
    assert rows[4]["ends"]["G_ref_MPa"] == {"low": "healed", "high": "open"}
    assert rows[2]["turned_by"] == ["relaxation_time_ref_s@low"]  # stuck: no hole to heal
    assert rows[2]["ends"]["relaxation_time_ref_s"]["low"] == "not perforated"
    assert [t for t, r in rows.items() if r["holds_over_all_ranges"]] == [3, 5, 6]
    text = robustness.robustness_markdown(MAT, TESTS, results, "constructed")
    assert "| G_ref_MPa@low | 0.3 | healed (10 µs) |" in text
    assert "| base | set | " in text and "| 6 of 6 |" in text and "| 5 of 6 |" in text
    assert "| 4 | open | open | yes | no | G_ref_MPa@low |" in text
    stuck = next(line for line in text.splitlines()
                 if line.startswith("| relaxation_time_ref_s@low |"))
    assert stuck.endswith("| 5 of 6 |") and "| not perforated |" in stuck
    figure = tmp_path / "grid.png"
    robustness.robustness_png(figure, MAT, TESTS, results, "constructed")
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_set_without_a_network_or_ranges_is_refused() -> None:
    with pytest.raises(InputError, match="expected a set with a network"):
        robustness.variants(load("table7"))
    bare = dataclasses.replace(MAT, network=dataclasses.replace(MAT.network, ranges={}))
    with pytest.raises(InputError, match=r"expected a \[network.ranges\] table"):
        robustness.variants(bare)
