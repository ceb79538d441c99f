"""A non-editable install carries the data its commands read: the wheel holds the impact
test table, the paper's SPH results, the published Taylor tests, the bundled reference
dataset, the settings of ionoheal paper, the presets, materials and meshes, and nothing of
the repository's tests, benchmarks or docs."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SHIPPED = ("sph_impact/data/impact_tests.csv", "ionoheal/data/reference/manifest.csv",
           "ionoheal/data/reference/curves/T23C_10mmpmin.csv", "material/presets/table7.toml",
           "sph_impact/materials/al2024_t351.toml", "meshes/dogbone_half_coarse_t2.0.msh",
           "sph_impact/data/paper_sph_results.csv", "sph_impact/data/taylor_ofhc_copper.csv",
           "ionoheal/data/paper/quick.toml", "ionoheal/data/paper/full.toml")


def test_the_wheel_carries_the_data_the_commands_read(tmp_path) -> None:
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "-w",
                    str(tmp_path), str(REPO)], check=True, capture_output=True)
    (wheel,) = tmp_path.glob("ionoheal-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    missing = [f for f in SHIPPED if f not in names]
    assert not missing, missing
    manifest = (REPO / "ionoheal/data/reference/manifest.csv").read_text().splitlines()
    curves = [line.split(",")[1] for line in manifest
              if line and not line.startswith(("#", "curve_id"))]
    assert all(f"ionoheal/data/reference/{c}" in names for c in curves)
    assert not [n for n in names if n.split("/")[0] in ("tests", "bench", "docs", "data")]
