"""Presets: functions that return the items of a common subsystem, to add to one system.

A preset is no new kind of item: :func:`pulley` returns a planar body, the drivers that hold or
move its axis and turn it, the torques on it and the :class:`~solver.contact.Wheel` a belt
contact touches — the items a pulley, sprocket or idler on a fixed or moving axis is made of.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from solver.bodies import PlanarBody, Ramp, VectorRamp
from solver.contact.belt import Wheel
from solver.drivers import Driver
from solver.errors import SolverError
from solver.force_elements import BodyTorque, RotationalSpringDamper

__all__ = ["Parts", "pulley"]


@dataclass(frozen=True)
class Parts:
    """Items of a subsystem: ``bodies``, ``drivers``, ``forces`` and contact ``wheels``
    (tuples); ``a + b`` joins two."""

    bodies: tuple = ()
    drivers: tuple = ()
    forces: tuple = ()
    wheels: tuple = ()

    def __add__(self, other: Parts) -> Parts:
        return Parts(*(getattr(self, k) + getattr(other, k)
                       for k in ("bodies", "drivers", "forces", "wheels")))


def pulley(
    name: str,
    inertia: float,
    radius: float,
    centre=(0.0, 0.0),
    *,
    width: float = math.inf,
    omega=None,
    torque=None,
    damping: float = 0.0,
    motion: VectorRamp | None = None,
    theta0: float = 0.0,
    omega0: float = 0.0,
    mass: float | None = None,
) -> Parts:
    """A pulley, sprocket or idler on a fixed or prescribed axis.

    Parameters
    ----------
    name : str
    inertia : float
        Moment of inertia about the axis [kg·m²] (thesis §3.4 driven pulley: 0.0075).
    radius, width : float
        Contact radius and width [m].
    centre : array_like (2,) or (3,)
        Axis position [m]; a third value is the plane ``z`` of a 3-D belt.
    omega : Ramp or number, optional
        Prescribed angular velocity [rad/s] (a velocity driver, thesis Eq. 3.12); None: free.
    torque : Ramp, number or callable, optional
        Applied torque [N·m] on a free pulley (Eq. 3.13).
    damping : float
        Viscous bearing torque ``−c θ̇`` [N·m·s].
    motion : VectorRamp, optional
        Prescribed translation of the axis (a pretension ramp); None: the axis is held.
    theta0, omega0 : float
        Initial angle [rad] and angular velocity [rad/s] of a free pulley.
    mass : float, optional
        [kg]; default a solid disc's ``2 J / R²`` (it only enters the axis reactions).

    Returns
    -------
    Parts
        One :class:`~solver.bodies.PlanarBody`, its drivers, torques and :class:`Wheel`.
    """
    c = np.asarray(centre, dtype=float).ravel()
    if c.size not in (2, 3) or not np.all(np.isfinite(c)):
        raise SolverError(f"pulley {name!r}: centre must be 2 or 3 finite numbers, got {centre}")
    if omega is not None and torque is not None:
        raise SolverError(f"pulley {name!r}: a driven pulley (omega given) takes no torque")
    for key, value in (("radius", radius), ("inertia", inertia)):
        if not (math.isfinite(value) and value > 0):
            raise SolverError(f"pulley {name!r}: {key} must be positive, got {value!r}")
    m = 2.0 * inertia / radius**2 if mass is None else mass
    body = PlanarBody(name, m, inertia, position=tuple(c[:2]),
                      angle=theta0 if omega is None else 0.0,
                      omega=omega0 if omega is None else 0.0)
    if motion is not None and motion.offset[2] != 0.0:
        raise SolverError(f"pulley {name!r}: the axis moves in its plane only")
    drivers = tuple(
        Driver(name, axis, position=None if motion is None else (motion, k))
        for k, axis in enumerate(("x", "y"))
    )
    if omega is not None:
        drivers += (Driver(name, "theta", velocity=omega),)
    forces = ()
    if torque is not None:
        scale = torque if (callable(torque) or isinstance(torque, Ramp)) else None
        forces += (BodyTorque(name, 1.0 if scale is not None else float(torque), scale=scale,
                              name=f"{name} torque"),)
    if damping:
        forces += (RotationalSpringDamper(None, name, 0.0, damping, name=f"{name} bearing"),)
    wheel = Wheel(name, radius, width, z=float(c[2]) if c.size == 3 else 0.0)
    return Parts((body,), drivers, forces, (wheel,))
