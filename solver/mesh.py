"""ANCF meshes: nodes with kinds, connectivity, sizes and the eliminated joint constraints.

Global nodal coordinates are ordered node by node, kind by kind, component by component,
``x[(node · n_kinds + kind) · dim + comp]``; elements gather them through ``connectivity``. A node
shared by two elements means shared coordinates (C¹ for cables); where a joint is a constraint, each
element has its own node copy and a :class:`~solver.constraints.Joint` ties the copies. HDF5 layout:
docs/mesh-format.md.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from solver.constraints import Joint, LinearConstraints, build_constraints
from solver.elements import ELEMENTS, Element, FullPlate, LineElement, Plate, Section
from solver.errors import SolverError
from solver.kinematics import tangent_frame

__all__ = ["FORMAT_NAME", "FORMAT_VERSION", "Mesh", "element_from_attrs", "write_group"]

FORMAT_NAME = "icada-ancf-mesh"
FORMAT_VERSION = 1


@dataclass(frozen=True, eq=False)
class Mesh:
    """An ANCF mesh of one element type.

    Parameters
    ----------
    element : Element
        Element type (with its section / thickness).
    nodes : ndarray, shape (n_nodes, n_kinds, dim)
        Reference nodal vectors in metres (gradients dimensionless), kinds as
        ``element.node_kinds``.
    connectivity : ndarray of int, shape (n_el, element.n_nodes)
    sizes : ndarray, shape (n_el,) or (n_el, 2)
        Element lengths (m) or plate sides (a, b).
    joints : tuple of Joint
        Linear joints, eliminated into :attr:`constraints` at construction.
    """

    element: Element
    nodes: np.ndarray
    connectivity: np.ndarray
    sizes: np.ndarray
    joints: tuple[Joint, ...] = ()
    constraints: LinearConstraints = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        el = self.element
        if not isinstance(el, Element):
            raise SolverError("Mesh: element must be a solver.elements.Element instance")
        nodes = np.array(self.nodes, dtype=float)
        conn = np.array(self.connectivity, dtype=np.int64)
        if nodes.ndim != 3 or nodes.shape[1:] != (len(el.node_kinds), el.dim):
            raise SolverError(
                f"Mesh: nodes must have shape (n_nodes, {len(el.node_kinds)}, {el.dim}) for "
                f"{el.name}, got {nodes.shape}"
            )
        if conn.ndim != 2 or conn.shape[1] != el.n_nodes:
            raise SolverError(
                f"Mesh: connectivity must have shape (n_el, {el.n_nodes}), got {conn.shape}"
            )
        if conn.size and (conn.min() < 0 or conn.max() >= nodes.shape[0]):
            raise SolverError(f"Mesh: connectivity refers to nodes outside 0..{nodes.shape[0] - 1}")
        if not np.all(np.isfinite(nodes)):
            raise SolverError("Mesh: nodes contain non-finite values")
        sizes = el.check_size(self.sizes)
        if sizes.shape[0] != conn.shape[0]:
            raise SolverError(f"Mesh: {sizes.shape[0]} sizes for {conn.shape[0]} elements")
        for key, v in (("nodes", nodes), ("connectivity", conn), ("sizes", sizes)):
            v.setflags(write=False)
            object.__setattr__(self, key, v)
        object.__setattr__(self, "joints", tuple(self.joints))
        object.__setattr__(
            self, "constraints", build_constraints(el, nodes, conn, sizes, self.joints)
        )

    # -- counts and maps ---------------------------------------------------------------------------
    @property
    def n_elements(self) -> int:
        """Number of elements."""
        return self.connectivity.shape[0]

    @property
    def n_nodes(self) -> int:
        """Number of nodes (copies included)."""
        return self.nodes.shape[0]

    @property
    def n_coordinates(self) -> int:
        """Number of nodal coordinates before elimination."""
        return self.nodes.size

    @property
    def n_dof(self) -> int:
        """Number of independent coordinates after eliminating the joints."""
        return self.constraints.n_dof

    @property
    def e0(self) -> np.ndarray:
        """Reference nodal coordinates ``(n_coordinates,)``."""
        return self.nodes.reshape(-1)

    @property
    def q0(self) -> np.ndarray:
        """Reference independent coordinates, ``B q0 + b = e0``."""
        return self.constraints.reduce(self.e0)

    def reference_coordinates(self) -> tuple[np.ndarray, np.ndarray]:
        """``(e0 (n_coordinates,), q0 (n_dof,))`` with ``B q0 + b = e0``."""
        return self.e0, self.q0

    @property
    def dof_map(self) -> np.ndarray:
        """Global coordinate index of each element coordinate, ``(n_el, n_coords)``."""
        nk, d = self.nodes.shape[1:]
        k = np.arange(nk)[None, None, :, None]
        c = np.arange(d)[None, None, None, :]
        return ((self.connectivity[:, :, None, None] * nk + k) * d + c).reshape(self.n_elements, -1)

    def element_coordinates(self, e: np.ndarray | None = None) -> np.ndarray:
        """Gather element nodal vectors ``(n_el, n_coords)`` (or ``(n_el, n_coords, k)``)."""
        e = self.e0 if e is None else np.asarray(e)
        return e[self.dof_map]

    def assemble_vector(self, fe: np.ndarray) -> np.ndarray:
        """Sum element vectors ``(n_el, n_coords)`` into ``(n_coordinates,)``."""
        return np.bincount(
            self.dof_map.ravel(), weights=np.asarray(fe).ravel(), minlength=self.n_coordinates
        )

    def assemble_matrix(self, ke: np.ndarray) -> sp.csr_matrix:
        """Sum element matrices ``(n_el, n_coords, n_coords)`` into a CSR matrix (COO → CSR)."""
        m = self.dof_map
        rows = np.broadcast_to(m[:, :, None], ke.shape).ravel()
        cols = np.broadcast_to(m[:, None, :], ke.shape).ravel()
        n = self.n_coordinates
        return sp.coo_matrix((np.asarray(ke).ravel(), (rows, cols)), shape=(n, n)).tocsr()

    def mass_matrix(self, rho: float) -> sp.csr_matrix:
        """Assembled constant mass matrix ``(n_coordinates, n_coordinates)`` in kg."""
        return self.assemble_matrix(self.element.mass_matrix(self.sizes, rho))

    # -- transformations ---------------------------------------------------------------------------
    def rigidly_moved(self, rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
        """Nodal coordinates after ``r → R r + t`` (gradients ``→ R·gradients``),
        ``(n_coordinates,)``."""
        rot = np.asarray(rotation, dtype=float)
        x = self.nodes @ rot.T
        x[:, self.element.node_kinds.index("r")] += np.asarray(translation, dtype=float)
        return x.reshape(-1)

    def moved(self, rotation: np.ndarray, translation: np.ndarray) -> Mesh:
        """A new mesh rigidly moved by ``r → R r + t`` (joint axes rotated with it)."""
        rot = np.asarray(rotation, dtype=float)
        if rot.shape != (self.element.dim,) * 2 or not np.allclose(
            rot.T @ rot, np.eye(rot.shape[0])
        ):
            raise SolverError(
                f"Mesh.moved: rotation must be an orthogonal {rot.shape[0]}×{rot.shape[0]} matrix"
            )
        joints = tuple(
            replace(j, axis=tuple(rot @ np.asarray(j.axis))) if j.kind == "spatial_pin" else j
            for j in self.joints
        )
        nodes = self.rigidly_moved(rot, translation).reshape(self.nodes.shape)
        return Mesh(self.element, nodes, self.connectivity, self.sizes, joints)

    def with_joints(self, joints: tuple[Joint, ...] | list[Joint]) -> Mesh:
        """A new mesh with ``joints`` appended."""
        return replace(self, joints=self.joints + tuple(joints))

    # -- generators --------------------------------------------------------------------------------
    @classmethod
    def straight(
        cls,
        element: Element,
        length: float,
        n_elements: int,
        origin: np.ndarray | None = None,
        direction: np.ndarray | None = None,
        normal: np.ndarray | None = None,
        joint: str | None = None,
    ) -> Mesh:
        """Straight line mesh of ``n_elements`` equal elements.

        Parameters
        ----------
        element : LineElement
        length : float
            Total length (m).
        n_elements : int
        origin, direction : array_like, shape (dim,)
            Start point (m) and axis (normalised here); defaults 0 and +x.
        normal : array_like, shape (dim,), optional
            Section y axis (3-D; default: a unit vector ⟂ direction). In 2-D it is the left normal.
        joint : str, optional
            None shares nodes between neighbours; otherwise each element gets its own node copies
            joined by this joint kind ("pin", "rigid", "c1", "belt", "spatial_pin" about the
            section z axis, ...).
        """
        return cls.polyline(
            element,
            _line_points(element, length, origin, direction),
            n_elements,
            normal=normal,
            joint=joint,
        )

    @classmethod
    def polyline(
        cls,
        element: Element,
        points: np.ndarray,
        n_per_segment: int = 1,
        normal: np.ndarray | None = None,
        joint: str | None = None,
        corner: str = "rigid",
    ) -> Mesh:
        """Mesh along a polyline ``points (k, dim)``; straight segments with ``n_per_segment``
        elements.

        Within a segment neighbours share nodes (or use ``joint``); at the corners each segment has
        its own node copy joined by ``corner`` ("rigid", "pin", ...).
        """
        if not isinstance(element, LineElement):
            raise SolverError(f"Mesh.polyline: needs a line element, got {element.name}")
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != element.dim or pts.shape[0] < 2:
            raise SolverError(f"Mesh.polyline: points must have shape (k >= 2, {element.dim})")
        if int(n_per_segment) != n_per_segment or n_per_segment < 1:
            raise SolverError(
                f"Mesh.polyline: n_per_segment must be a positive integer, got {n_per_segment}"
            )
        nodes, conn, sizes, joints = [], [], [], []
        for s in range(pts.shape[0] - 1):
            seg = pts[s + 1] - pts[s]
            seg_len = float(np.linalg.norm(seg))
            if seg_len == 0:
                raise SolverError(f"Mesh.polyline: segment {s} has zero length")
            frame = _frame(element, seg / seg_len, normal)
            xi = np.linspace(0.0, 1.0, n_per_segment + 1)
            base = len(nodes)
            for i, u in enumerate(xi):
                if joint is not None and 0 < i < n_per_segment:  # two copies at interior nodes
                    nodes.append(_node_vectors(element, pts[s] + u * seg, frame))
                    joints.append(_joint(joint, len(nodes) - 1, len(nodes), frame))
                nodes.append(_node_vectors(element, pts[s] + u * seg, frame))
            step = 1 if joint is None else 2  # copies: end of element k, start of element k+1
            starts = base + np.arange(n_per_segment) * step
            conn += [[a, a + 1] for a in starts]
            sizes += [seg_len / n_per_segment] * n_per_segment
            if s > 0:
                joints.append(_joint(corner, base - 1, base, frame))
        return cls(element, np.array(nodes), np.array(conn), np.array(sizes), tuple(joints))

    @classmethod
    def rectangle(
        cls, element: Plate | FullPlate, a: float, b: float, na: int, nb: int,
        origin: np.ndarray | None = None
    ) -> Mesh:
        """Flat ``a × b`` plate mesh in the z = const plane with ``na × nb`` elements, shared
        nodes (a ``fullplate`` gets r_z = e_z)."""
        if not isinstance(element, (Plate, FullPlate)):
            raise SolverError(f"Mesh.rectangle: needs a plate element, got {element.name}")
        o = np.zeros(3) if origin is None else np.asarray(origin, dtype=float)
        xs, ys = np.linspace(0, a, na + 1), np.linspace(0, b, nb + 1)
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        n = gx.size
        nodes = np.zeros((n, len(element.node_kinds), 3))
        nodes[:, 0] = o + np.stack([gx.ravel(), gy.ravel(), np.zeros(n)], 1)
        nodes[:, 1] = [1.0, 0.0, 0.0]
        nodes[:, 2] = [0.0, 1.0, 0.0]
        if "r_z" in element.node_kinds:
            nodes[:, element.node_kinds.index("r_z")] = [0.0, 0.0, 1.0]
        nid = np.arange(n).reshape(na + 1, nb + 1)
        conn = np.stack([nid[:-1, :-1], nid[1:, :-1], nid[1:, 1:], nid[:-1, 1:]], -1).reshape(-1, 4)
        sizes = np.tile([a / na, b / nb], (na * nb, 1))
        return cls(element, nodes, conn, sizes)

    # -- persistence -------------------------------------------------------------------------------
    def save(self, path: str | os.PathLike) -> None:
        """Write the mesh to HDF5 atomically (``path.tmp-<pid>`` then ``os.replace``)."""
        _save(self, Path(path))

    def write_group(self, group) -> None:
        """Write the mesh into an HDF5 group (e.g. a results file's ``/mesh``); see
        :func:`write_group`."""
        write_group(self, group)

    @classmethod
    def load(cls, path: str | os.PathLike) -> Mesh:
        """Read a mesh written by :meth:`save`."""
        return _load(Path(path))

    def export(
        self,
        path: str | os.PathLike,
        e: np.ndarray | None = None,
        n_samples: int = 9,
        point_data: dict[str, np.ndarray] | None = None,
    ) -> None:
        """Export through meshio (VTU, XDMF, ...) with each element's own copy of shared nodes.

        Each element is sampled at ``n_samples`` points along its axis (plates: an ``n_samples ×
        n_samples`` grid) of the configuration ``e`` (default: reference) and written as line
        (quad) cells. Point data: ``element`` (index), ``axial_strain`` (lines, Green strain along
        x w.r.t. the reference) and any ``point_data`` arrays ``(n_el, n_points_per_element)``, so
        quantities that jump between elements stay visible.
        """
        _export(self, Path(path), e, n_samples, point_data)


def _line_points(element, length, origin, direction) -> np.ndarray:
    d = element.dim
    o = np.zeros(d) if origin is None else np.asarray(origin, dtype=float)
    u = np.eye(d)[0] if direction is None else np.asarray(direction, dtype=float)
    if not (length > 0) or o.shape != (d,) or u.shape != (d,) or np.linalg.norm(u) == 0:
        raise SolverError(f"Mesh.straight: need length > 0 and origin/direction of shape ({d},)")
    return np.stack([o, o + length * u / np.linalg.norm(u)])


def _frame(element: Element, t: np.ndarray, normal) -> np.ndarray:
    """Orthonormal columns (t, n[, b]) of the element axes in the reference configuration."""
    return tangent_frame(t, None if element.dim == 2 else normal, "Mesh: normal").T


def _node_vectors(element: Element, r: np.ndarray, frame: np.ndarray) -> np.ndarray:
    vec = {
        "r": r,
        "r_x": frame[:, 0],
        "r_y": frame[:, 1],
        "r_z": frame[:, 2] if frame.shape[1] > 2 else None,
        "r_xy": np.zeros_like(r),
    }
    return np.stack([vec[k] for k in element.node_kinds])


def _joint(kind: str, i: int, j: int, frame: np.ndarray) -> Joint:
    if kind == "spatial_pin":
        return Joint("spatial_pin", (i, j), axis=tuple(frame[:, 2]))
    if kind == "eb_pin":
        return Joint("eb_pin", (i, j), axis=(2,))
    return Joint(kind, (i, j))


# ------------------------------------------------------------------------------------------ HDF5
def _element_attrs(el: Element) -> dict:
    attrs: dict = {"name": el.name, "dim": el.dim}
    if isinstance(el, LineElement):
        s = el.section
        attrs.update(
            area=s.area,
            iy=s.iy,
            iz=s.iz,
            width=np.nan if s.width is None else s.width,
            height=np.nan if s.height is None else s.height,
        )
    if isinstance(el, (Plate, FullPlate)):
        attrs["thickness"] = el.thickness
    return attrs


def element_from_attrs(attrs, where) -> Element:
    """The element type stored as the attributes of a mesh file's ``element`` group
    (docs/mesh-format.md); ``where`` names the file or group in the one-line error."""
    name = str(attrs.get("name", ""))
    if name not in ELEMENTS:
        raise SolverError(f"{where}: unknown element type {name!r}")
    cls = ELEMENTS[name]
    if cls in (Plate, FullPlate):
        return cls(thickness=float(attrs["thickness"]))
    w, h = float(attrs.get("width", np.nan)), float(attrs.get("height", np.nan))
    sec = Section(
        float(attrs["area"]),
        float(attrs["iy"]),
        float(attrs["iz"]),
        None if np.isnan(w) else w,
        None if np.isnan(h) else h,
    )
    if name == "cubiclinear":
        return cls(sec, dim=int(attrs["dim"]))
    return cls(sec)


def write_group(mesh: Mesh, group) -> None:
    """Write ``mesh`` into an HDF5 group in the docs/mesh-format.md layout.

    The one writer of that layout: :meth:`Mesh.save` fills a file's root with it, and a results
    file's ``/mesh`` group gets it through ``ResultWriter(path, mesh_writer=mesh.write_group)``.

    Parameters
    ----------
    mesh : Mesh
    group : h5py.Group
        An empty group (or a new file's root): receives the ``format``, ``format_version`` and
        ``joints`` attributes, the ``/element`` attributes, the ``nodes`` ``(n_nodes, n_kinds,
        dim)``, ``connectivity`` ``(n_el, n_nodes_per_el)`` and ``sizes`` ``(n_el,)`` or
        ``(n_el, 2)`` datasets (m) and the derived ``/constraints`` group (CSR ``B``, ``b``,
        ``masters``, ``slave_joint``).
    """
    group.attrs["format"] = FORMAT_NAME
    group.attrs["format_version"] = FORMAT_VERSION
    g = group.create_group("element")
    for k, v in _element_attrs(mesh.element).items():
        g.attrs[k] = v
    g.attrs["node_kinds"] = json.dumps(list(mesh.element.node_kinds))
    group["nodes"] = mesh.nodes
    group["connectivity"] = mesh.connectivity
    group["sizes"] = mesh.sizes
    group.attrs["joints"] = mesh.constraints.joints_json()
    c = group.create_group("constraints")
    bm = mesh.constraints.B.tocsr()
    c["B_data"], c["B_indices"], c["B_indptr"] = bm.data, bm.indices, bm.indptr
    c.attrs["B_shape"] = bm.shape
    c["b"], c["masters"] = mesh.constraints.b, mesh.constraints.masters
    c["slave_joint"] = mesh.constraints.slave_joint


def _save(mesh: Mesh, path: Path) -> None:
    import h5py

    tmp = path.with_name(f"{path.name}.tmp-{os.getpid()}")
    if not path.parent.is_dir():
        raise SolverError(f"{path}: cannot write the mesh, directory {path.parent} does not exist")
    try:
        with h5py.File(tmp, "w") as f:
            write_group(mesh, f)
            f.flush()
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def _load(path: Path) -> Mesh:
    import h5py

    if not path.is_file():
        raise SolverError(f"{path}: no such mesh file")
    with h5py.File(path, "r") as f:
        if f.attrs.get("format") != FORMAT_NAME:
            raise SolverError(f"{path}: not an {FORMAT_NAME} file (attribute 'format')")
        version = int(f.attrs.get("format_version", -1))
        if version != FORMAT_VERSION:
            raise SolverError(
                f"{path}: mesh format_version {version} is not supported "
                f"(expected {FORMAT_VERSION})"
            )
        el = element_from_attrs(dict(f["element"].attrs), path)
        joints = tuple(Joint.from_dict(d) for d in json.loads(f.attrs["joints"]))
        return Mesh(el, f["nodes"][()], f["connectivity"][()], f["sizes"][()], joints)


# ----------------------------------------------------------------------------------------- meshio
def _export(mesh: Mesh, path: Path, e, n_samples: int, point_data) -> None:
    import meshio

    from solver.kinematics import axial_strain, position

    el, n_el = mesh.element, mesh.n_elements
    if int(n_samples) != n_samples or n_samples < 2:
        raise SolverError(f"Mesh.export: n_samples must be an integer >= 2, got {n_samples}")
    ee = mesh.element_coordinates(e)
    e0 = mesh.element_coordinates()
    u = np.linspace(0.0, 1.0, n_samples)
    if el.size_width == 1:
        x = np.zeros((n_el, n_samples, 3))
        x[..., 0] = u[None] * mesh.sizes[:, None]
        cells = np.stack([np.arange(n_samples - 1), np.arange(1, n_samples)], 1)
        cell_type = "line"
    else:
        gu, gv = np.meshgrid(u, u, indexing="ij")
        x = np.zeros((n_el, n_samples**2, 3))
        x[..., 0] = gu.ravel()[None] * mesh.sizes[:, 0:1]
        x[..., 1] = gv.ravel()[None] * mesh.sizes[:, 1:2]
        k = np.arange(n_samples**2).reshape(n_samples, n_samples)
        cells = np.stack([k[:-1, :-1], k[1:, :-1], k[1:, 1:], k[:-1, 1:]], -1).reshape(-1, 4)
        cell_type = "quad"
    pts = position(el, ee, mesh.sizes, x)
    n_pe = pts.shape[1]
    pts3 = np.zeros((n_el * n_pe, 3))
    pts3[:, : el.dim] = pts.reshape(-1, el.dim)
    all_cells = (cells[None] + (np.arange(n_el) * n_pe)[:, None, None]).reshape(-1, cells.shape[1])
    data = {"element": np.repeat(np.arange(n_el), n_pe).astype(float)}
    if el.size_width == 1:
        data["axial_strain"] = axial_strain(el, ee, e0, mesh.sizes, x).ravel()
    for key, arr in (point_data or {}).items():
        arr = np.asarray(arr, dtype=float)
        if arr.shape[:2] != (n_el, n_pe):
            raise SolverError(
                f"Mesh.export: point_data {key!r} must have shape ({n_el}, {n_pe}, ...)"
            )
        data[key] = arr.reshape((n_el * n_pe,) + arr.shape[2:])
    meshio.write(str(path), meshio.Mesh(pts3, [(cell_type, all_cells)], point_data=data))
