"""Nonlinear joints of a :class:`~solver.multibody.MultibodySystem` (Lagrange multipliers).

Linear ANCF joints are eliminated in the mesh (``e = B q + b``); what remains nonlinear is kept
here and enforced by the index-3 implicit integrators:

* :class:`PinJoint` — pin / spherical joint ``r₁ − r₂ = 0`` between points of the mesh
  (:class:`MeshPoint`), of planar rigid bodies (:class:`BodyPoint`, ``x + R(θ) s``), of spatial
  bodies (:class:`SpatialBodyPoint`, ``r + A s``, linear in natural coordinates) or of the ground
  (:class:`GroundPoint`).
* :class:`SlidingJoint` — thesis §4.3.3 (Eq. 4): with the two *non-generalized coordinates*
  ``u`` (position of the joint point along the base element i) and ``m`` (ratio of the gradient
  lengths along the sliding axis),

  .. math:: r^i(u) - r^j_P = 0, \\qquad r^i_ζ(u) - m\\, r^j_γ = 0,

  which removes 2 rotations and 2 translations in space (1 + 1 in the plane) without local
  frames. ``u`` and ``m`` carry no mass; the constraint rows determine them.

A joint sees the system through a :class:`JointContext` (coordinate slices, the mesh and
``e = B q + b(t)``) and returns ``Φ``, dense-row Jacobians and ``∂(Φ_qᵀλ)/∂q``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from solver.bodies import rotation2d
from solver.errors import SolverError

__all__ = [
    "BodyPoint",
    "GroundPoint",
    "JointContext",
    "MeshPoint",
    "PinJoint",
    "RigidBodyConstraint",
    "SlidingJoint",
    "SpatialBodyPoint",
]


@dataclass
class JointContext:
    """What a joint needs of the system: layout and the mesh map.

    Attributes
    ----------
    n : int
        Number of system coordinates.
    mesh_slice : slice
        Reduced mesh coordinates in ``q``.
    body_slices : dict name -> slice
    extra : slice
        The joint's own (non-generalized) coordinates.
    model : AncfModel or None
    """

    n: int
    mesh_slice: slice
    body_slices: dict
    extra: slice
    model: object = None
    _cache: dict = field(default_factory=dict, repr=False)

    def element_rows(self, element: int) -> np.ndarray:
        """Global mesh coordinates of ``element`` ``(n_coords,)``."""
        if "dof" not in self._cache:
            self._cache["dof"] = self.model.mesh.dof_map
        return self._cache["dof"][element]

    def moving_shape(self, element: int, u: float) -> tuple[np.ndarray, ...]:
        """Shape functions and their first/second derivatives at ``(u, 0, 0)``; the last point is
        kept because constraints, Jacobian and force Jacobian of one Newton iterate share it."""
        key = ("U", element)
        hit = self._cache.get(key)
        if hit is None or hit[0] != u:
            x = (u, 0.0, 0.0)
            hit = (u,) + tuple(_shape(self.model, element, x, k) for k in (0, 1, 2))
            self._cache[key] = hit
        return hit[1:]

    def fixed_shape(self, element: int, x, order: int) -> np.ndarray:
        """:func:`_shape` at a fixed material point, memoised (joint points do not move)."""
        key = ("S", element, tuple(x), order)
        if key not in self._cache:
            self._cache[key] = _shape(self.model, element, x, order)
        return self._cache[key]

    def mesh_coordinates(self, t: float, q: np.ndarray) -> np.ndarray:
        """``e = B q_mesh + b(t)``."""
        return self.model.coordinates(t, q[self.mesh_slice])[0]

    def lift(self, element: int, rows: np.ndarray) -> np.ndarray:
        """Map ``rows (k, n_coords)`` on element coordinates to system coordinates ``(k, n)``."""
        key = ("B", element)
        if key not in self._cache:  # dense rows of B for the element (n_coords, n_mesh_dof)
            self._cache[key] = self.model.B[self.element_rows(element)].toarray()
        out = np.zeros((rows.shape[0], self.n))
        out[:, self.mesh_slice] = rows @ self._cache[key]
        return out


def _shape(model, element: int, x, order: int) -> np.ndarray:
    """Shape functions (order 0: (n_shape,), 1: (3, n_shape), 2: (3, 3, n_shape)) at local ``x``."""
    el, size = model.mesh.element, model.mesh.sizes[element : element + 1]
    pts = np.asarray(x, dtype=float).reshape(1, 3)
    if order == 0:
        return el.shape(pts, size)[0, 0]
    if order == 1:
        return el.shape_derivatives(pts, size)[0, 0]
    return el.shape_second(pts, size)[0, 0]


def _kron(shape_row: np.ndarray, d: int) -> np.ndarray:
    """Row of scalar shape functions → ``(d, n_shape·d)`` matrix ``S`` with ``r = S e``."""
    return np.kron(shape_row[None, :], np.eye(d))


@dataclass(frozen=True)
class MeshPoint:
    """Material point of the mesh: element index and local point ``x (3,)`` [m]."""

    element: int
    x: tuple[float, ...] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "x", tuple(float(v) for v in self.x) + (0.0,) * (3 - len(self.x)))

    def evaluate(self, ctx: JointContext, t: float, q: np.ndarray):
        """Position ``(d,)``, Jacobian ``(d, n)`` and the θθ-curvature (None: linear in q)."""
        d = ctx.model.mesh.element.dim
        S = _kron(ctx.fixed_shape(self.element, self.x, 0), d)
        e = ctx.mesh_coordinates(t, q)[ctx.element_rows(self.element)]
        return S @ e, ctx.lift(self.element, S), None


@dataclass(frozen=True)
class BodyPoint:
    """Point ``s (2,)`` [m] in the frame of a :class:`~solver.bodies.PlanarBody`."""

    body: str
    s: tuple[float, float] = (0.0, 0.0)

    dim = 2

    def evaluate(self, ctx: JointContext, t: float, q: np.ndarray):
        """Position, Jacobian ``(2, n)`` and ``(index of θ, ∂²r/∂θ² (2,))``."""
        if self.body not in ctx.body_slices:
            raise SolverError(f"joint: unknown body {self.body!r}")
        sl = ctx.body_slices[self.body]
        qb = q[sl]
        Rs = rotation2d(qb[2]) @ np.asarray(self.s, dtype=float)
        J = np.zeros((2, ctx.n))
        J[:, sl.start : sl.start + 2] = np.eye(2)
        J[:, sl.start + 2] = [-Rs[1], Rs[0]]
        return qb[:2] + Rs, J, (sl.start + 2, -Rs)


@dataclass(frozen=True)
class SpatialBodyPoint:
    """Point ``s (3,)`` [m] in the frame of a :class:`~solver.bodies.SpatialBody`:
    ``r + A s = r + s₁u + s₂v + s₃w`` — linear in the natural coordinates."""

    body: str
    s: tuple[float, float, float] = (0.0, 0.0, 0.0)

    dim = 3

    def evaluate(self, ctx: JointContext, t: float, q: np.ndarray):
        """Position ``(3,)``, constant Jacobian ``(3, n)``, no curvature."""
        if self.body not in ctx.body_slices:
            raise SolverError(f"joint: unknown body {self.body!r}")
        i0 = ctx.body_slices[self.body].start
        J = np.zeros((3, ctx.n))
        J[:, i0 : i0 + 3] = np.eye(3)
        for k in range(3):
            J[:, i0 + 3 * (k + 1) : i0 + 3 * (k + 2)] = self.s[k] * np.eye(3)
        return J[:, i0 : i0 + 12] @ q[i0 : i0 + 12], J, None


@dataclass(frozen=True)
class GroundPoint:
    """Fixed point of the ground [m]."""

    point: tuple[float, ...]

    def evaluate(self, ctx: JointContext, t: float, q: np.ndarray):
        """Constant position, zero Jacobian."""
        p = np.asarray(self.point, dtype=float)
        return p, np.zeros((p.size, ctx.n)), None


@dataclass(frozen=True)
class PinJoint:
    """Pin (planar) or spherical (spatial) joint ``r₁ − r₂ = 0`` between two points (mesh, body
    or ground)."""

    first: object
    second: object
    name: str = "pin"

    n_extra = 0

    def n_equations(self, dim: int) -> int:
        """Position rows: 3 with a spatial body point, 2 with a planar one, else ``dim``."""
        for p in (self.first, self.second):
            if isinstance(p, (SpatialBodyPoint, BodyPoint)):
                return p.dim
        return dim

    def initial_extra(self, ctx: JointContext, q: np.ndarray) -> np.ndarray:
        """No extra coordinates."""
        return np.zeros(0)

    def _parts(self, ctx, t, q):
        return self.first.evaluate(ctx, t, q), self.second.evaluate(ctx, t, q)

    def constraints(self, ctx: JointContext, t: float, q: np.ndarray) -> np.ndarray:
        """``Φ (2,)`` [m]."""
        (r1, _, _), (r2, _, _) = self._parts(ctx, t, q)
        return r1 - r2

    def jacobian(self, ctx: JointContext, t: float, q: np.ndarray) -> np.ndarray:
        """``Φ_q (2, n)``."""
        (_, J1, _), (_, J2, _) = self._parts(ctx, t, q)
        return J1 - J2

    def force_jacobian(self, ctx: JointContext, t: float, q: np.ndarray, lam: np.ndarray):
        """``∂(Φ_qᵀλ)/∂q`` as COO triplets (rows, cols, values)."""
        rows, cols, vals = [], [], []
        for sign, (_, _, curv) in zip((1.0, -1.0), self._parts(ctx, t, q), strict=True):
            if curv is not None:
                i, r_tt = curv
                rows.append(i), cols.append(i), vals.append(sign * float(lam @ r_tt))
        return rows, cols, vals


@dataclass(frozen=True)
class SlidingJoint:
    """Sliding joint of thesis §4.3.3 between base element ``i`` and slider element ``j``.

    Parameters
    ----------
    base, slider : int
        Element indices of the mesh.
    slider_x : array_like (3,)
        Local joint point ``P`` on the slider [m].
    base_axis, slider_axis : int
        Local coordinate lines ζ (of i) and γ (of j) along the sliding axis (0 = x, 1 = y, 2 = z).
    u0 : float or None
        Initial position along the base element's x [m]; None: closest to ``P`` at the start.
    name : str
    """

    base: int
    slider: int
    slider_x: tuple[float, ...] = (0.0, 0.0, 0.0)
    base_axis: int = 0
    slider_axis: int = 0
    u0: float | None = None
    name: str = "sliding"

    n_extra = 2

    def __post_init__(self) -> None:
        object.__setattr__(
            self,
            "slider_x",
            tuple(float(v) for v in self.slider_x) + (0.0,) * (3 - len(self.slider_x)),
        )
        if self.base_axis not in (0, 1, 2) or self.slider_axis not in (0, 1, 2):
            raise SolverError(f"joint {self.name}: base_axis/slider_axis must be 0, 1 or 2")

    def n_equations(self, dim: int) -> int:
        """``2 dim``: position and gradient rows."""
        return 2 * dim

    def _vectors(self, ctx, t, q):
        d = ctx.model.mesh.element.dim
        e = ctx.mesh_coordinates(t, q)
        ei = e[ctx.element_rows(self.base)].reshape(-1, d)
        ej = e[ctx.element_rows(self.slider)].reshape(-1, d)
        u, m = q[ctx.extra]
        Si0, Si1, Si2 = ctx.moving_shape(self.base, float(u))
        Sj0, Sj1 = (ctx.fixed_shape(self.slider, self.slider_x, k) for k in (0, 1))
        z, g = self.base_axis, self.slider_axis
        return dict(
            d=d,
            ei=ei,
            ej=ej,
            u=u,
            m=m,
            Si0=Si0,
            Siz=Si1[z],
            Six=Si1[0],
            Sizx=Si2[z, 0],
            Sixx=Si2[0, 0],
            Sj0=Sj0,
            Sjg=Sj1[g],
        )

    def initial_extra(self, ctx: JointContext, q: np.ndarray) -> np.ndarray:
        """``(u0, m0)`` from the reference: ``u`` given or projected, ``m = |r^i_ζ|/|r^j_γ|``."""
        model = ctx.model
        d = model.mesh.element.dim
        e = ctx.mesh_coordinates(0.0, q)
        ei = e[ctx.element_rows(self.base)].reshape(-1, d)
        ej = e[ctx.element_rows(self.slider)].reshape(-1, d)
        P = _shape(model, self.slider, self.slider_x, 0) @ ej
        if self.u0 is None:
            us = np.linspace(0.0, model.mesh.sizes[self.base], 201)
            pts = np.stack([_shape(model, self.base, (x, 0, 0), 0) @ ei for x in us])
            u = float(us[np.argmin(np.linalg.norm(pts - P, axis=1))])
        else:
            u = float(self.u0)
        rz = _shape(model, self.base, (u, 0, 0), 1)[self.base_axis] @ ei
        rg = _shape(model, self.slider, self.slider_x, 1)[self.slider_axis] @ ej
        return np.array([u, float(rz @ rg / (rg @ rg))])

    def constraints(self, ctx: JointContext, t: float, q: np.ndarray) -> np.ndarray:
        """``Φ (2 d,)``: position [m] then gradient (dimensionless) rows."""
        z = self._vectors(ctx, t, q)
        pos = z["Si0"] @ z["ei"] - z["Sj0"] @ z["ej"]
        grad = z["Siz"] @ z["ei"] - z["m"] * (z["Sjg"] @ z["ej"])
        return np.concatenate([pos, grad])

    def jacobian(self, ctx: JointContext, t: float, q: np.ndarray) -> np.ndarray:
        """``Φ_q (2 d, n)`` including the ``u`` and ``m`` columns."""
        z = self._vectors(ctx, t, q)
        d, iu, im = z["d"], ctx.extra.start, ctx.extra.start + 1
        J = np.zeros((2 * d, ctx.n))
        J[:d] = ctx.lift(self.base, _kron(z["Si0"], d)) - ctx.lift(self.slider, _kron(z["Sj0"], d))
        J[d:] = ctx.lift(self.base, _kron(z["Siz"], d)) - z["m"] * ctx.lift(
            self.slider, _kron(z["Sjg"], d)
        )
        J[:d, iu] = z["Six"] @ z["ei"]  # ∂r^i/∂u = r^i_x
        J[d:, iu] = z["Sizx"] @ z["ei"]  # ∂r^i_ζ/∂u = r^i_ζx
        J[d:, im] = -(z["Sjg"] @ z["ej"])
        return J

    def force_jacobian(self, ctx: JointContext, t: float, q: np.ndarray, lam: np.ndarray):
        """``∂(Φ_qᵀλ)/∂q`` as COO triplets: the (e, u), (u, u) and (e, m) couplings."""
        z = self._vectors(ctx, t, q)
        d, iu, im = z["d"], ctx.extra.start, ctx.extra.start + 1
        lp, lg = lam[:d], lam[d:]
        # ∂/∂u of the e-columns of λᵀΦ_q and of the u-column; the third x-derivative of the
        # cubic Hermite functions is constant, so a central difference of S_ζx is exact.
        h = 1e-3 * ctx.model.mesh.sizes[self.base]
        Szxx = (
            _shape(ctx.model, self.base, (z["u"] + h, 0, 0), 2)[self.base_axis, 0]
            - _shape(ctx.model, self.base, (z["u"] - h, 0, 0), 2)[self.base_axis, 0]
        ) / (2 * h)
        row_u = ctx.lift(self.base, (_kron(z["Six"], d).T @ lp + _kron(z["Sizx"], d).T @ lg)[None])
        row_m = -ctx.lift(self.slider, (_kron(z["Sjg"], d).T @ lg)[None])
        uu = float(lp @ (z["Sixx"] @ z["ei"]) + lg @ (Szxx @ z["ei"]))
        cols = np.flatnonzero(row_u[0])
        colm = np.flatnonzero(row_m[0])
        rows = [iu] * cols.size + list(cols) + [im] * colm.size + list(colm) + [iu]
        cc = list(cols) + [iu] * cols.size + list(colm) + [im] * colm.size + [iu]
        vals = list(row_u[0, cols]) * 2 + list(row_m[0, colm]) * 2 + [uu]
        return rows, cc, vals


#: Pairs (a, b) of rotation columns in the six orthonormality conditions of a natural-coordinate
#: body: ½(a·a − 1) for a = b, a·b otherwise.
_ORTHO_PAIRS = ((0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (2, 0))


@dataclass(frozen=True)
class RigidBodyConstraint:
    """Orthonormality of the rotation columns ``u, v, w`` of a :class:`~solver.bodies.SpatialBody`
    (6 equations, quadratic: constant second derivatives)."""

    body: str
    name: str = "rigid body"

    n_extra = 0

    def n_equations(self, dim: int) -> int:
        """6."""
        return 6

    def initial_extra(self, ctx: JointContext, q: np.ndarray) -> np.ndarray:
        """No extra coordinates."""
        return np.zeros(0)

    def _cols(self, ctx, q):
        sl = ctx.body_slices[self.body]
        return sl.start + 3, q[sl][3:12].reshape(3, 3)  # rows of the reshape: u, v, w

    def constraints(self, ctx: JointContext, t: float, q: np.ndarray) -> np.ndarray:
        """``Φ (6,)``."""
        _, c = self._cols(ctx, q)
        return np.array(
            [c[a] @ c[b] - (0.5 * (c[a] @ c[a]) + 0.5 if a == b else 0.0) for a, b in _ORTHO_PAIRS]
        )

    def jacobian(self, ctx: JointContext, t: float, q: np.ndarray) -> np.ndarray:
        """``Φ_q (6, n)``."""
        i0, c = self._cols(ctx, q)
        J = np.zeros((6, ctx.n))
        for k, (a, b) in enumerate(_ORTHO_PAIRS):
            J[k, i0 + 3 * a : i0 + 3 * a + 3] += c[b] if a != b else c[a]
            if a != b:
                J[k, i0 + 3 * b : i0 + 3 * b + 3] += c[a]
        return J

    def force_jacobian(self, ctx: JointContext, t: float, q: np.ndarray, lam: np.ndarray):
        """``Σ λ_k ∂²Φ_k/∂q²`` as COO triplets (constant blocks ``λ_k I``)."""
        i0, _ = self._cols(ctx, q)
        rows, cols, vals = [], [], []
        for k, (a, b) in enumerate(_ORTHO_PAIRS):
            for x, y in ((a, b), (b, a)) if a != b else ((a, a),):
                for c3 in range(3):
                    rows.append(i0 + 3 * x + c3), cols.append(i0 + 3 * y + c3)
                    vals.append(float(lam[k]))
        return rows, cols, vals
