"""material package: the one constitutive kernel that the FE and SPH solvers share."""

from material import numba_cache  # noqa: F401 (first: names the kernel cache)
