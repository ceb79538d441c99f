"""sph_impact: 3-D updated-Lagrangian SPH for the impact tests (docs/sph.md).

Public API (what calibration/cli.py calls):

- :func:`load_case` (TOML case file -> :class:`ImpactCase`),
- :func:`paper_test_case` and :func:`taylor_case` (cases from plain numbers),
- :func:`run_case` (runs, writes DIR/result.json, history.csv, VTU and PNG frames,
  returns the result dict; :class:`SimulationFaultError` when a fault stops the run).
"""

import material  # noqa: F401 (first: names the Numba kernel cache)
from sph_impact.case import ImpactCase, load_case, paper_test_case, taylor_case
from sph_impact.run import SimulationFaultError, run_case

__all__ = ["ImpactCase", "SimulationFaultError", "load_case", "paper_test_case", "run_case",
           "taylor_case"]
