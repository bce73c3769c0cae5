"""Plate edge supports as linear constraints: ``prescribed`` joints on the edge nodes.

Along an edge whose tangent is the node kind ``t`` (``r_x`` for an edge of constant y, ``r_y`` for
one of constant x) and whose cross-edge gradient is ``c`` (the other one), with ``N`` the
reference unit normal at the node:

=============  ================================================================================
``pinned``     r fixed at the edge nodes (point supports; the edge may bow between them)
``simply``     r and r_t fixed: the whole edge curve r(t) is fixed (Hermite interpolation of fixed
               nodal values), rotation about the edge free. Kirchhoff's simple support w = 0
               (plus the in-plane edge displacement, which linear bending does not see)
``clamped``    as ``simply`` and the normal components N·r_c and N·r_xy fixed: the cross-edge
               slope ∂w/∂n = 0 along the whole edge; the in-plane cross-edge stretch stays free.
               N must be a coordinate axis at every edge node (a ``prescribed`` joint fixes global
               components); use ``fixed`` otherwise
``fixed``      every nodal vector fixed (r, r_x, r_y, r_xy): the edge and its tangent plane rigid
=============  ================================================================================

Corner nodes shared by two edges get the union of both sets, one joint per (node, kind), so the
joints are never redundant.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from solver.constraints import Joint
from solver.errors import SolverError

__all__ = ["SUPPORTS", "edge_nodes", "edge_supports", "rectangle_supports"]

SUPPORTS = ("pinned", "simply", "clamped", "fixed")
_AXIS_TOL = 1e-9


def edge_nodes(mesh, axis: int, value: float, tol: float = 1e-9) -> np.ndarray:
    """Nodes whose reference position has ``r[axis] = value`` within ``tol`` (m), sorted.

    Parameters
    ----------
    mesh : solver.mesh.Mesh
    axis : int
        Global coordinate 0, 1 or 2.
    value : float
        Coordinate of the edge (m).
    tol : float
        Absolute tolerance (m).
    """
    r = mesh.nodes[:, mesh.element.node_kinds.index("r"), axis]
    found = np.flatnonzero(np.abs(r - value) <= tol)
    if found.size == 0:
        raise SolverError(f"edge_nodes: no node with r[{axis}] = {value:g} (tolerance {tol:g} m)")
    return found


def _normal_axis(mesh, node: int, name: str) -> int:
    kinds = mesh.element.node_kinds
    n = np.cross(mesh.nodes[node, kinds.index("r_x")], mesh.nodes[node, kinds.index("r_y")])
    n = n / np.linalg.norm(n)
    axis = int(np.argmax(np.abs(n)))
    if abs(abs(n[axis]) - 1.0) > _AXIS_TOL:
        raise SolverError(f"edge_supports: {name}: node {node}: the reference normal "
                          f"{np.round(n, 6).tolist()} is not a coordinate axis; "
                          "clamp it as 'fixed'")
    return axis


def _wanted(mesh, node: int, along: str, support: str, name: str) -> dict[str, set[int]]:
    every = {0, 1, 2}
    want = {"r": set(every)}
    if support in ("simply", "clamped"):
        want[along] = set(every)
    if support == "clamped":
        axis = _normal_axis(mesh, node, name)
        cross = "r_y" if along == "r_x" else "r_x"
        want.setdefault(cross, set()).add(axis)
        want.setdefault("r_xy", set()).add(axis)
    if support == "fixed":
        want = {k: set(every) for k in mesh.element.node_kinds}
    return want


def edge_supports(mesh, edges: Iterable[tuple[np.ndarray, str, str]],
                  name: str = "edge") -> tuple[Joint, ...]:
    """``prescribed`` joints (reference values) for plate edge supports.

    Parameters
    ----------
    mesh : solver.mesh.Mesh
        A ``plate`` mesh.
    edges : iterable of (nodes, along, support)
        ``nodes`` the edge's node indices (:func:`edge_nodes`), ``along`` the node kind tangent to
        the edge (``"r_x"`` or ``"r_y"``), ``support`` one of :data:`SUPPORTS`.
    name : str
        Joint name prefix for messages.

    Returns
    -------
    tuple of Joint
        One joint per (node, kind); append with ``mesh.with_joints``.
    """
    kinds = mesh.element.node_kinds
    if "r_xy" not in kinds:
        raise SolverError(f"edge_supports: needs a plate mesh, got {mesh.element.name}")
    per_node: dict[int, dict[str, set[int]]] = {}
    for nodes, along, support in edges:
        if support not in SUPPORTS:
            raise SolverError(f"edge_supports: unknown support {support!r}, expected {SUPPORTS}")
        if along not in ("r_x", "r_y"):
            raise SolverError(f"edge_supports: along must be 'r_x' or 'r_y', got {along!r}")
        for node in np.asarray(nodes, dtype=int).reshape(-1):
            slot = per_node.setdefault(int(node), {})
            for kind, comps in _wanted(mesh, int(node), along, support, name).items():
                slot.setdefault(kind, set()).update(comps)
    return tuple(
        Joint("prescribed", (node,), kinds=(kind,), components=tuple(sorted(comps)),
              name=f"{name} node {node} {kind}")
        for node, slot in sorted(per_node.items())
        for kind, comps in ((k, slot[k]) for k in kinds if k in slot)
    )


def rectangle_supports(mesh, support: str, tol: float = 1e-9) -> tuple[Joint, ...]:
    """The same ``support`` on all four edges of a flat rectangular plate in a z = const plane
    (``Mesh.rectangle``): edges of constant y run along ``r_x``, edges of constant x along
    ``r_y``."""
    r = mesh.nodes[:, mesh.element.node_kinds.index("r")]
    lo, hi = r.min(axis=0), r.max(axis=0)
    edges = [(edge_nodes(mesh, 1, v, tol), "r_x", support) for v in (lo[1], hi[1])]
    edges += [(edge_nodes(mesh, 0, v, tol), "r_y", support) for v in (lo[0], hi[0])]
    return edge_supports(mesh, edges, name=f"{support} edge")
