"""The tangent on the free dofs, assembled straight into its factorization order.

Why a second pattern beside :class:`~fem_tensile.discretization.Discretization`'s: slicing
the full CSR matrix to the free dofs and converting it to CSC for SuperLU cost 16 ms per
factorization (default mesh), and a reverse Cuthill–McKee order of this long, thin specimen
factorizes faster than SuperLU's own column order (COLAMD) at the same fill. Measured on the
default mesh's tangent (18,320 free dofs): 0.206 s per factorization with COLAMD, 0.173 s in
RCM order with SuperLU's ordering off (fill 5.2 M both; nested dissection by coordinate
bisection filled twice as much). Partial pivoting stays on: past the load
maximum the tangent of the necking specimen is indefinite. A lumped mass goes onto the
diagonal slots in place (a sparse sum K + diags(M / dt^2) cost 48 ms a factorization).

A tangent that is symmetric and positive definite (all but the rare one in a run: 114 of
the 115 at 10 mm/min to 200 %) is factorized by a banded Cholesky (LAPACK dpbtrf) in the
same RCM order, whose half-bandwidth is 254 on the default mesh: 74 ms against SuperLU's
262, 6.8 ms a solve against 13, the whole run 36 % shorter (docs/fem_tensile.md). The
band holds the lower triangle only, so a tangent is first tested for symmetry, element by
element; an unsymmetric one, or one the Cholesky finds not positive definite (past the load
maximum a necking specimen's can be indefinite), goes to SuperLU's pivoted LU as before.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.linalg.lapack import dpbtrf, dpbtrs
from scipy.sparse.csgraph import reverse_cuthill_mckee

from fem_tensile.discretization import Discretization


@dataclass(frozen=True, eq=False)
class ReducedPattern:
    order: np.ndarray  # (n,) free-dof index at each position of the factorization order
    indptr: np.ndarray  # CSC pattern of the reordered free-dof matrix
    indices: np.ndarray
    scatter: np.ndarray  # (nel * 576,) slot of each element entry; fixed-dof entries -> nnz
    diagonal: np.ndarray  # (n,) slot of each diagonal entry, in the factorization order
    half_bandwidth: int  # of the reordered matrix: max |row - col| over its entries
    band_scatter: np.ndarray  # (nel * 576,) slot of each element entry in the lower band
    # (LAPACK storage ab[row - col, col], column-major); upper and fixed-dof entries -> the
    # spare slot (half_bandwidth + 1) * n


# Largest |K_e - K_e^T| relative to the largest |K_e| that counts as symmetric: the consistent
# tangent is symmetric to ~2e-16 (fbar.py); any loss of symmetry a model brings is far above.
SYMMETRY_RTOL = 1e-12


@dataclass(frozen=True, eq=False)
class Factor:
    """A factorized reduced tangent (SuperLU's LU); solve takes and returns free-dof vectors."""

    lu: spla.SuperLU
    order: np.ndarray

    def solve(self, b: np.ndarray) -> np.ndarray:
        x = np.empty_like(b)
        x[self.order] = self.lu.solve(b[self.order])
        return x


@dataclass(frozen=True, eq=False)
class BandFactor:
    """A banded Cholesky factor (LAPACK dpbtrf) of a symmetric positive definite reduced
    tangent; solve as :class:`Factor`'s."""

    band: np.ndarray  # (half_bandwidth + 1, n) lower band of L, column-major
    order: np.ndarray

    def solve(self, b: np.ndarray) -> np.ndarray:
        y, info = dpbtrs(self.band, b[self.order], lower=1)
        if info != 0:
            raise RuntimeError(f"dpbtrs: argument {-info} is invalid")
        x = np.empty_like(b)
        x[self.order] = y
        return x


def reduced_pattern(disc: Discretization, free: np.ndarray) -> ReducedPattern:
    n_all = disc.n_dofs
    position = np.full(n_all, -1, np.int64)
    position[free] = np.arange(free.size)
    full = sp.csr_matrix((np.ones(disc.indices.size), disc.indices, disc.indptr),
                         shape=(n_all, n_all))
    order = reverse_cuthill_mckee(full[free][:, free].tocsr(), symmetric_mode=True)
    rank = np.empty(free.size, np.int64)
    rank[order] = np.arange(free.size)
    dof_rank = np.where(position >= 0, rank[np.maximum(position, 0)], -1)
    rows = dof_rank[np.repeat(disc.dofs, 24, axis=1).ravel()]
    cols = dof_rank[np.tile(disc.dofs, (1, 24)).ravel()]
    inside = (rows >= 0) & (cols >= 0)
    key = cols[inside] * free.size + rows[inside]  # column-major: CSC
    unique, slot = np.unique(key, return_inverse=True)
    u_cols, u_rows = unique // free.size, unique % free.size
    scatter = np.full(rows.size, unique.size, np.int64)  # the spare slot nnz takes the rest
    scatter[inside] = slot
    indptr = np.concatenate([[0], np.cumsum(np.bincount(u_cols, minlength=free.size))])
    kd = int(np.abs(u_rows - u_cols).max()) if unique.size else 0
    lower = inside & (rows >= cols)
    band_scatter = np.full(rows.size, (kd + 1) * free.size, np.int64)
    band_scatter[lower] = rows[lower] - cols[lower] + (kd + 1) * cols[lower]
    return ReducedPattern(order.astype(np.int64), indptr.astype(np.int32),
                          u_rows.astype(np.int32), scatter,
                          np.flatnonzero(u_rows == u_cols), kd, band_scatter)


def is_symmetric(K_e: np.ndarray) -> bool:
    """Whether every element matrix (nel, 24, 24) equals its transpose to SYMMETRY_RTOL of
    the largest entry (then so does the assembled matrix)."""
    scale = np.abs(K_e).max()
    return bool(np.abs(K_e - K_e.transpose(0, 2, 1)).max() <= SYMMETRY_RTOL * scale)


def factorize(pattern: ReducedPattern, K_e: np.ndarray,
              diagonal_add: np.ndarray | None = None) -> Factor | BandFactor:
    """The free-dof tangent from element matrices (nel, 24, 24), factorized: banded Cholesky
    where it is symmetric positive definite, else LU; diagonal_add (n,) free-dof values added
    to the diagonal (a lumped mass over dt^2). Raises RuntimeError or MatrixRankWarning (as
    an error, when warnings are errors) if singular."""
    n = pattern.order.size
    if n and is_symmetric(K_e):
        size = (pattern.half_bandwidth + 1) * n
        band = np.bincount(pattern.band_scatter, weights=K_e.ravel(), minlength=size + 1)[:size]
        if diagonal_add is not None:
            band[(pattern.half_bandwidth + 1) * np.arange(n)] += diagonal_add[pattern.order]
        c, info = dpbtrf(band.reshape((pattern.half_bandwidth + 1, n), order="F"), lower=1,
                         overwrite_ab=1)
        if info == 0:
            return BandFactor(c, pattern.order)
        # info > 0: not positive definite (indefinite or singular): the pivoted LU decides
    nnz = pattern.indices.size
    data = np.bincount(pattern.scatter, weights=K_e.ravel(), minlength=nnz + 1)[:nnz]
    if diagonal_add is not None:
        data[pattern.diagonal] += diagonal_add[pattern.order]
    K = sp.csc_matrix((data, pattern.indices, pattern.indptr), shape=(n, n))
    return Factor(spla.splu(K, permc_spec="NATURAL"), pattern.order)
