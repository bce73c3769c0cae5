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
``solver.elimination.Eliminator.add_batch``). Redundant or inconsistent joints raise
:class:`~solver.errors.SolverError` naming the joint.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from solver.elements.base import Element
from solver.elimination import Eliminator
from solver.errors import SolverError
from solver.tolerances import (
    AXIS_COS_TOL,
    REFERENCE_TOL,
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
#: Runs of at least this many consecutive C2 joints are eliminated together (Eliminator.add_batch).
_BATCH_MIN = 4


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
def _checked(lay: _Layout, joint: Joint, x0: np.ndarray) -> tuple:
    """The joint's equations, after checking that the reference satisfies them."""
    idx, c, rhs, prefer = _equations(lay, joint)
    if np.abs(c @ x0[idx] - rhs).max() > REFERENCE_TOL * max(1.0, np.abs(x0[idx]).max()):
        raise SolverError(f"joint {joint.label}: the reference configuration does not satisfy it")
    return idx, c, rhs, prefer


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
    elim = Eliminator(n)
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
