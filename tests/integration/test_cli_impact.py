"""End to end: ionoheal impact and taylor write their results; bad options exit 2."""


import pytest

from tests.cli_runner import run_cli


@pytest.mark.parametrize(("args", "message"), [
    (["impact", "--test", "9", "--out", "o"], "--test 9: expected one of [1, 2, 3, 4, 5, 6]"),
    (["impact", "--out", "o"], "expected exactly one of --test N or --case FILE"),
    (["impact", "--case", "missing.toml", "--out", "o"], "missing.toml: file not found"),
    (["taylor", "--velocity-m-s", "-5", "--out", "o"], "velocity_m_s"),
    (["taylor", "--velocity-m-s", "130", "--wall-friction", "-0.1", "--out", "o"],
     "wall_friction: expected a number >= 0, got -0.1"),
    # a spacing coarser than the bar rounds to zero layers: it divided by zero here once
    (["taylor", "--velocity-m-s", "130", "--spacing-mm", "60", "--out", "o"],
     "spacing_mm: expected at most 3.81 (2 particles across the 7.62 mm diameter of body 'bar')"),
    (["taylor", "--velocity-m-s", "130", "--length-mm", "-1", "--out", "o"],
     "length_mm: expected a number > 0, got -1.0"),
    (["impact", "--test", "1", "--spacing-mm", "3", "--out", "o"],
     "spacing_mm: expected at most 1 (2 particles across the 2 mm z size of body 'plate')"),
])
def test_bad_impact_options_exit_2_with_one_line(tmp_path, args, message) -> None:
    out = run_cli(*args, check=False, cwd=tmp_path)  # a traceback would raise here
    assert out.returncode == 2, out.stderr
    assert message in out.stderr
