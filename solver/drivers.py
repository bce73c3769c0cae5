"""Drivers: prescribed motion of body coordinates, eliminated once at assembly.

A driver prescribes one coordinate of a body — absolutely, ``x_s(t) = x_s(0) + f(t)``, or
relative to the same coordinate of another body, ``x_s(t) − x_m(t) = x_s(0) − x_m(0) + f(t)``
(a sprocket turning on a chassis). Both are *linear* constraints, so the system eliminates the
driven coordinate before the simulation (``x = T y + g(t)``, :class:`~solver.multibody.
MultibodySystem`), as the ANCF joints are eliminated in the mesh: no multiplier, no constraint
drift. ``f`` is given as a position (displacement) profile or as a velocity profile (then
``f = ∫₀ᵗ ω``): the thesis's driver of Eq. 3.12 is ``Driver("driving", "theta",
velocity=Ramp(0.3, 1.0, 100.0))``. A held coordinate (``f = 0``) fixes a body to the ground in that
coordinate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from solver.bodies import Ramp, VectorRamp
from solver.errors import SolverError

__all__ = ["Driver", "profile_state"]

#: Names of the coordinates of the body kinds (a driver may also give an index).
COORDINATE_NAMES = {3: ("x", "y", "theta")}


def profile_state(fn, t: float, integrate: bool = False) -> tuple[float, float, float]:
    """``(f, ḟ, f̈)`` of a profile at ``t``; with ``integrate`` the profile is a rate and
    ``f = ∫₀ᵗ``.

    Parameters
    ----------
    fn : Ramp, number, callable or ``(VectorRamp, component)``
        A callable ``f(t)`` has its derivatives by central differences (h = 1e-6 s).
    t : float
        [s].
    integrate : bool
        Treat ``fn`` as a velocity: only a Ramp or a number can be integrated exactly.
    """
    if fn is None:
        return 0.0, 0.0, 0.0
    if isinstance(fn, (int, float)):
        c = float(fn)
        return (c * t, c, 0.0) if integrate else (c, 0.0, 0.0)
    if isinstance(fn, Ramp):
        if integrate:
            return fn.integral(t), fn(t), fn.rate(t)
        return fn(t), fn.rate(t), 0.0
    if isinstance(fn, tuple) and isinstance(fn[0], VectorRamp):
        d, dv, da = fn[0].state(t)
        k = fn[1]
        return float(d[k]), float(dv[k]), float(da[k])
    if integrate:
        raise SolverError("driver: a velocity profile must be a Ramp or a number")
    h = 1e-6
    f0, fp, fm = float(fn(t)), float(fn(t + h)), float(fn(t - h))
    return f0, (fp - fm) / (2 * h), (fp - 2 * f0 + fm) / h**2


@dataclass(frozen=True)
class Driver:
    """Prescribed motion of one coordinate of a body (eliminated, not a multiplier).

    Parameters
    ----------
    body : str
        The driven body.
    coordinate : str or int
        ``"x"``, ``"y"``, ``"theta"`` of a planar body, or an index into the body's coordinates.
    position : Ramp, number, callable, (VectorRamp, component) or None
        Displacement ``f(t)`` from the initial value [m or rad].
    velocity : Ramp or number or None
        Rate profile; ``f = ∫₀ᵗ`` (give ``position`` or ``velocity``, or neither to hold).
    relative_to : str or None
        Drive relative to this body's same coordinate.
    name : str
    """

    body: str
    coordinate: str | int
    position: object = None
    velocity: object = None
    relative_to: str | None = None
    name: str = ""
    _label: str = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        label = f"driver {self.name or self.body + '.' + str(self.coordinate)!r}"
        object.__setattr__(self, "_label", label)
        if self.position is not None and self.velocity is not None:
            raise SolverError(f"{label}: give a position or a velocity profile, not both")
        fn = self.position if self.velocity is None else self.velocity
        if isinstance(fn, (int, float)) and not math.isfinite(float(fn)):
            raise SolverError(f"{label}: the profile value must be finite, got {fn!r}")
        if self.velocity is not None and not isinstance(self.velocity, (Ramp, int, float)):
            raise SolverError(f"{label}: a velocity profile must be a Ramp or a number")
        if self.relative_to == self.body:
            raise SolverError(f"{label}: a body cannot be driven relative to itself")

    @property
    def label(self) -> str:
        """``driver '<name>'`` for messages."""
        return self._label

    def index(self, body) -> int:
        """Position of the driven coordinate among ``body``'s coordinates."""
        c = self.coordinate
        if isinstance(c, str):
            names = getattr(body, "coordinate_names", COORDINATE_NAMES.get(body.n_coordinates))
            if not names or c not in names:
                raise SolverError(
                    f"{self.label}: body {body.name!r} has no coordinate {c!r}"
                    + (f" (it has {', '.join(names)})" if names else "")
                )
            return names.index(c)
        if not 0 <= int(c) < body.n_coordinates:
            raise SolverError(
                f"{self.label}: coordinate {c!r} out of range for body {body.name!r} "
                f"({body.n_coordinates} coordinates)"
            )
        return int(c)

    def state(self, t: float) -> tuple[float, float, float]:
        """``(f, ḟ, f̈)`` at ``t``."""
        if self.velocity is not None:
            return profile_state(self.velocity, t, integrate=True)
        return profile_state(self.position, t)
