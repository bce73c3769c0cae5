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

A joint sees the system through a :class:`SystemView` (coordinate slices, the mesh and
``e = B q + b(t)``) and returns ``Φ``, dense-row Jacobians and ``∂(Φ_qᵀλ)/∂q``. A kind may also
evaluate many of its joints at once (``grouped``, see
:meth:`~solver.multibody.MultibodySystem._group_joints`): the pins between planar bodies and the
ground — a rigid-link track has one per link — are :class:`PlanarPins`, vectorised over the pins.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from solver.bodies import rotation2d
from solver.errors import SolverError
from solver.items import SystemView, shape_at
from solver.markers import BodyPoint, GroundPoint, kron_rows

__all__ = [
    "FixedJoint", "PinJoint", "PlanarPins", "PrismaticJoint", "RigidBodyConstraint",
    "SlidingJoint",
]


@dataclass(frozen=True)
class PinJoint:
    """Pin (planar) or spherical (spatial) joint ``r₁ − r₂ = 0`` between two points (mesh, body
    or ground).

    A pin between points of planar bodies or the ground is evaluated by :class:`PlanarPins`
    (the system evaluates all of them at once, this joint alone as a group of one); pins with a
    mesh or spatial-body point by their markers.
    """

    first: object
    second: object
    name: str = "pin"

    n_extra = 0

    def n_equations(self, view: SystemView) -> int:
        """Position rows: the markers' dimension (they must agree)."""
        dims = {self.first.dim(view), self.second.dim(view)}
        if len(dims) != 1:
            raise SolverError(
                f"joint {self.name!r}: its markers have {' and '.join(map(str, sorted(dims)))} "
                "position components (a planar and a spatial point cannot be pinned)"
            )
        return dims.pop()

    def initial_extra(self, ctx: SystemView, q: np.ndarray) -> np.ndarray:
        """No extra coordinates."""
        return np.zeros(0)

    @classmethod
    def grouped(cls, joints, views, starts):
        """The pins among ``joints`` that :class:`PlanarPins` evaluates together.

        Parameters
        ----------
        joints : sequence of joints
            Every joint of a system, in order.
        views : sequence of SystemView
            Their views.
        starts : ndarray of int (len(joints),)
            Each joint's first row in the system's ``Φ``.

        Returns
        -------
        groups : list of PlanarPins
            At most one group (none if no joint is a planar pin).
        taken : set of int
            Positions in ``joints`` the group evaluates.
        """
        taken = [k for k, j in enumerate(joints) if type(j) is cls and _planar_pin(j)]
        if not taken:
            return [], set()
        group = PlanarPins([joints[k] for k in taken], views[taken[0]],
                           np.asarray(starts)[taken])
        return [group], set(taken)

    def _alone(self, ctx: SystemView) -> PlanarPins | None:
        return PlanarPins([self], ctx, np.zeros(1, dtype=np.intp)) if _planar_pin(self) else None

    def _parts(self, ctx, t, q):
        return self.first.evaluate(ctx, t, q), self.second.evaluate(ctx, t, q)

    def constraints(self, ctx: SystemView, t: float, q: np.ndarray) -> np.ndarray:
        """``Φ (d,)`` [m]."""
        group = self._alone(ctx)
        if group is not None:
            return group.constraints(t, q)
        (r1, _, _), (r2, _, _) = self._parts(ctx, t, q)
        return r1 - r2

    def jacobian(self, ctx: SystemView, t: float, q: np.ndarray) -> np.ndarray:
        """``Φ_q (d, n)``."""
        group = self._alone(ctx)
        if group is not None:
            J = np.zeros((2, ctx.n))
            rows, cols, vals = group.jacobian_entries(t, q)
            np.add.at(J, (rows, cols), vals)
            return J
        (_, J1, _), (_, J2, _) = self._parts(ctx, t, q)
        return J1 - J2

    def force_jacobian(self, ctx: SystemView, t: float, q: np.ndarray, lam: np.ndarray):
        """``∂(Φ_qᵀλ)/∂q`` as COO triplets (rows, cols, values)."""
        group = self._alone(ctx)
        if group is not None:
            return tuple(a.tolist() for a in group.force_jacobian(t, q, lam))
        rows, cols, vals = [], [], []
        for sign, (_, _, curv) in zip((1.0, -1.0), self._parts(ctx, t, q), strict=True):
            if curv is not None:  # a body point pinned to a mesh point
                i, r_tt = curv
                rows.append(i), cols.append(i), vals.append(sign * float(lam @ r_tt))
        return rows, cols, vals


def _planar_pin(joint: PinJoint) -> bool:
    """Whether both markers of a pin are planar body points or planar ground points."""
    return all(type(m) is BodyPoint or (type(m) is GroundPoint and len(m.point) == 2)
               for m in (joint.first, joint.second))


class PlanarPins:
    """Planar pins ``Φ_k = r_k¹ − r_k² = 0`` between points of planar bodies
    (``r = x + R(θ) s``) or the ground, evaluated together: no loop over the pins.

    Parameters
    ----------
    joints : sequence of PinJoint
        Pins whose markers are :class:`~solver.markers.BodyPoint` or planar
        :class:`~solver.markers.GroundPoint`.
    view : SystemView
        The system's view (the bodies' coordinates).
    starts : ndarray of int (k,)
        First row of each pin in the system's ``Φ`` (its rows are ``start, start + 1``).

    Notes
    -----
    With ``ρ = R(θ) s`` the Jacobian of a body point is ``[I, ρ⊥]`` on ``(x, y, θ)``,
    ``ρ⊥ = (−ρ_y, ρ_x)``, and its only second derivative ``∂²r/∂θ² = −ρ``, so ``∂(Φ_qᵀλ)/∂q``
    of pin ``k`` has one entry per body marker, ``∓ λ_k·ρ`` on ``(θ, θ)``.
    """

    def __init__(self, joints, view: SystemView, starts: np.ndarray) -> None:
        starts = np.asarray(starts, dtype=np.intp)
        self.rows = np.stack([starts, starts + 1], axis=1).ravel()  # (2k,) rows of Φ
        self._sides = [self._side(joints, starts, view, a) for a in ("first", "second")]

    @staticmethod
    def _side(joints, starts, view: SystemView, attr: str) -> dict:
        """One marker of every pin: the pins with a body point there (their rows, body
        coordinates ``(x, y, θ)`` and local points) and the ground points of the others."""
        body, idx, s, ground = [], [], [], np.zeros((len(joints), 2))
        for k, j in enumerate(joints):
            m = getattr(j, attr)
            if type(m) is GroundPoint:
                ground[k] = m.point
                continue
            view.body(m.body, f"joint {j.name!r}")
            coords = view.body_index[m.body]
            if len(coords) != 3:
                raise SolverError(f"joint {j.name!r}: body {m.body!r} is not a planar body "
                                  "(x, y, θ)")
            body.append(k), idx.append(coords), s.append(m.s)
        body = np.asarray(body, dtype=np.intp)
        idx = np.asarray(idx, dtype=np.intp).reshape(-1, 3)
        return dict(body=body, rows=starts[body], idx=idx,
                    s=np.asarray(s, dtype=float).reshape(-1, 2), ground=ground)

    @staticmethod
    def _rho(side: dict, q: np.ndarray) -> np.ndarray:
        """``ρ = R(θ) s`` ``(k_b, 2)`` of the side's body points [m]."""
        th = q[side["idx"][:, 2]]
        c, sn = np.cos(th), np.sin(th)
        s = side["s"]
        return np.stack([c * s[:, 0] - sn * s[:, 1], sn * s[:, 0] + c * s[:, 1]], axis=1)

    def _position(self, side: dict, q: np.ndarray) -> np.ndarray:
        r = side["ground"].copy()
        r[side["body"]] = q[side["idx"][:, :2]] + self._rho(side, q)
        return r

    def constraints(self, t: float, q: np.ndarray) -> np.ndarray:
        """``Φ (2k,)`` [m] on :attr:`rows`, pin after pin."""
        first, second = self._sides
        return (self._position(first, q) - self._position(second, q)).ravel()

    def jacobian_entries(self, t: float, q: np.ndarray):
        """``Φ_q`` as COO triplets ``(rows, cols, values)`` of arrays (rows of the system's
        ``Φ``); a pin whose two markers share a body repeats entries (to be summed)."""
        rows, cols, vals = [], [], []
        for sign, side in zip((1.0, -1.0), self._sides, strict=True):
            rho, r0, idx = self._rho(side, q), side["rows"], side["idx"]
            ones = np.full(r0.size, sign)
            rows += [r0, r0 + 1, r0, r0 + 1]
            cols += [idx[:, 0], idx[:, 1], idx[:, 2], idx[:, 2]]
            vals += [ones, ones, -sign * rho[:, 1], sign * rho[:, 0]]
        return np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)

    def force_jacobian(self, t: float, q: np.ndarray, lam: np.ndarray):
        """``∂(Φ_qᵀλ)/∂q`` as COO triplets ``(rows, cols, values)`` of arrays, ``lam`` the
        system's multipliers (the pins' at :attr:`rows`)."""
        rows, vals = [], []
        for sign, side in zip((1.0, -1.0), self._sides, strict=True):
            rho, r0 = self._rho(side, q), side["rows"]
            rows.append(side["idx"][:, 2])
            vals.append(-sign * (lam[r0] * rho[:, 0] + lam[r0 + 1] * rho[:, 1]))
        rows = np.concatenate(rows)
        return rows, rows.copy(), np.concatenate(vals)


def _angle(view: SystemView, marker, who: str) -> int | None:
    """Full-coordinate index of the angle of the planar body carrying ``marker`` (None: the
    ground)."""
    return view.angle(getattr(marker, "body", None), who)


def _perp(x: np.ndarray) -> np.ndarray:
    """Planar vector rotated by +90°."""
    return np.array([-x[1], x[0]])


@dataclass(frozen=True)
class PrismaticJoint:
    """Planar prismatic (slider) joint: marker 2 slides along ``axis`` of marker 1's frame and
    the relative angle stays ``angle``.

    .. math:: Φ = [n(θ_1)·(r_2 - r_1),\\; θ_2 - θ_1 - φ_0], \\qquad n = R(θ_1) n_0,

    with ``n₀ ⊥ axis``; the ground as marker 1 (a :class:`~solver.markers.GroundPoint`) has
    ``θ₁ = 0``. Both markers are planar (:class:`~solver.markers.BodyPoint` or ground).

    Parameters
    ----------
    first, second : marker
    axis : array_like (2,)
        Sliding direction in the frame of marker 1's body (normalised here).
    angle : float
        Relative angle ``φ₀ = θ₂ − θ₁`` held [rad].
    name : str
    """

    first: object
    second: object
    axis: tuple[float, float] = (1.0, 0.0)
    angle: float = 0.0
    name: str = "prismatic"

    n_extra = 0

    def __post_init__(self) -> None:
        a = np.asarray(self.axis, dtype=float).ravel()
        if a.shape != (2,) or not np.all(np.isfinite(a)) or not np.linalg.norm(a) > 0:
            raise SolverError(f"joint {self.name!r}: axis must be 2 finite numbers, not zero")
        object.__setattr__(self, "axis", tuple(a / np.linalg.norm(a)))

    def n_equations(self, view: SystemView) -> int:
        """2: the offset across the axis and the relative angle."""
        for m in (self.first, self.second):
            if m.dim(view) != 2:
                raise SolverError(f"joint {self.name!r}: a prismatic joint is planar")
            if hasattr(m, "gradient"):
                raise SolverError(f"joint {self.name!r}: a prismatic joint is between bodies "
                                  "or a body and the ground, not a mesh point")
        return 2

    def initial_extra(self, ctx: SystemView, q: np.ndarray) -> np.ndarray:
        """No extra coordinates."""
        return np.zeros(0)

    def _parts(self, ctx, t, q):
        who = f"joint {self.name!r}"
        i1, i2 = _angle(ctx, self.first, who), _angle(ctx, self.second, who)
        (r1, J1, c1), (r2, J2, c2) = self.first.evaluate(ctx, t, q), self.second.evaluate(ctx, t, q)
        th1 = q[i1] if i1 is not None else 0.0
        c, s = np.cos(th1), np.sin(th1)
        n = np.array([[c, -s], [s, c]]) @ _perp(np.asarray(self.axis))
        return i1, i2, r2 - r1, J2 - J1, n, [(sg, cv) for sg, cv in ((-1.0, c1), (1.0, c2))
                                             if cv is not None]

    def constraints(self, ctx: SystemView, t: float, q: np.ndarray) -> np.ndarray:
        """``Φ (2,)``: offset [m] and angle [rad]."""
        i1, i2, d, _, n, _ = self._parts(ctx, t, q)
        th1 = q[i1] if i1 is not None else 0.0
        th2 = q[i2] if i2 is not None else 0.0
        return np.array([n @ d, th2 - th1 - self.angle])

    def jacobian(self, ctx: SystemView, t: float, q: np.ndarray) -> np.ndarray:
        """``Φ_q (2, n)``."""
        i1, i2, d, Jd, n, _ = self._parts(ctx, t, q)
        J = np.zeros((2, ctx.n))
        J[0] = n @ Jd
        if i1 is not None:
            J[0, i1] += _perp(n) @ d
            J[1, i1] -= 1.0
        if i2 is not None:
            J[1, i2] += 1.0
        return J

    def force_jacobian(self, ctx: SystemView, t: float, q: np.ndarray, lam: np.ndarray):
        """``λ₀ ∂²Φ₀/∂q²`` as COO triplets (the angle row is linear)."""
        i1, _, d, Jd, n, curv = self._parts(ctx, t, q)
        rows, cols, vals = [], [], []
        for sg, (i, r_tt) in curv:  # nᵀ ∂J/∂θ on the markers' angles
            rows.append(i), cols.append(i), vals.append(float(lam[0]) * sg * float(n @ r_tt))
        if i1 is not None:
            g = _perp(n) @ Jd  # n_θᵀ Jd, symmetric coupling with θ₁
            nz = np.flatnonzero(g)
            for j in nz:
                rows += [i1, int(j)]
                cols += [int(j), i1]
                vals += [float(lam[0] * g[j])] * 2
            rows.append(i1), cols.append(i1), vals.append(-float(lam[0]) * float(n @ d))
        return rows, cols, vals


@dataclass(frozen=True)
class FixedJoint:
    """Planar fixed joint: a pin between two markers and the relative orientation held.

    Between bodies (or a body and the ground) ``Φ = [r₁ − r₂, θ₂ − θ₁ − φ₀]``. A mesh point
    (an ANCF node attached rigidly to a body or the ground) has no angle: its orientation is
    its gradient ``g = r_x``, kept along the direction it has in the reference in the other
    marker's frame, ``Φ₃ = u(θ) × g`` with ``u = R(θ) d₀`` (``φ₀`` must then be 0: the
    reference orientation is the one held). Two mesh points are joined by the mesh's own
    linear ``rigid`` joint instead.

    Parameters
    ----------
    first, second : marker
        Planar markers (body points, mesh points or the ground).
    angle : float
        ``φ₀`` [rad].
    name : str
    """

    first: object
    second: object
    angle: float = 0.0
    name: str = "fixed"
    _local: dict = field(default_factory=dict, compare=False, repr=False)

    n_extra = 0

    def _pin(self) -> PinJoint:
        return PinJoint(self.first, self.second, self.name)

    def _mesh(self):
        """``(mesh marker, other marker)`` for an attachment, else None."""
        meshes = [m for m in (self.first, self.second) if hasattr(m, "gradient")]
        if not meshes:
            return None
        if len(meshes) == 2:
            raise SolverError(f"joint {self.name!r}: two mesh points are joined by the mesh's "
                              "rigid joint, not a fixed joint between markers")
        if self.angle != 0.0:
            raise SolverError(f"joint {self.name!r}: a fixed joint to a mesh point holds its "
                              "reference orientation; angle must be 0")
        m = meshes[0]
        return m, self.second if m is self.first else self.first

    def n_equations(self, view: SystemView) -> int:
        """3 (planar)."""
        if self._pin().n_equations(view) != 2:
            raise SolverError(f"joint {self.name!r}: a fixed joint here is planar")
        pair = self._mesh()
        self._local.clear()  # measured again in each system's reference (one system per joint)
        if pair is not None:
            x0 = view.system.reference_coordinates()
            g0 = pair[0].gradient(view, 0.0, x0)[0]
            i = _angle(view, pair[1], f"joint {self.name!r}")
            th0 = x0[i] if i is not None else 0.0
            self._local["d0"] = rotation2d(-th0) @ (g0 / np.linalg.norm(g0))
        return 3

    def _attachment(self, ctx, q):
        """``(i, u, g, J_g)``: the other marker's angle index (None: ground), the held
        direction ``u = R(θ) d₀`` and the mesh point's gradient with its Jacobian."""
        mesh, other = self._mesh()
        i = _angle(ctx, other, f"joint {self.name!r}")
        u = rotation2d(q[i] if i is not None else 0.0) @ self._local["d0"]
        g, Jg = mesh.gradient(ctx, 0.0, q)
        return i, u, g, Jg

    def initial_extra(self, ctx: SystemView, q: np.ndarray) -> np.ndarray:
        """No extra coordinates."""
        return np.zeros(0)

    def _angles(self, ctx):
        who = f"joint {self.name!r}"
        return _angle(ctx, self.first, who), _angle(ctx, self.second, who)

    def constraints(self, ctx: SystemView, t: float, q: np.ndarray) -> np.ndarray:
        """``Φ (3,)``."""
        if "d0" in self._local:
            _, u, g, _ = self._attachment(ctx, q)
            return np.append(self._pin().constraints(ctx, t, q), _perp(u) @ g)
        i1, i2 = self._angles(ctx)
        rel = (q[i2] if i2 is not None else 0.0) - (q[i1] if i1 is not None else 0.0)
        return np.append(self._pin().constraints(ctx, t, q), rel - self.angle)

    def jacobian(self, ctx: SystemView, t: float, q: np.ndarray) -> np.ndarray:
        """``Φ_q (3, n)``."""
        row = np.zeros((1, ctx.n))
        if "d0" in self._local:  # u × g: ∂/∂g = perp(u), ∂/∂θ = perp(u) × g = −u·g
            i, u, g, Jg = self._attachment(ctx, q)
            row[0] = _perp(u) @ Jg
            if i is not None:
                row[0, i] -= u @ g
        else:
            i1, i2 = self._angles(ctx)
            if i1 is not None:
                row[0, i1] -= 1.0
            if i2 is not None:
                row[0, i2] += 1.0
        return np.vstack([self._pin().jacobian(ctx, t, q), row])

    def force_jacobian(self, ctx: SystemView, t: float, q: np.ndarray, lam: np.ndarray):
        """The pin's curvature terms; an attachment's ``λ₃ (Φ_θθ = −u × g, Φ_θg = −u)``."""
        rows, cols, vals = self._pin().force_jacobian(ctx, t, q, lam[:2])
        if "d0" in self._local:
            i, u, g, Jg = self._attachment(ctx, q)
            if i is not None:
                cross = -lam[2] * (u @ Jg)
                nz = np.flatnonzero(cross)
                rows += [i] + [int(j) for j in nz] + [i] * nz.size
                cols += [i] + [i] * nz.size + [int(j) for j in nz]
                vals += [-float(lam[2] * (_perp(u) @ g))] + [float(c) for c in cross[nz]] * 2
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

    def n_equations(self, view: SystemView) -> int:
        """``2 d``: position and gradient rows (``d`` the mesh dimension)."""
        return 2 * view.model.mesh.element.dim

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

    def initial_extra(self, ctx: SystemView, q: np.ndarray) -> np.ndarray:
        """``(u0, m0)`` from the reference: ``u`` given or projected, ``m = |r^i_ζ|/|r^j_γ|``."""
        model = ctx.model
        d = model.mesh.element.dim
        e = ctx.mesh_coordinates(0.0, q)
        ei = e[ctx.element_rows(self.base)].reshape(-1, d)
        ej = e[ctx.element_rows(self.slider)].reshape(-1, d)
        P = shape_at(model, self.slider, self.slider_x, 0) @ ej
        if self.u0 is None:
            us = np.linspace(0.0, model.mesh.sizes[self.base], 201)
            pts = np.stack([shape_at(model, self.base, (x, 0, 0), 0) @ ei for x in us])
            u = float(us[np.argmin(np.linalg.norm(pts - P, axis=1))])
        else:
            u = float(self.u0)
        rz = shape_at(model, self.base, (u, 0, 0), 1)[self.base_axis] @ ei
        rg = shape_at(model, self.slider, self.slider_x, 1)[self.slider_axis] @ ej
        return np.array([u, float(rz @ rg / (rg @ rg))])

    def constraints(self, ctx: SystemView, t: float, q: np.ndarray) -> np.ndarray:
        """``Φ (2 d,)``: position [m] then gradient (dimensionless) rows."""
        z = self._vectors(ctx, t, q)
        pos = z["Si0"] @ z["ei"] - z["Sj0"] @ z["ej"]
        grad = z["Siz"] @ z["ei"] - z["m"] * (z["Sjg"] @ z["ej"])
        return np.concatenate([pos, grad])

    def jacobian(self, ctx: SystemView, t: float, q: np.ndarray) -> np.ndarray:
        """``Φ_q (2 d, n)`` including the ``u`` and ``m`` columns."""
        z = self._vectors(ctx, t, q)
        d, iu, im = z["d"], ctx.extra.start, ctx.extra.start + 1
        J = np.zeros((2 * d, ctx.n))
        J[:d] = ctx.lift(self.base, kron_rows(z["Si0"], d)) - ctx.lift(
            self.slider, kron_rows(z["Sj0"], d)
        )
        J[d:] = ctx.lift(self.base, kron_rows(z["Siz"], d)) - z["m"] * ctx.lift(
            self.slider, kron_rows(z["Sjg"], d)
        )
        J[:d, iu] = z["Six"] @ z["ei"]  # ∂r^i/∂u = r^i_x
        J[d:, iu] = z["Sizx"] @ z["ei"]  # ∂r^i_ζ/∂u = r^i_ζx
        J[d:, im] = -(z["Sjg"] @ z["ej"])
        return J

    def force_jacobian(self, ctx: SystemView, t: float, q: np.ndarray, lam: np.ndarray):
        """``∂(Φ_qᵀλ)/∂q`` as COO triplets: the (e, u), (u, u) and (e, m) couplings."""
        z = self._vectors(ctx, t, q)
        d, iu, im = z["d"], ctx.extra.start, ctx.extra.start + 1
        lp, lg = lam[:d], lam[d:]
        # ∂/∂u of the e-columns of λᵀΦ_q and of the u-column; the third x-derivative of the
        # cubic Hermite functions is constant, so a central difference of S_ζx is exact.
        h = 1e-3 * ctx.model.mesh.sizes[self.base]
        Szxx = (
            shape_at(ctx.model, self.base, (z["u"] + h, 0, 0), 2)[self.base_axis, 0]
            - shape_at(ctx.model, self.base, (z["u"] - h, 0, 0), 2)[self.base_axis, 0]
        ) / (2 * h)
        gu = kron_rows(z["Six"], d).T @ lp + kron_rows(z["Sizx"], d).T @ lg
        row_u = ctx.lift(self.base, gu[None])
        row_m = -ctx.lift(self.slider, (kron_rows(z["Sjg"], d).T @ lg)[None])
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

    def n_equations(self, view: SystemView) -> int:
        """6."""
        return 6

    def initial_extra(self, ctx: SystemView, q: np.ndarray) -> np.ndarray:
        """No extra coordinates."""
        return np.zeros(0)

    def _cols(self, ctx, q):
        idx = ctx.body_index[self.body][3:12]
        return idx, q[idx].reshape(3, 3)  # rows of the reshape: u, v, w

    def constraints(self, ctx: SystemView, t: float, q: np.ndarray) -> np.ndarray:
        """``Φ (6,)``."""
        _, c = self._cols(ctx, q)
        return np.array(
            [c[a] @ c[b] - (0.5 * (c[a] @ c[a]) + 0.5 if a == b else 0.0) for a, b in _ORTHO_PAIRS]
        )

    def jacobian(self, ctx: SystemView, t: float, q: np.ndarray) -> np.ndarray:
        """``Φ_q (6, n)``."""
        idx, c = self._cols(ctx, q)
        J = np.zeros((6, ctx.n))
        for k, (a, b) in enumerate(_ORTHO_PAIRS):
            J[k, idx[3 * a : 3 * a + 3]] += c[b] if a != b else c[a]
            if a != b:
                J[k, idx[3 * b : 3 * b + 3]] += c[a]
        return J

    def force_jacobian(self, ctx: SystemView, t: float, q: np.ndarray, lam: np.ndarray):
        """``Σ λ_k ∂²Φ_k/∂q²`` as COO triplets (constant blocks ``λ_k I``)."""
        idx, _ = self._cols(ctx, q)
        rows, cols, vals = [], [], []
        for k, (a, b) in enumerate(_ORTHO_PAIRS):
            for x, y in ((a, b), (b, a)) if a != b else ((a, a),):
                for c3 in range(3):
                    rows.append(int(idx[3 * x + c3])), cols.append(int(idx[3 * y + c3]))
                    vals.append(float(lam[k]))
        return rows, cols, vals
