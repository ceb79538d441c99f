"""The Table 6 comparison of a sweep, on constructed results; the ensemble's shot lines."""

import pytest

from sph_impact import sweep
from sph_impact.paper_tests import PAPER_IMPACT_TESTS, read_impact_tests

TESTS = read_impact_tests(PAPER_IMPACT_TESTS)


def _result(healed: bool, perforated: bool = True) -> dict:
    return {"healed": healed, "perforated": perforated, "closure_time_us": 20.0 if healed
            else None, "stop": "healed" if healed else "end time", "end_time_us": 60.0,
            sweep.MELT_ZONE_KEY: 2.0, "v_out_km_s": 0.5 if perforated else 0.0}


def test_a_run_that_does_not_perforate_matches_neither_outcome() -> None:
    healed_test, open_test = TESTS[0], TESTS[3]  # tests 1 (healed) and 4 (open)
    assert healed_test.healed and not open_test.healed
    assert sweep.matches_table6(healed_test, _result(True))
    assert sweep.matches_table6(open_test, _result(False))
    assert not sweep.matches_table6(healed_test, _result(False))
    assert not sweep.matches_table6(healed_test, _result(True, perforated=False))
    assert not sweep.matches_table6(open_test, _result(False, perforated=False))


def test_table6_counts_matches_and_names_a_run_that_stuck() -> None:
    results = {t.test: _result(t.healed) for t in TESTS}
    results[2] = _result(True, perforated=False)  # healed in Table 6; the sphere stuck
    md = sweep.table6_markdown(TESTS, results, "constructed")
    assert "Healing outcomes matched: **5 of 6**" in md
    row = next(line for line in md.splitlines() if line.startswith("| 2 |"))
    assert "| not perforated |" in row


def test_the_ensembles_shot_lines_cover_half_a_spacing_and_reproduce() -> None:
    assert sweep.impact_offset_mm(1, 0, 0.4) == (0.0, 0.0)  # member 0: the centred run
    offsets = [sweep.impact_offset_mm(t, k, 0.4) for t in (1, 4) for k in range(1, 21)]
    assert all(0.0 <= o <= 0.2 for xy in offsets for o in xy)
    assert len(set(offsets)) == len(offsets)  # every member its own
    assert sweep.impact_offset_mm(4, 3, 0.4) == offsets[20 + 2]  # drawn again, the same
    # each spans its half spacing (40 draws: the extremes come within a tenth of the ends)
    xs = [xy[0] for xy in offsets]
    assert min(xs) < 0.02 and max(xs) > 0.18
    for bad in (-1, 1.5, True):
        with pytest.raises(ValueError, match="member: expected an integer >= 0"):
            sweep.impact_offset_mm(1, bad, 0.4)


def test_the_ensemble_verdict_is_the_majority_and_a_tie_is_undecided() -> None:
    healed, opened, stuck = _result(True), _result(False), _result(True, perforated=False)
    assert sweep.ensemble_verdict([healed, opened, healed]) == "healed"
    assert sweep.ensemble_verdict([stuck, stuck, opened]) == "not perforated"
    assert sweep.ensemble_verdict([healed, opened]) == "undecided"
    assert sweep.ensemble_verdict([opened]) == "open"


def test_table6_counts_the_ensembles_verdicts() -> None:
    results = {t.test: _result(t.healed) for t in TESTS}  # the centred runs all match
    ensemble = {t.test: [results[t.test], _result(not t.healed), _result(not t.healed)]
                for t in TESTS}  # and two members of three say the other
    ensemble[5] = [results[5], results[5], _result(False)]
    md = sweep.table6_markdown(TESTS, results, "constructed", ensemble)
    assert "Healing outcomes matched: **6 of 6**" in md
    assert "(the shot line moved against the particle lattice, 3 runs a test): **1 of 6**" in md
    row = next(line for line in md.splitlines() if line.startswith("| 5 |"))
    assert row.endswith(" 2 / 1 / 0 → healed |")
    row = next(line for line in md.splitlines() if line.startswith("| 4 |"))
    assert row.endswith(" 2 / 1 / 0 → healed |")  # test 4: open centred, healed twice
    assert "ensemble of" not in sweep.table6_markdown(TESTS, results, "constructed")
