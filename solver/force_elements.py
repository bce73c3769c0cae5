"""Force elements between markers of any two items: spring-dampers, bushings, loads, torques.

Each is a :class:`~solver.items.ForceItem`: it adds its generalized forces ``Q = Jᵀ f`` (``J``
the markers' Jacobians, :mod:`solver.markers`) and the exact tangents ``K = −∂Q/∂q``,
``C = −∂Q/∂v`` — including the curvature of a planar body's marker ``x + R(θ) s`` in θ.

* :class:`SpringDamper` — translational spring-damper along the line between two markers with
  free length and preload (Chrono's TSDA): tension ``f = k (ℓ − ℓ₀) + c ℓ̇ + f₀``;
* :class:`RotationalSpringDamper` — between the angles of two planar bodies (or a body and the
  ground): moment ``m = k (φ − φ₀) + c φ̇ + m₀``, ``φ = θ₂ − θ₁``;
* :class:`Bushing` — a linear spring-damper per global axis between two markers;
* :class:`PointForce` — a force at a marker, :class:`BodyTorque` — a torque on a body's angle,
  :class:`AxialTorque` — a torque about a beam's own axis at a mesh point;
  both scaled by a time function.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from solver.errors import DivergenceError, SolverError
from solver.items import ForceItem, SystemView
from solver.kinematics import skew

__all__ = [
    "AxialTorque",
    "BodyTorque",
    "Bushing",
    "PointForce",
    "RotationalSpringDamper",
    "SpringDamper",
]


def _number(who: str, key: str, v, minimum: float | None = None) -> float:
    x = float(v)
    if not math.isfinite(x) or (minimum is not None and x < minimum):
        need = "finite" if minimum is None else f"finite and >= {minimum:g}"
        raise SolverError(f"{who}: {key} must be {need}, got {v!r}")
    return x


def _columns(Jd: np.ndarray, curv: list) -> np.ndarray:
    """System coordinates on which the Jacobian ``Jd (d, n)`` is non-zero, and the angles of
    curved markers (a point at a body's origin has a zero angle column but is still listed)."""
    angles = np.array([i for _, (i, _) in curv], dtype=int)  # int even when empty (mesh points)
    return np.union1d(np.flatnonzero(np.any(Jd != 0.0, axis=0)), angles)


def _entries(cols: np.ndarray, k: np.ndarray, c: np.ndarray):
    """COO entries of dense ``k, c (m, m)`` blocks on coordinates ``cols (m,)``."""
    return np.repeat(cols, cols.size), np.tile(cols, cols.size), k.ravel(), c.ravel()


class _TwoMarkers(ForceItem):
    """Shared evaluation of two markers: ``d = r₂ − r₁``, ``Jd = J₂ − J₁`` and curvatures."""

    first: object
    second: object

    def bind(self, view: SystemView) -> None:
        d1, d2 = self.first.dim(view), self.second.dim(view)
        if d1 != d2:
            raise SolverError(
                f"force element {self.name!r}: its markers have {d1} and {d2} components"
            )
        for m in (self.first, self.second):  # unknown bodies fail here, once
            m.evaluate(view, 0.0, np.zeros(view.n))

    def _pair(self, view: SystemView, t: float, q: np.ndarray):
        r1, J1, c1 = self.first.evaluate(view, t, q)
        r2, J2, c2 = self.second.evaluate(view, t, q)
        curv = [(s, c) for s, c in ((-1.0, c1), (1.0, c2)) if c is not None]
        return r2 - r1, J2 - J1, curv

    def _velocity(self, view, t, q, v) -> np.ndarray:
        return self.second.velocity(view, t, q, v) - self.first.velocity(view, t, q, v)


@dataclass(eq=False)
class SpringDamper(_TwoMarkers):
    """Translational spring-damper between two markers.

    Parameters
    ----------
    first, second : marker
        :mod:`solver.markers` points of any two items (or the ground).
    stiffness : float
        ``k`` [N/m].
    damping : float
        ``c`` [N·s/m].
    free_length : float
        ``ℓ₀`` [m] (>= 0).
    preload : float
        ``f₀`` [N]: tension at the free length (positive pulls the markers together).
    name : str
    """

    first: object
    second: object
    stiffness: float
    damping: float = 0.0
    free_length: float = 0.0
    preload: float = 0.0
    name: str = "spring"

    def __post_init__(self) -> None:
        who = f"spring-damper {self.name!r}"
        self.stiffness = _number(who, "stiffness", self.stiffness, 0.0)
        self.damping = _number(who, "damping", self.damping, 0.0)
        self.free_length = _number(who, "free_length", self.free_length, 0.0)
        self.preload = _number(who, "preload", self.preload)

    def _state(self, view, t, q, v):
        d, Jd, curv = self._pair(view, t, q)
        ell = float(np.linalg.norm(d))
        if not ell > 1e-12 * (1.0 + self.free_length):
            raise DivergenceError(
                f"spring-damper {self.name!r}: its markers coincide at t = {t:.9g}"
            )
        u = d / ell
        dd = self._velocity(view, t, q, v)
        rate = float(u @ dd)
        f = self.stiffness * (ell - self.free_length) + self.damping * rate + self.preload
        return d, Jd, curv, ell, u, dd, rate, f

    def energy(self, view, t, q) -> tuple[float, float]:
        """``½ k (ℓ − ℓ₀)² + f₀ (ℓ − ℓ₀)`` [J] (elastic): the potential of the spring and its
        preload."""
        stretch = self.length(view, t, q) - self.free_length
        return 0.5 * self.stiffness * stretch**2 + self.preload * stretch, 0.0

    def tension(self, view: SystemView, t: float, q: np.ndarray, v: np.ndarray) -> float:
        """Spring-damper force [N] (positive in tension)."""
        return self._state(view, t, q, v)[-1]

    def length(self, view: SystemView, t: float, q: np.ndarray) -> float:
        """Current length ``ℓ`` [m]."""
        return float(np.linalg.norm(self._pair(view, t, q)[0]))

    def add_forces(self, view, t, q, v, Q) -> None:
        """``Q = −f Jdᵀ u``: the tension pulls marker 2 towards marker 1 and back."""
        _, Jd, _, _, u, _, _, f = self._state(view, t, q, v)
        Q -= f * (Jd.T @ u)

    def tangent_entries(self, view, t, q, v):
        """Exact ``K``, ``C`` on the markers' coordinates (geometric and curvature terms)."""
        d, Jd, curv, ell, u, dd, rate, f = self._state(view, t, q, v)
        cols = _columns(Jd, curv)
        J = Jd[:, cols]
        P = (np.eye(u.size) - np.outer(u, u)) / ell  # ∂u/∂d
        g = u @ J  # ∂ℓ/∂q
        rate_q = dd @ P @ J  # ∂ℓ̇/∂q through u
        curv_u = np.zeros(cols.size)  # (∂Jdᵀ/∂q u) on the diagonal of θ coordinates
        for s, (i, r_tt) in curv:
            k = int(np.searchsorted(cols, i))
            rate_q[k] += s * float(u @ r_tt) * v[i]  # ∂(Jd v)/∂θ = ±r_θθ θ̇
            curv_u[k] += s * float(u @ r_tt)
        f_q = self.stiffness * g + self.damping * rate_q
        K = np.outer(g, f_q) + f * (J.T @ P @ J) + f * np.diag(curv_u)
        C = self.damping * np.outer(g, g)
        return _entries(cols, K, C)


@dataclass(eq=False)
class Bushing(_TwoMarkers):
    """Linear spring-damper per global axis: the force on marker 2 is
    ``−(K (d − d₀) + C ḋ)`` with ``d = r₂ − r₁`` and diagonal ``K``, ``C``.

    Parameters
    ----------
    first, second : marker
    stiffness : float or array_like (dim,)
        [N/m] per axis.
    damping : float or array_like (dim,)
        [N·s/m] per axis.
    offset : array_like (dim,) or None
        ``d₀`` [m], the unloaded relative position (None: zero).
    name : str
    """

    first: object
    second: object
    stiffness: object
    damping: object = 0.0
    offset: object = None
    name: str = "bushing"

    def __post_init__(self) -> None:
        who = f"bushing {self.name!r}"
        for key in ("stiffness", "damping"):
            a = np.atleast_1d(np.asarray(getattr(self, key), dtype=float))
            if not np.all(np.isfinite(a)) or np.any(a < 0):
                raise SolverError(f"{who}: {key} must be finite and >= 0")
            setattr(self, key, a)

    def _diag(self, key: str, d: int) -> np.ndarray:
        a = getattr(self, key)
        if a.size not in (1, d):
            raise SolverError(f"bushing {self.name!r}: {key} needs 1 or {d} values")
        return np.broadcast_to(a, (d,))

    def _force(self, view, t, q, v):
        d, Jd, curv = self._pair(view, t, q)
        n = d.size
        d0 = np.zeros(n) if self.offset is None else np.asarray(self.offset, dtype=float)
        k, c = self._diag("stiffness", n), self._diag("damping", n)
        dd = self._velocity(view, t, q, v)
        return Jd, curv, k, c, k * (d - d0) + c * dd

    def energy(self, view, t, q) -> tuple[float, float]:
        """``½ Σ k (d − d₀)²`` [J] (elastic)."""
        d = self._pair(view, t, q)[0]
        d0 = np.zeros(d.size) if self.offset is None else np.asarray(self.offset, dtype=float)
        return 0.5 * float(self._diag("stiffness", d.size) @ (d - d0) ** 2), 0.0

    def force(self, view: SystemView, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``K (d − d₀) + C ḋ`` [N]: the force on marker 1 (marker 2 gets its opposite)."""
        return self._force(view, t, q, v)[-1]

    def add_forces(self, view, t, q, v, Q) -> None:
        """``Q = −Jdᵀ F``."""
        Jd, _, _, _, F = self._force(view, t, q, v)
        Q -= Jd.T @ F

    def tangent_entries(self, view, t, q, v):
        """``K = Jdᵀ diag(k) Jd`` plus the curvature terms, ``C = Jdᵀ diag(c) Jd``."""
        Jd, curv, k, c, F = self._force(view, t, q, v)
        cols = _columns(Jd, curv)
        J = Jd[:, cols]
        K = J.T @ (k[:, None] * J)
        for s, (i, r_tt) in curv:
            m = int(np.searchsorted(cols, i))
            K[m, m] += s * float(F @ r_tt)
            K[:, m] += J.T @ (c * (s * r_tt * v[i]))  # ∂(C ḋ)/∂θ via ∂(Jd v)/∂θ
        return _entries(cols, K, J.T @ (c[:, None] * J))


@dataclass(eq=False)
class RotationalSpringDamper(ForceItem):
    """Rotational spring-damper between the angles of two planar bodies (or a body and ground).

    Parameters
    ----------
    first, second : str or None
        Body names (None: the ground, angle 0); ``φ = θ₂ − θ₁``.
    stiffness : float
        ``k`` [N·m/rad].
    damping : float
        ``c`` [N·m·s/rad].
    free_angle : float
        ``φ₀`` [rad].
    preload : float
        ``m₀`` [N·m] at the free angle.
    name : str
    """

    first: str | None
    second: str | None
    stiffness: float
    damping: float = 0.0
    free_angle: float = 0.0
    preload: float = 0.0
    name: str = "rotational spring"

    def __post_init__(self) -> None:
        who = f"rotational spring-damper {self.name!r}"
        self.stiffness = _number(who, "stiffness", self.stiffness, 0.0)
        self.damping = _number(who, "damping", self.damping, 0.0)
        self.free_angle = _number(who, "free_angle", self.free_angle)
        self.preload = _number(who, "preload", self.preload)

    def bind(self, view: SystemView) -> None:
        who = f"rotational spring-damper {self.name!r}"
        self._idx = (view.angle(self.first, who), view.angle(self.second, who))
        if self._idx == (None, None):
            raise SolverError(f"{who}: needs at least one body")

    def _moment(self, q, v) -> float:
        i1, i2 = self._idx
        phi = (q[i2] if i2 is not None else 0.0) - (q[i1] if i1 is not None else 0.0)
        rate = (v[i2] if i2 is not None else 0.0) - (v[i1] if i1 is not None else 0.0)
        return self.stiffness * (phi - self.free_angle) + self.damping * rate + self.preload

    def energy(self, view, t, q) -> tuple[float, float]:
        """``½ k (φ − φ₀)² + m₀ (φ − φ₀)`` [J] (elastic)."""
        i1, i2 = self._idx
        phi = (q[i2] if i2 is not None else 0.0) - (q[i1] if i1 is not None else 0.0)
        turn = phi - self.free_angle
        return 0.5 * self.stiffness * turn**2 + self.preload * turn, 0.0

    def moment(self, view: SystemView, t: float, q: np.ndarray, v: np.ndarray) -> float:
        """The spring-damper moment ``m`` [N·m] (acts as −m on the second body)."""
        return self._moment(q, v)

    def add_forces(self, view, t, q, v, Q) -> None:
        m = self._moment(q, v)
        i1, i2 = self._idx
        if i2 is not None:
            Q[i2] -= m
        if i1 is not None:
            Q[i1] += m

    def tangent_entries(self, view, t, q, v):
        idx = [(i, s) for i, s in zip(self._idx, (-1.0, 1.0), strict=True) if i is not None]
        rows = [a for a, _ in idx for _ in idx]
        cols = [b for _ in idx for b, _ in idx]
        sign = np.array([sa * sb for _, sa in idx for _, sb in idx])
        return rows, cols, self.stiffness * sign, self.damping * sign


def _scaled(fn: Callable[[float], float] | None, t: float) -> float:
    return 1.0 if fn is None else float(fn(t))


@dataclass(eq=False)
class PointForce(ForceItem):
    """Force ``F s(t)`` [N] at a marker (fixed global direction).

    Parameters
    ----------
    marker : marker
    force : array_like (dim,)
        [N].
    scale : callable ``s(t)`` or None
        Time function (None: constant).
    name : str
    """

    marker: object
    force: object
    scale: Callable[[float], float] | None = None
    name: str = "force"

    def bind(self, view: SystemView) -> None:
        F = np.asarray(self.force, dtype=float).ravel()
        if F.shape != (self.marker.dim(view),) or not np.all(np.isfinite(F)):
            raise SolverError(
                f"force {self.name!r}: force must be {self.marker.dim(view)} finite numbers [N]"
            )
        self._F = F

    def add_forces(self, view, t, q, v, Q) -> None:
        _, J, _ = self.marker.evaluate(view, t, q)
        Q += J.T @ (_scaled(self.scale, t) * self._F)

    def energy(self, view, t, q) -> tuple[float, float]:
        """``−F(t)·r`` [J] (potential of a force of fixed direction at its current size)."""
        r = self.marker.evaluate(view, t, q)[0]
        return 0.0, -float(_scaled(self.scale, t) * self._F @ r)

    def tangent_entries(self, view, t, q, v):
        _, _, curv = self.marker.evaluate(view, t, q)
        if curv is None:  # linear marker: a constant force has no tangent
            return [], [], [], []
        i, r_tt = curv
        return [i], [i], [-_scaled(self.scale, t) * float(self._F @ r_tt)], [0.0]


@dataclass(eq=False)
class BodyTorque(ForceItem):
    """Torque ``τ s(t)`` [N·m] on the angle of a planar body (or a free rotor).

    Parameters
    ----------
    body : str
    torque : float
        [N·m].
    scale : callable or None
    name : str
    """

    body: str
    torque: float
    scale: Callable[[float], float] | None = None
    name: str = "torque"

    def bind(self, view: SystemView) -> None:
        self.torque = _number(f"torque {self.name!r}", "torque", self.torque)
        self._i = view.angle(self.body, f"torque {self.name!r}")

    def add_forces(self, view, t, q, v, Q) -> None:
        Q[self._i] += self.torque * _scaled(self.scale, t)

    def energy(self, view, t, q) -> tuple[float, float]:
        """``−τ(t) θ`` [J] (potential)."""
        return 0.0, -float(self.torque * _scaled(self.scale, t) * q[self._i])

    def tangent_entries(self, view, t, q, v):
        return [], [], [], []


@dataclass(eq=False)
class AxialTorque(ForceItem):
    """Torque ``T s(t)`` [N·m] about a beam's own axis at a mesh point (a follower torque: a
    shaft's motor torque, the twist a cross section feels).

    The torque acts through the section gradients ``r_y, r_z`` (a cable has none) as forces
    ``Q_k = T (a × r_k) / (2 |r_k|²)`` on them, with ``a = A⁻¹ t``, ``t = r_x/|r_x|`` and
    ``A = I − ½ Σ_k r_k r_kᵀ/|r_k|²``: their moment ``Σ_k r_k × Q_k`` is exactly ``T t`` for
    any deformation of the section, and for a rigid section normal to ``t`` (``a = t``) the
    work ``T δφ`` of its rotation. Needs a ``beam3d`` mesh point (moments about other axes:
    :class:`solver.forces.loads.PointMoment`). Not conservative: no potential; the tangent is
    exact (and non-symmetric).

    Parameters
    ----------
    marker : solver.markers.MeshPoint
    torque : float
        [N·m], positive about ``+t``.
    scale : callable ``s(t)`` or None
    name : str
    """

    marker: object
    torque: float
    scale: Callable[[float], float] | None = None
    name: str = "axial torque"

    def bind(self, view: SystemView) -> None:
        self.torque = _number(f"torque {self.name!r}", "torque", self.torque)
        if not hasattr(self.marker, "frame"):
            raise SolverError(f"torque {self.name!r}: an axial torque acts on a beam3d mesh point")
        self.marker.frame(view, 0.0, np.zeros(view.n))  # refuses elements without a frame

    def _parts(self, view, t, q):
        """Frame, its Jacobian on the used columns, and ``(τ, |r_x|, t, A⁻¹, a, Q_y, Q_z)``."""
        F, dF = self.marker.frame(view, t, q)
        cols = np.flatnonzero(np.any(dF != 0.0, axis=(0, 1)))
        tau = self.torque * _scaled(self.scale, t)
        nx = np.linalg.norm(F[:, 0])
        tan = F[:, 0] / nx
        A = np.eye(3) - 0.5 * sum(np.outer(F[:, k], F[:, k]) / (F[:, k] @ F[:, k]) for k in (1, 2))
        Ainv = np.linalg.inv(A)
        a = Ainv @ tan
        Qs = [0.5 * tau * np.cross(a, F[:, k]) / (F[:, k] @ F[:, k]) for k in (1, 2)]
        return F, dF[:, :, cols], cols, (tau, nx, tan, Ainv, a, Qs)

    def add_forces(self, view, t, q, v, Q) -> None:
        _, dF, cols, (*_, Qs) = self._parts(view, t, q)
        for k, Qk in zip((1, 2), Qs, strict=True):
            Q[cols] += dF[:, k].T @ Qk

    def energy(self, view, t, q) -> tuple[float, float]:
        """None stored: a follower torque has no potential."""
        return 0.0, 0.0

    def tangent_entries(self, view, t, q, v):
        F, dF, cols, (tau, nx, tan, Ainv, a, Qs) = self._parts(view, t, q)
        # δa = A⁻¹ (δt + ½ Σ_k δP_k a), P_k = r_k r_kᵀ/|r_k|²
        da = Ainv @ ((np.eye(3) - np.outer(tan, tan)) / nx) @ dF[:, 0]
        for k in (1, 2):
            rk = F[:, k]
            m2 = rk @ rk
            ra = rk @ a
            G = (ra * np.eye(3) + np.outer(rk, a)) / m2 - 2.0 * ra * np.outer(rk, rk) / m2**2
            da = da + 0.5 * Ainv @ G @ dF[:, k]
        dQ = np.zeros((cols.size, cols.size))
        for k, Qk in zip((1, 2), Qs, strict=True):
            rk = F[:, k]
            m2 = rk @ rk
            direct = 0.5 * tau / m2 * skew(a) - 2.0 * np.outer(Qk, rk) / m2
            dQk = -0.5 * tau / m2 * skew(rk) @ da + direct @ dF[:, k]
            dQ += dF[:, k].T @ dQk
        return _entries(cols, -dQ, np.zeros_like(dQ))
