"""Post-processing of a half-vehicle run (samples/vehicle/half_vehicle.toml).

Two entry points: the built scene with its coordinates (:func:`link_tensions`,
:func:`span_tensions`, :func:`sprocket_tensions`; used by the tests on a short run), and a
**results file** of ``icada simulate`` (:func:`open_results` and the functions taking its
:class:`VehicleRun`; they read only the file, as ``icada plot`` does): the chassis motion, the
first pin's force, the axial force and stress along the chain, a link point's trajectory in the
chassis frame, and planar pictures of the chain coloured by axial stress with the link
deformation magnified (thesis Figs. 49–50).

Frame of the scene: x forward, y up, origin at the sprocket axis in the design configuration.
The chassis frame is the chassis's design frame carried by its motion (so the design span boxes
of :data:`SPANS` apply at any time).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

__all__ = ["SPANS", "VehicleRun", "chain_picture", "chain_profile", "chassis_figure",
           "chassis_motion", "link_point_trajectory", "link_tensions", "loop_geometry",
           "magnified_links",
           "open_results", "pin_figure", "pin_force", "profile_figure", "span_tensions",
           "sprocket_balance", "sprocket_tensions", "to_chassis"]

#: Spans of the design pin line in the chassis frame (x range, y range) [m]: the top span (tight
#: when the front sprocket drives forward: "before the sprocket"), the front span from the
#: sprocket down to road wheel 1 (slack: "after the sprocket") and the bottom span on the ground.
SPANS = {
    "top": ((-3.6, -0.3), (0.05, 0.5)),
    "front": ((-0.55, -0.1), (-0.5, -0.15)),
    "bottom": ((-3.2, -0.75), (-0.7, -0.45)),
}
SPROCKET_RADIUS = 0.245326  # m, the pin-line (pitch) radius of the sprocket (make_track)


def _strain_and_middles(mesh, e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Axial strain at each link's middle ``(n_el,)`` and the middles ``(n_el, 2)`` [m] of the
    mesh configuration ``e (n_coordinates,)``."""
    from solver.kinematics import axial_strain

    el = mesh.element
    size = float(mesh.sizes[0])  # element-local points are in metres; the links are equal
    if np.ptp(mesh.sizes) > 1e-12 * size:
        raise ValueError("vehicle_results: the links differ in length")
    pts = np.array([[0.5 * size, 0.0, 0.0]])
    e_el = e[mesh.dof_map]  # (n_el, n_coords)
    eps = axial_strain(el, e_el, mesh.element_coordinates(), mesh.sizes, pts)[:, 0]
    S = el.shape(pts, mesh.sizes)[:, 0]  # (n_el, n_shape)
    mid = np.einsum("es,esi->ei", S, e_el.reshape(len(mesh.sizes), el.n_shape, el.dim))
    return eps, mid


def to_chassis(points: np.ndarray, pose: np.ndarray, design: np.ndarray) -> np.ndarray:
    """Points ``(..., 2)`` [m] in the chassis frame: the chassis at ``pose = (x, y, θ)`` maps
    back to its design position ``design = (x0, y0)`` (design angle 0)."""
    c, s = np.cos(pose[2]), np.sin(pose[2])
    rot_t = np.array([[c, s], [-s, c]])  # R(θ)ᵀ
    return (np.asarray(points) - pose[:2]) @ rot_t.T + np.asarray(design)[:2]


def link_tensions(b, t: float, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Axial force ``EA ε`` at each link's middle ``(64,)`` [N] and the middles in the chassis
    frame ``(64, 2)`` [m]. ``b`` is the built scene (``icada.scenes.builder.build``), ``q`` its
    reduced coordinates."""
    system, mesh = b.model, b.mesh
    x, _ = system.expand(t, q, np.zeros_like(q))
    e = system.view.mesh_state(t, x, np.zeros_like(x))[0]
    eps, mid = _strain_and_middles(mesh, e)
    pose = x[system.body_index["chassis"]]
    design = b.scene.system.bodies["chassis"]["position"]
    return mesh.element.section.area * b.scene.material["E"] * eps, to_chassis(mid, pose, design)


def loop_geometry(b, t: float, q: np.ndarray, wheels: dict[str, float],
                  chain: np.ndarray) -> dict:
    """Where the pin line lies against the path a loop-length model assumes.

    ``wheels``: body name → pin-line radius [m]; for each, the pins on its wrap — within 1 cm of
    that circle with both neighbours too (the run's end pins sit on the spans, up to a few mm
    outside) — and how far inside it they lie: ``{name: (mean sink, largest, count)}`` [m].
    ``rocking`` [m]: the polyline through the pins ``chain`` (indices, in order) less its
    horizontal run, less the same in the design configuration (``q`` of t = 0 is not needed:
    the mesh's reference pins are the design's).
    """
    system, mesh = b.model, b.mesh
    x, _ = system.expand(t, q, np.zeros_like(q))
    e = system.view.mesh_state(t, x, np.zeros_like(x))[0]
    row, _ = _point_rows(mesh, 0, 0.0)  # equal links: one row for every link's first pin
    nodes = e[mesh.dof_map].reshape(len(mesh.sizes), mesh.element.n_shape, mesh.element.dim)
    pins = np.einsum("s,esi->ei", row, nodes)[:, :2]
    ref = np.einsum("s,esi->ei", row, mesh.element_coordinates().reshape(
        len(mesh.sizes), mesh.element.n_shape, mesh.element.dim))[:, :2]
    out = {}
    for name, radius in wheels.items():
        r = np.hypot(*(pins - x[system.body_index[name]][:2]).T)
        near = np.abs(r - radius) < 0.01
        on = near & np.roll(near, 1) & np.roll(near, -1)  # the loop's pins are in order
        out[name] = (float(np.mean(radius - r[on])), float(np.max(radius - r[on])), int(on.sum()))

    def excess(p: np.ndarray) -> float:
        d = np.diff(p[chain], axis=0)
        return float(np.linalg.norm(d, axis=1).sum() - np.abs(d[:, 0]).sum())

    out["rocking"] = excess(pins) - excess(ref)
    return out


def _in_spans(mid: np.ndarray) -> dict[str, np.ndarray]:
    return {name: (mid[:, 0] > x0) & (mid[:, 0] < x1) & (mid[:, 1] > y0) & (mid[:, 1] < y1)
            for name, ((x0, x1), (y0, y1)) in SPANS.items()}


def span_tensions(b, t: float, q: np.ndarray) -> dict:
    """Mean axial force [N] of the links whose middles lie in each span of :data:`SPANS`
    (chassis frame), and how many links that was: ``{span: (mean, count)}``."""
    force, mid = link_tensions(b, t, q)
    return {name: (float(force[m].mean()) if m.any() else float("nan"), int(m.sum()))
            for name, m in _in_spans(mid).items()}


def sprocket_tensions(b, t: float, q: np.ndarray, radius: float) -> tuple[float, float]:
    """Axial force [N] of the link arriving at the sprocket over its top (the first link off the
    arc above the axis: tight when driving forward) and of the link leaving it below (slack):
    of the links whose middles lie more than 1 cm outside the pitch circle ``radius`` [m] (off
    the arc; chords on the arc have their middles inside it), the closest above and below."""
    force, mid = link_tensions(b, t, q)
    d = np.hypot(mid[:, 0], mid[:, 1])
    off = d > radius + 0.01
    up, down = off & (mid[:, 1] > 0), off & (mid[:, 1] < 0)
    arriving = np.flatnonzero(up)[np.argmin(d[up])]
    leaving = np.flatnonzero(down)[np.argmin(d[down])]
    return float(force[arriving]), float(force[leaving])


# ------------------------------------------------------------------------------ results files
@dataclass(frozen=True)
class VehicleRun:
    """A results file of the half vehicle: the :class:`icada.viz.data.Run`, the link modulus
    ``E`` [Pa] and section area [m²], the chassis's design position (2,) [m]."""

    run: object
    E: float
    area: float
    design: np.ndarray

    def pose(self, k: int) -> np.ndarray:
        """Chassis ``(x, y, θ)`` at output ``k`` (the ``chassis`` body probe)."""
        return self.run.probes["chassis"][1][k, :3]

    @cached_property
    def elastic(self):
        """The links' :class:`solver.model.AncfModel` of the recorded scene (its force model and
        material), built once: its ``element_forces`` give the links' forces on their nodes."""
        from solver.forces import Material
        from solver.model import AncfModel

        scene = self.run.settings["scene"]
        return AncfModel(self.run.mesh, scene["force"]["model"],
                         Material(E=self.E, rho=float(scene["material"]["rho"])))


def open_results(path: str | Path) -> VehicleRun:
    """Read a half-vehicle results file (``icada simulate``): it must hold the ``chassis`` probe;
    the material and the chassis's design position come from the recorded scene (a run of the
    rigid links has no mesh: modulus and area NaN, only the chassis functions apply)."""
    from icada.viz.data import load_run

    run = load_run(path)
    scene = run.settings["scene"]
    run.probe("chassis")  # one-line error naming the probes when missing
    if run.mesh is None:  # rigid links (model (1)): the chassis and body probes only
        return VehicleRun(run, float("nan"), float("nan"),
                          np.asarray(scene["bodies"]["chassis"]["position"], dtype=float))
    return VehicleRun(run, float(scene["material"]["E"]), float(run.mesh.element.section.area),
                      np.asarray(scene["bodies"]["chassis"]["position"], dtype=float))


def chassis_motion(vr: VehicleRun) -> dict[str, np.ndarray]:
    """Chassis centre of mass over time: ``t`` [s], forward ``travel`` x − x(0) [m], forward
    speed ``vx`` [m/s], ``drop`` y(0) − y (settlement) [m], ``pitch`` θ − θ(0) [rad] (nose up
    +, about the out-of-plane axis: x forward, y up)."""
    t, c = vr.run.probes["chassis"]
    return {"t": t, "travel": c[:, 0] - c[0, 0], "vx": c[:, 3], "drop": c[0, 1] - c[:, 1],
            "pitch": c[:, 2] - c[0, 2]}


def pin_force(vr: VehicleRun, probe: str = "pin1") -> dict[str, np.ndarray]:
    """A ``pin_force`` probe split up: ``first`` and ``second`` ``(k, 2)`` [N], the force of the
    pin on the link before it (in the loop order) and on the link after it, each from that
    link's elastic force (icada.scenes.probes); ``estimate`` = (first − second)/2, the force on
    the link before, in which a load share common to both links' end nodes (a wheel's pressure
    on both sides of the pin) cancels. Longitudinal = x (forward), vertical = y."""
    t, f = vr.run.probe(probe)
    first, second = f[:, :2], f[:, 2:4]
    return {"t": t, "first": first, "second": second, "estimate": 0.5 * (first - second)}


def _regions(mid: np.ndarray) -> np.ndarray:
    """Region of each link middle (chassis frame): ``tight`` (top span, before the sprocket),
    ``sprocket`` (on the pitch circle: the transition), ``slack`` (front span, after it),
    ``ground`` (bottom span), ``other`` (road wheels 1/5, idler)."""
    out = np.full(len(mid), "other", dtype=object)
    spans = _in_spans(mid)
    for span, label in (("top", "tight"), ("front", "slack"), ("bottom", "ground")):
        out[spans[span]] = label
    out[np.abs(np.hypot(mid[:, 0], mid[:, 1]) - SPROCKET_RADIUS) < 0.03] = "sprocket"
    return out


def chain_profile(vr: VehicleRun, time: float | None = None) -> dict:
    """Axial force and stress along the chain at the output nearest ``time`` (None: the last).

    Links in the chain's running order starting at the first link of the tight (top) span after
    the idler, so the profile reads: tight span, sprocket (transition), slack span, road wheel
    1, ground, idler. Returns ``t`` [s], ``link`` (n_el,) element indices, ``s`` [m] (n_el,)
    arc position of the link middles from the start, ``force`` EA ε [N], ``stress`` E ε [Pa],
    ``strain`` [-], ``middle`` (n_el, 2) chassis frame [m], ``region`` labels (:func:`_regions`).
    """
    k = vr.run.index(time)
    mesh = vr.run.mesh
    eps, mid = _strain_and_middles(mesh, vr.run.e[k])
    mid = to_chassis(mid, vr.pose(k), vr.design)
    region = _regions(mid)
    n = mesh.n_elements
    tight = region == "tight"
    starts = np.flatnonzero(tight & ~np.roll(tight, 1))  # a tight link after a non-tight one
    order = np.roll(np.arange(n), -int(starts[0]) if starts.size else 0)
    return {"t": float(vr.run.times[k]), "link": order,
            "s": (np.arange(n) + 0.5) * float(mesh.sizes[0]), "strain": eps[order],
            "force": vr.E * vr.area * eps[order], "stress": vr.E * eps[order],
            "middle": mid[order], "region": region[order]}


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _engaged_segment(engaged: np.ndarray) -> np.ndarray:
    """Indices of the longest cyclic run of True in ``engaged (n,)``, in loop order."""
    n = engaged.size
    if not engaged.any() or engaged.all():
        raise ValueError("vehicle_results: no link lies on the sprocket's pitch circle, or all")
    off = int(np.flatnonzero(~engaged)[0])  # start the loop at a link off the sprocket
    edges = np.diff(np.concatenate([[0], np.roll(engaged, -off).astype(int), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    k = int(np.argmax(ends - starts))
    return (np.arange(starts[k], ends[k]) + off) % n


def sprocket_balance(vr: VehicleRun, time: float | None = None, tol: float = 0.04) -> dict:
    """Moment balance about the sprocket axis of the chain segment on the sprocket, at the
    output nearest ``time``: the engineering bookkeeping ``(T_tight − T_slack) R`` against the
    teeth's torque, with the two terms it leaves out.

    The segment: the links with a pin within ``tol`` [m] of the pitch circle (the longest run
    in loop order, which is the running order: the chain arrives over the top from the tight
    span). ``tol`` must reach every pin a tooth can touch (a pin on a tip lies tip radius + pin
    radius − R = 3.8 cm outside the pitch circle here), so that the pins beyond the two cut
    pins carry no tooth force and the teeth's whole torque acts on the segment. At each cut pin
    the neighbouring link pulls with its elastic force on that node (the element's generalized
    force on the node's r; the ``pin_force`` probe is its opposite: along the chord of a link
    loaded at its ends only, not along its end tangent when it is curved): ``F_in`` (tight
    side), ``F_out`` (slack side), with their actual lever arms about the axis. The links'
    weight on the sprocket's front half (their centres of mass by 4-point Gauss) has a moment
    too. In equilibrium (steady cruise:
    the segment's angular momentum about the axis constant) the teeth's torque on the sprocket
    equals ``M_cuts + M_weight``. Moments counter-clockwise positive [N m] (a forward drive is
    clockwise, so the teeth's torque on the sprocket is positive and the driver's negative).
    Returns ``t``, ``links`` (the segment), ``tight``/``slack`` [N] (the neighbours' axial
    force EA ε at the cut pins), ``F_in``/``F_out`` (2,) [N], ``arm_in``/``arm_out`` [m] (of
    ``F_in``, ``F_out``),
    ``dT_R`` = (tight − slack) R, ``M_cuts``, ``M_weight``, ``teeth`` (the ``sprocket_torque``
    probe), ``driver`` (the ``drive`` probe) and ``residual`` = teeth − (M_cuts + M_weight)."""
    from solver.kinematics import axial_strain, position

    k = vr.run.index(time)
    mesh, e = vr.run.mesh, vr.run.e[k]
    el, l = mesh.element, mesh.sizes
    e_el = e[mesh.dof_map]
    scene = vr.run.settings["scene"]
    # the pitch radius is the body's (the drawn wheel is the tips' circle)
    c = np.asarray(vr.run.bodies["sprocket"]["centre"][k][:2])
    R = float(scene["bodies"]["sprocket"]["radius"])
    ends = np.zeros((l.size, 2, 3))
    ends[..., 0] = l[:, None] * np.array([0.0, 1.0])
    r = position(el, e_el, l, ends)[..., :2]  # (n_el, 2, 2) start and end pins
    on = np.abs(np.linalg.norm(r - c, axis=-1) - R) < tol
    seg = _engaged_segment(on[:, 0] | on[:, 1])
    n = l.size
    before, after = (seg[0] - 1) % n, (seg[-1] + 1) % n
    force = vr.E * vr.area * axial_strain(el, e_el, mesh.element_coordinates(), l, ends)
    tight, slack = float(force[before, 1]), float(force[after, 0])
    Q = vr.elastic.element_forces(e_el)[[before, after]]  # the model works on all elements
    d, nk = el.dim, len(el.node_kinds)
    # element_forces is each element's force on its coordinates (−∂U/∂e): on the cut nodes
    f_in, f_out = Q[0, nk * d: nk * d + d][:2], Q[1, :d][:2]  # end of before, start of after
    p_in, p_out = r[seg[0], 0] - c, r[seg[-1], 1] - c
    m_cuts = _cross(p_in, f_in) + _cross(p_out, f_out)
    xi, w = np.polynomial.legendre.leggauss(4)
    gp = np.zeros((seg.size, 4, 3))
    gp[..., 0] = l[seg, None] * (xi + 1) / 2
    com = np.einsum("p,epi->ei", w / 2, position(el, e_el[seg], l[seg], gp)[..., :2])
    g = np.asarray(scene["gravity"]["g"], dtype=float)[:2]
    mass = float(scene["material"]["rho"]) * vr.area * l[seg]
    m_weight = float(_cross(com - c, mass[:, None] * g[None]).sum())
    teeth = float(vr.run.probe("sprocket_torque")[1][k, 0])
    driver = float(vr.run.probe("drive")[1][k, 0])
    return {"t": float(vr.run.times[k]), "links": seg, "tight": tight, "slack": slack,
            "F_in": f_in, "F_out": f_out,
            "arm_in": float(abs(_cross(p_in, f_in)) / np.linalg.norm(f_in)),
            "arm_out": float(abs(_cross(p_out, f_out)) / np.linalg.norm(f_out)),
            "dT_R": (tight - slack) * R, "M_cuts": float(m_cuts), "M_weight": m_weight,
            "teeth": teeth, "driver": driver, "residual": teeth - float(m_cuts) - m_weight}


def _point_rows(mesh, element: int, xi: float) -> tuple[np.ndarray, np.ndarray]:
    pt = np.array([[xi * float(mesh.sizes[element]), 0.0, 0.0]])
    row = mesh.element.shape(pt, mesh.sizes[element : element + 1])[0, 0]
    return row, mesh.dof_map[element].reshape(mesh.element.n_shape, mesh.element.dim)


def link_point_trajectory(vr: VehicleRun, element: int = 0, xi: float = 0.5) -> np.ndarray:
    """The point at ``xi`` (0..1) of link ``element`` at every output, in the chassis frame,
    ``(k, 2)`` [m]."""
    row, idx = _point_rows(vr.run.mesh, element, xi)
    pts = np.einsum("s,ksi->ki", row, vr.run.e[:, idx])
    return np.array([to_chassis(p, vr.pose(k), vr.design) for k, p in enumerate(pts)])


def magnified_links(mesh, e: np.ndarray, factor: float, n: int = 9) -> np.ndarray:
    """Each link's centre line with its deformation magnified: ``(n_el, n, 2)`` [m].

    The rigid part of a link's motion is that of its chord (the rotation of the pin-to-pin
    vector, the translation of its midpoint); the deformation is the current centre line minus
    the rigidly moved reference one, drawn ``factor`` times (thesis Figs. 49–50: 1e5)."""
    from solver.kinematics import position

    x = np.zeros((mesh.n_elements, n, 3))
    x[..., 0] = mesh.sizes[:, None] * np.linspace(0.0, 1.0, n)
    now = position(mesh.element, e[mesh.dof_map], mesh.sizes, x)[..., :2]
    ref = position(mesh.element, mesh.element_coordinates(), mesh.sizes, x)[..., :2]
    c, c0 = now[:, -1] - now[:, 0], ref[:, -1] - ref[:, 0]
    ang = np.arctan2(c[:, 1], c[:, 0]) - np.arctan2(c0[:, 1], c0[:, 0])
    rot = np.stack([np.stack([np.cos(ang), -np.sin(ang)], -1),
                    np.stack([np.sin(ang), np.cos(ang)], -1)], -2)  # (n_el, 2, 2)
    m, m0 = 0.5 * (now[:, -1] + now[:, 0]), 0.5 * (ref[:, -1] + ref[:, 0])
    rigid = m[:, None] + np.einsum("eij,epj->epi", rot, ref - m0[:, None])
    return rigid + factor * (now - rigid)


def _figure(size: tuple[float, float] = (10.0, 4.0)):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.add_subplot()


def profile_figure(profile: dict, out: str | Path) -> Path:
    """Axial stress [MPa] along the chain (:func:`chain_profile`), the regions marked."""
    from icada.viz.plots import save_figure

    fig, ax = _figure((8.0, 4.0))
    s, stress, region = profile["s"], 1e-6 * profile["stress"], profile["region"]
    ax.plot(s, stress, "k.-", lw=1)
    for name, colour in (("tight", "C3"), ("sprocket", "C1"), ("slack", "C0"), ("ground", "C2")):
        m = region == name
        ax.plot(s[m], stress[m], "o", color=colour, label=name)
    ax.legend()
    ax.set_xlabel("arc position of the link middle from the tight span's start [m]")
    ax.set_ylabel("axial stress E ε [MPa]")
    ax.set_title(f"axial stress along the chain at t = {profile['t']:.2f} s")
    return save_figure(fig, out)


def pin_figure(vr: VehicleRun, out: str | Path, probe: str = "pin1") -> Path:
    """Longitudinal and vertical force [kN] of a pin on the link before it over time
    (:func:`pin_force`: the estimate, and the one-sided value of that link, thin)."""
    from icada.viz.plots import save_figure

    p = pin_force(vr, probe)
    fig, ax = _figure((8.0, 4.0))
    for i, (name, colour) in enumerate((("longitudinal x", "C0"), ("vertical y", "C3"))):
        ax.plot(p["t"], 1e-3 * p["estimate"][:, i], color=colour, label=name)
        ax.plot(p["t"], 1e-3 * p["first"][:, i], color=colour, lw=0.5, alpha=0.6)
    ax.legend()
    ax.set_xlabel("time t [s]")
    ax.set_ylabel(f"force of {probe} on the link before it [kN]")
    return save_figure(fig, out)


def chassis_figure(vr: VehicleRun, out: str | Path, element: int = 0, xi: float = 0.5) -> Path:
    """Chassis forward position, speed, settlement and pitch over time (:func:`chassis_motion`)
    and the path of link ``element``'s point ``xi`` in the chassis frame
    (:func:`link_point_trajectory`), on one figure of five panels."""
    from icada.viz.plots import save_figure

    m = chassis_motion(vr)
    fig, _ = _figure((11.0, 6.0))
    fig.clear()
    axes = fig.subplot_mosaic([["x", "path"], ["v", "path"], ["drop", "path"], ["pitch", "path"]])
    for key, value, label in (("x", m["travel"], "travel x [m]"), ("v", m["vx"], "vx [m/s]"),
                              ("drop", 1e3 * m["drop"], "settlement [mm]"),
                              ("pitch", 1e3 * m["pitch"], "pitch [mrad]")):
        axes[key].plot(m["t"], value)
        axes[key].set_ylabel(label)
    axes["pitch"].set_xlabel("time t [s]")
    path = link_point_trajectory(vr, element, xi)
    axes["path"].plot(path[:, 0], path[:, 1])
    axes["path"].plot(*path[0], "go", label="start")
    axes["path"].plot(*path[-1], "rs", label=f"t = {m['t'][-1]:.2f} s")
    axes["path"].set_aspect("equal")
    axes["path"].legend()
    axes["path"].set_title(f"link {element} at xi = {xi:g} in the chassis frame [m]")
    return save_figure(fig, out)


def chain_picture(vr: VehicleRun, out: str | Path, time: float | None = None,
                  magnify: float = 1.0, window: tuple[float, ...] | None = None) -> Path:
    """Planar picture (PNG/PDF/SVG) of the chain at the output nearest ``time``, each link's
    centre line coloured by its axial stress E ε at the middle [MPa] (:func:`chain_profile`),
    the wheels as circles; ``magnify`` draws the link deformation magnified
    (:func:`magnified_links`); ``window = (xmin, xmax, ymin, ymax)`` [m] zooms on a region of
    the design frame carried along by the chassis's translation (e.g. the sprocket at 0, 0)."""
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Circle

    k = vr.run.index(time)
    mesh = vr.run.mesh
    eps, _ = _strain_and_middles(mesh, vr.run.e[k])
    lines = magnified_links(mesh, vr.run.e[k], magnify)
    fig, ax = _figure()
    for body in vr.run.bodies.values():
        ax.add_patch(Circle(body["centre"][k][:2], body["radius"], color="0.85", zorder=0))
    stress = 1e-6 * vr.E * eps
    lim = float(np.max(np.abs(stress))) or 1.0
    # all in tension (the usual case): a sequential map over the range shows the differences
    cmap, clim = (("viridis", (float(stress.min()), lim)) if stress.min() > 0
                  else ("coolwarm", (-lim, lim)))
    coll = LineCollection(lines, array=stress, cmap=cmap, clim=clim, linewidths=2.5)
    ax.add_collection(coll)
    fig.colorbar(coll, ax=ax, label="axial stress E ε at the link middle [MPa]", shrink=0.8)
    ax.set_aspect("equal")
    ax.autoscale_view()
    if window is not None:
        shift = vr.pose(k)[:2] - vr.design
        ax.set_xlim(np.add(window[:2], shift[0]))
        ax.set_ylim(np.add(window[2:], shift[1]))
    what = f", link deformation × {magnify:g}" if magnify != 1.0 else ""
    ax.set_title(f"half vehicle at t = {vr.run.times[k]:.2f} s{what}")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    from icada.viz.plots import save_figure

    return save_figure(fig, out)
