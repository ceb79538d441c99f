"""The Table 6 comparison of a sweep, on constructed results."""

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
