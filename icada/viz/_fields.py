"""Scalar fields on ANCF elements for pictures and plots (numpy only, no PyVista).

Every field is evaluated at local points ``x (n_el, n_pts, 3)`` of every element of a configuration
``e (n_coordinates,)`` and returned as ``(n_el, n_pts)``, element by element, so values of two
elements that meet at a joint stay separate and a jump shows.

Strains are the Green–Lagrange components in the element's *reference local frame*: an orthonormal
frame ``Q`` of the reference gradients ``J0 = Q L`` (thin QR, ``diag L > 0``), first axis along the
reference axis ``R_x``. Then ``E = ½ L⁻ᵀ (JᵀJ − J0ᵀJ0) L⁻¹``, which for a fully parameterised
element equals ``Qᵀ ½(FᵀF − I) Q`` with ``F = J J0⁻¹`` (so ``ε_xx`` is the axial strain of a curved
beam too) and for a cable is ``½(|r_x|²/|R_x|² − 1)``.

A planar cable has no section gradient; at a fibre ``y`` off its centre line ``ε_xx`` is that of
its force model (thesis Eq. 4.8–4.10, Euler–Bernoulli): ``ε(y) = ε − y (κ − κ₀)`` with the signed
curvature ``κ``, so ribbons of bent cables show tension and compression across the section.

Plates (``plate``, ``fullplate``) are sampled on their mid-surface. ``exx, eyy, exy`` are its
membrane Green strains in the reference local frame (the first two columns of ``Q``: x along
``R_x``, y normal to it in the tangent plane; for ``fullplate`` the in-plane block of the 3-D strain
above, which is the same, since ``L`` is upper triangular). ``kxx, kyy, kxy`` are the bending
curvature changes of the Kirchhoff–Love model (docs/plates.md, ``plate-kl``),
``κ_ab = r_,ab·n − R_,ab·N`` with ``n = r_x×r_y/|r_x×r_y|``, turned into the same frame,
``K = L⁻ᵀ κ L⁻¹`` (1/m); ``kxx = 1/R`` for a flat plate bent to a cylinder of radius R about y,
towards ``+n``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from icada.errors import IcadaError

__all__ = [
    "FIELDS",
    "FieldInfo",
    "FieldSampler",
    "arc_length",
    "available_fields",
    "field_values",
    "local_strain",
    "section_extent",
]

_STRAIN_INDEX = {"exx": (0, 0), "eyy": (1, 1), "ezz": (2, 2), "exy": (0, 1), "exz": (0, 2),
                 "eyz": (1, 2)}
_BENDING_INDEX = {"kxx": (0, 0), "kyy": (1, 1), "kxy": (0, 1)}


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
        FieldInfo("kxx", "curvature change κ_xx", "1/m", "curvature change k_xx"),
        FieldInfo("kyy", "curvature change κ_yy", "1/m", "curvature change k_yy"),
        FieldInfo("kxy", "curvature change κ_xy", "1/m", "curvature change k_xy"),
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
    else:  # plates: bending curvature changes of the mid-surface
        names += list(_BENDING_INDEX)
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


class FieldSampler:
    """Fields of many configurations at fixed local points ``x``.

    The shape functions and every reference quantity (``J0`` and its QR factor, ``R``, ``κ0``)
    depend on the points only, so they are computed once here and each configuration costs a few
    batched products (exports and animations evaluate every field at every output time).

    Parameters
    ----------
    mesh : solver.mesh.Mesh
    x : ndarray, shape (n_pts, 3) or (n_el, n_pts, 3)
        Local points (m).
    """

    def __init__(self, mesh, x: np.ndarray) -> None:
        el, size = mesh.element, mesh.sizes
        self.mesh, self.k = mesh, _strain_rank(el)
        self.n_pts = np.asarray(x).shape[-2]
        self._x = x
        self._s = el.shape(x, size)
        self._ds = el.shape_derivatives(x, size)[..., : self.k, :]
        self._d2s = None
        self._fibre_y = None
        if el.name == "cable2d":  # Euler–Bernoulli fibres: ε(y) = ε − y Δκ
            y = np.broadcast_to(np.asarray(x, dtype=float)[..., 1], self._s.shape[:2])
            self._fibre_y = y if np.any(y != 0.0) else None
        e0 = self._nodal(mesh.e0)
        self._r0 = self._position(e0)
        self._j0 = self._jacobian(e0)
        _, l = np.linalg.qr(self._j0)
        # QR is unique up to the signs of L's rows; positive diagonal puts axis 1 along +R_x.
        sign = np.sign(np.diagonal(l, axis1=-2, axis2=-1))
        self._linv = np.linalg.inv(l * sign[..., :, None])
        self._gram0 = np.swapaxes(self._j0, -1, -2) @ self._j0
        self._kappa0 = None
        self._d2_plate = None  # plates: rows of (r_xx, r_yy, r_xy), (n_el, n_pts, 3, n_shape)
        self._b0 = None  # plates: reference r_,ab·N, (n_el, n_pts, 3)

    def _nodal(self, e: np.ndarray) -> np.ndarray:
        el = self.mesh.element
        return self.mesh.element_coordinates(e).reshape(self.mesh.n_elements, el.n_shape, el.dim)

    def _position(self, en: np.ndarray) -> np.ndarray:
        return np.einsum("eps,esi->epi", self._s, en)

    def _jacobian(self, en: np.ndarray) -> np.ndarray:
        """``(n_el, n_pts, dim, k)``: gradients along the parameterised directions."""
        return np.einsum("epjs,esi->epij", self._ds, en)

    def _curvature(self, en: np.ndarray) -> np.ndarray:
        """Centre-line curvature as :func:`solver.kinematics.curvature` (signed in 2-D)."""
        if self._d2s is None:
            self._d2s = self.mesh.element.shape_second(self._x, self.mesh.sizes)[..., 0, 0, :]
        rx = np.einsum("eps,esi->epi", self._ds[..., 0, :], en)
        rxx = np.einsum("eps,esi->epi", self._d2s, en)
        norm3 = np.einsum("epi,epi->ep", rx, rx) ** 1.5
        if rx.shape[-1] == 2:
            return (rx[..., 0] * rxx[..., 1] - rx[..., 1] * rxx[..., 0]) / norm3
        return np.linalg.norm(np.cross(rx, rxx), axis=-1) / norm3

    def positions(self, e: np.ndarray) -> np.ndarray:
        """Positions ``(n_el, n_pts, dim)`` (m) of configuration ``e`` at the points."""
        return self._position(self._nodal(e))

    def strain(self, e: np.ndarray) -> np.ndarray:
        """Local-frame Green–Lagrange strain ``(n_el, n_pts, k, k)`` of configuration ``e``."""
        en = self._nodal(e)
        j = self._jacobian(en)
        diff = np.swapaxes(j, -1, -2) @ j - self._gram0
        strain = 0.5 * np.swapaxes(self._linv, -1, -2) @ diff @ self._linv
        if self._fibre_y is not None:
            strain[..., 0, 0] -= self._fibre_y * self._kappa_change(en)
        return strain

    def _kappa_change(self, en: np.ndarray) -> np.ndarray:
        if self._kappa0 is None:
            self._kappa0 = self._curvature(self._nodal(self.mesh.e0))
        return self._curvature(en) - self._kappa0

    def _normal_curvature(self, en: np.ndarray) -> np.ndarray:
        """Plates: ``b_I = r_,I·n`` for I = (xx, yy, xy), ``(n_el, n_pts, 3)`` in 1/m."""
        from solver.forces.plate_kl import PlateKL

        if self._d2_plate is None:
            d2 = self.mesh.element.shape_second(self._x, self.mesh.sizes)
            self._d2_plate = np.stack([d2[..., 0, 0, :], d2[..., 1, 1, :], d2[..., 0, 1, :]], 2)
        y = np.concatenate([self._jacobian(en)[..., :2].swapaxes(-1, -2),
                            np.einsum("epIs,esi->epIi", self._d2_plate, en)], axis=2)
        return PlateKL._curvature(y)[0]  # the plate-kl definition, not a second one

    def bending(self, e: np.ndarray) -> np.ndarray:
        """Plates: curvature change ``K = L⁻ᵀ κ L⁻¹`` in the reference local frame,
        ``(n_el, n_pts, 2, 2)`` in 1/m, of configuration ``e`` (see module)."""
        if self.mesh.element.size_width != 2:
            raise IcadaError(f"bending curvatures: {self.mesh.element.name} is not a plate")
        if self._b0 is None:
            self._b0 = self._normal_curvature(self._nodal(self.mesh.e0))
        db = self._normal_curvature(self._nodal(e)) - self._b0
        kappa = np.stack([db[..., [0, 2]], db[..., [2, 1]]], axis=-2)
        # L⁻¹ is upper triangular: its in-plane block is the inverse of the tangent-plane factor
        linv = self._linv[..., :2, :2]
        return np.swapaxes(linv, -1, -2) @ kappa @ linv

    def area_ratio(self, e: np.ndarray) -> np.ndarray:
        """Fully parameterised: Nanson ``da/dA = det F |F⁻ᵀ N|`` with ``F = J J0⁻¹`` and the
        section normal ``N = R_x/|R_x|``; surfaces (plates, strips): ``√(det JᵀJ / det J0ᵀJ0)``."""
        j, j0 = self._jacobian(self._nodal(e)), self._j0
        if not self.mesh.element.fully_parameterised:
            gram = np.linalg.det(np.swapaxes(j, -1, -2) @ j)
            return np.sqrt(gram / np.linalg.det(self._gram0))
        n = j0[..., 0] / np.linalg.norm(j0[..., 0], axis=-1, keepdims=True)
        # F⁻ᵀ N = J⁻ᵀ (J0ᵀ N), det F = det J / det J0
        cof_n = np.linalg.solve(np.swapaxes(j, -1, -2), (np.swapaxes(j0, -1, -2) @ n[..., None]))
        return np.linalg.det(j) / np.linalg.det(j0) * np.linalg.norm(cof_n[..., 0], axis=-1)

    def values(self, e: np.ndarray, name: str) -> np.ndarray:
        """Field ``name`` of configuration ``e (n_coordinates,)``, ``(n_el, n_pts)``."""
        check_field(self.mesh.element, name)
        if name in _STRAIN_INDEX:
            i, j = _STRAIN_INDEX[name]
            return self.strain(e)[..., i, j]
        if name in _BENDING_INDEX:
            return self.bending(e)[(..., *_BENDING_INDEX[name])]
        if name == "area_ratio":
            return self.area_ratio(e)
        if name == "element":
            return np.repeat(np.arange(self.mesh.n_elements, dtype=float)[:, None], self.n_pts, 1)
        en = self._nodal(e)
        if name == "kappa":
            return self._kappa_change(en)
        u = self._position(en) - self._r0
        if name == "disp":
            return np.linalg.norm(u, axis=-1)
        return u[..., "xyz".index(name[1])]

    def many(self, e: np.ndarray, names) -> dict[str, np.ndarray]:
        """Several fields of one configuration; the strain and bending tensors are computed once."""
        out, tensors = {}, {}
        for name in names:
            for kind, index, fn in (("strain", _STRAIN_INDEX, self.strain),
                                    ("bending", _BENDING_INDEX, self.bending)):
                if name in index:
                    check_field(self.mesh.element, name)
                    if kind not in tensors:
                        tensors[kind] = fn(e)
                    out[name] = tensors[kind][(..., *index[name])]
                    break
            else:
                out[name] = self.values(e, name)
        return out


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
    return FieldSampler(mesh, x).values(e, name)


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
