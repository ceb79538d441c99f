"""SPH smoothing kernels in 3-D: W(r, h) = sigma(h) f(q) with q = r / h.

Both kernels have compact support 2h. ``kind`` is an integer so the choice travels into the
compiled loops without Python objects:

- CUBIC_SPLINE (Monaghan 1992; paper Table 4): sigma = 1/(pi h^3),
  f = 1 - 1.5 q^2 + 0.75 q^3 for q < 1, (2 - q)^3 / 4 for 1 <= q < 2.
- WENDLAND_C2 (Wendland 1995; Dehnen & Aly 2012): sigma = 21/(16 pi h^3),
  f = (1 - q/2)^4 (2 q + 1) for q < 2; free of the pairing instability at large h/dx.
"""

import numpy as np
from numba import njit

CUBIC_SPLINE, WENDLAND_C2 = 0, 1
NAMES = {"cubic_spline": CUBIC_SPLINE, "wendland_c2": WENDLAND_C2}
SUPPORT = 2.0  # support radius in units of h, for both kernels


@njit(cache=True)
def sigma(h, kind):
    """Normalisation [1/m^3]."""
    if kind == WENDLAND_C2:
        return 21.0 / (16.0 * np.pi * h * h * h)
    return 1.0 / (np.pi * h * h * h)


@njit(cache=True)
def shape(q, kind):
    """(f(q), df/dq): the dimensionless kernel and its slope."""
    if q >= 2.0:
        return 0.0, 0.0
    if kind == WENDLAND_C2:
        t = 1.0 - 0.5 * q
        t3 = t * t * t
        return t3 * t * (2.0 * q + 1.0), -5.0 * q * t3
    # f = (2 - q)^3 / 4 - (1 - q)^3 [q < 1]: the same spline written without a branch, which
    # the pair loops would mispredict at random
    t = 2.0 - q
    u = max(1.0 - q, 0.0)
    return 0.25 * t * t * t - u * u * u, -0.75 * t * t + 3.0 * u * u


@njit(cache=True)
def w(r, h, kind):
    """Kernel value [1/m^3]."""
    return sigma(h, kind) * shape(r / h, kind)[0]


@njit(cache=True)
def dwdr(r, h, kind):
    """Radial derivative dW/dr [1/m^4] (<= 0); the gradient is dW/dr (x_i - x_j)/r."""
    return sigma(h, kind) / h * shape(r / h, kind)[1]
