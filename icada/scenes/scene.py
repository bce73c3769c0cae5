"""Validated scene objects: what :func:`icada.scenes.load_scene` returns.

Every object is a frozen dataclass; values are already checked (types, ranges, combinations) by
:mod:`icada.scenes.parse`, and ``__post_init__`` re-checks the invariants that the builder relies
on.
Node and element indices are 0-based; ``xi ∈ [0, 1]`` is the element-local coordinate x / l.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from icada.errors import SceneError

__all__ = [
    "Geometry",
    "IntegratorSpec",
    "JointSpec",
    "LoadSpec",
    "Location",
    "OutputSpec",
    "Part",
    "ProbeSpec",
    "Scene",
    "TimeFunction",
]


@dataclass(frozen=True)
class Location:
    """A place on the mesh: an end, a node, a material point ``(element, xi)``, a fraction of the
    total element length (elements in mesh order, e.g. 0.5 = the middle of a straight beam) or
    the material point at a reference ``point`` (m; for a joint: the node there). ``part`` names
    the ``[parts.<name>]`` mesh the place is on (None: the first part, the top-level tables)."""

    at: str | None = None
    node: int | None = None
    element: int | None = None
    xi: float | None = None
    fraction: float | None = None
    point: tuple[float, ...] | None = None
    part: str | None = None

    def __post_init__(self) -> None:
        given = sum(
            x is not None for x in (self.at, self.node, self.element, self.fraction, self.point)
        )
        if given != 1:
            raise SceneError("location: give exactly one of at, node, element, fraction, point")
        if self.fraction is not None and not 0.0 <= self.fraction <= 1.0:
            raise SceneError(f"location: fraction must lie in [0, 1], got {self.fraction}")
        if self.xi is not None and self.element is None:
            raise SceneError("location: xi needs element")
        if self.xi is not None and not 0.0 <= self.xi <= 1.0:
            raise SceneError(f"location: xi must lie in [0, 1], got {self.xi}")

    def describe(self) -> str:
        """Short text for messages, e.g. ``end`` or ``element 3, xi 0.5``."""
        if self.at is not None:
            return self.at
        if self.node is not None:
            return f"node {self.node}"
        if self.fraction is not None:
            return f"fraction {self.fraction} of the length"
        if self.point is not None:
            return f"point {list(self.point)}"
        return f"element {self.element}, xi {0.0 if self.xi is None else self.xi}"


@dataclass(frozen=True)
class TimeFunction:
    """A scalar function of time (or of the load factor in statics).

    ``sine``: ``offset + amplitude · sin(2π · frequency · t + phase)`` (frequency in Hz, phase in
    rad);
    ``ramp``: piecewise linear through ``(times, values)``, constant outside;
    ``smooth``: from ``values[0]`` at ``times[0]`` to ``values[1]`` at ``times[1]`` along
    ``3τ² − 2τ³`` (rate continuous: a pulley axis moved without a blow), constant outside;
    ``constant``: ``value``.
    """

    type: str
    amplitude: float = 0.0
    frequency: float = 0.0
    phase: float = 0.0
    offset: float = 0.0
    times: tuple[float, ...] = ()
    values: tuple[float, ...] = ()
    value: float = 0.0
    name: str = ""

    def __post_init__(self) -> None:
        if self.type not in ("sine", "ramp", "constant", "smooth"):
            raise SceneError(f"function {self.name}: unknown type {self.type!r}")
        if self.type == "smooth" and (len(self.times) != 2 or len(self.values) != 2
                                      or not self.times[1] > self.times[0]):
            raise SceneError(f"function {self.name}: smooth needs times = [t0, t1] with t1 > t0 "
                             "and values = [v0, v1]")
        if self.type == "ramp":
            t = np.asarray(self.times, dtype=float)
            if t.size < 1 or t.size != len(self.values) or np.any(np.diff(t) <= 0):
                raise SceneError(
                    f"function {self.name}: ramp needs equally long times/values with "
                    "increasing times"
                )

    def __call__(self, t: float | np.ndarray, order: int = 0) -> float | np.ndarray:
        """Value (``order=0``) or time derivative of order 1 or 2 at ``t``."""
        if self.type == "constant":
            return self.value + 0.0 * np.asarray(t) if order == 0 else 0.0 * np.asarray(t)
        if self.type == "sine":
            w = 2.0 * math.pi * self.frequency
            arg = w * np.asarray(t, dtype=float) + self.phase
            if order == 0:
                return self.offset + self.amplitude * np.sin(arg)
            if order == 1:
                return self.amplitude * w * np.cos(arg)
            return -self.amplitude * w * w * np.sin(arg)
        if self.type == "smooth":
            return self._smooth(np.asarray(t, dtype=float), order)
        tt, vv = np.asarray(self.times), np.asarray(self.values)
        t = np.asarray(t, dtype=float)
        if order == 0:
            return np.interp(t, tt, vv)
        if order == 2 or tt.size == 1:
            return 0.0 * t  # the kinks' impulses are not represented
        slopes = np.diff(vv) / np.diff(tt)
        k = np.clip(np.searchsorted(tt, t, side="right") - 1, 0, slopes.size - 1)
        inside = (t >= tt[0]) & (t < tt[-1])
        return np.where(inside, slopes[k], 0.0)

    def _smooth(self, t: np.ndarray, order: int) -> np.ndarray:
        (t0, t1), (v0, v1) = self.times, self.values
        T, dv = t1 - t0, v1 - v0
        tau = np.clip((t - t0) / T, 0.0, 1.0)
        inside = (t >= t0) & (t < t1)
        if order == 0:
            return v0 + dv * tau * tau * (3.0 - 2.0 * tau)
        if order == 1:
            return np.where(inside, dv * 6.0 * tau * (1.0 - tau) / T, 0.0)
        return np.where(inside, dv * (6.0 - 12.0 * tau) / T**2, 0.0)


@dataclass(frozen=True)
class Geometry:
    """``[geometry]``: a generated straight/polyline mesh or a CAD file."""

    type: str
    length: float | None = None
    n_elements: int | None = None
    origin: tuple[float, ...] | None = None
    direction: tuple[float, ...] | None = None
    connection: str = "c1"
    points: tuple[tuple[float, ...], ...] = ()
    n_per_segment: int = 1
    corner: str = "rigid"
    file: Path | None = None
    tolerance: float | None = None
    kinks: str = "structural"
    junctions: str = "structural"
    relax_c2: bool = False
    axis: tuple[float, ...] | None = None  # section y axis of every node (icada.scenes.loops)
    omit_joints: tuple[str, ...] = ()  # type "mesh": joints of the file left out, by name


@dataclass(frozen=True)
class JointSpec:
    """``[joints.<name>]``: clamp (r and all gradients), pin (r), prescribed components, or rigid
    (the converter's pin at the location made a rigid joint).

    ``components`` maps a component index (0 = x, 1 = y, 2 = z) of the nodal vector ``kind`` to the
    function giving its displacement from the reference value.
    """

    name: str
    type: str
    location: Location
    kind: str = "r"
    components: tuple[tuple[int, TimeFunction], ...] = ()

    def __post_init__(self) -> None:
        if self.location.element is not None:
            raise SceneError(f"joint {self.name}: joints act on nodes (use at or node)")
        if self.type == "prescribed" and not self.components:
            raise SceneError(f"joint {self.name}: prescribed needs at least one of x, y, z")


@dataclass(frozen=True)
class LoadSpec:
    """``[loads.<name>]``: point force / moment at a location or a distributed line load."""

    name: str
    type: str
    value: tuple[float, ...]
    location: Location | None = None
    elements: tuple[int, ...] | None = None
    function: TimeFunction | None = None
    part: str | None = None  # the [parts.<name>] loaded (None: the first part)


@dataclass(frozen=True)
class ProbeSpec:
    """``[probes.<name>]``: a quantity recorded at every output time."""

    name: str
    quantity: str
    location: Location | None = None
    component: str = "xx"
    joint: str | None = None
    elements: tuple[int, ...] = ()
    xis: tuple[float, ...] = ()
    target: str | None = None  # the body, force element, contact or driver probed
    coordinate: str | None = None  # one coordinate of a body probe
    body: str | None = None  # one wheel of a contact probe
    between: tuple[str, ...] = ()  # tension probes: the midpoint of these bodies' centres ...
    offset: tuple[float, ...] = ()  # ... plus this offset [m], or a fixed point (location)
    part: str | None = None  # the [parts.<name>] of a mesh probe (None: the first part)


@dataclass(frozen=True)
class Part:
    """``[parts.<name>]``: one more flexible part, with its own geometry, element, material,
    section, force model and mesh joints (validated as the top-level tables of the first part).
    """

    name: str
    geometry: Geometry
    element: str
    dim: int
    material: dict = field(default_factory=dict)
    section: dict = field(default_factory=dict)
    force: dict = field(default_factory=dict)
    joints: tuple[JointSpec, ...] = ()


@dataclass(frozen=True)
class IntegratorSpec:
    """``[integrator]``: method name and the options passed to :func:`solver.simulate.simulate`.

    ``method = "auto"`` (also a scene without ``[integrator]``) carries ``tolerance`` and
    optionally ``max_step``; the step is chosen when the scene is run (icada.scenes.auto).
    """

    method: str
    options: tuple[tuple[str, float | int], ...] = ()

    @property
    def auto(self) -> bool:
        """True when the step is chosen automatically."""
        return self.method == "auto"

    def option(self, key: str, default=None):
        """The value of ``key`` or ``default``."""
        return dict(self.options).get(key, default)


@dataclass(frozen=True)
class OutputSpec:
    """``[output]``: end time and output times (``times`` includes 0 and ``t_end``)."""

    t_end: float
    times: tuple[float, ...]

    def __post_init__(self) -> None:
        t = np.asarray(self.times)
        if t.size < 1 or t[0] < 0 or t[-1] > self.t_end * (1 + 1e-12) or np.any(np.diff(t) <= 0):
            raise SceneError("output: times must be increasing inside [0, t_end]")


@dataclass(frozen=True)
class Scene:
    """A validated scene.

    Attributes
    ----------
    path : Path
        The scene file (relative paths inside it are relative to its folder).
    dim : int
        2 or 3, from the element type (a body-only scene: 3 with a spatial body, else 2).
    raw : dict
        The TOML document after overrides (recorded as the run's settings).
    geometry, element : Geometry, str or None
        The first part's mesh and element type; None for a scene of rigid bodies only
        (:attr:`bodies_only`).
    """

    path: Path
    name: str
    description: str
    geometry: Geometry | None
    element: str | None
    dim: int
    material: dict = field(default_factory=dict)
    section: dict = field(default_factory=dict)
    force: dict = field(default_factory=dict)
    gravity: tuple[float, ...] | None = None
    velocity: tuple[float, ...] | None = None
    angular_velocity: float | tuple[float, float, float] | None = None  # about z / vector
    prestretch: float = 0.0
    integrator: IntegratorSpec = field(default_factory=lambda: IntegratorSpec("hht"))
    output: OutputSpec = field(default_factory=lambda: OutputSpec(1.0, (0.0, 1.0)))
    joints: tuple[JointSpec, ...] = ()
    loads: tuple[LoadSpec, ...] = ()
    probes: tuple[ProbeSpec, ...] = ()
    raw: dict = field(default_factory=dict)
    system: object = None  # icada.scenes.system.SystemSpec: bodies, drivers, forces, contacts
    plate: object = None  # icada.scenes.plates.PlateSpec of a plate scene
    parts: tuple[Part, ...] = ()  # the [parts.<name>] after the first part
    part: str | None = None  # set on the view of one part that the builder builds

    def part_view(self, part: Part) -> Scene:
        """This scene as the builder sees part ``part``: its mesh tables, its loads and probes,
        the scene's gravity and integrator; it starts at rest in its reference."""
        from dataclasses import replace

        return replace(self, geometry=part.geometry, element=part.element, material=part.material,
                       section=part.section, force=part.force, joints=part.joints, velocity=None,
                       angular_velocity=None, prestretch=0.0, system=None, parts=(),
                       part=part.name)

    @property
    def bodies_only(self) -> bool:
        """True for a scene of rigid bodies without a flexible part (no ``[geometry]``)."""
        return self.geometry is None and self.plate is None

    @property
    def static(self) -> bool:
        """True for load stepping (``t`` is the load factor)."""
        return self.integrator.method == "static"
