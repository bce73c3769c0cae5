"""Cubic Bézier chains -> ANCF line-element nodes, connectivity, sizes and joints.

Per entity one global reparameterisation ``x = c (u − u_a)`` with ``c = arc length / parameter
length`` (so |r_x| ≈ 1 on average); element sizes are ``l_e = c Δu_e``, and the Bézier → ANCF map of
reference §1.1 (``r_A = P0``, ``r_xA = 3(P1 − P0)/l``, ``r_B = P3``, ``r_xB = 3(P3 − P2)/l``) gives
equal gradients on both sides of every break where the B-spline is C¹, so the node is shared there.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from icada.conversion.segments import CubicSegments
from icada.errors import ConversionError
from icada.tolerances import ANGLE_TOL_DEG

__all__ = ["Break", "EntityMesh", "classify_breaks", "entity_nodes", "rows_matrix"]

FloatArray = NDArray[np.float64]
_C1_RTOL = 1e-9


@dataclass(frozen=True)
class Break:
    """One interior break (or the seam) of an entity after conversion.

    ``kind`` is ``"c2"`` (shared node + Eq. 2.10), ``"c1"`` (shared node), ``"g1"`` (tangent
    directions equal, speeds differ: separate nodes + structural joint) or ``"kink"``.
    """

    u: float
    kind: str
    angle_deg: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in ("c2", "c1", "g1", "kink"):
            raise ConversionError(f"break at u={self.u:g}: unknown kind {self.kind!r}")


@dataclass(frozen=True, eq=False)
class EntityMesh:
    """Nodes of one entity: per-node r and r_x, element end nodes, sizes, breaks and seam."""

    id: str
    scale: float
    r: FloatArray  # (n_nodes, d)
    rx: FloatArray  # (n_nodes, d)
    conn: NDArray[np.int_]  # (n_el, 2), local node numbers
    sizes: FloatArray  # (n_el,)
    breaks: tuple[Break, ...]
    #: (node_i, node_j, Break) of every break that keeps separate nodes, local numbers
    split_pairs: tuple[tuple[int, int, Break], ...]
    #: (element_i, element_j) for every C² break (local element numbers)
    c2_pairs: tuple[tuple[int, int], ...]
    #: sparse map control points -> node vectors [r, r_x], (n_nodes·2, n_cp), or None
    rows: sp.csr_matrix | None = field(default=None, repr=False)
    segments: CubicSegments | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        n = self.r.shape[0]
        if self.rx.shape != self.r.shape or self.conn.ndim != 2 or self.conn.shape[1] != 2:
            raise ConversionError(f"entity {self.id}: inconsistent node/connectivity shapes")
        if self.sizes.shape != (self.conn.shape[0],) or np.any(self.sizes <= 0):
            raise ConversionError(f"entity {self.id}: one positive size per element expected")
        if self.conn.size and (self.conn.min() < 0 or self.conn.max() >= n):
            raise ConversionError(f"entity {self.id}: connectivity refers to missing nodes")

    @property
    def n_nodes(self) -> int:
        """Number of nodes of this entity."""
        return int(self.r.shape[0])


def _angle(a: FloatArray, b: FloatArray) -> FloatArray:
    na, nb = np.linalg.norm(a, axis=-1), np.linalg.norm(b, axis=-1)
    cos = np.einsum("...d,...d->...", a, b) / np.maximum(na * nb, 1e-300)
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def classify_breaks(seg: CubicSegments, relax_c2: bool) -> list[Break]:
    """Kind of every interior break from its multiplicity and the one-sided tangents.

    A multiplicity-3 break whose one-sided parameter derivatives agree is C¹ in fact (shared node);
    multiplicity 1 is C² unless ``relax_c2``.
    """
    t_in, t_out = seg.end_tangents()
    left, right = t_out[:-1], t_in[1:]
    scale = np.maximum(np.linalg.norm(left, axis=1), np.linalg.norm(right, axis=1))
    equal = np.linalg.norm(left - right, axis=1) <= _C1_RTOL * scale
    ang = _angle(left, right)
    out = []
    for u, m, eq, a in zip(seg.breaks[1:-1], seg.multiplicity, equal, ang, strict=True):
        if m == 1 and not relax_c2:
            kind = "c2"
        elif m <= 2 or eq:
            kind = "c1"
        else:
            kind = "g1" if a <= ANGLE_TOL_DEG else "kink"
        out.append(Break(float(u), kind, float(a)))
    return out


def _seam(seg: CubicSegments, closed: bool, relax_c2: bool, periodic: bool) -> Break | None:
    """Continuity across the seam of a closed curve (None when open)."""
    if not closed:
        return None
    t_in, t_out = seg.end_tangents()
    left, right = t_out[-1], t_in[0]
    scale = max(np.linalg.norm(left), np.linalg.norm(right))
    a = float(_angle(left, right))
    u = float(seg.breaks[0])
    if np.linalg.norm(left - right) > _C1_RTOL * scale:
        return Break(u, "g1" if a <= ANGLE_TOL_DEG else "kink", a)
    if seg.exact and not relax_c2:  # C² across the seam, checked numerically
        du = np.diff(seg.breaks)
        b = seg.bezier
        acc_l = 6 * (b[-1, 3] - 2 * b[-1, 2] + b[-1, 1]) / du[-1] ** 2
        acc_r = 6 * (b[0, 2] - 2 * b[0, 1] + b[0, 0]) / du[0] ** 2
        ref = max(
            np.linalg.norm(acc_l), scale / min(du[0], du[-1]), 1e-300
        )  # curvature-free seams too
        if np.linalg.norm(acc_l - acc_r) <= 1e-8 * ref:
            return Break(u, "c2")
    return Break(u, "c1")


def entity_nodes(
    entity_id: str, seg: CubicSegments, scale: float, closed: bool, periodic: bool, relax_c2: bool
) -> EntityMesh:
    """ANCF nodes of one entity's cubic chain (local numbering).

    Parameters
    ----------
    entity_id : str
    seg : CubicSegments
        The chain, Bézier points in metres.
    scale : float
        c = dx/du in metres per parameter unit.
    closed, periodic : bool
        Closed curves get their seam joined (shared node when C¹).
    relax_c2 : bool
        Treat C² breaks as plain C¹ nodes.
    """
    nseg = seg.n_segments
    l = scale * np.diff(seg.breaks)
    b = seg.bezier
    breaks = classify_breaks(seg, relax_c2)
    seam = _seam(seg, closed, relax_c2, periodic)
    shared = np.array([br.kind in ("c1", "c2") for br in breaks], dtype=bool)
    start_node, end_node = _renumber(shared)
    n_nodes = int(end_node[-1]) + 1
    seam_shared = seam is not None and seam.kind in ("c1", "c2")
    if seam_shared:
        end_node[-1] = 0
        n_nodes -= 1
    r = np.zeros((n_nodes, b.shape[2]))
    rx = np.zeros_like(r)
    r[end_node] = b[:, 3]
    rx[end_node] = 3 * (b[:, 3] - b[:, 2]) / l[:, None]
    r[start_node] = b[:, 0]  # start values win at shared nodes (equal there up to rounding)
    rx[start_node] = 3 * (b[:, 1] - b[:, 0]) / l[:, None]
    rows = None if seg.rows is None else _node_rows(seg.rows, start_node, end_node, l, n_nodes)
    split = [
        (int(end_node[k]), int(start_node[k + 1]), br)
        for k, br in enumerate(breaks)
        if not shared[k]
    ]
    c2 = [(k, k + 1) for k, br in enumerate(breaks) if br.kind == "c2"]
    if seam is not None and not seam_shared:
        split.append((int(end_node[-1]), 0, seam))
    if seam is not None and seam.kind == "c2":
        c2.append((nseg - 1, 0))
    all_breaks = tuple(breaks) + ((seam,) if seam is not None else ())
    return EntityMesh(
        entity_id,
        scale,
        r,
        rx,
        np.column_stack([start_node, end_node]),
        l,
        all_breaks,
        tuple(split),
        tuple(c2),
        rows,
        seg,
    )


def _node_rows(
    rows: sp.csr_matrix, start: NDArray[np.int_], end: NDArray[np.int_], l: FloatArray, n_nodes: int
) -> sp.csr_matrix:
    """Sparse ``(n_nodes·2, n_cp)`` map control points -> [r, r_x] per node (reference §1.1)."""
    nseg = l.size
    b = [rows[np.arange(nseg) * 4 + k] for k in range(4)]
    inv_l = sp.diags(3.0 / l)
    r_end, rx_end = b[3], inv_l @ (b[3] - b[2])
    r_start, rx_start = b[0], inv_l @ (b[1] - b[0])
    # start values win at shared nodes (they are equal there up to rounding)
    last = np.full(n_nodes, -1)
    last[end] = np.arange(nseg)
    only_end = np.flatnonzero(~np.isin(np.arange(n_nodes), start))
    pick = sp.vstack([r_start, rx_start, r_end[last[only_end]], rx_end[last[only_end]]]).tocsr()
    node = np.concatenate([start, start, only_end, only_end])
    kind = np.concatenate(
        [
            np.zeros(nseg, int),
            np.ones(nseg, int),
            np.zeros(only_end.size, int),
            np.ones(only_end.size, int),
        ]
    )
    # rows of a closed shared seam appear twice in ``start``; keep the first occurrence
    target, first = np.unique(node * 2 + kind, return_index=True)
    perm = sp.csr_matrix(
        (np.ones(target.size), (target, first)), shape=(n_nodes * 2, pick.shape[0])
    )
    return (perm @ pick).tocsr()


def _renumber(shared: NDArray[np.bool_]) -> tuple[NDArray[np.int_], NDArray[np.int_]]:
    """Start/end node numbers of a chain: a shared break reuses the previous end node.

    ``S_0 = 0``, ``E_s = S_s + 1``, ``S_{s+1} = E_s`` (shared) or ``E_s + 1`` (separate copies).
    """
    start = np.concatenate([[0], np.cumsum(1 + (~shared).astype(int))])
    return start, start + 1


def rows_matrix(
    meshes: list[EntityMesh], d: int, metres_per_unit: float, n_kinds: int
) -> sp.csr_matrix | None:
    """Sparse map from all control points (model units, flattened ``(n_cp, d)`` per entity, in
    entity order) to the mesh nodal coordinates ``e`` (only for exact cable meshes)."""
    if any(m.rows is None for m in meshes) or n_kinds != 2:
        return None
    scalar = sp.block_diag([m.rows for m in meshes], format="csr")
    scalar.data[np.abs(scalar.data) < 1e-14 * np.abs(scalar.data).max(initial=1.0)] = 0.0
    scalar.eliminate_zeros()
    return (sp.kron(scalar, sp.identity(d), format="csr") * metres_per_unit).tocsr()
