"""Scene → mesh → :class:`~icada.scenes.model.SceneModel` → ready-to-run simulation.

:func:`build` makes the mesh (generated or converted from CAD), adds the scene's joints as
``prescribed`` solver joints (clamp: r and every gradient; pin: r; prescribed: chosen components,
following time functions through :class:`solver.model.PrescribedMotion`), the loads, the force model
and the probes; a scene of rigid bodies only (no ``[geometry]``) has no mesh and is a
:class:`solver.multibody.MultibodySystem` of its bodies alone. In statics (``method =
"static"``) the time is the load factor λ ∈ [0, t_end] and loads and gravity without a function
grow linearly with it. Mesh-dependent checks (indices, curved
references) raise :class:`~icada.errors.SceneError` naming the file and the table.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from icada.errors import SceneError
from icada.scenes.auto import DEFAULT_ALPHA, AutoChoice, AutoSpec, choose_step, report_stderr
from icada.scenes.model import PointMoment, SceneModel
from icada.scenes.scene import JointSpec, Location, Scene, TimeFunction
from icada.scenes.schema import PART_TABLES

__all__ = ["Build", "build", "choose", "resolve_location", "run"]

#: Scene integrator key → solver option name.
_OPTION_NAMES = {
    "step": "h",
    "alpha": "alpha",
    "rho_inf": "rho_inf",
    "rtol": "rtol",
    "atol": "atol",
    "newton_tol": "newton_tol",
    "max_iterations": "newton_max_iter",
    "newton": "newton",
}


@dataclass
class Build:
    """Everything needed to run a scene.

    Attributes
    ----------
    scene : Scene
    mesh : solver.mesh.Mesh or None
        With the scene's joints eliminated; None for a scene of rigid bodies only.
    model : SceneModel
    q0, v0 : ndarray (n_dof,)
        Initial reduced coordinates and velocities.
    method : str or solver integrator class
    options : dict
        Integrator options for :func:`solver.simulate.simulate`.
    times : ndarray (k,)
        Output times (load factors in statics).
    probes : dict name -> callable ``(t, q, v) -> ndarray``
        Of the system's coordinates (every part's, bodies').
    auto : AutoSpec or None
        Set for ``method = "auto"``: :func:`run` chooses ``options["h"]`` first.
    choice : AutoChoice or None
        The automatic choice once made (reused by later runs to the same end time).
    """

    scene: Scene
    mesh: object
    model: SceneModel
    q0: np.ndarray
    v0: np.ndarray
    method: object
    options: dict
    times: np.ndarray
    probes: dict = field(default_factory=dict)
    auto: AutoSpec | None = None
    choice: AutoChoice | None = None
    parts: tuple = ()  # (name, mesh, model) of each [parts.<name>] after the first

    @property
    def n_constraints_eliminated(self) -> int:
        """Mesh coordinates eliminated by joints, ``n_coordinates − n_dof`` (of every part)."""
        meshes = [self.mesh, *(m for _, m, _ in self.parts)]
        return int(sum(m.n_coordinates - m.n_dof for m in meshes if m is not None))


def _err(scene: Scene, table: str, message: str) -> SceneError:
    # a part's own tables are [parts.<name>.<table>] in its messages
    if scene.part is not None and table.split(".")[0] in PART_TABLES:
        table = f"parts.{scene.part}.{table}"
    return SceneError(f"{scene.path}: [{table}] {message}")


# ------------------------------------------------------------------------------------------ mesh
def _element(scene: Scene):
    from solver.elements import ELEMENTS, Section

    s = scene.section
    if "width" in s:
        section = Section.rectangle(s["width"], s["height"])
    else:
        section = Section(s["A"], s.get("Iy", s["I"]), s["I"])
    return ELEMENTS[scene.element](section=section)


def _cad_mesh(scene: Scene, element):
    from icada.conversion import convert
    from icada.io import read

    g = scene.geometry
    conv = convert(
        read(g.file),
        element=scene.element,
        tol=g.tolerance,
        kinks=g.kinks,
        junctions=g.junctions,
        relax_c2=g.relax_c2,
        section=element.section,
    )
    return conv.mesh


def _base_mesh(scene: Scene, element):
    from solver.errors import SolverError
    from solver.mesh import Mesh

    g = scene.geometry
    try:
        if g.type == "straight":
            return Mesh.straight(
                element,
                g.length,
                g.n_elements,
                origin=g.origin,
                direction=g.direction,
                joint=None if g.connection == "c1" else "pin",
            )
        if g.type == "polyline":
            return Mesh.polyline(element, np.asarray(g.points), g.n_per_segment, corner=g.corner)
    except SolverError as exc:
        raise _err(scene, "geometry", str(exc)) from None
    if g.type == "mesh":
        return _file_mesh(scene, element)
    return _cad_mesh(scene, element)


def _file_mesh(scene: Scene, element):
    """A mesh written by ``icada convert``; its element and section must be the scene's."""
    from solver.errors import SolverError
    from solver.mesh import Mesh

    try:
        mesh = Mesh.load(scene.geometry.file)
    except (SolverError, OSError) as exc:
        raise _err(scene, "geometry", f"cannot read the mesh file: {exc}") from None
    el = mesh.element
    if el.name != element.name:
        raise _err(scene, "element", f"type '{element.name}' but the mesh file "
                   f"'{scene.geometry.file.name}' holds {el.name} elements")
    a, b = el.section, element.section
    mine, theirs = (a.area, a.iy, a.iz), (b.area, b.iy, b.iz)
    if not np.allclose(mine, theirs, rtol=1e-9, atol=0.0):
        raise _err(scene, "section", f"A, Iy, Iz = {theirs} differ from the mesh file's {mine}")
    omit = scene.geometry.omit_joints
    for name in omit:
        if sum(j.name == name for j in mesh.joints) != 1:
            raise _err(scene, "geometry", f"omit_joints: '{name}' names no single joint of the "
                       f"mesh file '{scene.geometry.file.name}'")
    return replace(mesh, joints=tuple(j for j in mesh.joints if j.name not in omit))


def _end_nodes(mesh) -> tuple[int, int]:
    return int(mesh.connectivity[0, 0]), int(mesh.connectivity[-1, -1])


def resolve_location(scene: Scene, mesh, loc: Location, table: str) -> tuple[int, float]:
    """``(element, x)``: the element and its local axial coordinate (m) of a location."""
    n_el = mesh.n_elements
    if loc.at is not None:
        return (0, 0.0) if loc.at == "start" else (n_el - 1, float(mesh.sizes[-1]))
    if loc.node is not None:
        hit = np.argwhere(mesh.connectivity == loc.node)
        if hit.size == 0:
            raise _err(scene, table, f"node {loc.node} is not in the mesh (0..{mesh.n_nodes - 1})")
        el, col = (int(v) for v in hit[0])
        return el, 0.0 if col == 0 else float(mesh.sizes[el])
    if loc.fraction is not None:
        ends = np.cumsum(mesh.sizes)
        s = loc.fraction * ends[-1]
        el = min(int(np.searchsorted(ends, s, side="left")), n_el - 1)
        return el, float(s - (ends[el] - mesh.sizes[el]))
    if loc.point is not None:
        return _material_point(scene, mesh, loc.point, table)
    if not 0 <= loc.element < n_el:
        raise _err(scene, table, f"element {loc.element} is not in the mesh (0..{n_el - 1})")
    return int(loc.element), float(loc.xi) * float(mesh.sizes[loc.element])


def _point_tol(mesh) -> float:
    """Distance [m] within which a given point lies on the reference mesh."""
    from icada.tolerances import JUNCTION_TOL

    r = mesh.nodes[:, 0]
    return JUNCTION_TOL * max(float(np.linalg.norm(np.ptp(r, axis=0))), 1e-300)


def _material_point(scene: Scene, mesh, point, table: str) -> tuple[int, float]:
    """``(element, x)`` of the material point of the reference centre line at ``point``: the
    nearest of 64 samples per element, then Newton on ``(r(x) − p)·r_x(x) = 0`` in its element
    (clipped to it); refused when the centre line passes farther than the tolerance."""
    from solver import kinematics as kin

    el, e0, sizes = mesh.element, mesh.element_coordinates(), mesh.sizes
    p = np.asarray(point, dtype=float)
    x = np.zeros((mesh.n_elements, 64, 3))
    x[..., 0] = sizes[:, None] * np.linspace(0.0, 1.0, 64)
    dist = np.linalg.norm(kin.position(el, e0, sizes, x) - p, axis=-1)
    k, j = np.unravel_index(np.argmin(dist), dist.shape)
    ek, lk, xk = e0[k : k + 1], sizes[k : k + 1], x[k : k + 1, j : j + 1].copy()
    for _ in range(20):
        d = kin.position(el, ek, lk, xk)[0, 0] - p
        rx = kin.gradient(el, ek, lk, xk)[0, 0, :, 0]
        rxx = kin.second_gradient(el, ek, lk, xk)[0, 0, :, 0, 0]
        step = float(d @ rx) / float(rx @ rx + d @ rxx)
        xk[0, 0, 0] = np.clip(xk[0, 0, 0] - step, 0.0, lk[0])
        if abs(step) <= 1e-15 * lk[0]:
            break
    gap = float(np.linalg.norm(kin.position(el, ek, lk, xk)[0, 0] - p))
    if gap > _point_tol(mesh):
        raise _err(scene, table, f"point {list(point)} is {gap:.3g} m off the mesh")
    return int(k), float(xk[0, 0, 0])


def _joint_node(scene: Scene, mesh, spec: JointSpec) -> int:
    loc = spec.location
    if loc.at is not None:
        return _end_nodes(mesh)[0 if loc.at == "start" else 1]
    if loc.point is not None:
        return _nodes_at(scene, mesh, loc.point, f"joints.{spec.name}")[0]
    if not 0 <= loc.node < mesh.n_nodes:
        raise _err(
            scene,
            f"joints.{spec.name}",
            f"node {loc.node} is not in the mesh (0..{mesh.n_nodes - 1})",
        )
    return int(loc.node)


def _nodes_at(scene: Scene, mesh, point, table: str) -> list[int]:
    """The nodes whose reference position is ``point`` (several where elements meet)."""
    d = np.linalg.norm(mesh.nodes[:, 0] - np.asarray(point, dtype=float), axis=1)
    hit = [int(i) for i in np.flatnonzero(d <= _point_tol(mesh))]
    if not hit:
        raise _err(scene, table, f"no node at point {list(point)} (nearest {d.min():.3g} m off)")
    return hit


def _rigid_joints(scene: Scene, mesh):
    """``mesh`` with the converter's pin at every ``rigid`` joint's point made rigid (a
    structural junction, thesis Eq. 3.7), in place so that the joint order stays."""
    from dataclasses import replace

    rigid = [s for s in scene.joints if s.type == "rigid"]
    if not rigid:
        return mesh
    joints = list(mesh.joints)
    for spec in rigid:
        table = f"joints.{spec.name}"
        at = set(_nodes_at(scene, mesh, spec.location.point, table))
        hit = [i for i, j in enumerate(joints) if j.kind == "pin" and set(j.nodes) <= at]
        if not hit:
            raise _err(scene, table, f"no pin of the converter at point "
                       f"{list(spec.location.point)} to make rigid (give [geometry] "
                       "junctions = \"pin\" or kinks = \"pin\")")
        for i in hit:
            joints[i] = replace(joints[i], kind="rigid", name=spec.name)
    return replace(mesh, joints=tuple(joints))


def _loop_mesh(scene: Scene, mesh):
    """Section frames along ``[geometry] axis`` and the ``c0c1`` interface joints."""
    from icada.scenes.loops import axis_frames, interface_joints

    g = scene.geometry
    if g.type != "cad" or g.axis is None:
        return mesh
    if g.connection == "c0c1":
        return interface_joints(mesh, g.axis, str(scene.path))
    return axis_frames(mesh, g.axis, str(scene.path))


def _clamp(mesh, node: int, name: str, centreline_bending: bool = False) -> list:
    """Joints of a clamp: what a clamped face of the continuum fixes.

    The position and the cross-section gradients (r_y, r_z) are fixed, the axial gradient r_x is
    not: the face may stretch. A gradient-deficient cable has no section gradients, so the clamp
    fixes the *direction* of r_x: its components that vanish in the reference (an axis along a
    coordinate axis). For an oblique axis the whole r_x is fixed (the stretch at the clamp is then
    zero, an O(h) stiffening of the first element).

    ``centreline_bending`` (the elastic-line model): bending lives on r_xx of the centre line and
    the section gradients carry no bending energy, so a fixed section alone leaves the slope at
    the root held only by the shear of the first element, a hinge whose stiffness GA·l_e vanishes
    under refinement. The direction of r_x is then fixed too, as for a cable.
    """
    from solver.constraints import Joint

    kinds = mesh.element.node_kinds
    fixed = tuple(k for k in kinds if k != "r_x")
    joints = [Joint("prescribed", (node,), kinds=fixed, name=name)]
    if "r_x" in kinds and (len(fixed) == 1 or centreline_bending):
        rx = mesh.nodes[node, kinds.index("r_x")]
        zero = np.flatnonzero(np.abs(rx) <= 1e-12 * np.linalg.norm(rx))
        comps = tuple(int(c) for c in zero) if zero.size == rx.size - 1 else tuple(range(rx.size))
        joints.append(Joint("prescribed", (node,), kinds=("r_x",), components=comps, name=name))
    return joints


def _scene_joints(scene: Scene, mesh):
    """Solver joints and prescribed motions for ``[joints.*]``."""
    from solver.constraints import Joint
    from solver.model import PrescribedMotion

    kinds = mesh.element.node_kinds
    nk, d = len(kinds), mesh.element.dim
    joints, motions = [], []
    for spec in scene.joints:
        if spec.type == "rigid":
            continue  # made in the converter's joint list (_rigid_joints)
        node = _joint_node(scene, mesh, spec)
        if spec.type == "clamp":
            joints += _clamp(mesh, node, spec.name, scene.force.get("model") == "elastic-line")
            continue
        if spec.type == "pin":
            joints.append(Joint("prescribed", (node,), kinds=("r",), name=spec.name))
            continue
        if spec.kind not in kinds:
            raise _err(
                scene,
                f"joints.{spec.name}",
                f"kind '{spec.kind}' is not a nodal vector of "
                f"{mesh.element.name} ({', '.join(kinds)})",
            )
        comps = tuple(c for c, _ in spec.components)
        joints.append(
            Joint("prescribed", (node,), kinds=(spec.kind,), components=comps, name=spec.name)
        )
        k = kinds.index(spec.kind)
        idx = [(node * nk + k) * d + c for c in comps]
        ref = mesh.e0[idx]
        fns = [f for _, f in spec.components]
        if all(f.type == "constant" and f.value == 0.0 for f in fns):
            continue
        motions.append(
            PrescribedMotion(
                tuple(idx),
                position=lambda t, ref=ref, fns=fns: (
                    ref + np.array([f(t) for f in fns], dtype=float)
                ),
                velocity=lambda t, fns=fns: np.array([f(t, 1) for f in fns], dtype=float),
                acceleration=lambda t, fns=fns: np.array([f(t, 2) for f in fns], dtype=float),
                name=spec.name,
            )
        )
    return joints, motions


# ----------------------------------------------------------------------------------------- loads
def _scale(scene: Scene, fn: TimeFunction | None):
    if fn is not None:
        return lambda t, fn=fn: float(fn(t))
    if scene.static:
        return lambda t: float(t)  # the load factor
    return None


def _loads(scene: Scene, mesh):
    from solver.model import DistributedLoad, PointLoad

    loads, moments = [], []
    for spec in scene.loads:
        if spec.part != scene.part:
            continue  # another part's
        table = f"loads.{spec.name}"
        scale = _scale(scene, spec.function)
        if spec.type == "distributed":
            els = spec.elements or ()
            bad = [e for e in els if not 0 <= e < mesh.n_elements]
            if bad:
                raise _err(
                    scene, table, f"element {bad[0]} is not in the mesh (0..{mesh.n_elements - 1})"
                )
            loads.append(DistributedLoad(spec.value, els, scale))
            continue
        el, x = resolve_location(scene, mesh, spec.location, table)
        if spec.type == "force":
            loads.append(PointLoad(el, (x, 0.0, 0.0), spec.value, scale))
        else:
            moments.append(PointMoment(el, x, spec.value, scale))
    return loads, moments


def _material(scene: Scene):
    from solver.forces import Material

    m = scene.material
    return Material(m["E"], m["nu"], m["rho"], m.get("mu"), m.get("k"))


def _force_options(scene: Scene) -> tuple[str, dict, object]:
    f = scene.force
    name = f["model"]  # the solver registry's key (solver.forces.FORCE_MODELS)
    opts = {"rule": f["rule"]} if "rule" in f else {}
    if "n_gauss" in f:
        opts["n_gauss"] = f["n_gauss"]
    if "damping_model" in f:
        opts["damping_model"] = f["damping_model"]
    # Poisson locking: with ν ≠ 0 the linear section field stiffens a continuum beam in bending
    # by 1/(1 − ν²) (beam2d) or (1 − ν)/((1 + ν)(1 − 2ν)) (beam3d): measured tip/EB 0.909 and
    # 0.742 at ν = 0.3, 0.9993 with the remedy, so the remedy is the default where ν ≠ 0
    remedy = f.get("poisson_remedy", "centreline" if scene.material["nu"] else "none")
    if name == "continuum" and remedy == "centreline":
        opts["poisson_fix"] = True
    damping = None
    if "damping" in f:
        damping = tuple(f["damping"]) if len(f["damping"]) > 1 else f["damping"][0]
    return name, opts, damping


def _model(scene: Scene, mesh, motions) -> SceneModel:
    from solver.errors import SolverError

    name, opts, damping = _force_options(scene)
    loads, moments = _loads(scene, mesh)
    gravity_scale = (lambda t: float(t)) if (scene.static and scene.gravity is not None) else None
    try:
        return SceneModel(
            mesh,
            name,
            _material(scene),
            gravity=scene.gravity,
            loads=loads,
            damping=damping,
            prescribed=motions,
            options=opts,
            moments=moments,
            gravity_scale=gravity_scale,
        )
    except SolverError as exc:
        msg = str(exc)
        if "straight" in msg or "curved" in msg:
            raise _err(
                scene,
                "force",
                f"model '{scene.force['model']}' needs a straight reference "
                f"but geometry {scene.geometry.type} is curved ({msg})",
            ) from None
        raise _err(scene, "force", msg) from None


def _initial(scene: Scene, mesh, model: SceneModel) -> tuple[np.ndarray, np.ndarray]:
    """Reference configuration at rest (stretched by ``1 + prestretch``: the geometry itself),
    plus the scene's rigid initial velocity field."""
    q0 = mesh.q0 if not scene.prestretch else mesh.constraints.reduce(
        (1.0 + scene.prestretch) * mesh.e0)
    el = mesh.element
    nodes = mesh.nodes
    ed = np.zeros_like(nodes)
    if scene.velocity is not None:
        ed[:, el.node_kinds.index("r")] += np.asarray(scene.velocity)
    w = scene.angular_velocity
    if isinstance(w, tuple):  # ω × (r and gradients), rigid rotation about the origin
        ed += np.cross(np.asarray(w), nodes)
    elif w:
        ed += w * np.stack([-nodes[..., 1], nodes[..., 0]], axis=-1)  # ω e_z × (r, gradients)
    v0 = mesh.constraints.reduce(ed.reshape(-1))
    return q0, v0


def _integrator_options(scene: Scene) -> dict:
    spec = scene.integrator
    opts = {_OPTION_NAMES[k]: v for k, v in spec.options if k in _OPTION_NAMES}
    if spec.method == "static":
        steps = spec.option("load_steps", 10)
        opts["h"] = scene.output.t_end / steps
    if spec.method in ("adams", "abm", "RK45", "DOP853", "Radau", "BDF", "LSODA") and "h" in opts:
        opts["max_step"] = opts.pop("h")
    if spec.auto:
        opts.setdefault("alpha", DEFAULT_ALPHA)  # "h" is chosen by run()
    return opts


def _auto_spec(scene: Scene) -> AutoSpec | None:
    spec = scene.integrator
    if not spec.auto:
        return None
    return AutoSpec(
        tolerance=float(spec.option("tolerance")),
        max_step=spec.option("max_step"),
        alpha=float(spec.option("alpha", DEFAULT_ALPHA)),
    )


def build(scene: Scene) -> Build:
    """Build the mesh, model, initial state and probes of ``scene``.

    Raises
    ------
    SceneError
        For mesh-dependent problems (an index outside the mesh, a curved reference for
        ``simplified-eb``), naming the file and table.
    """
    if scene.plate is not None:
        from icada.scenes.plates import build_plate

        first = build_plate(scene, lambda fn: _scale(scene, fn))
    elif scene.bodies_only:  # rigid bodies only: a system without a flexible part
        first = (None, None, None, None, {})
    else:
        first = _build_part(scene)
    mesh, model, q0, v0, probes = first
    parts = [(p.name, *_build_part(scene.part_view(p))) for p in scene.parts]
    if scene.system is not None or parts:
        model, q0, v0, probes = _with_system(scene, first, parts)
    method = scene.integrator.method
    if method == "static":
        from icada.scenes.static import SceneStatic

        method = SceneStatic
    elif method == "auto":
        method = "hht"
    return Build(
        scene,
        mesh,
        model,
        q0,
        v0,
        method,
        _integrator_options(scene),
        np.asarray(scene.output.times),
        probes,
        _auto_spec(scene),
        parts=tuple((name, m, mdl) for name, m, mdl, *_ in parts),
    )


def _build_part(scene: Scene):
    """``(mesh, model, q0, v0, probes)`` of one flexible part (``scene`` or a
    :meth:`~icada.scenes.scene.Scene.part_view`): its mesh with its joints, its model with its
    loads, its initial state and its mesh probes (of its own coordinates)."""
    from icada.scenes.loops import prestretched
    from icada.scenes.probes import make_probes
    from solver.errors import SolverError

    element = _element(scene)
    mesh = _rigid_joints(scene, _loop_mesh(scene, _base_mesh(scene, element)))
    if scene.prestretch:
        mesh = prestretched(mesh, scene.prestretch)[0]
    joints, motions = _scene_joints(scene, mesh)
    try:
        mesh = mesh.with_joints(joints)
    except SolverError as exc:
        raise _err(scene, "joints", str(exc)) from None
    model = _model(scene, mesh, motions)
    q0, v0 = _initial(scene, mesh, model)
    return mesh, model, q0, v0, make_probes(scene, mesh, model)


def _profile(scene: Scene, fn: TimeFunction, table: str, velocity: bool):
    """A scene time function as a driver profile (a velocity must integrate exactly: a constant
    or a two-point ramp)."""
    from solver.bodies import Ramp, VectorRamp

    if fn.type == "constant":
        return float(fn.value)
    if fn.type == "smooth" and not velocity:  # exact rate and acceleration (no differences)
        shift = fn.values[1] - fn.values[0]
        return (VectorRamp((shift, 0.0, 0.0), fn.times[0], fn.times[1], "smooth"), 0)
    if velocity:
        if fn.type == "ramp" and len(fn.times) == 2:
            return Ramp(fn.times[0], fn.times[1], fn.values[1], start=fn.values[0])
        raise _err(scene, table, "a velocity driver takes a constant or a two-point ramp "
                   f"(its angle is the exact integral), not a {fn.type} function")
    return fn


def _with_system(scene: Scene, first: tuple, parts: list):
    """The scene's parts, bodies, drivers, forces and contacts as one system: the system, its
    initial state and the probes (mesh probes read their part of the coordinates).

    ``first`` is ``(mesh, model, q0, v0, probes)`` of the first part, ``parts`` the same
    prefixed by the name of each ``[parts.<name>]``; the other parts start at their reference,
    at rest."""
    from icada.scenes.probes import system_probes
    from icada.scenes.system import SystemSpec, build_system

    mesh, model, q0, v0, probes = first
    meshes = {None: (scene, mesh), **{p[0]: (scene.part_view(s), p[1])
                                      for p, s in zip(parts, scene.parts, strict=True)}}
    part_probes = [probes, *(p[5] for p in parts)] if mesh is not None else []

    def resolve(loc, table):
        part_scene, part_mesh = meshes[loc.part]
        return resolve_location(part_scene, part_mesh, loc, table)

    system = build_system(
        scene,
        scene.system or SystemSpec(),
        model,
        resolve,
        lambda fn, table, velocity: _profile(scene, fn, table, velocity),
        {p[0]: p[2] for p in parts},
    )
    q0, v0 = system.initial_state(q_mesh=q0, v_mesh=v0)
    wrapped = {}
    for ms, probes_k in zip(system.mesh_slices, part_probes, strict=True):
        wrapped.update({n: (lambda t, q, v, f=f, ms=ms: f(t, q[ms], v[ms]))
                        for n, f in probes_k.items()})
    wrapped.update(system_probes(scene, system))
    return system, q0, v0, wrapped


class _AutoSettingsWriter:
    """A results writer that adds the automatic choice to the settings it is opened with."""

    def __init__(self, writer, choice: AutoChoice) -> None:
        self._writer, self._choice = writer, choice

    def open(self, n, probe_shapes=None, settings=None):
        return self._writer.open(
            n, probe_shapes, {**(settings or {}), "auto": self._choice.to_settings()}
        )

    def __getattr__(self, name):  # everything else is the wrapped writer's
        return getattr(self._writer, name)


def choose(b: Build, t_end: float | None = None) -> AutoChoice:
    """Make (or reuse) the automatic step choice of an auto scene for a run to ``t_end``.

    Sets ``b.options["h"]`` and ``b.choice``.

    Raises
    ------
    SceneError
        The scene's integrator is not ``"auto"``.
    """
    if b.auto is None:
        raise _err(b.scene, "integrator", f"method '{b.scene.integrator.method}' is not 'auto'")
    t1 = b.scene.output.t_end if t_end is None else float(t_end)
    if b.choice is None or abs(b.choice.t_end - t1) > 1e-12 * t1:
        b.choice = choose_step(b, t1, b.auto)
        b.options = {**b.options, "h": b.choice.h}
    return b.choice


def run(
    b: Build,
    writer=None,
    progress=None,
    t_end: float | None = None,
    report: Callable[[str], None] | None = report_stderr,
):
    """Integrate a built scene; returns :class:`solver.simulate.Result`.

    Parameters
    ----------
    b : Build
    writer : solver.results.ResultWriter, optional
    progress : callable ``(t, steps_per_second, eta_seconds)``, optional
    t_end : float, optional
        Stop earlier than the scene's ``t_end`` (output times beyond it are dropped).
    report : callable ``(line)``, optional
        Receives the one-line report of an automatic step choice (default: stderr; None: quiet).
    """
    from solver.simulate import simulate

    t1 = b.scene.output.t_end if t_end is None else float(t_end)
    if b.auto is not None:
        fresh = b.choice is None or abs(b.choice.t_end - t1) > 1e-12 * t1
        choice = choose(b, t1)
        if report is not None and fresh:
            report(choice.line())
        if writer is not None:
            writer = _AutoSettingsWriter(writer, choice)
    times = b.times[b.times <= t1 * (1 + 1e-12)]
    if times[-1] < t1 * (1 - 1e-12):
        times = np.append(times, t1)
    return simulate(
        b.model,
        (0.0, t1),
        b.q0,
        b.v0,
        method=b.method,
        output_times=times,
        probes=b.probes,
        writer=writer,
        progress=progress,
        **b.options,
    )
