"""Post-processing of a half-vehicle run (samples/vehicle/half_vehicle.toml): the links' axial
forces and the span tensions. Used by tests/test_vehicle_scene.py and
benchmarks/scenes/bench_vehicle.py.

Frame of the scene: x forward, y up, origin at the sprocket axis in the design configuration.
"""

from __future__ import annotations

import numpy as np

__all__ = ["link_tensions", "span_tensions", "sprocket_tensions"]

#: Spans of the design pin line in the chassis frame (x range, y range) [m]: the top span (tight
#: when the front sprocket drives forward: "before the sprocket"), the front span from the
#: sprocket down to road wheel 1 (slack: "after the sprocket") and the bottom span on the ground.
SPANS = {
    "top": ((-3.6, -0.3), (0.05, 0.5)),
    "front": ((-0.55, -0.1), (-0.5, -0.15)),
    "bottom": ((-3.2, -0.75), (-0.7, -0.45)),
}


def link_tensions(b, t: float, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Axial force ``EA ε`` at each link's middle ``(64,)`` [N] and the middles in the chassis
    frame ``(64, 2)`` [m] (relative to the chassis's initial pose, so design span boxes apply).

    ``b`` is the built scene (``icada.scenes.builder.build``), ``q`` its reduced coordinates.
    """
    from solver.kinematics import axial_strain

    system, mesh = b.model, b.mesh
    x, _ = system.expand(t, q, np.zeros_like(q))
    e = system.view.mesh_state(t, x, np.zeros_like(x))[0]
    el = mesh.element
    size = float(mesh.sizes[0])  # element-local points are in metres; the links are equal
    if np.ptp(mesh.sizes) > 1e-12 * size:
        raise ValueError("link_tensions: the links differ in length")
    pts = np.array([[0.5 * size, 0.0, 0.0]])
    e_el = e[mesh.dof_map]  # (n_el, n_coords)
    eps = axial_strain(el, e_el, mesh.element_coordinates(), mesh.sizes, pts)[:, 0]
    S = el.shape(pts, mesh.sizes)[:, 0]  # (n_el, n_shape)
    mid = np.einsum("es,esi->ei", S, e_el.reshape(len(mesh.sizes), el.n_shape, el.dim))
    ci = system.body_index["chassis"]
    c = x[ci]
    c0 = np.array([*b.scene.system.bodies["chassis"]["position"], 0.0])
    rot = np.array([[np.cos(c[2]), np.sin(c[2])], [-np.sin(c[2]), np.cos(c[2])]])  # R(θ)ᵀ
    local = (mid - c[:2]) @ rot.T + c0[:2]
    return el.section.area * b.scene.material["E"] * eps, local


def span_tensions(b, t: float, q: np.ndarray) -> dict:
    """Mean axial force [N] of the links whose middles lie in each span of :data:`SPANS`
    (chassis frame), and how many links that was: ``{span: (mean, count)}``."""
    force, mid = link_tensions(b, t, q)
    out = {}
    for name, ((x0, x1), (y0, y1)) in SPANS.items():
        inside = (mid[:, 0] > x0) & (mid[:, 0] < x1) & (mid[:, 1] > y0) & (mid[:, 1] < y1)
        out[name] = (float(force[inside].mean()) if inside.any() else float("nan"),
                     int(inside.sum()))
    return out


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
