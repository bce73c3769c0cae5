"""Scalar fields on ANCF elements for pictures and plots (numpy only, no PyVista).

Every field is evaluated at local points ``x (n_el, n_pts, 3)`` of every element of a configuration
``e (n_coordinates,)`` and returned as ``(n_el, n_pts)``, element by element, so values of two
elements that meet at a joint stay separate and a jump shows.

Strains are the Green–Lagrange components in the element's *reference local frame*: an orthonormal
frame ``Q`` of the reference gradients ``J0 = Q L`` (thin QR, ``diag L > 0``), first axis along the
reference axis ``R_x``. Then ``E = ½ L⁻ᵀ (JᵀJ − J0ᵀJ0) L⁻¹``, which for a fully parameterised
element equals ``Qᵀ ½(FᵀF − I) Q`` with ``F = J J0⁻¹`` (so ``ε_xx`` is the axial strain of a curved
beam too) and for a cable is ``½(|r_x|²/|R_x|² − 1)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from icada.errors import IcadaError

__all__ = [
    "FIELDS",
    "FieldInfo",
    "arc_length",
    "available_fields",
    "field_values",
    "local_strain",
    "section_extent",
]

_STRAIN_INDEX = {"exx": (0, 0), "eyy": (1, 1), "ezz": (2, 2), "exy": (0, 1), "exz": (0, 2),
                 "eyz": (1, 2)}


@dataclass(frozen=True)
class FieldInfo:
    """A named field: ``label`` for axes and scalar bars, SI ``unit`` ("-" dimensionless)."""

    name: str
    label: str
    unit: str
    plain: str = ""

    def __post_init__(self) -> None:
        if not self.name or not self.label:
            raise IcadaError("FieldInfo: name and label must be non-empty")
        if not self.plain:
            object.__setattr__(self, "plain", self.label)

    @property
    def title(self) -> str:
        """``label [unit]``, e.g. ``ε_xx [-]`` (matplotlib axes)."""
        return f"{self.label} [{self.unit}]"

    @property
    def plain_title(self) -> str:
        """ASCII title for VTK scalar bars, whose font has no Greek letters, e.g. ``e_xx [-]``."""
        return f"{self.plain} [{self.unit}]"


FIELDS: dict[str, FieldInfo] = {
    f.name: f
    for f in (
        FieldInfo("exx", "strain ε_xx", "-", "strain e_xx"),
        FieldInfo("eyy", "strain ε_yy", "-", "strain e_yy"),
        FieldInfo("ezz", "strain ε_zz", "-", "strain e_zz"),
        FieldInfo("exy", "strain ε_xy", "-", "strain e_xy"),
        FieldInfo("exz", "strain ε_xz", "-", "strain e_xz"),
        FieldInfo("eyz", "strain ε_yz", "-", "strain e_yz"),
        FieldInfo("area_ratio", "Nanson area ratio da/dA", "-"),
        FieldInfo("kappa", "curvature change κ − κ₀", "1/m", "curvature change k - k0"),
        FieldInfo("disp", "displacement |u|", "m", "displacement magnitude"),
        FieldInfo("ux", "displacement u_x", "m"),
        FieldInfo("uy", "displacement u_y", "m"),
        FieldInfo("uz", "displacement u_z", "m"),
        FieldInfo("element", "element", "index"),
    )
}


def _strain_rank(element) -> int:
    """Number of local directions k of the strain tensor (1 cable, 2 plane/surface, 3 solid)."""
    if element.fully_parameterised:
        return element.dim
    return 2 if "r_y" in element.node_kinds else 1


def available_fields(element) -> tuple[str, ...]:
    """Names of the fields defined for ``element`` (a :class:`solver.elements.Element`)."""
    k = _strain_rank(element)
    names = [n for n, (i, j) in _STRAIN_INDEX.items() if max(i, j) < k]
    if k >= 2:
        names.append("area_ratio")
    if element.size_width == 1:
        names.append("kappa")
    names += ["disp", "ux", "uy"] + (["uz"] if element.dim == 3 else []) + ["element"]
    return tuple(names)


def check_field(element, name: str) -> FieldInfo:
    """The :class:`FieldInfo` of ``name``; one-line :class:`IcadaError` if ``element`` lacks it."""
    names = available_fields(element)
    if name not in names:
        raise IcadaError(f"field {name!r} is not defined for {element.name} elements "
                         f"(choose from {', '.join(names)})")
    return FIELDS[name]


def local_strain(element, e: np.ndarray, e0: np.ndarray, size: np.ndarray,
                 x: np.ndarray) -> np.ndarray:
    """Green–Lagrange strain in the reference local frame, ``(n_el, n_pts, k, k)`` (see module).

    Parameters
    ----------
    element : solver.elements.Element
    e, e0 : ndarray, shape (n_el, n_coords)
        Current and reference element nodal vectors.
    size : ndarray, shape (n_el,) or (n_el, 2)
    x : ndarray, shape (n_pts, 3) or (n_el, n_pts, 3)
        Local points in metres.
    """
    from solver.kinematics import jacobian

    j, j0 = jacobian(element, e, size, x), jacobian(element, e0, size, x)
    _, l = np.linalg.qr(j0)
    # QR is unique up to the signs of L's rows; positive diagonal puts axis 1 along +R_x.
    s = np.sign(np.diagonal(l, axis1=-2, axis2=-1))
    linv = np.linalg.inv(l * s[..., :, None])
    diff = np.swapaxes(j, -1, -2) @ j - np.swapaxes(j0, -1, -2) @ j0
    return 0.5 * np.swapaxes(linv, -1, -2) @ diff @ linv


def _area_ratio(element, e, e0, size, x) -> np.ndarray:
    """Fully parameterised: Nanson ``da/dA = det F |F⁻ᵀ N|``, section normal ``N = R_x/|R_x|``;
    surfaces (plates, strips): the mid-surface ratio ``√(det JᵀJ / det J0ᵀJ0)``."""
    from solver.kinematics import deformation_gradient, jacobian

    if not element.fully_parameterised:
        j, j0 = jacobian(element, e, size, x), jacobian(element, e0, size, x)
        gram = np.linalg.det(np.swapaxes(j, -1, -2) @ j)
        gram0 = np.linalg.det(np.swapaxes(j0, -1, -2) @ j0)
        return np.sqrt(gram / gram0)
    f = deformation_gradient(element, e, e0, size, x)
    n = jacobian(element, e0, size, x)[..., 0]
    n = n / np.linalg.norm(n, axis=-1, keepdims=True)
    cof_n = np.linalg.solve(np.swapaxes(f, -1, -2), n[..., None])[..., 0]
    return np.linalg.det(f) * np.linalg.norm(cof_n, axis=-1)


def field_values(mesh, e: np.ndarray, name: str, x: np.ndarray) -> np.ndarray:
    """Field ``name`` of configuration ``e`` at local points ``x``, ``(n_el, n_pts)``.

    Parameters
    ----------
    mesh : solver.mesh.Mesh
    e : ndarray, shape (n_coordinates,)
        Mesh nodal coordinates (SI).
    name : str
        A key of :data:`FIELDS` available for the element (:func:`available_fields`).
    x : ndarray, shape (n_pts, 3) or (n_el, n_pts, 3)
        Local points (m).
    """
    from solver.kinematics import curvature, position

    el = mesh.element
    check_field(el, name)
    ee, e0, size = mesh.element_coordinates(e), mesh.element_coordinates(), mesh.sizes
    n_pts = np.asarray(x).shape[-2]
    if name in _STRAIN_INDEX:
        i, j = _STRAIN_INDEX[name]
        return local_strain(el, ee, e0, size, x)[..., i, j]
    if name == "area_ratio":
        return _area_ratio(el, ee, e0, size, x)
    if name == "kappa":
        return curvature(el, ee, size, x) - curvature(el, e0, size, x)
    if name == "element":
        return np.repeat(np.arange(mesh.n_elements, dtype=float)[:, None], n_pts, axis=1)
    u = position(el, ee, size, x) - position(el, e0, size, x)
    if name == "disp":
        return np.linalg.norm(u, axis=-1)
    return u[..., "xyz".index(name[1])]


def section_extent(element) -> tuple[float, float]:
    """Cross-section extents ``(height along y, width along z)`` in metres.

    A rectangle's sides when the section records them, otherwise the equivalent rectangle with the
    same A, I_z, I_y (``h = √(12 I_z / A)``, ``w = √(12 I_y / A)``). Plates: ``(0, thickness)``.
    """
    sec = getattr(element, "section", None)
    if sec is None:
        return 0.0, float(getattr(element, "thickness", 0.0))
    h = sec.height if sec.height is not None else float(np.sqrt(12.0 * sec.iz / sec.area))
    w = sec.width if sec.width is not None else float(np.sqrt(12.0 * sec.iy / sec.area))
    return float(h), float(w)


def arc_length(mesh, u: np.ndarray, n_quad: int = 16) -> np.ndarray:
    """Reference arc length ``s (n_el, len(u))`` in metres at element parameters ``u ∈ [0, 1]``.

    Elements are laid end to end in mesh order: ``s`` starts at the sum of the reference lengths of
    the elements before. The length ``∫|R_x| dx`` is integrated with a ``n_quad``-point composite
    Gauss rule between successive ``u`` (exact enough for any smooth reference, not only arc-length
    parameterised ones). Line elements only.
    """
    from solver.kinematics import gradient

    if mesh.element.size_width != 1:
        raise IcadaError(f"arc length: {mesh.element.name} is not a line element")
    u = np.asarray(u, dtype=float)
    if u.ndim != 1 or u.size < 2 or u[0] != 0.0 or np.any(np.diff(u) <= 0):
        raise IcadaError("arc length: u must increase from 0 with at least 2 values")
    g, w = np.polynomial.legendre.leggauss(n_quad)
    a, b = u[:-1], u[1:]
    xi = (0.5 * (b - a)[:, None] * (g + 1.0)[None] + a[:, None]).reshape(-1)
    l = mesh.sizes
    x = np.zeros((mesh.n_elements, xi.size, 3))
    x[..., 0] = xi[None] * l[:, None]
    rx = gradient(mesh.element, mesh.element_coordinates(), l, x)[..., 0]
    speed = np.linalg.norm(rx, axis=-1)
    piece = (speed.reshape(mesh.n_elements, a.size, n_quad) @ w) * 0.5 * (b - a) * l[:, None]
    local = np.concatenate([np.zeros((mesh.n_elements, 1)), np.cumsum(piece, axis=1)], axis=1)
    start = np.concatenate([[0.0], np.cumsum(local[:, -1])[:-1]])
    return local + start[:, None]
