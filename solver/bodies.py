"""Rigid bodies and the time profiles drivers use.

* :class:`PlanarBody` — a rigid body in the plane, coordinates ``(x, y, θ)`` of its centre of
  mass. The mass matrix ``diag(m, m, J)`` is constant and exact, so no velocity-dependent inertia
  terms arise; joints to it are nonlinear (:mod:`solver.joints`, Lagrange multipliers) unless
  linear (a driver, :mod:`solver.drivers`, is eliminated). A pulley on a fixed or moving axis is
  a planar body with drivers (:func:`solver.presets.pulley`).
* :class:`SpatialBody` — a rigid body in space in natural coordinates.
* Profiles: :class:`Ramp` (piecewise-linear, exact integral and rate) and :class:`VectorRamp`
  (a translation ramp, e.g. of a pulley axis).
* Mass properties from a closed triangle mesh (a CAD/STL tessellation): trimesh's
  ``Trimesh.mass_properties`` (``mass``, ``center_mass``, ``moment_inertia``) is the library
  that does it; solver keeps no copy of its own.

Every body exposes ``n_coordinates``, ``mass_matrix()``, ``initial()``, ``forces(t, q, v)`` and
``tangent(t, q, v)`` in its own coordinates; :class:`solver.multibody.MultibodySystem` places them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from solver.errors import SolverError

__all__ = [
    "PlanarBody",
    "SpatialBody",
    "Ramp",
    "VectorRamp",
    "rotation2d",
]


def _finite(name: str, key: str, v: float, positive: bool = False) -> float:
    v = float(v)
    if not math.isfinite(v) or (positive and v <= 0):
        need = "positive and finite" if positive else "finite"
        raise SolverError(f"{name}: {key} must be {need}, got {v!r}")
    return v


@dataclass(frozen=True)
class Ramp:
    """Piecewise-linear profile: ``start`` until ``t0``, linear to ``value`` at ``t1``, then held.

    Thesis Eq. 3.12 (driver ω, rad/s) is ``Ramp(0.3, 1.0, 100.0)`` and Eq. 3.13 (resistance
    moment, N·m) ``Ramp(0.3, 1.0, -1.1)``.

    Parameters
    ----------
    t0, t1 : float
        Start and end of the ramp [s], ``t1 > t0``.
    value : float
        Value held after ``t1`` (any unit).
    start : float
        Value held before ``t0``.
    """

    t0: float
    t1: float
    value: float
    start: float = 0.0

    def __post_init__(self) -> None:
        for key in ("t0", "t1", "value", "start"):
            object.__setattr__(self, key, _finite("Ramp", key, getattr(self, key)))
        if not self.t1 > self.t0:
            raise SolverError(f"Ramp: t1 ({self.t1}) must exceed t0 ({self.t0})")

    @property
    def slope(self) -> float:
        """Rate during the ramp (unit/s)."""
        return (self.value - self.start) / (self.t1 - self.t0)

    def __call__(self, t: float) -> float:
        """Profile value at ``t``."""
        s = min(max(float(t), self.t0), self.t1) - self.t0
        return self.start + self.slope * s

    def rate(self, t: float) -> float:
        """Time derivative at ``t`` (right-continuous at the corners)."""
        return self.slope if self.t0 <= t < self.t1 else 0.0

    def integral(self, t: float) -> float:
        """``∫_0^t`` of the profile (e.g. the driver angle in rad for an ω profile)."""
        t = float(t)
        s = min(max(t, self.t0), self.t1) - self.t0  # time spent on the ramp
        before = self.start * min(t, self.t0) if t > 0 else self.start * t
        after = self.value * max(t - self.t1, 0.0)
        return before + self.start * s + 0.5 * self.slope * s * s + after


@dataclass(frozen=True)
class VectorRamp:
    """Translation ``offset · s(τ)``, ``τ = (t − t0)/(t1 − t0)`` clipped to [0, 1].

    Parameters
    ----------
    offset : array_like (2,) or (3,)
        Total displacement [m] reached at ``t1``.
    t0, t1 : float
        Ramp interval [s] (thesis §3.4 pretension: 0 → 0.2 s).
    shape : {"smooth", "linear"}
        ``"smooth"``: ``s = 3τ² − 2τ³`` (velocity continuous, so the pulley does not strike the
        belt at ``t0``); ``"linear"``: ``s = τ`` (velocity jumps at both ends).
    """

    offset: tuple[float, ...]
    t0: float = 0.0
    t1: float = 0.2
    shape: str = "smooth"

    def __post_init__(self) -> None:
        off = np.asarray(self.offset, dtype=float).reshape(-1)
        if off.size not in (2, 3) or not np.all(np.isfinite(off)):
            raise SolverError(
                f"VectorRamp: offset must be 2 or 3 finite numbers, got {self.offset}"
            )
        if self.shape not in ("smooth", "linear"):
            raise SolverError(f"VectorRamp: shape must be 'smooth' or 'linear', got {self.shape!r}")
        Ramp(self.t0, self.t1, 1.0)  # validates the interval
        object.__setattr__(self, "offset", tuple(np.pad(off, (0, 3 - off.size))))

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Displacement [m], velocity [m/s] and acceleration [m/s²] ``(3,)`` each at ``t``."""
        T = self.t1 - self.t0
        tau = min(max((float(t) - self.t0) / T, 0.0), 1.0)
        inside = self.t0 <= t < self.t1
        if self.shape == "linear":
            s, ds, dds = tau, (1.0 / T if inside else 0.0), 0.0
        else:
            s = tau * tau * (3.0 - 2.0 * tau)
            ds = 6.0 * tau * (1.0 - tau) / T if inside else 0.0
            dds = (6.0 - 12.0 * tau) / T**2 if inside else 0.0
        off = np.asarray(self.offset)
        return off * s, off * ds, off * dds


def rotation2d(theta: float) -> np.ndarray:
    """Planar rotation matrix ``(2, 2)`` of angle ``theta`` [rad]."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


@dataclass(frozen=True)
class PlanarBody:
    """Free rigid body in the plane: coordinates ``(x, y, θ)`` of the centre of mass.

    Parameters
    ----------
    name : str
    mass : float
        [kg].
    inertia : float
        Moment of inertia about the centre of mass [kg·m²].
    position : array_like (2,)
        Initial centre of mass [m].
    angle : float
        Initial angle [rad].
    velocity : array_like (2,), omega : float
        Initial velocities [m/s, rad/s].
    gravity : array_like (2,) or None
        Gravitational acceleration [m/s²].
    """

    name: str
    mass: float
    inertia: float
    position: tuple[float, float] = (0.0, 0.0)
    angle: float = 0.0
    velocity: tuple[float, float] = (0.0, 0.0)
    omega: float = 0.0
    gravity: tuple[float, float] | None = None

    n_coordinates = 3
    #: Position of the angle θ among the body's coordinates (rotational force elements use it).
    angle_index = 2

    def __post_init__(self) -> None:
        label = f"body {self.name!r}"
        _finite(label, "mass", self.mass, positive=True)
        _finite(label, "inertia", self.inertia, positive=True)
        for key in ("position", "velocity") + (("gravity",) if self.gravity is not None else ()):
            v = np.asarray(getattr(self, key), dtype=float).reshape(-1)
            if v.shape != (2,) or not np.all(np.isfinite(v)):
                raise SolverError(
                    f"{label}: {key} must be 2 finite numbers, got {getattr(self, key)}"
                )
            object.__setattr__(self, key, tuple(v))

    def mass_matrix(self) -> np.ndarray:
        """``diag(m, m, J)`` (constant and exact in these coordinates)."""
        return np.diag([self.mass, self.mass, self.inertia])

    def initial(self) -> tuple[np.ndarray, np.ndarray]:
        """Initial ``(x, y, θ)`` and velocities."""
        return (np.array([*self.position, self.angle]), np.array([*self.velocity, self.omega]))

    def forces(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Gravity ``(m g_x, m g_y, 0)`` [N]."""
        g = np.zeros(2) if self.gravity is None else np.asarray(self.gravity)
        return np.array([self.mass * g[0], self.mass * g[1], 0.0])

    def tangent(self, t: float, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Gravity is constant: zero ``(K, C)``."""
        return np.zeros((3, 3)), np.zeros((3, 3))

    def potential(self, q: np.ndarray) -> float:
        """Gravity potential ``−m g·x`` [J], zero at the origin."""
        return 0.0 if self.gravity is None else -self.mass * float(np.dot(self.gravity, q[:2]))

    def point(self, q: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Global position ``x + R(θ) s`` of body point ``s (2,)`` (m, body frame)."""
        return q[:2] + rotation2d(q[2]) @ np.asarray(s, dtype=float)


@dataclass(frozen=True)
class SpatialBody:
    """Free rigid body in space in natural coordinates ``q = [r, u, v, w]`` (12 numbers).

    ``r`` is the centre of mass and ``u, v, w`` the columns of the rotation matrix ``A``, so a
    body point is ``r + A s`` — linear in ``q`` — and the mass matrix ``[[m I, 0], [0, Ĵ ⊗ I]]``
    with ``Ĵ = ∫ρ s sᵀ dV = ½ tr(J) I − J`` is constant. The six orthonormality conditions of
    ``A`` (:class:`solver.joints.RigidBodyConstraint`, added by the multibody system) leave six
    degrees of freedom and are enforced with Lagrange multipliers by the implicit integrators.

    Parameters
    ----------
    name : str
    mass : float
        [kg].
    inertia : array_like (3, 3)
        Inertia tensor about the centre of mass in body axes [kg·m²] (e.g. from
        ``trimesh.Trimesh(...).moment_inertia``).
    position : array_like (3,)
    rotation : array_like (3, 3)
        Initial rotation matrix (orthonormal, det +1).
    velocity, omega : array_like (3,)
        Initial velocity [m/s] and angular velocity in world axes [rad/s].
    gravity : array_like (3,) or None
    """

    name: str
    mass: float
    inertia: tuple
    position: tuple = (0.0, 0.0, 0.0)
    rotation: tuple = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    velocity: tuple = (0.0, 0.0, 0.0)
    omega: tuple = (0.0, 0.0, 0.0)
    gravity: tuple | None = None

    n_coordinates = 12
    #: names of the coordinates (drivers name them): the centre of mass, then u, v, w
    coordinate_names = ("x", "y", "z", "ux", "uy", "uz", "vx", "vy", "vz", "wx", "wy", "wz")

    def __post_init__(self) -> None:
        label = f"body {self.name!r}"
        _finite(label, "mass", self.mass, positive=True)
        J = np.asarray(self.inertia, dtype=float)
        A = np.asarray(self.rotation, dtype=float)
        if J.shape != (3, 3) or not np.allclose(J, J.T) or np.any(np.linalg.eigvalsh(J) <= 0):
            raise SolverError(f"{label}: inertia must be a symmetric positive-definite 3×3 tensor")
        if A.shape != (3, 3) or not np.allclose(A.T @ A, np.eye(3)) or np.linalg.det(A) < 0:
            raise SolverError(f"{label}: rotation must be a proper orthonormal 3×3 matrix")
        for key in ("position", "velocity", "omega") + (("gravity",) if self.gravity else ()):
            x = np.asarray(getattr(self, key), dtype=float).reshape(-1)
            if x.shape != (3,) or not np.all(np.isfinite(x)):
                raise SolverError(f"{label}: {key} must be 3 finite numbers")
            object.__setattr__(self, key, tuple(x))
        object.__setattr__(self, "inertia", tuple(map(tuple, J)))
        object.__setattr__(self, "rotation", tuple(map(tuple, A)))

    def mass_matrix(self) -> np.ndarray:
        """Constant ``(12, 12)`` mass matrix [kg, kg·m²]."""
        J = np.asarray(self.inertia)
        Jhat = 0.5 * np.trace(J) * np.eye(3) - J  # second moments ∫ρ s sᵀ dV
        M = np.zeros((12, 12))
        M[:3, :3] = self.mass * np.eye(3)
        M[3:, 3:] = np.kron(Jhat, np.eye(3))
        return M

    def initial(self) -> tuple[np.ndarray, np.ndarray]:
        """``q0 = [r, u, v, w]`` and ``v0 = [ṙ, ω × u, ω × v, ω × w]``."""
        A, w = np.asarray(self.rotation), np.asarray(self.omega)
        q = np.concatenate([self.position, A.T.ravel()])
        v = np.concatenate([self.velocity, np.cross(w, A.T).ravel()])
        return q, v

    def forces(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Gravity on the centre of mass [N] (no velocity-dependent terms: M is constant)."""
        Q = np.zeros(12)
        if self.gravity is not None:
            Q[:3] = self.mass * np.asarray(self.gravity)
        return Q

    def tangent(self, t: float, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Zero ``(K, C)``."""
        return np.zeros((12, 12)), np.zeros((12, 12))

    def potential(self, q: np.ndarray) -> float:
        """Gravity potential ``−m g·r`` [J], zero at the origin."""
        return 0.0 if self.gravity is None else -self.mass * float(np.dot(self.gravity, q[:3]))

    def own_joints(self) -> tuple:
        """The six orthonormality conditions of ``A`` (a joint the body carries itself)."""
        from solver.joints import RigidBodyConstraint  # joints import markers, which import us

        return (RigidBodyConstraint(self.name),)

    @staticmethod
    def rotation_matrix(q: np.ndarray) -> np.ndarray:
        """``A = [u v w]`` ``(3, 3)`` from the body coordinates."""
        return q[3:12].reshape(3, 3).T

    @staticmethod
    def body_angular_velocity(q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Angular velocity in body axes: ``vee(Aᵀ Ȧ)`` ``(3,)`` [rad/s]."""
        A, Ad = q[3:12].reshape(3, 3).T, v[3:12].reshape(3, 3).T
        W = A.T @ Ad
        return 0.5 * np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]])
