"""The axisymmetric Lagrangian FE reference for the Taylor bar (sph_impact/axisym_fe.py, run by
bench/taylor_axisym.py): the independent continuum answer the SPH bar's length is compared
with (docs/validation.md).

Closed forms first (the impact face in uniaxial strain), then the bookkeeping that makes its
numbers trustworthy (energy and axial momentum balances, mesh convergence).
"""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from material.elasticity import lame_parameters
from sph_impact import axisym_fe as axisym
from sph_impact.taylor_tests import COLUMNS, PUBLISHED_TAYLOR_TESTS, read_taylor_tests

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "bench" / "taylor_axisym.py"
DATA = PUBLISHED_TAYLOR_TESTS

# sph_impact/materials/ofhc_copper.toml; the bulk modulus is the Hugoniot's rho c0^2 (the
# pressure comes from the Mie–Grüneisen EOS), not E / (3 (1 - 2 nu))
RHO, E, NU, C0 = 8920.0, 124e9, 0.34, 3940.0


def test_impact_face_is_in_uniaxial_strain_before_the_edge_release_arrives() -> None:
    """At 1 m/s (elastic: von Mises 20 MPa against A = 90 MPa) and 0.4 us (the release from
    the rim, at c_p, reaches the axis after 0.80 us), the element on the axis at the wall
    carries sigma_zz = -rho c_p v and sigma_rr = (K - 2 mu / 3) / (K + 4 mu / 3) sigma_zz
    (1-D strain), K = rho c0^2."""
    v0 = 1.0
    # measured +0.18 % and +0.04 %
    r = axisym.solve(v0, 24, end_us=0.4, friction=0.0, keep_fields=True)
    f = r["fields"]
    assert r["max_plastic_strain"] == 0.0
    _, mu = lame_parameters(E, NU)
    K = RHO * C0 ** 2
    c_p = np.sqrt((K + 4.0 * mu / 3.0) / RHO)
    s = f["s"][0].mean(axis=0)  # element 0: on the axis, on the wall; mean of its 4 points
    sigma_zz = s[1, 1] - f["pressure"][0]
    sigma_rr = s[0, 0] - f["pressure"][0]
    assert sigma_zz == pytest.approx(-RHO * c_p * v0, rel=0.005)
    assert sigma_rr / sigma_zz == pytest.approx((K - 2.0 * mu / 3.0) / (K + 4.0 * mu / 3.0),
                                                rel=0.001)


def test_bad_cells_option_is_one_line_and_exit_2() -> None:
    out = subprocess.run([sys.executable, str(SCRIPT), "--cells", "8,x"], capture_output=True,
                         text=True)
    assert out.returncode == 2
    assert out.stderr.strip() == ("--cells: expected positive integers separated by commas, "
                                  "got '8,x'")


def test_command_prints_json_and_writes_the_section_png(tmp_path) -> None:
    png = tmp_path / "bar.png"
    out = subprocess.run([sys.executable, str(SCRIPT), "--cells", "4", "--end-us", "5",
                          "--png", str(png), "--json"], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    (run,) = json.loads(out.stdout)["runs"]
    assert run["cells_radial"] == 4 and run["end_us"] == pytest.approx(5.0)
    assert 0.0 < 25.4 - run["final_length_mm"] < 5e-6 * 130.0 * 1e3  # at most v t shorter
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_taylor_dataset_rows_are_checked_with_file_and_line(tmp_path) -> None:
    tests = read_taylor_tests(DATA)
    assert len(tests) == 47 and len({t["source"] for t in tests}) == 5
    bad = tmp_path / "bad.csv"
    bad.write_text("# a comment\n" + ",".join(COLUMNS) + "\nx,295,7.62,25.4,fast,19.5\n")
    out = subprocess.run([sys.executable, str(ROOT / "bench" / "taylor_datasets.py"), "--data",
                          str(bad)], capture_output=True, text=True)
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert out.stderr.strip() == f"{bad}:3: expected numbers in {', '.join(COLUMNS[1:])}"
