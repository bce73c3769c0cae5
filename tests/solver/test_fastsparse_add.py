"""``solver.fastsparse.add_csr`` (through ``solver.items.add_block``) adds a CSR matrix into a
dense view as scipy's own ``toarray`` does: canonical and with duplicate entries, scaled, into a
strided block of a larger array, and bit for bit the fancy-index update it replaced."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from solver.items import add_block


def test_csr_added_into_a_strided_view_equals_scipy():
    rng = np.random.default_rng(7)
    A = sp.random(6, 6, density=0.4, random_state=rng, format="csr")
    # duplicates: the same entry stored twice (scipy sums them in toarray)
    dup = sp.csr_matrix((np.array([1.5, -0.25, 2.0]), np.array([2, 2, 0]), np.array(
        [0, 2, 2, 2, 2, 3, 3])), shape=(6, 6))
    assert not dup.has_canonical_format
    for M, scale in ((A, 1.0), (A, -1.0), (dup, 0.3), (sp.csr_matrix((6, 6)), 2.0)):
        base = rng.standard_normal((9, 9))
        out = base.copy()
        add_block(out[1:7, 2:8], M, scale)
        ref = base.copy()
        ref[1:7, 2:8] += scale * M.toarray()
        np.testing.assert_allclose(out, ref, rtol=1e-15, atol=1e-15)
        assert np.array_equal(out[0], base[0]) and np.array_equal(out[:, :2], base[:, :2])
    # canonical CSR: the same numbers as the numpy update it replaced, to the last bit
    out, ref = np.ones((6, 6)), np.ones((6, 6))
    add_block(out, A, -1.0)
    rows = np.repeat(np.arange(6), np.diff(A.indptr))
    ref[rows, A.indices] += -1.0 * A.data
    assert np.array_equal(out, ref)


def test_other_sparse_formats_sum_their_duplicates():
    M = sp.coo_matrix((np.array([1.0, 2.0, 4.0]), (np.array([0, 0, 2]), np.array([1, 1, 0]))),
                      shape=(3, 3))
    out = np.zeros((3, 3))
    add_block(out, M, 0.5)
    np.testing.assert_array_equal(out, 0.5 * M.toarray())
