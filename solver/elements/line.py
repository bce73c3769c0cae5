"""Two-node ANCF line elements: cables, fully parameterised beams and the complete cubic×linear
element.

Every shape function factors as ``f(x) · g(y, z)`` with ``f`` a cubic Hermite or linear
function along
the axis and ``g ∈ {1, y, z}`` (physical cross-section coordinates, centroidal), which makes the
derivatives and the mass integrals straightforward and exact.

* cable2d / cable3d (gradient deficient, Gerstmayr & Shabana 2006): kinds (r, r_x).
* beam2d (Omar & Shabana 2001, thesis Eq. 2.9): kinds (r, r_x, r_y), ``s3 = y(1 − ξ)``, ``s6 =
y ξ``.
* beam3d (Yakoub & Shabana 2001, thesis Eq. 3.9): kinds (r, r_x, r_y, r_z).
* cubiclinear (thesis §3.2): kinds (r, r_x, r_y, r_xy) with r_y interpolated by the Hermite
functions,
  i.e. the complete basis 1, x, x², x³, y, xy, x²y, x³y, so a cubic×linear B-spline surface converts
  exactly.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from solver.elements.base import Element, Section, hermite_basis, line_rule, linear_basis
from solver.errors import SolverError

__all__ = ["Beam2D", "Beam3D", "Cable2D", "Cable3D", "CubicLinear", "LineElement"]

# (axial family, index, section factor) per node kind; family "H": Hermite column index offset
# (value 0 / slope 1) added to 2·node, family "L": linear column = node; factor 0: 1, 1: y, 2: z.
_HERMITE_KINDS = {"r": ("H", 0, 0), "r_x": ("H", 1, 0)}
_BEAM_KINDS = {**_HERMITE_KINDS, "r_y": ("L", 0, 1), "r_z": ("L", 0, 2)}
_CUBICLINEAR_KINDS = {**_HERMITE_KINDS, "r_y": ("H", 0, 1), "r_xy": ("H", 1, 1)}


@dataclass(frozen=True)
class LineElement(Element):
    """Two-node line element with a cross section (the mass matrix integrates over it)."""

    section: Section = field(default_factory=lambda: Section.rectangle(1.0, 1.0))
    _kind_table: ClassVar[dict[str, tuple[str, int, int]]] = _BEAM_KINDS

    def __post_init__(self) -> None:
        if not isinstance(self.section, Section):
            raise SolverError(f"{self.name}: section must be a solver.elements.Section")

    def _basis(self, x: np.ndarray, size: np.ndarray, order: int) -> list[np.ndarray]:
        l = size[:, None]
        xi = x[..., 0] / l
        fam = {"H": hermite_basis(xi, l, order), "L": linear_basis(xi, l, order)}
        one = np.ones_like(xi)
        g = [one, x[..., 1], x[..., 2]]  # section factors 1, y, z
        cols_f, cols_g = [], []
        for node in range(2):
            for kind in self.node_kinds:
                family, slope, factor = self._kind_table[kind]
                col = 2 * node + slope if family == "H" else node
                cols_f.append(fam[family][:, ..., col])
                cols_g.append(factor)
        f = np.stack(cols_f, axis=-1)  # (order+1, n_el, n_pts, n_shape)
        gv = np.stack([g[k] for k in cols_g], axis=-1)
        # ∂g/∂(y, z): unit for g = y (axis 1) or g = z (axis 2)
        gd = np.zeros((3, len(cols_g)))
        for j, k in enumerate(cols_g):
            if k:
                gd[k, j] = 1.0
        out = [f[0] * gv]
        if order >= 1:
            d1 = np.empty(xi.shape + (3, self.n_shape))
            d1[..., 0, :] = f[1] * gv
            d1[..., 1, :] = f[0] * gd[1]
            d1[..., 2, :] = f[0] * gd[2]
            out.append(d1)
        if order >= 2:
            d2 = np.zeros(xi.shape + (3, 3, self.n_shape))
            d2[..., 0, 0, :] = f[2] * gv
            d2[..., 0, 1, :] = d2[..., 1, 0, :] = f[1] * gd[1]
            d2[..., 0, 2, :] = d2[..., 2, 0, :] = f[1] * gd[2]
            out.append(d2)
        return out

    def volume_rule(self, size: np.ndarray | float, n: int = 4) -> tuple[np.ndarray, np.ndarray]:
        """Gauss rule along the axis (``n`` points) × the exact 4-point section rule."""
        return line_rule(self.check_size(size), self.section, n)


@dataclass(frozen=True)
class Cable2D(LineElement):
    """Planar gradient-deficient cable: nodes (r, r_x), 8 coordinates."""

    name: ClassVar[str] = "cable2d"
    dim: ClassVar[int] = 2
    node_kinds: ClassVar[tuple[str, ...]] = ("r", "r_x")
    _kind_table: ClassVar[dict[str, tuple[str, int, int]]] = _HERMITE_KINDS


@dataclass(frozen=True)
class Cable3D(LineElement):
    """Spatial gradient-deficient cable: nodes (r, r_x), 12 coordinates."""

    name: ClassVar[str] = "cable3d"
    dim: ClassVar[int] = 3
    node_kinds: ClassVar[tuple[str, ...]] = ("r", "r_x")
    _kind_table: ClassVar[dict[str, tuple[str, int, int]]] = _HERMITE_KINDS


@dataclass(frozen=True)
class Beam2D(LineElement):
    """Planar fully parameterised shear-deformable beam (thesis Eq. 2.9), 12 coordinates.

    The section's y extent is the beam height (``Section.iz`` = ∫y² dA pairs with r_y).
    """

    name: ClassVar[str] = "beam2d"
    dim: ClassVar[int] = 2
    node_kinds: ClassVar[tuple[str, ...]] = ("r", "r_x", "r_y")
    fully_parameterised: ClassVar[bool] = True


@dataclass(frozen=True)
class Beam3D(LineElement):
    """Spatial fully parameterised beam (thesis Eq. 3.9), 24 coordinates."""

    name: ClassVar[str] = "beam3d"
    dim: ClassVar[int] = 3
    node_kinds: ClassVar[tuple[str, ...]] = ("r", "r_x", "r_y", "r_z")
    fully_parameterised: ClassVar[bool] = True


@dataclass(frozen=True)
class CubicLinear(LineElement):
    """Complete cubic×linear element (thesis §3.2): nodes (r, r_x, r_y, r_xy), r cubic in x,
    linear in y.

    ``dim`` is 2 (planar shear beam that includes the x²y, x³y terms; fully parameterised) or 3 (a
    cubic×linear surface strip in space; gradient deficient). The section's y extent is the strip
    width (centroidal, the nodes lie on y = 0); ``Section.width`` is the thickness.
    """

    name: ClassVar[str] = "cubiclinear"
    dim: int = field(default=2, kw_only=True)  # type: ignore[misc]
    node_kinds: ClassVar[tuple[str, ...]] = ("r", "r_x", "r_y", "r_xy")
    _kind_table: ClassVar[dict[str, tuple[str, int, int]]] = _CUBICLINEAR_KINDS

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.dim not in (2, 3):
            raise SolverError(f"cubiclinear: dim must be 2 or 3, got {self.dim!r}")

    @property
    def fully_parameterised(self) -> bool:  # type: ignore[override]
        """Planar: (r_x, r_y) span the plane; spatial: a surface strip has no r_z."""
        return self.dim == 2
