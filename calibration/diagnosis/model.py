"""The result of a diagnosis: fitted models, findings and the whole record (docs/diagnose.md).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from calibration.diagnosis.candidates import CANDIDATES
from calibration.diagnosis.point_fit import PointFit
from calibration.diagnosis.residuals import Structure
from calibration.noise import NoiseModel

ALPHA = 1e-3  # family-wise false-finding rate of each test


@dataclass
class Evaluated:
    """A model fitted to all curves, with its held-out predictions."""

    fit: PointFit
    rmse_MPa: float  # noqa: N815
    per_curve_rmse_MPa: list[float]  # noqa: N815
    heldout_rmse_MPa: float | None = None  # noqa: N815
    heldout_MPa: list[np.ndarray] = field(default_factory=list)  # noqa: N815
    model_MPa: list[np.ndarray] = field(default_factory=list)  # noqa: N815
    eps_p: list[np.ndarray] = field(default_factory=list)
    structure: dict[str, Structure] = field(default_factory=dict)


@dataclass(frozen=True)
class Finding:
    effect: str
    covariate: str
    evaluated: Evaluated | None  # JC + this extension alone (None when unexplained)
    gain: float
    marginal_gain: float
    p_value: float
    structure: Structure | None = None


@dataclass
class Diagnosis:
    dataset: str
    curves: tuple
    baseline: Evaluated
    extended: Evaluated
    findings: list[Finding]
    folds: list[list[int]]
    log: list[dict]
    candidates: list[str] = field(default_factory=lambda: sorted(CANDIDATES))
    measure: str = "true"
    fe: dict | None = None  # the FE baseline's fit and check (engineering curves)
    noise: list[NoiseModel] = field(default_factory=list)  # per curve
    sigma: list[np.ndarray] = field(default_factory=list)  # noise sd per point [MPa]
