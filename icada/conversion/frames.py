"""Nodal vectors of curve meshes per element type, with cross-section gradients for beams.

Cables carry ``(r, r_x)``. Beams add unit cross-section gradients: planar ``r_y`` = the in-plane
unit normal (``r_x`` turned by +90°); spatial ``r_y, r_z`` from a rotation-minimising frame carried
from node to node by the smallest rotation between successive tangents (for a planar curve in space
``r_z`` stays the plane normal). The reference configuration is the stress-free state, so these
need not be orthogonal to ``r_x`` where the parameterisation is not arc length.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from icada.conversion.curves import EntityMesh
from icada.tolerances import PLANAR_TOL
from solver.kinematics import tangent_frame

__all__ = ["node_vectors", "oriented_normal", "transport_frames"]

FloatArray = NDArray[np.float64]


def _unit(v: FloatArray) -> FloatArray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def oriented_normal(normal: FloatArray, centred: FloatArray) -> FloatArray:
    """The plane normal ``normal (3,)`` with a sense fixed by the points ``centred (m, 3)``
    (their mean removed) rather than by the SVD that found it: its sign there is arbitrary and
    flips with round-off (one curve moved along the normal could come out with the other sense).
    The sense is the points' circulation (right-hand rule, polygon closed back to its start);
    for a polygon of no area, the normal's largest component is positive."""
    area = np.cross(centred, np.roll(centred, -1, axis=0)).sum(axis=0)
    a = float(area @ normal)
    if abs(a) > 1e-9 * float(np.sum(centred * centred)):
        return normal if a > 0 else -normal
    return normal if normal[np.argmax(np.abs(normal))] > 0 else -normal


def _initial_normal(t0: FloatArray, points: FloatArray) -> FloatArray:
    """A unit normal at the first node: in-plane for planar point sets, else any ⊥ t0."""
    centred = points - points.mean(axis=0)
    if points.shape[0] >= 3:
        _, s, vt = np.linalg.svd(centred, full_matrices=False)
        if s[-1] <= PLANAR_TOL * max(s[0], 1e-300) and s[1] > PLANAR_TOL * s[0]:
            # r_y in the plane (up = plane normal × t0), so r_z = t0 × r_y is the plane normal
            n = oriented_normal(vt[2], centred)
            return tangent_frame(t0, np.cross(n, t0))[1]
    # the binormal of the default frame (t0 × its reference axis), as converted meshes always had
    return tangent_frame(t0)[2]


def _rotate_min(v: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """Rotate ``v`` by the smallest rotation taking unit ``a`` to unit ``b`` (Rodrigues)."""
    k = np.cross(a, b)
    s, c = np.linalg.norm(k), float(np.dot(a, b))
    if s < 1e-15:
        return v
    k = k / s
    return v * c + np.cross(k, v) * s + k * np.dot(k, v) * (1 - c)


def transport_frames(tangents: FloatArray, points: FloatArray) -> FloatArray:
    """Rotation-minimising unit normals ``(n, 3)`` along a node sequence.

    Parameters
    ----------
    tangents : (n, 3) float
        Node tangents (any length), in chain order.
    points : (m, 3) float
        Points of the curve (to detect a plane).
    """
    t = _unit(tangents)
    n = np.empty_like(t)
    n[0] = _initial_normal(t[0], points)
    # a recurrence over the node sequence (each frame depends on the previous one)
    for k in range(1, t.shape[0]):
        v = _rotate_min(n[k - 1], t[k - 1], t[k])
        v = v - np.dot(v, t[k]) * t[k]
        n[k] = _unit(v)
    return n


def node_vectors(element: str, mesh: EntityMesh) -> FloatArray:
    """Reference nodal vectors ``(n_nodes, n_kinds, dim)`` of one entity for ``element``."""
    r, rx = mesh.r, mesh.rx
    if element in ("cable2d", "cable3d"):
        return np.stack([r, rx], axis=1)
    if element == "beam2d":
        return np.stack([r, rx, tangent_frame(rx)[:, 1]], axis=1)
    if element == "beam3d":
        order = _chain_order(mesh)
        ny = np.empty_like(r)
        ny[order] = transport_frames(rx[order], r)
        return np.stack([r, rx, ny, tangent_frame(rx, ny, "beam3d frame")[:, 2]], axis=1)
    raise ValueError(f"no nodal layout for element {element!r}")


def _chain_order(mesh: EntityMesh) -> NDArray[np.int_]:
    """Node numbers in chain order (each node once; a shared seam node appears first)."""
    seq = np.column_stack([mesh.conn[:, 0], mesh.conn[:, 1]]).ravel()
    _, first = np.unique(seq, return_index=True)
    return seq[np.sort(first)]
