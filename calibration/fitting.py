"""What every fit of the calibration and the diagnosis shares: the free Johnson–Cook values and
their bounds, the noise of a tensile curve, the RMS and the sandwich covariance.

Units: the values in edge units (``material.params.EDGE_UNITS``: MPa, K), stresses in MPa.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from calibration.data.tensile import TensileCurve
from material.params import Material

JC_FREE = ("A_MPa", "B_MPa", "n", "C", "m", "theta_trans_K")
JC_BOUNDS = {"A_MPa": (0.1, 1e3), "B_MPa": (0.0, 1e4), "n": (0.05, 20.0), "C": (0.0, 5.0),
             "m": (0.01, 20.0), "theta_trans_K": (200.0, None)}  # None: theta_melt - 1 K
NOISE_FLOOR = 0.1  # relative noise is taken on at least 10 % of the curve's peak stress


def jc_bounds(base: Material, key: str) -> tuple[float, float]:
    """(lower, upper) of a free Johnson–Cook value; theta_trans stays below theta_melt."""
    lower, upper = JC_BOUNDS[key]
    return lower, base.johnson_cook.theta_melt_K - 1.0 if upper is None else upper


def noise_scale_MPa(curve: TensileCurve) -> np.ndarray:
    """Standard deviation of each point's noise [MPa], estimated from the data alone.

    Model: relative noise s * |stress| (floored at NOISE_FLOOR of the peak, so the first
    elastic points are not weighted without bound). s comes from second differences, which
    cancel a smooth curve and leave 6 s^2 of white noise; the median absolute deviation
    ignores the few points at the yield kink. An estimate from 200 points is good to ~8 %.
    """
    y = np.asarray(curve.stress_MPa, float)
    scale = np.maximum(np.abs(y), NOISE_FLOOR * np.abs(y).max())
    second = np.diff(y, 2) / scale[1:-1]
    s = 1.4826 * float(np.median(np.abs(second - np.median(second)))) / math.sqrt(6.0)
    return np.maximum(s, 1e-6) * scale  # 1e-6: noise-free data still get finite weights


def rms(arrays: Sequence[np.ndarray]) -> float:
    """Root mean square over all entries of the arrays together."""
    flat = np.concatenate([np.asarray(a, float).ravel() for a in arrays])
    return float(np.sqrt(np.mean(flat**2)))


def sandwich_covariance(J: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Covariance of least-squares values from the Jacobian J and residuals r at the
    solution, in the sandwich (heteroscedasticity-robust) form, and the bread (J'J)^-1.

    The noise of tensile data grows with the stress (1 % of it in the synthetic data), which
    the s^2 (J'J)^-1 form would average away.
    """
    bread = np.linalg.pinv(J.T @ J)
    n_values = J.shape[1]
    cov = bread @ ((J * r[:, None] ** 2).T @ J) @ bread * r.size / max(1, r.size - n_values)
    return cov, bread
