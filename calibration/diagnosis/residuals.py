"""Residual structure: is what a model leaves in the data more than noise, and along what?

The residuals are standardized by each point's noise and whitened along their curve
(``PointModel.standardized``, calibration/noise.py), so that a correct model leaves white
noise of unit variance, correlated data included. For each covariate of data-format §4 the
points are grouped in cells along it and the statistic is

    chi2 = sum over cells of n_cell * mean(z in cell)^2,

chi-square with one degree of freedom per cell when the residuals are noise (a fitted model
leaves slightly less, so the test errs on the side of "no effect"). Cells:

- ``strain_rate``: the curves at one nominal rate (within 5 %), all their points;
- ``temperature``: the curves at one initial temperature (within 1 °C), all their points;
- ``plastic_strain``: per curve, the points past yield in PLASTIC_BINS equal-count bins of
  plastic strain;
- ``elastic_strain``: per curve, the points before yield in up to ELASTIC_BINS bins.

The two strain covariates look at where along a curve the misfit sits (before or after
yield, at small or large plastic strain); the two test covariates at which curves it sits
in. Noise correlated from point to point (a real extensometer, filtering, resampling) is
whitened before the cells are formed; a cell of whitened residuals then has the variance the
test assumes (docs/diagnose.md, "Noise").
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.stats import chi2 as chi2_dist

from calibration.data.tensile import TensileCurve

COVARIATES = ("strain_rate", "temperature", "plastic_strain", "elastic_strain")
YIELD_PLASTIC_STRAIN = 0.002  # a point is "past yield" above this plastic strain
PLASTIC_BINS = 8
ELASTIC_BINS = 4
MIN_CELL = 3  # fewer points make a cell mean too noisy to add a degree of freedom for


@dataclass(frozen=True)
class Structure:
    """The test of one covariate: statistic, degrees of freedom, p-value, and the cells
    (covariate value, mean standardized residual, points) for figures."""

    covariate: str
    chi2: float
    dof: int
    p_value: float
    cells: tuple[tuple[float, float, int], ...]

    def as_dict(self) -> dict:
        return {"covariate": self.covariate, "chi2": round(self.chi2, 3), "dof": self.dof,
                "p_value": float(f"{self.p_value:.3e}")}


def _levels(values: np.ndarray, same) -> np.ndarray:
    """Group label of each value: consecutive sorted values that ``same`` joins."""
    order = np.argsort(values)
    label = np.empty(values.size, int)
    group, prev = 0, None
    for i in order:
        if prev is not None and not same(values[prev], values[i]):
            group += 1
        label[i], prev = group, i
    return label


def _bins(x: np.ndarray, n_bins: int) -> list[np.ndarray]:
    """Equal-count bins of the indices of x, sorted by x."""
    if x.size < MIN_CELL:
        return []
    n = max(1, min(n_bins, x.size // MIN_CELL))
    return list(np.array_split(np.argsort(x), n))


def structure(curves: Sequence[TensileCurve], z: Sequence[np.ndarray],
              eps_p: Sequence[np.ndarray]) -> dict[str, Structure]:
    """The tests of all covariates on standardized residuals z (per curve) with the model's
    plastic strain per point."""
    rates = np.array([c.strain_rate_per_s for c in curves])
    temps = np.array([c.temperature_C for c in curves])
    cells: dict[str, list[tuple[float, np.ndarray]]] = {k: [] for k in COVARIATES}
    for key, values, same in (("strain_rate", rates, lambda a, b: b <= 1.05 * a),
                              ("temperature", temps, lambda a, b: b - a <= 1.0)):
        label = _levels(values, same)
        for g in range(label.max() + 1):
            members = np.flatnonzero(label == g)
            cells[key].append((float(values[members].mean()),
                               np.concatenate([z[i] for i in members])))
    for c, zc, ep in zip(curves, z, eps_p, strict=True):
        # the elastic strain of the model path: true strain less plastic strain
        true = np.log1p(c.strain) if c.measure == "engineering" else c.strain
        elastic_strain = true - ep
        past = ep > YIELD_PLASTIC_STRAIN
        for key, mask, x, n_bins in (("plastic_strain", past, ep, PLASTIC_BINS),
                                     ("elastic_strain", ~past, elastic_strain, ELASTIC_BINS)):
            idx = np.flatnonzero(mask)
            for b in _bins(x[idx], n_bins):
                cells[key].append((float(x[idx][b].mean()), zc[idx][b]))
    out = {}
    for key, found in cells.items():
        stat = float(sum(v.size * v.mean() ** 2 for _, v in found))
        dof = len(found)
        p = float(chi2_dist.sf(stat, dof)) if dof else 1.0
        out[key] = Structure(key, stat, dof, p,
                             tuple((x, float(v.mean()), int(v.size)) for x, v in found))
    return out
