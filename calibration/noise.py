"""The noise of tensile curves, estimated from the data alone.

Model: per curve a constant floor (load-cell and extensometer resolution) plus a part
proportional to the stress, correlated from point to point (filtered or resampled data) in
the same way in every curve of a dataset:

    e_i = sigma_i u_i,   sigma_i^2 = floor^2 + (relative * stress_i)^2,

u stationary with unit variance and one of two correlation shapes:

- ``ar1``: first-order autoregressive, corr(u_i, u_(i+k)) = rho^k (a first-order filter);
- ``ma``: a moving average over a window of L points, corr = max(0, 1 - k / L) (smoothing
  over a window, resampling); L = 1 is independent noise.

Estimation: second differences at lag h, d_i = y_(i-h) - 2 y_i + y_(i+h), cancel a smooth
curve and keep the noise. Their variance is, for independent noise,
s_-^2 + 4 s^2 + s_+^2 (s = sigma_i, s_-+ = sigma_(i-+h)), and for correlated noise that times
(6 - 8 c_h + 2 c_2h) / 6, c_k the correlation at lag k, where sigma changes slowly. The
Gaussian likelihood of the lag-1 differences gives the shape (floor against relative part:
the spread of stress along the curve tells them apart); the variance of the differences at
each lag of LAGS over the shape's white prediction, about its median and trimmed, gives the
correlation and the level by least squares in logarithms (white noise has the same variance
at every lag, correlated noise less at short lags). Points whose difference is more than
TRIM_SD of its predicted spread (the yield kink, a yield drop) are left out and the fit
repeated. Every lag needs at least MIN_DIFFERENCES differences.

Which shape: AR(1) is fitted on the lags up to ALWAYS_LAGS and on longer ones while they
span at most MAX_LAG_STRAIN of strain, where a hardening curve's own curvature does not
raise the level. A window replaces it when, on the lags spanning up to SHAPE_LAG_STRAIN (long
enough to see the plateau past a window of ten points at 200 points per unit strain), the
best window fits with at most WINDOW_PREFERENCE of the misfit of that AR(1), and only from
MIN_LAGS_FOR_WINDOW lags on: at fewer lags, or by a smaller margin, sampling scatter picks a
window on one curve of AR(1) noise as often as not (bench/noise.py). Over n curves the
margin is 1 - (1 - WINDOW_PREFERENCE) / sqrt(n), as the summed misfit's scatter falls: on
the 15 curves of the `diagnose` conditions (201 and 2000 points, 0.05 MPa floor, 6 seeds
each) the best window's misfit over AR(1)'s is 0.99-11 on AR(1) noise (rho 0-0.9) and
0.1-0.84 on windows (lag-1 0.5-0.9), against a margin of 0.81. A window longer than twice the
longest lag less one is not tried: every lag would fall inside it, where every window (and
AR(1) near 1) gives the same shape of variance against lag at a different level, so the
data cannot tell them apart.

One correlation per dataset: the curves of a dataset come from one machine, one load cell
and one filter or resampling, so the correlation (its shape and value) is fitted once for
all of them (:func:`estimate_shared`), each curve's misfit weighted by its number of points,
while floor and relative part stay per curve. One curve's lag variances do not pin the
correlation against its level: on 201-point curves with AR(1) 0.6 the estimates of single
curves spread over 0.43-0.82 (5-95 %), some at the bound 0.98 with four times the noise,
and 15 curves together give 0.57-0.69 (tests/unit/test_noise.py). A dataset that mixes
acquisition chains is whitened by their common estimate. Only curves with at least
MIN_LAGS_FOR_WINDOW lags (about 200 points per unit strain) share it; each shorter curve
keeps its own. On three lags the shape cannot be chosen and the lag variances carry the
curve's own curvature (three lags span 0.05 of strain at 63 points, the elastic rise a few
points), a bias that pooling adds up rather than averages out. On 15 curves of 63 points
with a two-point window (lag-1 0.5; the null test of tests/acceptance/test_diagnose.py,
dataset 11) one AR(1) for all of them lands at its bound, and a blind diagnosis of these
pure Johnson-Cook data with it claims an `unexplained` effect along strain rate; each curve
alone, 6 of the 15 stay below the bound and nothing is claimed.

Whitening: z_i = e_i / sigma_i has unit variance, and

    w_0 = z_0,   w_i = (z_i - rho z_(i-1)) / sqrt(1 - rho^2)

is white with unit variance for ``ar1`` noise. For ``ma`` noise, rho is the AR(1) of the same
long-run variance (tau = 1 + 2 sum_k c_k = (1 + rho) / (1 - rho)): the sums of whitened
residuals over many points, a curve's level and every cell of the structure tests, then have
the variance of independent noise, while single points are over-corrected (conservative).
The sum of squares of whitened residuals is a chi-square with one degree of freedom per
point, what a likelihood ratio, an information criterion or a cell test assumes
(docs/diagnose.md, "Noise").
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize, minimize_scalar

from calibration.data.tensile import TensileCurve
from material.fileio import InputError

LAGS = (1, 2, 3, 4, 6, 8, 12, 16, 24, 32)
MAX_LAG_STRAIN = 0.02
# The correlation's shape (AR(1) or a window) is chosen on lags up to this span: long enough
# to see the plateau beyond a window of ~10 points at 200 points per unit strain; the AR(1)
# fit itself stays on MAX_LAG_STRAIN, where the curve's curvature does not raise the level
SHAPE_LAG_STRAIN = 0.05
ALWAYS_LAGS = 3  # lags up to this are used whatever their span
MIN_DIFFERENCES = 8
TRIM_SD = 4.0
TRIM_PASSES = 3
RHO_BOUNDS = (-0.5, 0.98)
# The first elastic points of a curve are weighted as if their stress were at least this
# fraction of the curve's peak (relative part only): a curve starts at zero stress, where a
# pure relative model would give them unbounded weight.
MIN_SIGMA_OF_PEAK = 0.1
MIN_RELATIVE = 1e-6  # noise-free data still get finite weights
# Correlation at or above this lag-1 value counts as found (NoiseModel.correlated)
CORRELATION_REPORTED = 0.2
WINDOW_STEP = 0.05  # the moving-average windows tried: 1, 1.05, ... points
# A window replaces AR(1) only where it fits the lags' variances with at most this fraction
# of AR(1)'s misfit, and only from this many lags on (module docstring, "Which shape").
WINDOW_PREFERENCE = 0.25
MIN_LAGS_FOR_WINDOW = 4


@dataclass(frozen=True)
class NoiseModel:
    """One curve's noise: floor [MPa], relative part, the AR(1) coefficient that whitens it,
    the peak stress [MPa] the weights are bounded by, the lag-1 differences the shape fit
    kept, and the correlation shape (``ar1``, or ``ma`` with its window in points)."""

    floor_MPa: float  # noqa: N815
    relative: float
    rho: float
    peak_MPa: float  # noqa: N815
    points_used: int = 0
    process: str = "ar1"
    window: float = 0.0  # moving-average window [points]; 0 for ar1

    def sigma_MPa(self, stress_MPa: np.ndarray) -> np.ndarray:
        """Standard deviation of the noise at each stress [MPa]."""
        y = np.abs(np.asarray(stress_MPa, float))
        sigma = np.hypot(self.floor_MPa, self.relative * y)
        return np.maximum(sigma, self.relative * MIN_SIGMA_OF_PEAK * self.peak_MPa)

    def whiten(self, z: np.ndarray) -> np.ndarray:
        """Standardized residuals along the curve (in its point order), whitened; z may be
        (points, k): each column whitened (a Jacobian's)."""
        z = np.asarray(z, float)
        if self.rho == 0.0 or len(z) < 2:
            return z
        w = np.empty_like(z)
        w[0] = z[0]
        w[1:] = (z[1:] - self.rho * z[:-1]) / math.sqrt(1.0 - self.rho**2)
        return w

    @property
    def lag1(self) -> float:
        """Correlation of neighbouring points' noise."""
        return self.rho if self.process == "ar1" else float(_window_correlation(self.window, 1))

    @property
    def correlated(self) -> bool:
        return self.lag1 >= CORRELATION_REPORTED

    def as_dict(self) -> dict[str, float | int | str]:
        return {"floor_MPa": float(f"{self.floor_MPa:.4g}"),
                "relative": float(f"{self.relative:.4g}"), "process": self.process,
                "lag1": round(self.lag1, 3), "window": round(self.window, 2),
                "rho": round(self.rho, 3), "points_used": self.points_used}


def _robust_sd(x: np.ndarray) -> float:
    """Standard deviation of Gaussian values about zero from their median absolute value."""
    return 1.4826 * float(np.median(np.abs(x)))


def _lags(strain: np.ndarray, n: int, span: float = MAX_LAG_STRAIN) -> list[int]:
    step = float(np.median(np.abs(np.diff(strain)))) if n > 1 else 0.0
    # lags up to ALWAYS_LAGS always (two or more lags tell the correlation from the level;
    # a curve of 50 points needs three), longer ones while they span at most ``span``
    # (1e-9: 4 * 0.005 is 0.02 in floating point only up to round-off, and counts as within)
    return [h for h in LAGS if n - 2 * h >= MIN_DIFFERENCES
            and (h <= ALWAYS_LAGS or h * step <= span + 1e-9)]


def _differences(y: np.ndarray, lags: list[int]) -> list[tuple[int, np.ndarray, slice]]:
    """(lag, second differences, slice of their centre points) per lag."""
    n = y.size
    return [(h, y[:n - 2 * h] - 2.0 * y[h:n - h] + y[2 * h:], slice(h, n - h)) for h in lags]


def _white_variances(floor2: float, rel2: float, y2: np.ndarray, h: int) -> np.ndarray:
    """Variance of the lag-h second differences of independent noise of the given shape."""
    v = floor2 + rel2 * y2
    n = y2.size
    return v[:n - 2 * h] + 4.0 * v[h:n - h] + v[2 * h:]


def _shape(y: np.ndarray, d1: np.ndarray, rel0: float, peak: float) -> tuple[float, float, int]:
    """floor^2, relative^2 of the lag-1 differences as if the noise were independent
    (Gaussian likelihood, points beyond TRIM_SD left out, repeated), and the points kept."""
    y2 = y * y
    keep = np.ones(d1.size, bool)
    theta = np.array([math.log((0.1 * rel0 * peak) ** 2), math.log(rel0**2)])
    bounds = [(math.log((1e-9 * peak) ** 2), math.log(peak**2)),
              (math.log(MIN_RELATIVE**2), 0.0)]

    def cost(th: np.ndarray) -> float:
        v = _white_variances(math.exp(th[0]), math.exp(th[1]), y2, 1)
        return 0.5 * float(np.sum((np.log(v) + d1 * d1 / v)[keep]))

    for _ in range(TRIM_PASSES + 1):
        theta = minimize(cost, theta, method="L-BFGS-B", bounds=bounds).x
        v = _white_variances(math.exp(theta[0]), math.exp(theta[1]), y2, 1)
        new = d1 * d1 <= TRIM_SD**2 * v
        if np.array_equal(new, keep):
            break
        keep = new
    return math.exp(theta[0]), math.exp(theta[1]), int(keep.sum())


def _lag_factor(rho: float, h: int) -> float:
    """Variance of lag-h second differences of unit AR(1) noise over that of white noise."""
    return (6.0 - 8.0 * rho**h + 2.0 * rho ** (2 * h)) / 6.0


def _window_correlation(window, k):
    """Correlation at lag k of a moving average over ``window`` points (arrays broadcast)."""
    return np.maximum(0.0, 1.0 - np.divide(k, window))


def _window_factor(window, h):
    """The same for moving-average noise over ``window`` points (arrays broadcast)."""
    return (6.0 - 8.0 * _window_correlation(window, h)
            + 2.0 * _window_correlation(window, 2 * h)) / 6.0


def _window_rho(window: float) -> float:
    """The AR(1) coefficient of the same long-run variance as a moving average."""
    tau = 1.0 + 2.0 * float(np.sum(_window_correlation(window, np.arange(1, math.ceil(window)))))
    return (tau - 1.0) / (tau + 1.0)


def _level_fit(log_ratio: np.ndarray, factors: np.ndarray) -> tuple[float, float]:
    """Misfit and level of one correlation shape (its factor at each lag), in logarithms."""
    r = log_ratio - np.log(factors)
    return float(np.sum((r - r.mean()) ** 2)), float(np.exp(r.mean()))


@dataclass(frozen=True)
class _LagRatios:
    """One curve's part of the estimate: the shape of its noise as if independent, and the
    logarithm of each lag's variance over that shape's white prediction."""

    floor2: float
    rel2: float
    peak: float
    kept: int
    lags: list[int]
    log_ratio: np.ndarray
    short: int  # the first `short` lags are AR(1)'s
    weight: float  # its lag-1 differences: a curve's say in the shared correlation

    def misfit(self, factor, upto: int | None = None) -> tuple[float, float]:
        """Misfit and level of a correlation shape, factor(h) at each lag (up to ``upto``)."""
        n = len(self.lags) if upto is None else upto
        return _level_fit(self.log_ratio[:n], np.array([factor(h) for h in self.lags[:n]]))

    def window_misfits(self, windows: np.ndarray) -> np.ndarray:
        """The misfit of each window on all the lags (:func:`_level_fit`, vectorized)."""
        r = self.log_ratio - np.log(_window_factor(windows[:, None], np.array(self.lags)))
        return np.sum((r - r.mean(axis=1, keepdims=True)) ** 2, axis=1)

    def model(self, level: float, rho: float, process: str, window: float) -> NoiseModel:
        floor = math.sqrt(level * self.floor2)
        if floor <= 1e-6 * self.peak:  # at its lower bound: no floor in the data
            floor = 0.0
        return NoiseModel(floor, max(math.sqrt(level * self.rel2), MIN_RELATIVE), rho,
                          self.peak, self.kept, process, window)


def _lag_ratios(stress_MPa: np.ndarray, strain: np.ndarray) -> _LagRatios:
    y = np.asarray(stress_MPa, float)
    strain = np.asarray(strain, float)
    peak = float(np.abs(y).max()) if y.size else 0.0
    lags = _lags(strain, y.size, SHAPE_LAG_STRAIN)
    if len(lags) < 2 or peak == 0.0:
        raise InputError(f"noise: a curve needs at least {2 * 2 + MIN_DIFFERENCES} points "
                         f"and a non-zero stress to estimate its noise, got {y.size}")
    parts = _differences(y, lags)
    # start: the relative part from the median absolute lag-1 difference (white noise)
    scale = np.maximum(np.abs(y), MIN_SIGMA_OF_PEAK * peak)
    d1 = parts[0][1] / scale[parts[0][2]]
    rel0 = max(_robust_sd(d1 - np.median(d1)) / math.sqrt(6.0),
               MIN_RELATIVE)
    floor2, rel2, kept = _shape(y, parts[0][1], rel0, peak)
    # each lag's variance over the white prediction of that shape, robustly: about the
    # median (the hardening's own curvature shifts the differences a little), without the
    # differences beyond TRIM_SD robust standard deviations (the yield kink spoils a few)
    y2 = y * y
    ratio = []
    for h, d, _ in parts:
        u = d / np.sqrt(_white_variances(floor2, rel2, y2, h))
        u = u - np.median(u)
        spread = _robust_sd(u)
        ratio.append(float(np.mean(u[np.abs(u) <= TRIM_SD * spread] ** 2)))
    return _LagRatios(floor2, rel2, peak, kept, [h for h, _, _ in parts],
                      np.log(np.maximum(ratio, 1e-300)), len(_lags(strain, y.size)),
                      float(y.size - 2))


def estimate_shared(curves: Sequence[tuple[np.ndarray, np.ndarray]]) -> list[NoiseModel]:
    """The noise models of curves (stress [MPa], strain) that share one correlation: a floor
    and a relative part per curve, one correlation shape for all (module docstring,
    "One correlation per dataset")."""
    return _shared([_lag_ratios(stress, strain) for stress, strain in curves])


def _shared(parts: list[_LagRatios]) -> list[NoiseModel]:
    """One correlation for the curves with MIN_LAGS_FOR_WINDOW lags or more, each of the
    others alone (module docstring, "One correlation per dataset")."""
    long = [p for p in parts if len(p.lags) >= MIN_LAGS_FOR_WINDOW]
    shared = iter(_one_correlation(long) if long else ())
    return [next(shared) if len(p.lags) >= MIN_LAGS_FOR_WINDOW else _one_correlation([p])[0]
            for p in parts]


def _one_correlation(parts: list[_LagRatios]) -> list[NoiseModel]:
    """The noise models of curves that share one correlation shape and value."""
    total = sum(p.weight for p in parts)

    def ar1_misfit(rho: float) -> float:
        return sum(p.weight * p.misfit(lambda h: _lag_factor(rho, h), p.short)[0]
                   for p in parts) / total

    rho = float(minimize_scalar(ar1_misfit, bounds=RHO_BOUNDS, method="bounded").x)
    out = [p.model(p.misfit(lambda h: _lag_factor(rho, h), p.short)[1], rho, "ar1", 0.0)
           for p in parts]
    # that AR(1) against every window, on all the lags of the curves that have enough of
    # them; windows on a grid: the misfit is only piecewise smooth in the window (a kink
    # where a lag or twice a lag crosses it)
    judged = [p for p in parts if len(p.lags) >= MIN_LAGS_FOR_WINDOW]
    if not judged:
        return out
    weight = sum(p.weight for p in judged)

    def misfit(factor) -> float:
        return sum(p.weight * p.misfit(factor)[0] for p in judged) / weight

    ar1_all = misfit(lambda h: _lag_factor(rho, h))
    longest = min(max(p.lags) for p in judged)
    windows = np.arange(1.0 + WINDOW_STEP, 2 * longest - 1 + 1e-9, WINDOW_STEP)
    costs = sum(p.weight * p.window_misfits(windows) for p in judged) / weight
    best = int(np.argmin(costs))  # the shortest of equal fits
    window = float(windows[best])
    # the misfits' sampling scatter, relative to their sum, falls as one over the square root
    # of the curves judged: one curve needs the window to fit four times better, 15 curves
    # 1.24 times (module docstring, "Which shape")
    preference = 1.0 - (1.0 - WINDOW_PREFERENCE) / math.sqrt(len(judged))
    if costs[best] >= preference * ar1_all:
        return out
    rho = _window_rho(window)
    return [p.model(p.misfit(lambda h: _window_factor(window, h))[1], rho, "ma", window)
            for p in parts]


def estimate(stress_MPa: np.ndarray, strain: np.ndarray) -> NoiseModel:
    """The noise model of one curve from its stresses and strains (module docstring)."""
    return estimate_shared([(stress_MPa, strain)])[0]


def of_curves(curves: Sequence[TensileCurve]) -> list[NoiseModel]:
    """:func:`estimate_shared` on the curves of a dataset; a curve too short names its
    file."""
    parts = []
    for curve in curves:
        try:
            parts.append(_lag_ratios(curve.stress_MPa, curve.strain))
        except InputError as err:
            raise InputError(f"curve {curve.curve_id}: {err.detail}",
                             file=curve.file) from None
    return _shared(parts)


def of_curve(curve: TensileCurve) -> NoiseModel:
    """:func:`of_curves` on one curve."""
    return of_curves([curve])[0]
