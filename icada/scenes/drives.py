"""Belt and chain drive scenes (thesis §3.4): geometry, model assembly and probes.

The drive of §3.4 is two pulleys (radius 0.058 m, width 0.01 m) and a closed belt or chain of 20
fully parameterised elements. The driving pulley follows a prescribed angular velocity (Eq. 3.12)
and moves along −X over 0.2 s to pretension the belt (span 0.12 → 0.18 m); the driven pulley has
inertia 0.0075 kg·m² and a resistance moment (Eq. 3.13). Three joint models between elements:

``c1``     all nodal vectors shared (smooth curve, continuous strains);
``c0c1``   only r and r_y shared (solver joint ``belt``): the centre line is smooth at rest but
           r_x, r_z may jump under load;
``chain``  the same joints on straight links (a polygon): r_x and r_z jump even at rest.

:func:`drive_geometry` gives the reference nodes (also what ``samples/drives`` CAD files hold);
:func:`build_drive` assembles the :class:`solver.multibody.MultibodySystem` with the probes of
:mod:`icada.scenes.drive_probes`; the ``[drive]`` / ``[mechanism]`` scene files (docs/drives.md) are
read here too (the T mechanism itself: :mod:`icada.scenes.mechanism`).
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field

import numpy as np

from icada.errors import SceneError

__all__ = [
    "DriveSpec",
    "DriveBuild",
    "build_drive",
    "build_drive_scene",
    "drive_geometry",
    "drive_mesh",
    "is_drive_document",
    "load_drive_scene",
    "parse_drive_scene",
    "run_drive_scene",
]

JOINT_MODELS = ("c1", "c0c1", "chain")


@dataclass(frozen=True)
class DriveSpec:
    """Parameters of a two-pulley drive (defaults: thesis §3.4).

    Lengths in metres, times in seconds; see the module docstring. ``dim`` 3 uses ``beam3d``
    elements, 2 the planar ``beam2d`` variant. ``gap`` is the initial clearance between the belt's
    inner surface and the pulleys.
    """

    joint_model: str = "c1"
    dim: int = 3
    radius: float = 0.058
    width: float = 0.01
    span: float = 0.12
    span_final: float = 0.18
    ramp_time: float = 0.2
    n_elements: int = 20
    section: tuple[float, float] = (0.01, 0.004)  # width (z) × height (y)
    rho: float = 3500.0
    mu: float = 2.0e6
    k: float = 1.0e8
    dissipation: tuple[float, float] = (1.0e-4, 5.0e-5)  # dilatation, deviatoric [s]
    inertia_driven: float = 0.0075
    inertia_driving: float = 0.0075
    omega: tuple[float, float, float] = (0.3, 1.0, 100.0)  # Eq. 3.12: t0, t1, ω_max [rad/s]
    torque: tuple[float, float, float] = (0.3, 1.0, -1.1)  # Eq. 3.13: t0, t1, M [N·m]
    stiffness: float = 9.0e7
    damping: float = 2.0e3
    friction: float = 1.2
    slope: float = 1.0e6
    gap: float = 2.0e-4
    n_contact: int = 5
    rule: str = "522"
    extra: dict = field(default_factory=dict)
    #: "cable2d" for a planar cable belt (cable-eb law, E and ν below), "" for beam belts
    element: str = ""
    E: float = 0.0  # Young's modulus of a cable belt [Pa]
    cable_damping: tuple[float, float] = (0.0, 0.0)  # cable-eb (ν1, ν2) [Pa·s]
    #: initial stretch of a cable belt: stress-free on the CAD loop scaled by 1/(1 + prestretch)
    prestretch: float = 0.0

    def __post_init__(self) -> None:
        if self.joint_model not in JOINT_MODELS:
            raise SceneError(
                f"drive: joint_model must be one of {JOINT_MODELS}, got {self.joint_model!r}"
            )
        if self.dim not in (2, 3):
            raise SceneError(f"drive: dim must be 2 or 3, got {self.dim!r}")
        for key in ("radius", "width", "span", "span_final", "ramp_time", "rho", "mu", "k"):
            v = getattr(self, key)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise SceneError(f"drive: {key} must be a positive number, got {v!r}")
        if self.element not in ("", "cable2d"):
            raise SceneError(f"drive: element must be '' or 'cable2d', got {self.element!r}")
        if self.element == "cable2d" and (self.dim != 2 or self.joint_model != "c1"):
            raise SceneError("drive: a cable2d belt is planar (dim 2) with joint_model 'c1'")
        if self.element == "cable2d" and not (math.isfinite(self.E) and self.E > 0):
            raise SceneError(f"drive: a cable2d belt needs E > 0, got {self.E!r}")
        if not (math.isfinite(self.prestretch) and 0.0 <= self.prestretch < 1.0):
            raise SceneError(f"drive: prestretch must be in [0, 1), got {self.prestretch!r}")
        if self.prestretch > 0 and self.element != "cable2d":
            raise SceneError("drive: prestretch needs a cable2d belt (beam belts use span_final)")
        if int(self.n_elements) != self.n_elements or self.n_elements < 8:
            raise SceneError(f"drive: n_elements must be an integer >= 8, got {self.n_elements!r}")

    @property
    def cable(self) -> bool:
        """True for a cable belt (contact on the centre line, see :func:`contact_surface`)."""
        return self.element == "cable2d"

    @property
    def centre_radius(self) -> float:
        """Radius of the belt centre line on the pulleys at rest [m]."""
        return self.radius + 0.5 * self.section[1] + self.gap


def _stadium(rc: float, span: float, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points and unit tangents ``(k, 2)`` at arc lengths ``s`` along a counter-clockwise stadium.

    Starts at the bottom of the driving pulley (centre ``(0, 0)``), bottom span toward the driven
    pulley at ``(span, 0)``.
    """
    arc = math.pi * rc
    L = 2 * span + 2 * arc
    s = np.mod(s, L)
    p, t = np.zeros((s.size, 2)), np.zeros((s.size, 2))
    seg = [(0.0, span), (span, span + arc), (span + arc, 2 * span + arc), (2 * span + arc, L)]
    for k, (a, b) in enumerate(seg):
        m = (s >= a) & (s < b) if k < 3 else (s >= a)
        u = s[m] - a
        if k == 0:
            p[m] = np.c_[u, np.full(u.size, -rc)]
            t[m] = [1.0, 0.0]
        elif k == 2:
            p[m] = np.c_[span - u, np.full(u.size, rc)]
            t[m] = [-1.0, 0.0]
        else:
            cx = span if k == 1 else 0.0
            phi = -0.5 * math.pi + u / rc + (0.0 if k == 1 else math.pi)
            p[m] = np.c_[cx + rc * np.cos(phi), rc * np.sin(phi)]
            t[m] = np.c_[-np.sin(phi), np.cos(phi)]
    return p, t


def drive_geometry(spec: DriveSpec) -> tuple[np.ndarray, np.ndarray]:
    """Node points and tangents ``(n_elements, 2)`` of the closed belt / chain at rest.

    Belts: nodes equally spaced in arc length on the stadium around the pulleys, exact tangents.
    Chain: the links are the chords between those points (a polygon), so each link's tangent is
    its chord direction and the tangents jump at every joint. The chain's stadium is enlarged so
    that the chord midpoints keep the clearance ``gap``.
    """
    n = int(spec.n_elements)
    rc = spec.centre_radius
    if spec.joint_model == "chain":
        # chords over an arc of angle α sag by rc(1 − cos(α/2)); lift the circle by that much
        L = 2 * spec.span + 2 * math.pi * rc
        rc = rc / math.cos(0.5 * (L / n) / rc)
    L = 2 * spec.span + 2 * math.pi * rc
    s = (np.arange(n) + 0.5) * L / n  # no node exactly on a line/arc junction
    return _stadium(rc, spec.span, s)


def drive_mesh(spec: DriveSpec):
    """The :class:`solver.mesh.Mesh` of the belt / chain (joints per ``spec.joint_model``)."""
    pts, tan = drive_geometry(spec)
    if spec.joint_model == "chain":
        chord = np.roll(pts, -1, axis=0) - pts
        lengths = np.linalg.norm(chord, axis=1)
        ta = tb = chord / lengths[:, None]
    else:
        ta, tb = tan, np.roll(tan, -1, axis=0)
        lengths = _hermite_lengths(pts, tan)
    return loop_mesh(spec, pts, ta, tb, lengths)


def loop_mesh(spec: DriveSpec, r: np.ndarray, ta: np.ndarray, tb: np.ndarray, lengths):
    """Closed loop of elements ``k: r[k] → r[k+1]`` with end tangents ``ta[k]``, ``tb[k]`` (unit,
    in the drive plane) and ``lengths`` [m], frames and joints per ``spec.joint_model``.

    Frames: planar ``r_y`` = left normal (toward the pulleys); 3-D thesis §3.4 frame with ``r_y``
    along the pulley axes (+Z, the axis of the C⁰/C¹ joints) and ``r_z = r_x × r_y`` across the
    thickness, away from the pulleys. ``c1`` shares every node; ``c0c1`` and ``chain`` give each
    element its own node copies joined by ``belt`` joints (r and r_y continuous).
    """
    from solver.constraints import Joint
    from solver.elements import Beam2D, Beam3D
    from solver.mesh import Mesh

    d = spec.dim
    r, ta, tb = (np.asarray(x, dtype=float)[:, :2] for x in (r, ta, tb))
    n = r.shape[0]
    if spec.cable:
        return cable_loop(spec, r, ta, tb, lengths)[0]
    el = (Beam3D if d == 3 else Beam2D)(section=drive_section(spec))

    def vectors(p, t):
        if d == 2:
            return np.stack([p, t, np.c_[-t[:, 1], t[:, 0]]], axis=1)
        z = np.zeros((p.shape[0], 1))
        ey = np.tile([0.0, 0.0, 1.0], (p.shape[0], 1))
        return np.stack([np.c_[p, z], np.c_[t, z], ey, np.c_[t[:, 1], -t[:, 0], z]], axis=1)

    if spec.joint_model == "c1":
        if not np.allclose(np.roll(tb, 1, axis=0), ta, atol=1e-9):
            raise SceneError("drive: a c1 belt needs a tangent-continuous centre line")
        conn = np.c_[np.arange(n), (np.arange(n) + 1) % n]
        return Mesh(el, vectors(r, ta), conn, lengths)
    # own node copies per element: A-nodes 0..n-1, B-nodes n..2n-1, joined by 'belt' joints
    nodes = np.concatenate([vectors(r, ta), vectors(np.roll(r, -1, axis=0), tb)])
    conn = np.c_[np.arange(n), n + np.arange(n)]
    joints = tuple(Joint("belt", (n + k, (k + 1) % n), name=f"belt joint {k}") for k in range(n))
    return Mesh(el, nodes, conn, lengths, joints)


def cable_loop(spec: DriveSpec, r: np.ndarray, ta: np.ndarray, tb: np.ndarray, lengths):
    """Closed ``cable2d`` loop ``k: r[k] → r[k+1]`` and its prestretched initial nodal vectors.

    The stress-free reference is the given loop scaled by ``s = 1/(1 + prestretch)`` about the
    origin (nodes ``[s r, t]``, element lengths ``s l``); the initial state is the given loop
    itself with slopes ``(1 + prestretch) t``. The Hermite interpolant of the initial state is
    then exactly ``(1 + prestretch)`` times the reference's at every material point, so the
    stretch is uniform, ``|r_x| / |X_x| = 1 + prestretch``, on the spans and the wraps alike.

    Returns
    -------
    mesh : solver.mesh.Mesh
        ``n`` elements, nodes ``(n, 2, 2)`` shared (C¹ loop).
    q_init : ndarray (4 n,)
        Initial nodal coordinates on the CAD geometry [m, -].
    """
    from solver.elements import Cable2D
    from solver.mesh import Mesh

    if not np.allclose(np.roll(tb, 1, axis=0), ta, atol=1e-9):
        raise SceneError("drive: a cable2d belt needs a tangent-continuous centre line")
    n = r.shape[0]
    stretch = 1.0 + spec.prestretch
    conn = np.c_[np.arange(n), (np.arange(n) + 1) % n]
    ref = np.stack([r / stretch, ta], axis=1)
    mesh = Mesh(Cable2D(section=drive_section(spec)), ref, conn, np.asarray(lengths) / stretch)
    return mesh, np.stack([r, stretch * ta], axis=1).reshape(-1)


def mesh_from_cad(spec: DriveSpec, path) -> object:
    """Belt / chain mesh from a CAD centre line through :func:`icada.conversion.convert`.

    The converter fixes the geometry (element end points, end tangents, lengths); the frames and
    joints are then set per ``spec`` by :func:`loop_mesh` (the converter's own frame has r_y in
    the plane, while the drive joints need r_y along the pulley axes).
    """
    from icada.conversion import convert
    from icada.io import read

    conv = convert(read(path), element="beam3d", kinks="pin", section=drive_section(spec))
    mesh = conv.mesh
    rA, rB = mesh.nodes[mesh.connectivity[:, 0], 0], mesh.nodes[mesh.connectivity[:, 1], 0]
    order = _loop_order(rA, rB, str(path))
    tA, tB = mesh.nodes[mesh.connectivity[:, 0], 1], mesh.nodes[mesh.connectivity[:, 1], 1]
    scale = np.linalg.norm(tA, axis=1)[:, None]  # unit tangents; lengths absorb the scale
    scale_b = np.linalg.norm(tB, axis=1)[:, None]
    return loop_mesh(spec, rA[order], (tA / scale)[order], (tB / scale_b)[order], mesh.sizes[order])


def _loop_order(rA: np.ndarray, rB: np.ndarray, label: str) -> np.ndarray:
    """Element order along the closed loop (the converter numbers elements per entity)."""
    n, order = rA.shape[0], [0]
    for _ in range(n - 1):
        nxt = np.flatnonzero(np.linalg.norm(rA - rB[order[-1]], axis=1) < 1e-9)
        if nxt.size != 1:
            raise SceneError(f"{label}: the drive centre line is not one closed loop")
        order.append(int(nxt[0]))
    if np.linalg.norm(rB[order[-1]] - rA[order[0]]) > 1e-9:
        raise SceneError(f"{label}: the drive centre line is not closed")
    return np.array(order)


def drive_section(spec: DriveSpec):
    """Cross section: 3-D belt width along y and thickness along z; planar thickness along y."""
    from solver.elements import Section

    width, thickness = spec.section
    if spec.dim == 3:
        return Section.rectangle(thickness, width)  # (extent along z, extent along y)
    return Section.rectangle(width, thickness)


def contact_surface(spec: DriveSpec) -> tuple[float, int]:
    """``(offset, thickness axis)`` of the inner surface for :class:`solver.contact.BeltContact`."""
    h = spec.section[1]
    if spec.cable:
        # a cable has no thickness gradient: contact acts on its centre line, and the rotors the
        # contact sees are the pulleys enlarged by half the thickness (build_drive)
        return 0.0, 1
    return (-0.5 * h, 2) if spec.dim == 3 else (0.5 * h, 1)


def _hermite_lengths(pts: np.ndarray, tan: np.ndarray) -> np.ndarray:
    """Element lengths for cubic Hermite segments with unit end tangents.

    The element length ``l`` scales the end tangents (``r_x = t`` means ``dr/dξ = l t``); the arc
    length of the Hermite cubic equals ``l`` for the chosen ``l`` (fixed point, a few iterations),
    so ``|r_x| ≈ 1`` along the element and the reference is close to arc-length parameterised.
    """
    a, b = pts, np.roll(pts, -1, axis=0)
    ta, tb = tan, np.roll(tan, -1, axis=0)
    xi, w = np.polynomial.legendre.leggauss(8)
    xi, w = 0.5 * (xi + 1), 0.5 * w
    l = np.linalg.norm(b - a, axis=1)
    for _ in range(20):
        dh = [6 * xi**2 - 6 * xi, 3 * xi**2 - 4 * xi + 1, -6 * xi**2 + 6 * xi, 3 * xi**2 - 2 * xi]
        dr = (
            dh[0][None, :, None] * a[:, None]
            + dh[1][None, :, None] * (l[:, None, None] * ta[:, None])
            + dh[2][None, :, None] * b[:, None]
            + dh[3][None, :, None] * (l[:, None, None] * tb[:, None])
        )
        l = np.einsum("q,eq->e", w, np.linalg.norm(dr, axis=-1))
    return l


@dataclass
class DriveBuild:
    """A ready-to-run drive: system, initial state, probes and the pieces.

    Attributes
    ----------
    spec : DriveSpec
    system : solver.multibody.MultibodySystem
    q0, v0 : ndarray (n,)
    probes : dict name -> callable ``(t, q, v) -> ndarray``
    mesh, model, contact
    driving, driven : str
        Names of the two pulleys (planar bodies of the system).
    """

    spec: DriveSpec
    system: object
    q0: np.ndarray
    v0: np.ndarray
    probes: dict
    mesh: object
    model: object
    contact: object
    driving: str
    driven: str

    def centre(self, name: str, t: float, q: np.ndarray) -> np.ndarray:
        """Centre ``(2,)`` [m] of pulley ``name`` at ``(t, q)`` (its axis may be driven)."""
        return self.system.body_coordinates(name, t, q, np.zeros_like(q))[0][:2]


def build_drive(spec: DriveSpec, mesh=None) -> DriveBuild:
    """Assemble the drive of ``spec`` (optionally on a given mesh, e.g. converted from CAD).

    The dissipation factors are read as relaxation times of the shear modulus:
    ``η_vol = 1e-4 s · μ``, ``η_dev = 5e-5 s · μ`` [Pa·s] of the Kelvin–Voigt law of
    :class:`solver.forces.Continuum` (scaling the dilatation factor with k = 1e8 Pa instead makes
    the belt's bending hysteresis at the pulleys eat ~40 % of the transmitted torque already at
    14 rad/s, which contradicts the thesis results).
    """
    from solver.bodies import Ramp, VectorRamp
    from solver.contact import BeltContact, ContactLaw
    from solver.forces import Material
    from solver.model import AncfModel
    from solver.multibody import MultibodySystem
    from solver.presets import pulley

    mesh = drive_mesh(spec) if mesh is None else mesh
    if spec.cable:
        mat = Material(E=spec.E, rho=spec.rho)
        damping = spec.cable_damping if any(spec.cable_damping) else None
        model = AncfModel(mesh, "cable-eb", mat, damping=damping)
    else:
        mat = Material(E=3 * spec.mu, nu=0.49, rho=spec.rho, mu_nh=spec.mu, k_nh=spec.k)
        damping = (spec.dissipation[0] * spec.mu, spec.dissipation[1] * spec.mu)
        model = AncfModel(
            mesh, "continuum", mat, damping=damping,
            options={"law": "neo-hookean", "rule": spec.rule},
        )
    stretch = spec.span_final - spec.span
    # cables touch on their centre line: the contact radius is the pulley's plus half the belt
    radius = spec.radius + (0.5 * spec.section[1] if spec.cable else 0.0)
    driving = pulley(
        "driving",
        spec.inertia_driving,
        radius,
        (0.0, 0.0, 0.0),
        width=spec.width,
        omega=Ramp(*spec.omega),
        motion=VectorRamp((-stretch, 0.0, 0.0), 0.0, spec.ramp_time),
    )
    driven = pulley(
        "driven",
        spec.inertia_driven,
        radius,
        (spec.span, 0.0, 0.0),
        width=spec.width,
        torque=Ramp(*spec.torque),
    )
    parts = driving + driven
    law = ContactLaw(spec.stiffness, spec.damping, spec.friction, spec.slope)
    surface, axis = contact_surface(spec)
    contact = BeltContact(
        mesh, parts.wheels, law, surface=surface, n_points=spec.n_contact, thickness_axis=axis
    )
    system = MultibodySystem(model, parts.bodies, contacts=[contact], forces=parts.forces,
                             drivers=parts.drivers)
    # a cable belt starts at (1 + prestretch) × its stress-free nodal vectors (cable_loop)
    q0, v0 = system.initial_state(
        q_mesh=(1.0 + spec.prestretch) * mesh.q0 if spec.cable else None
    )
    b = DriveBuild(spec, system, q0, v0, {}, mesh, model, contact, "driving", "driven")
    from icada.scenes.drive_probes import drive_probes

    b.probes = drive_probes(b)
    return b


# ------------------------------------------------------------------------------ scene files
#: Keys of the ``[drive]`` table (and sub-tables) → DriveSpec fields.
_DRIVE_KEYS = {
    "joint_model", "span", "span_final", "ramp_time", "gap", "radius", "width", "prestretch"
}
_PULLEY_KEYS = {"radius", "width", "inertia", "omega", "torque"}
_CONTACT_KEYS = {
    "stiffness": "stiffness",
    "damping": "damping",
    "mu": "friction",
    "slope": "slope",
    "points_per_element": "n_contact",
}


@dataclass(frozen=True)
class DriveScene:
    """A validated drive scene file (``[drive]`` or ``[mechanism]`` plus the base tables).

    Attributes
    ----------
    path : Path
    kind : {"drive", "mechanism"}
    spec : DriveSpec or None
    cad : Path
        The CAD file the mesh is converted from.
    E : float
        Young's modulus of the mechanism [Pa].
    method : str
    options : dict
        Integrator options (``h``, ...).
    times : ndarray
        Output times [s].
    """

    path: object
    kind: str
    spec: DriveSpec | None
    cad: object
    E: float
    method: str
    options: dict
    times: np.ndarray


def _table(doc: dict, path, name: str, allowed) -> dict:
    """Sub-table ``name`` (dotted below ``doc``'s own level: ``drive.contact`` of the ``[drive]``
    table is looked up as ``contact``), checked for unknown keys."""
    t = doc.get(name.split(".")[-1], {})
    if not isinstance(t, dict):
        raise SceneError(f"{path}: [{name}] must be a table")
    bad = sorted(set(t) - set(allowed))
    if bad:
        raise SceneError(
            f"{path}: [{name}] unknown key {bad[0]!r}; expected one of {sorted(allowed)}"
        )
    return t


def _num(path, table: str, key: str, v, positive: bool = True) -> float:
    """A finite (positive) number of the scene, or one line naming the table and key."""
    import math

    ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
    if not ok or (positive and v <= 0):
        need = "a positive number" if positive else "a finite number"
        raise SceneError(f"{path}: [{table}] {key} must be {need}, got {v!r}")
    return float(v)


def _ramp(path, table: str, key: str, v) -> tuple[float, float, float]:
    """``{type = "ramp", times = [t0, t1], values = [0, v]}`` → ``(t0, t1, v)``."""
    ok = (
        isinstance(v, dict)
        and v.get("type") == "ramp"
        and len(v.get("times", ())) == 2
        and len(v.get("values", ())) == 2
        and float(v["values"][0]) == 0.0
    )
    if not ok:
        raise SceneError(
            f'{path}: [{table}] {key} must be {{type = "ramp", times = [t0, t1], '
            f"values = [0, value]}}, got {v!r}"
        )
    return float(v["times"][0]), float(v["times"][1]), float(v["values"][1])


def load_drive_scene(path, overrides: dict | None = None) -> DriveScene:
    """Read a drive / mechanism scene (samples/drives/*.toml; keys in docs/drives.md).

    ``overrides`` maps dotted keys to values (``{"output.t_end": 0.05}``) before validation.
    """
    from pathlib import Path

    import tomllib

    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise SceneError(f"{path}: no such scene file") from None
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"{path}: not valid TOML ({exc})") from None
    return parse_drive_scene(doc, path, overrides)


def is_drive_document(doc: dict) -> bool:
    """True for a TOML document of a drive or mechanism scene (a ``[drive]`` or ``[mechanism]``
    table, docs/drives.md)."""
    return "drive" in doc or "mechanism" in doc


def parse_drive_scene(doc: dict, path, overrides: dict | None = None) -> DriveScene:
    """Validate a drive / mechanism scene document (its file ``path`` names messages and
    resolves the CAD path); ``overrides`` are dotted keys set first."""
    from pathlib import Path

    from icada.scenes.parse import apply_overrides

    path = Path(path)
    doc = apply_overrides(doc, overrides or {})
    kind = "drive" if "drive" in doc else "mechanism" if "mechanism" in doc else None
    if kind is None:
        raise SceneError(f"{path}: a drive scene needs a [drive] or [mechanism] table")
    tables = {"scene", "geometry", "element", "material", "integrator", "output", kind}
    tables |= {"section", "force"} if kind == "drive" else set()
    extra = sorted(set(doc) - tables)
    if extra:
        raise SceneError(
            f"{path}: unknown table [{extra[0]}] in a {kind} scene; expected {sorted(tables)}"
        )
    _table(doc, path, "scene", {"name", "description"})
    geo = _table(doc, path, "geometry", {"type", "file"})
    if geo.get("type") != "cad" or "file" not in geo:
        raise SceneError(f'{path}: [geometry] needs type = "cad" and a file')
    cad = (path.parent / geo["file"]).resolve()
    integ = _table(
        doc, path, "integrator",
        {"method", "step", "alpha", "rho_inf", "newton_tol", "max_iterations", "newton"},
    )
    out = _table(doc, path, "output", {"t_end", "dt"})
    t_end = _num(path, "output", "t_end", out.get("t_end", 1.0))
    dt = _num(path, "output", "dt", out.get("dt", 0.01))
    if not (t_end > 0 and dt > 0):
        raise SceneError(f"{path}: [output] t_end and dt must be positive")
    times = np.linspace(0.0, t_end, int(round(t_end / dt)) + 1)
    names = {
        "step": "h",
        "alpha": "alpha",
        "rho_inf": "rho_inf",
        "newton_tol": "newton_tol",
        "max_iterations": "newton_max_iter",
        "newton": "newton",
    }
    options = {names[k]: v for k, v in integ.items() if k in names}
    if options.get("newton", "full") not in ("full", "modified"):
        raise SceneError(
            f"{path}: [integrator] newton must be 'full' or 'modified', got {options['newton']!r}"
        )
    method = integ.get("method", "hht")
    if method not in ("hht", "genalpha"):
        raise SceneError(
            f"{path}: [integrator] method must be 'hht' or 'genalpha' (contact and "
            f"nonlinear joints need the implicit index-3 methods), got {method!r}"
        )
    mat = _table(doc, path, "material", {"E", "rho", "mu", "k", "nu"})
    mat = {k: _num(path, "material", k, v, positive=k != "nu") for k, v in mat.items()}
    if "step" in integ:
        _num(path, "integrator", "step", integ["step"])
    if kind == "mechanism":
        _table(doc, path, "mechanism", {"description"})
        if "E" not in mat:
            raise SceneError(f"{path}: [material] E is required")
        return DriveScene(path, kind, None, cad, float(mat["E"]), method, options, times)
    spec = _drive_spec(doc, path, mat)
    # Belt / chain drives default to modified Newton: their tangent (mesh + contact) costs
    # 4-6 residuals, and the kept matrix converges on these problems (issue 7, 0.1 s of
    # belt_drive_planar and 0.02 s of belt_drive_c1: 0.38x and 0.53x the factorisations,
    # 0.8x the time, the same error against an h/2 run)
    options.setdefault("newton", "modified")
    E = spec.E if spec.cable else 3.0 * spec.mu
    return DriveScene(path, kind, spec, cad, E, method, options, times)


def _drive_spec(doc: dict, path, mat: dict) -> DriveSpec:
    drive = _table(doc, path, "drive", _DRIVE_KEYS | {"driving", "driven", "contact"})
    elem = _table(doc, path, "element", {"type"}).get("type", "beam3d")
    if elem not in ("beam3d", "beam2d", "cable2d"):
        raise SceneError(
            f"{path}: [element] type must be beam3d, beam2d or cable2d, got {elem!r}"
        )
    sec = _table(doc, path, "section", {"width", "thickness"})
    force = _table(doc, path, "force", {"model", "damping", "rule"})
    model = force.get("model", "cable_eb" if elem == "cable2d" else "neo_hookean")
    kw = {k: drive[k] for k in _DRIVE_KEYS if k in drive}
    if elem == "cable2d":
        if model == "simplified_eb":
            raise SceneError(
                f"{path}: [force] model 'simplified_eb' needs straight references; a drive belt "
                "is curved, use 'cable_eb'"
            )
        if model != "cable_eb":
            raise SceneError(f"{path}: [force] model must be 'cable_eb' for cable2d, got {model!r}")
        if "rule" in force:
            raise SceneError(f"{path}: [force] rule is for neo_hookean belts, not cable_eb")
        bad = sorted({"mu", "k", "nu"} & set(mat))
        if bad:
            raise SceneError(f"{path}: [material] {bad[0]} is not used by cable_eb (E, rho)")
        if "E" not in mat:
            raise SceneError(f"{path}: [material] E is required for a cable2d belt")
        kw.update(dim=2, element="cable2d", E=float(mat["E"]))
        if "damping" in force:
            kw["cable_damping"] = _pair(path, force["damping"])
        moved = sorted({"span_final", "ramp_time"} & set(drive))
        if drive.get("prestretch", 0.0) and moved:
            raise SceneError(
                f"{path}: [drive] prestretch and {moved[0]} are alternatives; give one of them"
            )
        if "span_final" not in drive:
            kw["span_final"] = float(drive.get("span", DriveSpec.span))  # no pulley move
    else:
        if model != "neo_hookean":
            raise SceneError(f"{path}: [force] model must be 'neo_hookean' for {elem} drives")
        if "prestretch" in drive:
            raise SceneError(f"{path}: [drive] prestretch needs [element] type = 'cable2d'")
        kw.update(dim=3 if elem == "beam3d" else 2, rule=force.get("rule", "522"))
        for key in ("mu", "k"):
            if key in mat:
                kw[key] = float(mat[key])
        if "damping" in force:
            kw["dissipation"] = _pair(path, force["damping"])
    if "rho" in mat:
        kw["rho"] = float(mat["rho"])
    if sec:
        kw["section"] = (_num(path, "section", "width", sec.get("width", 0.01)),
                         _num(path, "section", "thickness", sec.get("thickness", 0.004)))
    given: dict = {}  # radius / width of each pulley: the drive has one of each
    for side in ("driving", "driven"):
        p = _table(drive, path, f"drive.{side}", _PULLEY_KEYS)
        if "inertia" in p:
            kw[f"inertia_{side}"] = _num(path, f"drive.{side}", "inertia", p["inertia"])
        for key in ("radius", "width"):
            if key in p:
                value = _num(path, f"drive.{side}", key, p[key])
                other = given.setdefault(key, (side, value))
                if other[1] != value:
                    raise SceneError(
                        f"{path}: [drive.{side}] {key} = {value:g} differs from "
                        f"[drive.{other[0]}] {key} = {other[1]:g}: a drive's two pulleys have "
                        f"one {key} (give it once in [drive])"
                    )
                kw[key] = value
    drv = drive.get("driving", {})
    if "omega" in drv:
        kw["omega"] = _ramp(path, "drive.driving", "omega", drv["omega"])
    if "torque" in drive.get("driven", {}):
        kw["torque"] = _ramp(path, "drive.driven", "torque", drive["driven"]["torque"])
    contact = _table(drive, path, "drive.contact", set(_CONTACT_KEYS))
    kw.update({_CONTACT_KEYS[k]: v for k, v in contact.items()})
    try:
        return DriveSpec(**kw)
    except (TypeError, ValueError) as exc:
        raise SceneError(f"{path}: [drive] {exc}") from None


def _pair(path, v) -> tuple[float, float]:
    """``[force] damping = [a, b]`` → two non-negative floats."""
    try:
        a, b = (float(x) for x in v)
    except (TypeError, ValueError):
        raise SceneError(f"{path}: [force] damping must be two numbers, got {v!r}") from None
    if not (a >= 0 and b >= 0):
        raise SceneError(f"{path}: [force] damping must be non-negative, got {v!r}")
    return a, b


def build_drive_scene(scene: DriveScene):
    """``(system, q0, v0, probes)`` of a loaded drive / mechanism scene (mesh from its CAD file)."""
    if scene.kind == "mechanism":
        from icada.scenes.mechanism import t_mechanism_model

        model, probes = t_mechanism_model(scene.cad, E=scene.E)
        return model, model.mesh.q0, np.zeros(model.n), probes
    b = build_drive(scene.spec, mesh=mesh_from_cad(scene.spec, scene.cad))
    _check_pulleys(scene, b)
    return b.system, b.q0, b.v0, b.probes


def _check_pulleys(scene: DriveScene, b: DriveBuild) -> None:
    """The CAD belt must wrap the pulleys the scene places (``span``, ``radius``): refused in
    one line otherwise (a pulley overlapping the other, a belt inside a pulley or off it)."""
    from icada.scenes.system import check_wheels

    wheels = b.contact.wheels
    centres = [b.centre(w.body, 0.0, b.q0) for w in wheels]
    e = b.model.coordinates(0.0, b.q0[b.system.mesh_slice])[0]  # the initial belt (prestretched)
    nodes = e.reshape(b.mesh.n_nodes, -1, b.mesh.element.dim)[:, 0, :2]
    surface = contact_surface(scene.spec)[0]
    check_wheels(scene.path, "drive", wheels, centres, nodes, surface)


def run_drive_scene(path, out=None, overrides: dict | None = None, progress=None):
    """Load, build and run a drive scene; stream to the HDF5 results file ``out`` if given.

    Returns :class:`solver.simulate.Result`.
    """
    from solver.results import ResultWriter, picture_outputs
    from solver.simulate import simulate

    scene = load_drive_scene(path, overrides)
    system, q0, v0, probes = build_drive_scene(scene)
    model = getattr(system, "model", system)
    writer = None if out is None else ResultWriter(
        out, mesh_writer=model.mesh.write_group, **picture_outputs(system)
    )
    t_end = float(scene.times[-1])
    return simulate(
        system,
        (0.0, t_end),
        q0,
        v0,
        method=scene.method,
        output_times=scene.times,
        probes=probes,
        writer=writer,
        progress=progress,
        **scene.options,
    )


def main(argv=None) -> int:
    """``python -m icada.scenes.drives SCENE [-o RESULT.h5] [--t-end T]``: run a drive scene.

    Prints one JSON summary line (success, message, counters, final probe scalars). Exit codes as
    ``icada simulate``: 0 done, 2 user error, 3 numerical failure.
    """
    import argparse
    import json

    from solver.errors import SolverError

    ap = argparse.ArgumentParser(prog="python -m icada.scenes.drives", description=main.__doc__)
    ap.add_argument("scene")
    ap.add_argument("-o", "--output", default=None)
    ap.add_argument("--t-end", type=float, default=None)
    args = ap.parse_args(argv)
    overrides = {} if args.t_end is None else {"output.t_end": args.t_end}
    try:
        res = run_drive_scene(args.scene, args.output, overrides)
    except (SceneError, SolverError) as exc:
        print(f"icada: error: {exc}", file=sys.stderr)
        return 2
    final = {
        k: float(np.asarray(v)[-1].ravel()[0])
        for k, v in res.probes.items()
        if np.asarray(v)[-1].size == 1
    }
    print(
        json.dumps(
            {
                "success": res.success,
                "message": res.message,
                "t": float(res.t[-1]),
                "counters": res.counters,
                "final": final,
            }
        )
    )
    return 0 if res.success else 3


if __name__ == "__main__":
    raise SystemExit(main())
