"""Square CSR / CSC matrices on a fixed, valid pattern without scipy's re-validation.

The ``(data, indices, indptr)`` constructor checks the index arrays on every call (≈15 µs, a fifth
of a 2-element cable tangent), and ``splu`` scans a CSC matrix for duplicates again. Where the
pattern is fixed and was valid when first built (the reduced stiffness of
:class:`solver.model.AncfModel`, the Newton matrix of the generalized-α integrators), a copy of a
constructor-made matrix's state with new arrays costs ≈1 µs. Whether that copy reproduces scipy's
own matrix is checked once, at import, on this scipy version; if not, the constructor is used.

:func:`add_csr` adds a CSR matrix into a dense array in one compiled loop (the fancy-index update
with its row index array cost ≈20 µs a call in the small systems' dense Newton matrix).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from solver._jit import njit

__all__ = ["add_csr", "square_constructor"]

Constructor = Callable[[np.ndarray, np.ndarray, np.ndarray, int], sp.spmatrix]


def square_constructor(fmt: str, canonical: bool = False) -> Constructor:
    """``make(data, indices, indptr, n) -> (n, n)`` matrix of format ``fmt`` ("csr" or "csc").

    ``canonical``: the caller guarantees sorted, duplicate-free indices, and the matrix is marked
    so (``splu`` then skips its duplicate scan); otherwise scipy recomputes the flags when needed.
    Returns the fast constructor if it passes the self-check, else scipy's.
    """
    cls = {"csr": sp.csr_matrix, "csc": sp.csc_matrix}[fmt]

    def checked(data, indices, indptr, n):
        return cls((data, indices, indptr), shape=(n, n))

    state: dict = {}

    def fast(data, indices, indptr, n):
        A = object.__new__(cls)
        A.__dict__.update(state)
        A.data, A.indices, A.indptr, A._shape = data, indices, indptr, (n, n)
        if canonical:
            A._has_sorted_indices = A._has_canonical_format = True
        return A

    try:
        ref = cls((np.array([4.0, 1.0, 3.0]), np.array([0, 0, 1], dtype=np.int32),
                   np.array([0, 1, 3], dtype=np.int32)), shape=(2, 2))
        # the state besides the arrays (e.g. maxprint); cached format flags are left out
        own = ("data", "indices", "indptr", "_shape")
        state.update({k: v for k, v in ref.__dict__.items()
                      if k not in own and not k.startswith("_has")})
        A = fast(ref.data.copy(), ref.indices.copy(), ref.indptr.copy(), 2)
        x = np.array([1.0, -1.0])
        ok = (np.array_equal(A.toarray(), ref.toarray()) and np.array_equal(A @ x, ref @ x)
              and np.array_equal((A + A.T).toarray(), (ref + ref.T).toarray())
              and A.shape == (2, 2) and A.nnz == 3 and A.format == fmt
              and type(A.asformat(fmt)) is type(ref)
              and (not canonical or A.has_canonical_format))
        if fmt == "csc":
            ok = ok and np.array_equal(spla.splu(A).solve(x), spla.splu(ref).solve(x))
    except Exception:  # noqa: BLE001 (any difference in scipy's internals: use the constructor)
        ok = False
    return fast if ok else checked


def add_csr(out: np.ndarray, A: sp.csr_matrix, scale: float = 1.0) -> None:
    """``out += scale · A`` in place, for a dense ``out`` (a view is fine) of ``A``'s shape.

    Entry by entry in storage order, duplicates summed in that order, each value ``scale · a``
    (``a`` itself for ``scale = 1``): the numbers of ``out[rows, cols] += scale · A.data``
    (canonical ``A``) or of :func:`numpy.add.at` (duplicates).
    """
    _csr_add(out, A.data, A.indices, A.indptr, float(scale))


@njit
def _csr_add(out, data, indices, indptr, scale):
    for r in range(indptr.size - 1):
        for q in range(indptr[r], indptr[r + 1]):
            out[r, indices[q]] += data[q] if scale == 1.0 else scale * data[q]
