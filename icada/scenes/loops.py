"""Mesh options of ``[geometry]`` for belts and chains: section frames along an axis, interface
joints at every element end, and a prestretched reference (docs/scenes.md, thesis §3.4).

* :func:`axis_frames` — the frame at every node becomes ``(t, a, t × a)``: the unit tangent, the
  given axis made normal to it (a belt's pulley axis: the thesis's r_y) and the normal across
  the thickness (key ``axis``). The converter's own frame keeps r_y in the curve's plane.
* :func:`interface_joints` — every element gets its own node copies, and every interface (a
  shared node or a kink the converter pinned) a ``belt`` joint: r and r_y shared, r_x and r_z
  free to jump (the C⁰/C¹ belt joint of §3.4; a chain's links; key ``connection = "c0c1"``).
* :func:`prestretched` — the stress-free reference is the geometry scaled by ``1/(1 + p)`` about
  the origin, and the structure starts on the geometry (key ``[initial] prestretch``).
"""

from __future__ import annotations

import numpy as np

from icada.errors import SceneError

__all__ = ["axis_frames", "interface_joints", "loop_order", "prestretched"]

#: Element ends closer than this [m] meet (the converter writes the shared ends exactly).
_MEET = 1e-9


def _frames(t: np.ndarray, axis: np.ndarray, label: str) -> np.ndarray:
    """``(k, 3, 3)`` rows r_x, r_y, r_z of the orthonormal frames at unit tangents ``t (k, 3)``."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    along = t @ a
    if np.max(np.abs(along), initial=0.0) > 1.0 - 1e-6:
        raise SceneError(f"{label}: [geometry] axis {tuple(axis)} is along the centre line: "
                         "it must cross it")
    ey = a[None, :] - along[:, None] * t  # the axis made normal to each tangent (exact if normal)
    ey = ey / np.linalg.norm(ey, axis=1)[:, None]
    return np.stack([t, ey, np.cross(t, ey)], axis=1)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1)[..., None]


def axis_frames(mesh, axis, label: str):
    """``mesh`` (a converted ``beam3d`` mesh) with the frame ``(t, a⊥, t × a⊥)`` at every node.

    The position and the element lengths stay; the nodal gradients become the unit tangent, the
    axis ``a`` made normal to it and their cross product (an orthonormal section frame, so the
    section's y axis runs along ``a``: the pulley axis of a belt).
    """
    from dataclasses import replace

    nodes = np.array(mesh.nodes, dtype=float)
    nodes[:, 1:4] = _frames(_unit(nodes[:, 1]), axis, label)
    return replace(mesh, nodes=nodes)


def loop_order(rA: np.ndarray, rB: np.ndarray, label: str) -> np.ndarray:
    """Element order along one closed loop, from element 0 (each element's end meets the next
    element's start)."""
    n, order = rA.shape[0], [0]
    for _ in range(n - 1):
        nxt = np.flatnonzero(np.linalg.norm(rA - rB[order[-1]], axis=1) < _MEET)
        if nxt.size != 1:
            raise SceneError(f"{label}: [geometry] connection 'c0c1' needs the centre line to be "
                             "one closed loop of elements running one way")
        order.append(int(nxt[0]))
    if np.linalg.norm(rB[order[-1]] - rA[order[0]]) > _MEET or len(set(order)) != n:
        raise SceneError(f"{label}: [geometry] connection 'c0c1' needs a closed centre line")
    return np.array(order)


def interface_joints(mesh, axis, label: str):
    """The closed loop of ``mesh`` with its own nodes per element and a ``belt`` joint (r and r_y
    shared) at every interface, frames along ``axis`` (:func:`axis_frames`).

    Elements are numbered along the loop from element 0; nodes ``k`` (start) and ``n + k``
    (end) belong to element ``k``; joint ``k`` joins the end of element ``k`` to the start of the
    next. The converter's joints at the interfaces (pins at kinks) are replaced.
    """
    from solver.constraints import Joint
    from solver.mesh import Mesh

    conn = mesh.connectivity
    rA, rB = mesh.nodes[conn[:, 0], 0], mesh.nodes[conn[:, 1], 0]
    order = loop_order(rA, rB, label)
    n = order.size
    tA = _unit(mesh.nodes[conn[:, 0], 1])[order]
    tB = _unit(mesh.nodes[conn[:, 1], 1])[order]
    start = np.concatenate([rA[order, None], _frames(tA, axis, label)], axis=1)
    end = np.concatenate([rB[order, None], _frames(tB, axis, label)], axis=1)
    nodes = np.concatenate([start, end])
    joints = tuple(Joint("belt", (n + k, (k + 1) % n), name=f"interface {k}") for k in range(n))
    return Mesh(mesh.element, nodes, np.c_[np.arange(n), n + np.arange(n)], mesh.sizes[order],
                joints)


def prestretched(mesh, p: float):
    """``(mesh, e_init)``: the reference of ``mesh`` scaled by ``1/(1 + p)`` about the origin
    (positions and element lengths; the gradients keep their direction and length), and the
    initial nodal coordinates ``(1 + p)`` times the new reference: the given geometry.

    On a cable the initial field is then ``(1 + p)`` times the reference's at every material
    point, so the axial stretch ``|r_x| / |X_x| = 1 + p`` is uniform, spans and wraps alike.
    """
    from dataclasses import replace

    s = 1.0 + p
    nodes = np.array(mesh.nodes, dtype=float)
    nodes[:, 0] = nodes[:, 0] / s
    ref = replace(mesh, nodes=nodes, sizes=np.asarray(mesh.sizes) / s)
    return ref, s * ref.e0
