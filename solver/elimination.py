"""Master–slave elimination of linear equations, the engine of :mod:`solver.constraints`.

Each joint's equations ``C x = c`` are rewritten in the current independent coordinates, a
non-singular block is chosen (preferring the joint's natural slaves), and the slaves
``x_S = T x_M + g`` are substituted everywhere (:class:`Eliminator`). Runs of consecutive C²
joints are eliminated in one banded step (linear in the chain length, same result;
:meth:`Eliminator.add_batch`). Redundant or inconsistent equations raise
:class:`~solver.errors.SolverError` naming the joint.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from solver.errors import SolverError
from solver.tolerances import (
    BAND_CHECK_TOL,
    BAND_DROP_TOL,
    BAND_RESIDUAL_TOL,
    CONSISTENCY_TOL,
    PRUNE_TOL,
    RANK_TOL,
    ZERO_COEFF_TOL,
)

__all__ = ["MAX_BAND", "Eliminator", "prune_rows"]

#: Largest band (rows) of a C2 run's slave block that the windowed banded solve accepts.
MAX_BAND = 64


def _pick_slaves(d: np.ndarray, order: np.ndarray, label: str, rhs: np.ndarray) -> np.ndarray:
    """Choose ``rank = n_rows`` columns of ``d`` greedily in preference ``order``."""
    m = d.shape[0]
    first = order[:m]
    if first.size == m and np.linalg.cond(d[:, first]) < 1e8:  # the natural slaves (usual case)
        return first
    scale = max(np.abs(d).max(initial=0.0), 1.0)
    chosen: list[int] = []
    basis = np.zeros((m, 0))
    for col in order:
        v = d[:, col]
        resid = v - basis @ (basis.T @ v)
        if np.linalg.norm(resid) > RANK_TOL * scale:
            basis = np.hstack([basis, (resid / np.linalg.norm(resid))[:, None]])
            chosen.append(int(col))
            if len(chosen) == m:
                return np.array(chosen)
    # dependent rows: consistent (redundant) or not
    res = rhs - basis @ (basis.T @ rhs)
    what = (
        "inconsistent with"
        if np.linalg.norm(res) > CONSISTENCY_TOL * max(1.0, np.abs(rhs).max())
        else "redundant with"
    )
    raise SolverError(
        f"joint {label}: {m - len(chosen)} of its {m} equations are {what} earlier joints; "
        "remove or change it"
    )


class Eliminator:
    """Master–slave elimination with slave expressions kept in free coordinates only.

    ``rows[s] = ({m: t_sm}, g_s)`` means ``x_s = Σ t_sm x_m + g_s`` over currently free ``m``;
    ``refs[m]`` lists the slaves whose expression uses ``m``. Eliminating a free coordinate
    substitutes it only in those expressions, so the cost per joint is local (no global B update).
    """

    def __init__(self, n: int) -> None:
        self.n = n
        self.rows: dict[int, tuple[dict[int, float], float]] = {}
        self.refs: dict[int, set[int]] = {}
        self.owner = np.full(n, -1)

    def _expr(self, i: int) -> tuple[dict[int, float], float]:
        return self.rows.get(i, ({i: 1.0}, 0.0))

    def add(self, jn: int, label: str, idx, c, rhs, prefer) -> None:
        """Eliminate the equations ``c @ x[idx] = rhs`` of joint number ``jn``."""
        # rewrite in the current free coordinates: D q_cols = r
        acc: dict[int, np.ndarray] = {}
        r = np.array(rhs, dtype=float)
        size = np.zeros(c.shape[0])  # largest term per row before cancellation
        for k, i in enumerate(idx):
            terms, g = self._expr(int(i))
            r -= c[:, k] * g
            for m, t in terms.items():
                acc[m] = acc[m] + c[:, k] * t if m in acc else c[:, k] * t
                size = np.maximum(size, np.abs(c[:, k] * t))
        cols = np.array(sorted(acc))
        dd = np.stack([acc[m] for m in cols], axis=1) if cols.size else np.zeros((c.shape[0], 0))
        # an equation that cancels to rounding in the free coordinates repeats earlier joints
        # (the rank test below is scale-free and would accept the rounding residue)
        gone = np.abs(dd).max(axis=1, initial=0.0) <= RANK_TOL * np.maximum(size, 1e-300)
        if gone.any():
            what = (
                "inconsistent with"
                if np.abs(r[gone]).max() > CONSISTENCY_TOL * max(
                    1.0, float(np.abs(rhs).max(initial=0.0))
                )
                else "redundant with"
            )
            raise SolverError(
                f"joint {label}: {int(gone.sum())} of its {c.shape[0]} equations are {what} "
                "earlier joints; remove or change it"
            )
        preferred = set(np.asarray(prefer).tolist())
        rank_pref = np.array([0 if c in preferred else 1 for c in cols.tolist()], dtype=int)
        order = np.lexsort((np.arange(cols.size), rank_pref))
        s_local = _pick_slaves(dd, order, label, r)
        m_local = np.setdiff1d(np.arange(cols.size), s_local)
        ds = dd[:, s_local]
        t = -np.linalg.solve(ds, dd[:, m_local])
        g = np.linalg.solve(ds, r)
        s_cols, m_cols = cols[s_local].tolist(), cols[m_local].tolist()
        new = {
            s: ({m: t[a, b] for b, m in enumerate(m_cols) if t[a, b] != 0.0}, g[a])
            for a, s in enumerate(s_cols)
        }
        self._substitute(new)  # into older expressions that use the new slaves
        for s, (terms, gs) in new.items():
            self.rows[s] = (terms, gs)
            for m in terms:
                self.refs.setdefault(m, set()).add(s)
            self.owner[s] = jn

    def add_batch(self, jns: list[int], eqs: list[tuple]) -> bool:
        """Eliminate a run of joints together through their natural slaves; False if not banded.

        A chain of C² joints couples the r_x of consecutive shared nodes like the tridiagonal
        system of cubic-spline slopes: with the joints in chain order the slave block ``D_S`` of
        the equations ``D_S x_S + D_M x_M = r`` is banded and diagonally dominant, and the rows
        of ``T = −D_S⁻¹ D_M`` decay geometrically away from the diagonal. T is computed by banded
        solves on windows around each block of master columns (:func:`_windowed_solve`), so the
        cost is linear in the chain length; the one-by-one substitution of :meth:`add` fills
        every older row instead. Returns False (nothing changed) when the natural slaves are not
        free and distinct, the block is not banded, or the result fails its residual check; the
        caller then uses :meth:`add`, which also reports redundant joints.
        """
        natural = [self._free_copy(p) for _, _, _, p in eqs]
        if any(p is None for p in natural):
            return False
        # chain order (by slave coordinate) keeps the slave block banded whatever the joint order
        order = sorted(range(len(eqs)), key=lambda k: min(natural[k]))
        rr, cc, vv, rhs_all, slaves, owner = [], [], [], [], [], []
        r0 = 0
        for k in order:
            idx, c, rhs, _ = eqs[k]
            m = c.shape[0]
            rr.append(r0 + np.repeat(np.arange(m), len(idx)))
            cc.append(np.tile(np.asarray(idx), m))
            vv.append(c.ravel())
            rhs_all.append(np.array(rhs, dtype=float))
            slaves.extend(natural[k])
            owner.extend([jns[k]] * len(natural[k]))
            r0 += m
        rows_i, cols_i, vals = np.concatenate(rr), np.concatenate(cc), np.concatenate(vv)
        rhs_v = np.concatenate(rhs_all)
        nz = vals != 0.0
        rows_i, cols_i, vals = rows_i[nz], cols_i[nz], vals[nz]
        # coordinates already eliminated by earlier joints: rewrite in the free ones
        done = np.zeros(self.n, dtype=bool)
        done[np.fromiter(self.rows, dtype=np.int64, count=len(self.rows))] = True
        sub = np.flatnonzero(done[cols_i])
        extra_r, extra_c, extra_v = [], [], []
        for a in sub.tolist():
            terms, g = self.rows[int(cols_i[a])]
            rhs_v[rows_i[a]] -= vals[a] * g
            for mcol, t in terms.items():
                extra_r.append(rows_i[a])
                extra_c.append(mcol)
                extra_v.append(vals[a] * t)
        keep = ~done[cols_i]
        rows_i = np.concatenate([rows_i[keep], np.asarray(extra_r, dtype=np.int64)])
        cols_i = np.concatenate([cols_i[keep], np.asarray(extra_c, dtype=np.int64)])
        vals = np.concatenate([vals[keep], np.asarray(extra_v, dtype=float)])
        slaves_a = np.array(slaves)
        if (
            slaves_a.size != r0
            or np.unique(slaves_a).size != r0
            or any(x in self.rows for x in slaves)
        ):
            return False
        dmat = sp.csc_matrix((vals, (rows_i, cols_i)), shape=(r0, self.n))
        is_slave = np.zeros(self.n, dtype=bool)
        is_slave[slaves_a] = True
        used = np.flatnonzero(np.diff(dmat.indptr) > 0)
        m_cols = used[~is_slave[used]]
        ds, dm = dmat[:, slaves_a].tocsr(), dmat[:, m_cols].tocsc()
        try:
            t_mat, g = _windowed_solve(ds, dm, rhs_v)
        except (np.linalg.LinAlgError, ValueError):
            return False
        if t_mat is None:
            return False
        self._install(slaves_a, np.asarray(owner), t_mat, m_cols, g)
        return True

    def _free_copy(self, prefer) -> list[int] | None:
        """The free coordinates the preferred slaves stand for: themselves, or the coordinate an
        earlier joint made them a plain copy of (``x_s = x_m``); None if any is neither."""
        out = []
        for s in np.asarray(prefer).tolist():
            terms, g = self._expr(int(s))
            if len(terms) != 1 or g != 0.0:
                return None
            ((m, t),) = terms.items()
            if t != 1.0:
                return None
            out.append(int(m))
        return out

    def _install(self, slaves, owner, t_mat, m_cols, g) -> None:
        """Register slaves ``x_s = Σ T[s, :] x_{m_cols} + g_s`` and substitute them into older
        expressions (as :meth:`add` does for one joint)."""
        t_csr = t_mat.tocsr()
        new = {}
        for a, s in enumerate(slaves.tolist()):
            lo, hi = t_csr.indptr[a], t_csr.indptr[a + 1]
            cols = m_cols[t_csr.indices[lo:hi]].tolist()
            new[s] = (dict(zip(cols, t_csr.data[lo:hi].tolist(), strict=True)), float(g[a]))
        self._substitute(new)
        for (s, (terms, gs)), jn in zip(new.items(), owner.tolist(), strict=True):
            self.rows[s] = (terms, gs)
            for m in terms:
                self.refs.setdefault(m, set()).add(s)
            self.owner[s] = jn

    def _substitute(self, new: dict[int, tuple[dict[int, float], float]]) -> None:
        """Rewrite every older row that uses one of the ``new`` slaves ``s -> (terms, g)`` in
        the new slaves' masters (keeping the master -> rows references up to date)."""
        for s, (terms_s, g_s) in new.items():
            for old in self.refs.pop(s, set()):
                terms, g_old = self.rows[old]
                coef = terms.pop(s)
                for m, v in terms_s.items():
                    terms[m] = terms.get(m, 0.0) + coef * v
                    self.refs.setdefault(m, set()).add(old)
                self._prune(old, terms)
                self.rows[old] = (terms, g_old + coef * g_s)

    def _prune(self, row: int, terms: dict[int, float]) -> None:
        """Drop terms below rounding relative to the row's largest coefficient.

        Chains of coupled joints (C2) fill B with coefficients that decay geometrically along the
        chain; pruning them as they fall below rounding keeps every row, and the set of rows that
        reference a master, of bounded size, so the elimination stays linear in the chain length.
        """
        if not terms:
            return
        floor = PRUNE_TOL * max(abs(v) for v in terms.values())
        for m in [m for m, v in terms.items() if abs(v) <= floor]:
            del terms[m]
            self.refs.get(m, set()).discard(row)

    def result(self) -> tuple[sp.csr_matrix, np.ndarray, np.ndarray, np.ndarray]:
        """``B (n, n_dof)``, ``b``, master coordinate indices, owning joint per coordinate."""
        masters = np.flatnonzero(self.owner < 0)
        col = np.full(self.n, -1)
        col[masters] = np.arange(masters.size)
        rows, cols, vals = [masters], [np.arange(masters.size)], [np.ones(masters.size)]
        b = np.zeros(self.n)
        for s, (terms, g) in self.rows.items():
            b[s] = g
            keep = [(m, v) for m, v in terms.items() if abs(v) > ZERO_COEFF_TOL]
            rows.append(np.full(len(keep), s))
            cols.append(col[[m for m, _ in keep]].astype(np.int64))
            vals.append(np.array([v for _, v in keep], dtype=float))
        bmat = sp.coo_matrix(
            (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
            shape=(self.n, masters.size),
        ).tocsr()
        return bmat, b, masters, self.owner.copy()


def _bandwidths(a: sp.coo_matrix) -> tuple[int, int]:
    off = a.row - a.col
    return int(max(off.max(initial=0), 0)), int(max(-off.min(initial=0), 0))


def _banded_solve(a: sp.csr_matrix, lo: int, hi: int, rhs: np.ndarray) -> np.ndarray:
    """Solve ``a[lo:hi, lo:hi] y = rhs`` with LAPACK's banded LU (gbsv through scipy)."""
    from scipy.linalg import solve_banded

    sub = a[lo:hi, lo:hi].tocoo()
    kl, ku = _bandwidths(sub)
    ab = np.zeros((kl + ku + 1, hi - lo))
    ab[ku + sub.row - sub.col, sub.col] = sub.data
    return solve_banded((kl, ku), ab, rhs, check_finite=False)


def _windowed_solve(ds: sp.csr_matrix, dm: sp.csc_matrix, r: np.ndarray, block: int = 48):
    """``T = −ds⁻¹ dm`` (sparse, rounding-level entries dropped) and ``g = ds⁻¹ r`` in linear time.

    ``ds`` is banded (band <= :data:`MAX_BAND`, else ``(None, None)``). The columns of ``dm`` are
    taken in blocks; a block's solution decays away from the rows it touches, so it is solved on a
    window of ``pad`` extra rows each side, and the window is accepted when the equations just
    outside it are met to rounding (else ``pad`` doubles, up to the whole system). Every result
    is checked against the full equations ``ds T + dm = 0``.
    """
    m = ds.shape[0]
    kl, ku = _bandwidths(ds.tocoo())
    if max(kl, ku) > MAX_BAND:
        return None, None
    g = _banded_solve(ds, 0, m, r)
    touched = [dm.indices[dm.indptr[j] : dm.indptr[j + 1]] for j in range(dm.shape[1])]
    first = np.array([t.min() if t.size else 0 for t in touched])
    order = np.argsort(first, kind="stable")
    scale = max(float(np.abs(ds.data).max(initial=0.0)), 1e-300)
    rows, cols, vals = [], [], []
    band = max(kl, ku, 1)
    for start in range(0, order.size, block):
        blk = order[start : start + block]
        hit = np.concatenate([touched[j] for j in blk])
        a, b = int(hit.min()), int(hit.max()) + 1
        rhs_full = -dm[:, blk].toarray()
        pad = 32 * band
        while True:
            lo, hi = max(a - pad, 0), min(b + pad, m)
            y = _banded_solve(ds, lo, hi, rhs_full[lo:hi])
            ymax = max(float(np.abs(y).max(initial=0.0)), 1e-300)
            # equations just outside the window (inside, y solves them to rounding); their
            # right-hand side is zero there, the window covering every row the block touches
            out = np.r_[max(lo - band, 0) : lo, hi : min(hi + band, m)]
            res = ds[out][:, lo:hi] @ y
            small = np.abs(res).max(initial=0.0) <= BAND_RESIDUAL_TOL * scale * ymax
            if (lo == 0 and hi == m) or small:
                break
            pad *= 2
        keep = np.abs(y) > BAND_DROP_TOL * ymax
        rr, cc = np.nonzero(keep)
        rows.append(rr + lo)
        cols.append(blk[cc])
        vals.append(y[keep])
    t_mat = sp.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
        shape=(m, dm.shape[1]),
    )
    t_mat = prune_rows(t_mat)
    check = ds @ t_mat + dm
    if np.abs(check.data).max(initial=0.0) > BAND_CHECK_TOL * scale * max(
        np.abs(t_mat.data).max(), 1.0
    ):
        return None, None
    return t_mat, g


def prune_rows(t: sp.csr_matrix) -> sp.csr_matrix:
    """Drop entries below :data:`~solver.tolerances.PRUNE_TOL` times their row's largest (as
    Eliminator._prune)."""
    t = t.tocsr()
    t.sum_duplicates()
    counts = np.diff(t.indptr)
    if not t.nnz:
        return t
    # reduceat needs valid start indices: empty rows (start = nnz) are masked out below
    row_max = np.maximum.reduceat(np.abs(t.data), np.minimum(t.indptr[:-1], t.nnz - 1))
    per_entry = np.repeat(np.where(counts > 0, row_max, 0.0), counts)
    t.data[np.abs(t.data) <= PRUNE_TOL * per_entry] = 0.0
    t.eliminate_zeros()
    return t
