"""Dense LU of the small Newton matrices of the implicit integrators (LAPACK, no wrappers).

Below :data:`DENSE_NEWTON_LIMIT` unknowns (``n + m``) the dynamic and static Newton iterations
factorise densely: scipy.sparse's per-call overhead (format checks, CSC conversion, SuperLU's
set-up, ≈50 µs per operation) exceeds the ``O(n³)`` arithmetic there. ``getrf``/``getrs`` are
called directly: scipy's ``lu_factor``/``lu_solve`` add ≈25 µs of argument checking per call on
top of ≈20 µs of arithmetic for ``n = 66``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import scipy.sparse as sp
from scipy.linalg import lapack

__all__ = ["DENSE_NEWTON_LIMIT", "as_dense", "factor_dense"]

#: Up to this many unknowns (n + m) Newton uses dense LAPACK solves.
DENSE_NEWTON_LIMIT = 200


def factor_dense(A: np.ndarray) -> Callable[[np.ndarray], np.ndarray] | None:
    """LU-factorise the square ``A (N, N)`` in place; return ``solve(rhs (N,)) -> x (N,)``, or
    None when ``A`` is exactly singular (a zero pivot)."""
    lu, piv, info = lapack.dgetrf(A, overwrite_a=True)
    if info > 0:
        return None
    return lambda rhs: lapack.dgetrs(lu, piv, rhs)[0]


def as_dense(A) -> np.ndarray:
    """A float copy of the sparse or dense ``A`` as a dense array (callers modify it in place)."""
    return A.toarray().astype(float, copy=False) if sp.issparse(A) else np.array(A, dtype=float)
