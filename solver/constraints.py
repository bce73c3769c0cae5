"""Linear joint constraints between ANCF node coordinates, eliminated once to ``e = B q + b``.

Joint kinds (thesis §2.4, §3.2–3.4, §4.3); ``i`` is the first node of a joint, ``j`` the second:

=================  ===========================================================================
``pin``            r_j = r_i (planar pin, Eq. 2.11)
``spherical``      r_j = r_i (Eq. 4.1; same equations as ``pin``, kept for the record)
``spatial_pin``    r_j = r_i, r_α,j = r_α,i for the pin axis α (Eq. 3.10/4.3) along ANY global
                   direction through the gradient tensor transformation (Eq. 3.11)
``rigid``          r_j = r_i, [r_x r_y (r_z)]_j = [r_x r_y (r_z)]_i A with the constant A of the
                   reference (Eq. 3.7); planar cables: r_x,j = A r_x,i with A a scaled rotation
``c1``             all nodal vectors equal (what node sharing does)
``c2``             ∂²r/∂x² of the centre line continuous between two line elements (Eq. 2.10)
``eb_pin``         r_j = r_i and the α-th global component of r_x equal (Euler–Bernoulli pin,
Eq. 4.2)
``belt``           r_j = r_i, r_y,j = r_y,i (the C⁰/C¹ belt joint of §3.4)
``prescribed``     chosen coordinates of one node fixed to values (default: the reference values)
=================  ===========================================================================

Elimination is master–slave: each joint's equations ``C x = c`` are rewritten in the current
independent coordinates, a non-singular block is chosen (preferring the joint's natural slaves), and
the slaves ``x_S = T x_M + g`` are substituted everywhere. Runs of consecutive C² joints are
eliminated in one banded step instead (linear in the chain length, same result; see
``_Eliminator.add_batch``). Redundant or inconsistent joints raise
:class:`~solver.errors.SolverError` naming the joint.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from solver.elements.base import Element
from solver.errors import SolverError
from solver.tolerances import (
    AXIS_COS_TOL,
    BAND_CHECK_TOL,
    BAND_DROP_TOL,
    BAND_RESIDUAL_TOL,
    CONSISTENCY_TOL,
    PRUNE_TOL,
    RANK_TOL,
    REFERENCE_TOL,
    ZERO_COEFF_TOL,
)

__all__ = ["JOINT_KINDS", "Joint", "LinearConstraints", "build_constraints"]

JOINT_KINDS = (
    "pin",
    "spherical",
    "spatial_pin",
    "rigid",
    "c1",
    "c2",
    "eb_pin",
    "belt",
    "prescribed",
)
#: Runs of at least this many consecutive C2 joints are eliminated together (_Eliminator.add_batch).
_BATCH_MIN = 4
#: Largest band (rows) of a C2 run's slave block that the windowed banded solve accepts.
_MAX_BAND = 64


@dataclass(frozen=True)
class Joint:
    """One joint record.

    Parameters
    ----------
    kind : str
        One of :data:`JOINT_KINDS`.
    nodes : tuple of int
        Global node indices ``(i, j)``; ``(node,)`` for ``prescribed``; for ``c2`` the shared
        (or C¹-connected) node pair, may be empty.
    elements : tuple of int
        ``(element_i, element_j)`` for ``c2`` (node B of i meets node A of j); informative
        otherwise.
    axis : tuple of float
        ``spatial_pin``: global direction of the pin axis; ``eb_pin``: ``(α,)`` component index.
    kinds, components : tuple
        ``prescribed``: node kinds (default all) and components (default all).
    values : tuple of float or None
        ``prescribed``: values in the order (kind, component); None = reference values.
    name : str
        Label used in error messages.
    """

    kind: str
    nodes: tuple[int, ...] = ()
    elements: tuple[int, ...] = ()
    axis: tuple[float, ...] = ()
    kinds: tuple[str, ...] = ()
    components: tuple[int, ...] = ()
    values: tuple[float, ...] | None = None
    name: str = ""

    def __post_init__(self) -> None:
        if self.kind not in JOINT_KINDS:
            raise SolverError(
                f"joint {self.label}: unknown kind {self.kind!r}, expected one of {JOINT_KINDS}"
            )
        for key in ("nodes", "elements", "axis", "kinds", "components"):
            object.__setattr__(self, key, tuple(getattr(self, key)))
        if self.values is not None:
            object.__setattr__(self, "values", tuple(float(v) for v in self.values))
        need = {"prescribed": 1, "c2": None}.get(self.kind, 2)
        if need is not None and len(self.nodes) != need:
            raise SolverError(
                f"joint {self.label}: {self.kind} needs {need} node(s), got {self.nodes}"
            )
        if self.kind == "c2" and len(self.elements) != 2:
            raise SolverError(
                f"joint {self.label}: c2 needs two elements (i, j), got {self.elements}"
            )
        if self.kind == "spatial_pin" and len(self.axis) != 3:
            raise SolverError(f"joint {self.label}: spatial_pin needs a 3-D axis, got {self.axis}")
        if self.kind == "eb_pin" and (len(self.axis) != 1 or self.axis[0] not in (0, 1, 2)):
            raise SolverError(f"joint {self.label}: eb_pin needs axis=(α,) with α in 0, 1, 2")

    @property
    def label(self) -> str:
        """Name, or kind and nodes, for messages."""
        return self.name or f"{self.kind}{tuple(self.nodes) or tuple(self.elements)}"

    def to_dict(self) -> dict:
        """Plain-JSON form (used by the HDF5 mesh format)."""
        return {
            "kind": self.kind,
            "nodes": list(self.nodes),
            "elements": list(self.elements),
            "axis": list(self.axis),
            "kinds": list(self.kinds),
            "components": list(self.components),
            "values": None if self.values is None else list(self.values),
            "name": self.name,
        }

    @classmethod
    def from_dict(cls, d: dict) -> Joint:
        """Inverse of :meth:`to_dict`."""
        return cls(**{k: (tuple(v) if isinstance(v, list) else v) for k, v in d.items()})


@dataclass(frozen=True)
class LinearConstraints:
    """Eliminated constraints ``e = B q + b``.

    Attributes
    ----------
    B : scipy.sparse.csr_matrix, shape (n_coordinates, n_dof)
    b : ndarray, shape (n_coordinates,)
    masters : ndarray of int, shape (n_dof,)
        Coordinate index of each independent coordinate (``q = e[masters]``).
    slave_joint : ndarray of int, shape (n_coordinates,)
        Index in ``joints`` of the joint that eliminated each coordinate, −1 for masters.
    joints : tuple of Joint
    joint_elements : tuple of tuple of int
        For each joint, the elements that use its nodes (or its ``elements`` for ``c2``).
    """

    B: sp.csr_matrix
    b: np.ndarray
    masters: np.ndarray
    slave_joint: np.ndarray
    joints: tuple[Joint, ...] = field(default=())
    joint_elements: tuple[tuple[int, ...], ...] = field(default=())

    def __post_init__(self) -> None:
        n, m = self.B.shape
        if self.b.shape != (n,) or self.masters.shape != (m,) or self.slave_joint.shape != (n,):
            raise SolverError(
                "LinearConstraints: inconsistent shapes of B, b, masters, slave_joint"
            )

    def slaves_of(self, joint: int) -> np.ndarray:
        """Coordinate indices eliminated by joint number ``joint`` (rows of B it produced)."""
        return np.flatnonzero(self.slave_joint == joint)

    def kind_of_coordinates(self) -> np.ndarray:
        """Joint kind that eliminated each coordinate, ``""`` for masters, ``(n_coordinates,)``."""
        kinds = np.array([""] + [j.kind for j in self.joints], dtype=object)
        return kinds[self.slave_joint + 1]

    @property
    def n_coordinates(self) -> int:
        """Number of mesh nodal coordinates."""
        return self.B.shape[0]

    @property
    def n_dof(self) -> int:
        """Number of independent coordinates."""
        return self.B.shape[1]

    def expand(self, q: np.ndarray) -> np.ndarray:
        """``e = B q + b`` for ``q (n_dof,)`` or ``(n_dof, k)``."""
        return self.B @ q + (self.b if np.ndim(q) == 1 else self.b[:, None])

    def reduce(self, e: np.ndarray) -> np.ndarray:
        """Independent coordinates of a configuration that satisfies the constraints."""
        return np.asarray(e)[self.masters]

    def residual(self, e: np.ndarray) -> float:
        """``max |B e[masters] + b − e|``: zero iff ``e`` satisfies every joint."""
        return float(np.abs(self.expand(self.reduce(e)) - e).max(initial=0.0))

    def joints_json(self) -> str:
        """Joint records as a JSON string."""
        return json.dumps([j.to_dict() for j in self.joints])


# ------------------------------------------------------------------------------------ equations
class _Layout:
    """Index arithmetic and reference data shared by the equation builders."""

    def __init__(self, element, nodes0, connectivity, sizes):
        self.el, self.x0 = element, nodes0
        self.conn, self.sizes = connectivity, sizes
        self.nk, self.d = nodes0.shape[1], nodes0.shape[2]

    def idx(self, node: int, kind: str) -> np.ndarray:
        """Coordinate indices (d,) of one nodal vector."""
        k = self.el.node_kinds.index(kind)
        return (node * self.nk + k) * self.d + np.arange(self.d)

    def grads(self, node: int) -> list[str]:
        return [k for k in ("r_x", "r_y", "r_z") if k in self.el.node_kinds][: self.d]

    def second_at_ends(self) -> np.ndarray:
        """∂²S/∂x² of every line element at x = l and x = 0, ``(n_el, 2, n_shape)`` (one call,
        cached: a C² chain needs it for every joint)."""
        if not hasattr(self, "_second"):
            x = np.zeros((self.sizes.shape[0], 2, 3))
            x[:, 0, 0] = self.sizes
            self._second = self.el.shape_second(x, self.sizes)[:, :, 0, 0]
        return self._second

    def g0(self, node: int) -> np.ndarray:
        """Reference gradient matrix [r_x r_y (r_z)] of a node (d, n_grad)."""
        return np.stack([self.x0[node, self.el.node_kinds.index(k)] for k in self.grads(node)], 1)


def _equal(lay: _Layout, j: Joint, kinds) -> tuple:
    """Equations ``v_j − v_i = 0`` for each kind; slaves: the j copy."""
    ni, nj = j.nodes
    rows = [(lay.idx(nj, k), lay.idx(ni, k)) for k in kinds]
    idx = np.concatenate([np.concatenate([a, b]) for a, b in rows])
    m, d = len(kinds), lay.d
    c = np.zeros((m * d, idx.size))
    for r in range(m):
        c[r * d : (r + 1) * d, 2 * r * d : (2 * r + 1) * d] = np.eye(d)
        c[r * d : (r + 1) * d, (2 * r + 1) * d : (2 * r + 2) * d] = -np.eye(d)
    return idx, c, np.zeros(m * d), np.concatenate([a for a, _ in rows])


def _refuse(lay: _Layout, j: Joint, what: str, better: str) -> SolverError:
    return SolverError(
        f"joint {j.label}: {lay.el.name} cannot express {what} linearly and invariantly; "
        f"use {better}"
    )


def _gradient_map(lay: _Layout, j: Joint, a: np.ndarray, b: np.ndarray, kinds_i, kinds_j) -> tuple:
    """Equations ``G_j b = G_i a`` (rows over components; columns a, b combine nodal gradients)."""
    ni, nj = j.nodes
    d = lay.d
    idx_i = np.concatenate([lay.idx(ni, k) for k in kinds_i])
    idx_j = np.concatenate([lay.idx(nj, k) for k in kinds_j])
    n_eq = a.shape[1]
    c = np.zeros((n_eq * d, idx_i.size + idx_j.size))
    for q in range(n_eq):
        c[q * d : (q + 1) * d, : idx_i.size] = -np.kron(a[:, q], np.eye(d))
        c[q * d : (q + 1) * d, idx_i.size :] = np.kron(b[:, q], np.eye(d))
    return np.concatenate([idx_i, idx_j]), c, np.zeros(n_eq * d), idx_j


def _stack(*eqs) -> tuple:
    idx = np.concatenate([e[0] for e in eqs])
    c = np.zeros((sum(e[1].shape[0] for e in eqs), idx.size))
    r0 = c0 = 0
    for e in eqs:  # block diagonal (a handful of blocks)
        c[r0 : r0 + e[1].shape[0], c0 : c0 + e[1].shape[1]] = e[1]
        r0, c0 = r0 + e[1].shape[0], c0 + e[1].shape[1]
    return idx, c, np.concatenate([e[2] for e in eqs]), np.concatenate([e[3] for e in eqs])


def _spatial_pin(lay: _Layout, j: Joint, kinds_extra=()) -> tuple:
    axis = np.asarray(j.axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    el, (ni, nj) = lay.el, j.nodes
    if el.dim != 3:
        raise SolverError(
            f"joint {j.label}: spatial_pin needs a 3-D element, got {el.name}; use pin"
        )
    if not el.fully_parameterised:
        # a cable can only carry its own x direction: axis ∥ r_x at both nodes (then it is C1-like)
        t = [lay.x0[n, 1] / np.linalg.norm(lay.x0[n, 1]) for n in (ni, nj)]
        if not all(abs(abs(ti @ axis) - 1) < AXIS_COS_TOL for ti in t):
            raise _refuse(lay, j, "a pin about an axis other than the cable axis", "beam3d")
    kinds = lay.grads(ni)
    # Eq. 3.11: r_α = [r_x r_y r_z] a with a = G0⁻¹ n (so that r_α0 = n at both nodes)
    solve = np.linalg.solve if el.fully_parameterised else _lstsq
    a_i = solve(lay.g0(ni), axis)[:, None]
    a_j = solve(lay.g0(nj), axis)[:, None]
    return _stack(_equal(lay, j, ["r"]), _gradient_map(lay, j, a_i, a_j, kinds, kinds))


def _lstsq(a: np.ndarray, y: np.ndarray) -> np.ndarray:
    return np.linalg.lstsq(a, y, rcond=None)[0]


def _rigid(lay: _Layout, j: Joint) -> tuple:
    el, (ni, nj) = lay.el, j.nodes
    if el.fully_parameterised:
        kinds = lay.grads(ni)
        g_i, g_j = lay.g0(ni), lay.g0(nj)
        a = np.linalg.solve(g_i, g_j)  # G_j = G_i A  (Eq. 3.7)
        return _stack(
            _equal(lay, j, ["r"]), _gradient_map(lay, j, a, np.eye(len(kinds)), kinds, kinds)
        )
    if el.name == "cable2d":
        # r_x,j = A r_x,i with A the scaled rotation taking R_x,i to R_x,j; it commutes with every
        # planar rotation, so the condition is invariant under rigid motions in the plane
        ti, tj = lay.x0[ni, 1], lay.x0[nj, 1]
        z = complex(*tj) / complex(*ti)
        rot = np.array([[z.real, -z.imag], [z.imag, z.real]])
        idx = np.concatenate([lay.idx(ni, "r_x"), lay.idx(nj, "r_x")])
        grad = (idx, np.hstack([-rot, np.eye(2)]), np.zeros(2), lay.idx(nj, "r_x"))
        return _stack(_equal(lay, j, ["r"]), grad)
    # 3-D: a relation invariant under every rotation has scalar coefficients (the commutant of
    # SO(3)); gradient-deficient nodes span only the tangent line/plane, so no such relation can
    # carry a different tangent plane (a crease or kink) rigidly from node i to node j
    if el.name == "plate":
        better = "belt or pin (no fully parameterised plate element with r_z exists)"
    else:
        better = "beam3d" if el.dim == 3 else "beam2d or cable2d"
    raise _refuse(lay, j, "a rigid (structural) junction", better)


def _c2(lay: _Layout, j: Joint) -> tuple:
    el = lay.el
    if el.size_width != 1:
        raise SolverError(f"joint {j.label}: c2 is defined for line elements, not {el.name}")
    ei, ej = j.elements
    d = lay.d
    # r_xx of the centre line at x = l (element i) and x = 0 (element j), Eq. 2.10
    second = lay.second_at_ends()
    s_i, s_j = second[ei, 0], second[ej, 1]
    comps = np.arange(d)
    nk = lay.nk

    def gidx(e):
        kinds = np.arange(nk)
        return ((lay.conn[e][:, None, None] * nk + kinds[None, :, None]) * d + comps).ravel()

    idx = np.concatenate([gidx(ei), gidx(ej)])
    c = np.hstack([np.kron(s_i, np.eye(d)), -np.kron(s_j, np.eye(d))])
    # slave: r_x at the shared node. Its coefficient 4/l_i + 4/l_j dominates those of the
    # neighbouring slopes (2/l_i, 2/l_j), so a chain of C2 joints eliminates like the diagonally
    # dominant tridiagonal system of cubic-spline slopes (coefficients decay along the chain).
    # The far node's r_x would instead follow a recurrence with root -2-sqrt(3): B grows as 3.73^n.
    slaves = lay.idx(int(lay.conn[ej][0]), "r_x")
    return idx, c, np.zeros(d), slaves


def _eb_pin(lay: _Layout, j: Joint) -> tuple:
    ni, nj = j.nodes
    a = int(j.axis[0])
    if a >= lay.d:
        raise SolverError(f"joint {j.label}: eb_pin axis {a} exceeds the dimension {lay.d}")
    ii, jj = lay.idx(ni, "r_x")[a], lay.idx(nj, "r_x")[a]
    comp = (np.array([ii, jj]), np.array([[-1.0, 1.0]]), np.zeros(1), np.array([jj]))
    return _stack(_equal(lay, j, ["r"]), comp)


def _prescribed(lay: _Layout, j: Joint) -> tuple:
    (node,) = j.nodes
    kinds = j.kinds or lay.el.node_kinds
    comps = np.array(j.components or range(lay.d))
    if any(k not in lay.el.node_kinds for k in kinds) or np.any((comps < 0) | (comps >= lay.d)):
        raise SolverError(
            f"joint {j.label}: kinds {kinds} / components {tuple(comps)} not in {lay.el.name}"
        )
    idx = np.concatenate([lay.idx(node, k)[comps] for k in kinds])
    vals = lay.x0.reshape(-1)[idx] if j.values is None else np.asarray(j.values)
    if vals.shape != idx.shape:
        raise SolverError(f"joint {j.label}: {idx.size} values expected, got {vals.size}")
    return idx, np.eye(idx.size), vals, idx


def _equations(lay: _Layout, j: Joint) -> tuple:
    kinds = lay.el.node_kinds
    if any(n < 0 or n >= lay.x0.shape[0] for n in j.nodes):
        raise SolverError(
            f"joint {j.label}: node index out of range (mesh has {lay.x0.shape[0]} nodes)"
        )
    if j.kind in ("pin", "spherical"):
        return _equal(lay, j, ["r"])
    if j.kind == "c1":
        return _equal(lay, j, list(kinds))
    if j.kind == "belt":
        if "r_y" not in kinds:
            raise _refuse(lay, j, "r_y continuity (belt joint)", "beam3d")
        return _equal(lay, j, ["r", "r_y"])
    if j.kind == "spatial_pin":
        return _spatial_pin(lay, j)
    if j.kind == "rigid":
        return _rigid(lay, j)
    if j.kind == "c2":
        return _c2(lay, j)
    if j.kind == "eb_pin":
        return _eb_pin(lay, j)
    return _prescribed(lay, j)


# ---------------------------------------------------------------------------------- elimination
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


class _Eliminator:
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


def _checked(lay: _Layout, joint: Joint, x0: np.ndarray) -> tuple:
    """The joint's equations, after checking that the reference satisfies them."""
    idx, c, rhs, prefer = _equations(lay, joint)
    if np.abs(c @ x0[idx] - rhs).max() > REFERENCE_TOL * max(1.0, np.abs(x0[idx]).max()):
        raise SolverError(f"joint {joint.label}: the reference configuration does not satisfy it")
    return idx, c, rhs, prefer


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

    ``ds`` is banded (band <= :data:`_MAX_BAND`, else ``(None, None)``). The columns of ``dm`` are
    taken in blocks; a block's solution decays away from the rows it touches, so it is solved on a
    window of ``pad`` extra rows each side, and the window is accepted when the equations just
    outside it are met to rounding (else ``pad`` doubles, up to the whole system). Every result
    is checked against the full equations ``ds T + dm = 0``.
    """
    m = ds.shape[0]
    kl, ku = _bandwidths(ds.tocoo())
    if max(kl, ku) > _MAX_BAND:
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
    t_mat = _prune_rows(t_mat)
    check = ds @ t_mat + dm
    if np.abs(check.data).max(initial=0.0) > BAND_CHECK_TOL * scale * max(
        np.abs(t_mat.data).max(), 1.0
    ):
        return None, None
    return t_mat, g


def _prune_rows(t: sp.csr_matrix) -> sp.csr_matrix:
    """Drop entries below :data:`~solver.tolerances.PRUNE_TOL` times their row's largest (as
    _Eliminator._prune)."""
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


def build_constraints(
    element: Element,
    nodes0: np.ndarray,
    connectivity: np.ndarray,
    sizes: np.ndarray,
    joints: tuple[Joint, ...] | list[Joint] = (),
) -> LinearConstraints:
    """Eliminate ``joints`` to ``e = B q + b`` (B sparse, built from an independent set).

    Parameters
    ----------
    element : Element
    nodes0 : ndarray, shape (n_nodes, n_kinds, dim)
        Reference nodal vectors (the reference must satisfy every joint).
    connectivity : ndarray of int, shape (n_el, n_nodes_per_el)
    sizes : ndarray, shape (n_el,) or (n_el, 2)
    joints : sequence of Joint

    Returns
    -------
    LinearConstraints
    """
    lay = _Layout(element, nodes0, connectivity, sizes)
    n = nodes0.size
    x0 = nodes0.reshape(-1)
    elim = _Eliminator(n)
    joints = tuple(joints)
    jn = 0
    while jn < len(joints):
        end = jn
        while end < len(joints) and joints[end].kind == "c2":
            end += 1
        if end - jn >= _BATCH_MIN:  # a run of C2 joints: one banded elimination (linear time)
            eqs = [_checked(lay, joints[k], x0) for k in range(jn, end)]
            if elim.add_batch(list(range(jn, end)), eqs):
                jn = end
                continue
            # a closed chain (seam joint last) is banded without its last joint, which then
            # touches only the rows near both ends of the chain
            if elim.add_batch(list(range(jn, end - 1)), eqs[:-1]):
                elim.add(end - 1, joints[end - 1].label, *eqs[-1])
                jn = end
                continue
            for k, eq in zip(range(jn, end), eqs, strict=True):  # not banded: one by one
                elim.add(k, joints[k].label, *eq)
            jn = end
            continue
        elim.add(jn, joints[jn].label, *_checked(lay, joints[jn], x0))
        jn += 1
    bmat, b, masters, owner = elim.result()
    conn = np.asarray(connectivity)
    node_elements: dict[int, set[int]] = {}
    for e, n in zip(
        np.repeat(np.arange(conn.shape[0]), conn.shape[1]).tolist(),
        conn.ravel().tolist(),
        strict=True,
    ):
        node_elements.setdefault(n, set()).add(e)
    used = tuple(
        tuple(int(e) for e in j.elements)
        if j.kind == "c2"
        else tuple(sorted(set().union(*(node_elements.get(n, set()) for n in j.nodes))))
        for j in joints
    )
    return LinearConstraints(bmat, b, masters, owner, tuple(joints), used)
