"""The eigenvalues of batches of real matrices, the same bits as `numpy.linalg.eigvals`, on both cores.

The margins' stability checks (`sim.margins.stability`) are eigenvalues of the closed loop's state
matrix at every frozen pose, some sixty batches of 20 matrices of 24 × 24 for one gain set's factor
range. numpy computes them with LAPACK's dgeev while holding the GIL, so two threads take as long
as one. Here the same routine (LAPACK's dgeev through numba's binding of SciPy's LAPACK, the
library numpy's own wrapper calls) runs in a numba function that releases the GIL, so that the factor
range's eigenvalues compute beside the frequency sweep (`sim.margins.report`), and a batch of
`SPLIT_FROM` matrices or more is split in two halves computed side by side. The input is copied to
column-major order as numpy's wrapper copies it, so each matrix's eigenvalues are numpy's, bit for
bit (tests/sim/margins/test_eigen.py); where numba's binding is missing (another numba release),
numpy computes them, the same numbers without the second core.

The kernel compiles on first use and is cached where the compiled engine's kernel is
(`sim.engines.cache`).
"""

from __future__ import annotations

import numpy as np

from ..engines.cache import use_shared_cache
from ..threads import ThreadPool

use_shared_cache()  # before the kernel is defined: numba picks its cache then

from numba import njit, types  # noqa: E402 - after the cache's place is set

try:  # numba's binding of LAPACK's dgeev, as its own np.linalg.eigvals calls it (not public API)
    from numba.np.linalg import _LAPACK

    _RGEEV = _LAPACK().numba_ez_rgeev(types.float64)
except (ImportError, AttributeError):  # pragma: no cover - another numba release
    _RGEEV = None

__all__ = ["eigenvalues", "spectral_radii", "SPLIT_FROM"]

SPLIT_FROM = 64
"""Matrices in a batch from which it is split between two threads. One gain set's poses (20 at the default
pose step) stay in one call: beside the sweep, the halves' hand-offs cost more than they save
(`benchmarks/margins_threads.py`)."""

_POOL = ThreadPool(2, "eigen")

_DOUBLE, _NO_VECTORS = ord("d"), ord("N")


@njit(nogil=True, cache=True)
def _dgeev(flat, out):  # pragma: no cover - compiled
    """Eigenvalues of flat (m, n, n) float64 into out (m, n) complex128; NaN rows where LAPACK failed."""
    m, n = flat.shape[0], flat.shape[1]
    real, imaginary, unused = np.empty(n), np.empty(n), np.empty(1)
    column_major = np.empty((n, n))
    for i in range(m):
        column_major[:, :] = flat[i].T  # row-major storage of Aᵀ: A in LAPACK's column-major order
        info = _RGEEV(
            _DOUBLE, _NO_VECTORS, _NO_VECTORS, n, column_major.ctypes, n, real.ctypes, imaginary.ctypes,
            unused.ctypes, 1, unused.ctypes, 1,
        )  # fmt: skip
        for k in range(n):
            out[i, k] = complex(real[k], imaginary[k]) if info == 0 else complex(np.nan, np.nan)
    return out


def _part(flat: np.ndarray) -> np.ndarray:
    return _dgeev(flat, np.empty(flat.shape[:2], dtype=complex))


def eigenvalues(matrices: np.ndarray) -> np.ndarray:
    """The eigenvalues of real matrices (..., n, n) -> (..., n) complex, as `numpy.linalg.eigvals`
    orders and rounds them; raises `numpy.linalg.LinAlgError` where it would (non-finite entries,
    no convergence)."""
    matrices = np.asarray(matrices, dtype=float)
    if _RGEEV is None or matrices.shape[-1] == 0:
        return np.linalg.eigvals(matrices).astype(complex)
    if not np.all(np.isfinite(matrices)):
        raise np.linalg.LinAlgError("Array must not contain infs or NaNs")
    flat = np.ascontiguousarray(matrices.reshape((-1,) + matrices.shape[-2:]))
    if flat.shape[0] < SPLIT_FROM:
        values = _part(flat)
    else:
        values = np.concatenate(list(_POOL.map(_part, np.array_split(flat, 2))))
    if np.isnan(values).any():
        raise np.linalg.LinAlgError("Eigenvalues did not converge")
    return values.reshape(matrices.shape[:-1])


def spectral_radii(matrices: np.ndarray) -> np.ndarray:
    """max |λ| of real matrices (..., n, n) -> (...): numpy's modulus of `eigenvalues`."""
    return np.abs(eigenvalues(matrices)).max(axis=-1)
