"""The extended model's tensile benchmark, its light part: bench/network_tensile.py's
point_added (what --point-only prints) says what each network set adds to Table 7's
material-point stress at the bundled data's conditions, and a bad set name is one line, not
a traceback."""

import importlib.util
import subprocess
import sys
from pathlib import Path

from calibration.data.tensile import read_tensile_dataset
from ionoheal.paper import REFERENCE_DATA
from material.params import load

ROOT = Path(__file__).resolve().parents[2]
BENCH = ROOT / "bench" / "network_tensile.py"


def _bench_module():
    """The script as a module, run in this process so that its kernels' compilation is
    the conftest's to leave out of the test's time."""
    spec = importlib.util.spec_from_file_location("network_tensile_bench", BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_melt_network_adds_nothing_where_the_network_everywhere_adds_stress() -> None:
    networks = {name: load(name) for name in ("table7_network", "table7_melt_network")}
    rows = _bench_module().point_added(read_tensile_dataset(REFERENCE_DATA), networks)
    by_set: dict[str, list[dict]] = {}
    for r in rows:
        by_set.setdefault(r["set"], []).append(r)
    assert set(by_set) == {"table7_network", "table7_melt_network"}
    assert len(by_set["table7_melt_network"]) == len(by_set["table7_network"]) > 20
    # up to its window's onset at 60 °C, the data's top, the melt network is exactly absent
    assert all(r["added_MPa"] == 0.0 for r in by_set["table7_melt_network"])
    # the network at every temperature adds more than 2 % at strain 1 but at the three
    # slowest conditions (23 °C at 0.0045 1/s, 40 and 60 °C at 0.0076 1/s), where it has
    # relaxed; up to 35 % at 60 °C (healing.md)
    at_one = [r for r in by_set["table7_network"] if r["strain"] == 1.0]
    assert max(r["added_pct"] for r in at_one) > 20.0
    assert sum(r["added_pct"] > 2.0 for r in at_one) >= len(at_one) - 3


def test_a_bad_set_name_is_one_line() -> None:
    out = subprocess.run([sys.executable, str(BENCH), "--point-only", "--sets", "table7,nope"],
                         capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 2
    last = out.stderr.strip().splitlines()[-1]
    assert "--sets" in last and "nope" in last and "Traceback" not in out.stderr
