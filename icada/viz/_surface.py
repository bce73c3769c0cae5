"""Surfaces of ANCF elements with their real cross-section (numpy only).

Each element is sampled on its own grid ``(n_u along the axis, n_v around/across)`` of local points,
so elements never share picture points and a field that jumps at a joint shows the jump.

* Line elements with section gradients (beam2d, beam3d, cubiclinear): the points are the ANCF
  position field at the section fibres ``(x, y, z)``, i.e. the deformed section itself:
  planar elements a ribbon ``y ∈ [−h/2, h/2]``, beam3d the closed rectangle ``(±h/2, ±w/2)``.
* Cables (no r_y): the section is placed on the centre line ``r(x)`` normal to ``r_x`` (the left
  normal in 2-D; in 3-D a frame built from the global axis least aligned with the element).
* Plates: the mid-surface grid.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from icada.errors import IcadaError
from icada.viz._fields import field_values, section_extent

__all__ = ["Surface", "drawn_section", "element_surface", "quad_faces"]

#: A section larger than this fraction of the mesh's extent is drawn scaled down to it (converted
#: meshes carry a placeholder unit section that would hide the geometry).
MAX_SECTION_FRACTION = 0.06


@dataclass(frozen=True)
class Surface:
    """Sampled element surfaces.

    Attributes
    ----------
    points : ndarray, shape (n_el, n_u, n_v, 3)
        Picture points in metres (magnified displacement; z = 0 for planar meshes).
    x : ndarray, shape (n_el, n_u * n_v, 3)
        Local points where the fields are evaluated (the centre line for spatial cables).
    closed : bool
        True when the v direction wraps around (beam3d, 3-D cable tubes).
    """

    points: np.ndarray
    x: np.ndarray
    closed: bool

    def __post_init__(self) -> None:
        if self.points.ndim != 4 or self.points.shape[-1] != 3:
            raise IcadaError(f"Surface: points must be (n_el, n_u, n_v, 3), "
                             f"got {self.points.shape}")
        n_el, n_u, n_v, _ = self.points.shape
        if self.x.shape != (n_el, n_u * n_v, 3):
            raise IcadaError(f"Surface: x must be ({n_el}, {n_u * n_v}, 3), got {self.x.shape}")

    def values(self, mesh, e: np.ndarray, name: str) -> np.ndarray:
        """Field ``name`` of configuration ``e`` at the surface points, ``(n_el, n_u, n_v)``."""
        return field_values(mesh, e, name, self.x).reshape(self.points.shape[:3])


def drawn_section(mesh, limit: bool = True) -> tuple[float, float, float]:
    """``(height, width, scale)``: the section extents (m) to draw and the factor applied to the
    real ones (1 unless ``limit`` and the section exceeds :data:`MAX_SECTION_FRACTION` of the mesh
    extent)."""
    h, w = section_extent(mesh.element)
    if not limit:
        return h, w, 1.0
    r = mesh.nodes[:, mesh.element.node_kinds.index("r")]
    extent = float(np.linalg.norm(r.max(axis=0) - r.min(axis=0)))
    biggest = max(h, w)
    if extent > 0 and biggest > MAX_SECTION_FRACTION * extent:
        scale = MAX_SECTION_FRACTION * extent / biggest
        return h * scale, w * scale, scale
    return h, w, 1.0


def _profile(mesh, limit: bool) -> tuple[np.ndarray, bool]:
    """Section points ``(n_v, 2)`` as (y, z) in metres and whether they close a loop."""
    element = mesh.element
    h, w, _ = drawn_section(mesh, limit)
    if element.dim == 2 or element.name == "cubiclinear":
        return np.array([[-0.5 * h, 0.0], [0.5 * h, 0.0]]), False
    c = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]], dtype=float)
    return 0.5 * c * np.array([h, w]), True


def _local_points(mesh, n: int, limit: bool) -> tuple[np.ndarray, np.ndarray, bool]:
    """``(x, xs, closed)``: local points ``(n_el, n_u·n_v, 3)`` where fields live, the picture
    fibres (same shape) and whether the section loop closes."""
    el, n_el = mesh.element, mesh.n_elements
    u = np.linspace(0.0, 1.0, n)
    if el.size_width == 2:
        gu, gv = np.meshgrid(u, u, indexing="ij")
        x = np.zeros((n_el, n * n, 3))
        x[..., 0] = gu.ravel()[None] * mesh.sizes[:, 0:1]
        x[..., 1] = gv.ravel()[None] * mesh.sizes[:, 1:2]
        return x, x, False
    prof, closed = _profile(mesh, limit)
    xs = np.zeros((n_el, n, prof.shape[0], 3))
    xs[..., 0] = u[None, :, None] * mesh.sizes[:, None, None]
    xs[..., 1:] = prof[None, None]
    xs = xs.reshape(n_el, -1, 3)
    if "r_y" in el.node_kinds or el.name == "cable2d":  # planar cables: fibre strains
        return xs, xs, closed
    x = xs.copy()
    x[..., 1:] = 0.0  # a spatial cable's fields live on its centre line (|κ| has no direction)
    return x, xs, closed


def _cable_points(mesh, e: np.ndarray, xs: np.ndarray, n_u: int) -> np.ndarray:
    """Section fibres of a cable placed around its centre line, ``(n_el, n_u, n_v, dim)``."""
    from solver.kinematics import gradient, position, reference_axis, tangent_frame

    el = mesh.element
    ee = mesh.element_coordinates(e)
    shape = (mesh.n_elements, n_u, -1)
    yz = xs[..., 1:].reshape(*shape, 2)
    centre = xs.copy()
    centre[..., 1:] = 0.0
    r = position(el, ee, mesh.sizes, centre).reshape(*shape, el.dim)
    t = gradient(el, ee, mesh.sizes, centre)[..., 0].reshape(*shape, el.dim)
    if el.dim == 2:
        return r + yz[..., 0:1] * tangent_frame(t)[..., 1, :]
    # one up-vector per element (from its mean reference tangent), so sections do not twist inside
    mean = mesh.element_coordinates()[:, 3:6] + mesh.element_coordinates()[:, 9:12]
    frame = tangent_frame(t, reference_axis(mean)[:, None, None, :], "viz: cable section")
    return r + yz[..., 0:1] * frame[..., 1, :] + yz[..., 1:2] * frame[..., 2, :]


def _points(mesh, e: np.ndarray, xs: np.ndarray, n_u: int) -> np.ndarray:
    from solver.kinematics import position

    el = mesh.element
    if el.size_width == 1 and "r_y" not in el.node_kinds:
        p = _cable_points(mesh, e, xs, n_u)
    else:
        p = position(el, mesh.element_coordinates(e), mesh.sizes, xs)
        p = p.reshape(mesh.n_elements, n_u, -1, el.dim)
    if el.dim == 2:
        p = np.concatenate([p, np.zeros(p.shape[:-1] + (1,))], axis=-1)
    return p


def element_surface(mesh, e: np.ndarray, n_samples: int = 9, magnify: float = 1.0,
                    limit_section: bool = True) -> Surface:
    """Sample every element's surface in configuration ``e``.

    Parameters
    ----------
    mesh : solver.mesh.Mesh
    e : ndarray, shape (n_coordinates,)
        Mesh nodal coordinates (SI).
    n_samples : int
        Points along each element axis (and across plates), ≥ 2.
    magnify : float
        Deformation magnification: picture points ``P0 + magnify (P − P0)`` (thesis Figs. 49–50).
    limit_section : bool
        Draw a section larger than :data:`MAX_SECTION_FRACTION` of the mesh extent scaled down to
        it (pictures); False keeps the real section (exports).
    """
    if int(n_samples) != n_samples or n_samples < 2:
        raise IcadaError(f"n_samples must be an integer >= 2, got {n_samples}")
    if not (np.isfinite(magnify) and magnify > 0):
        raise IcadaError(f"magnification must be a positive number, got {magnify}")
    x, xs, closed = _local_points(mesh, int(n_samples), limit_section)
    p = _points(mesh, e, xs, int(n_samples))
    if magnify != 1.0:
        p0 = _points(mesh, mesh.e0, xs, int(n_samples))
        p = p0 + magnify * (p - p0)
    return Surface(p, x, closed)


def quad_faces(n_el: int, n_u: int, n_v: int) -> np.ndarray:
    """VTK face array ``[4, a, b, c, d, ...]`` of the quads of ``n_el`` separate ``n_u × n_v``
    grids stored element by element, u-major."""
    k = np.arange(n_u * n_v).reshape(n_u, n_v)
    quads = np.stack([k[:-1, :-1], k[1:, :-1], k[1:, 1:], k[:-1, 1:]], axis=-1).reshape(-1, 4)
    allq = (quads[None] + (np.arange(n_el) * n_u * n_v)[:, None, None]).reshape(-1, 4)
    return np.hstack([np.full((allq.shape[0], 1), 4), allq]).ravel()
