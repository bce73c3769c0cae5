"""PyVista pictures of ANCF meshes: strain-coloured beams, snapshots over time, meshes by element.

Rendering is off-screen, always: no display and no environment variable are needed (the EGL window
is selected before VTK loads, see /work/shared/reference/platform-notes.md). Every element is drawn
with its own points (see :mod:`icada.viz._surface`), so a strain jump at a joint shows as a colour
jump. Pictures are returned as RGB arrays ``(height, width, 3)`` and written as PNG when asked.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from icada.errors import IcadaError
from icada.viz._fields import check_field
from icada.viz._surface import drawn_section, element_surface, quad_faces

__all__ = ["Body", "Pulley", "pyvista", "is_planar", "render_configurations", "render_mesh",
           "DISCONTINUOUS_JOINTS"]

#: Joint kinds at which the mesh is (or may be) less than C¹: drawn as markers on mesh pictures.
DISCONTINUOUS_JOINTS = ("pin", "spherical", "spatial_pin", "eb_pin", "rigid", "belt")
_DIVERGING = {"exx", "eyy", "ezz", "exy", "exz", "eyz", "kappa", "kxx", "kyy", "kxy", "ux", "uy",
              "uz"}
_BACKGROUND = "white"


def pyvista():
    """Import PyVista set up for off-screen rendering (EGL window, ``OFF_SCREEN``)."""
    # Must be set before vtk loads: it selects EGL instead of trying (and warning about) X.
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    import pyvista as pv

    pv.OFF_SCREEN = True
    return pv


@dataclass(frozen=True)
class Pulley:
    """A pulley or sprocket drawn as a disc (2-D) or cylinder (3-D).

    ``centre (3,)`` m, ``radius`` m, ``axis (3,)`` unit normal, ``width`` m (3-D only).
    """

    centre: tuple[float, float, float]
    radius: float
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    width: float = 0.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.radius) and self.radius > 0):
            raise IcadaError(f"Pulley: radius must be positive, got {self.radius}")
        if np.linalg.norm(self.axis) == 0 or len(self.centre) != 3:
            raise IcadaError("Pulley: centre must have 3 components and axis must be non-zero")


@dataclass(frozen=True)
class Body:
    """A rigid body drawn as a box ``size (3,)`` m centred at ``centre (3,)``, turned by ``angle``
    rad about z."""

    centre: tuple[float, float, float]
    size: tuple[float, float, float]
    angle: float = 0.0

    def __post_init__(self) -> None:
        if len(self.centre) != 3 or len(self.size) != 3 or min(self.size) < 0:
            raise IcadaError("Body: centre and size must have 3 components, size >= 0")


def is_planar(mesh, surfs: Sequence) -> bool:
    """True when every drawn surface lies in the plane z = 0 (seen from above, unlit); a plate
    that is flat at the reference but bends later is drawn in 3-D."""
    return mesh.element.dim == 2 or all(bool(np.allclose(s.points[..., 2], 0.0)) for s in surfs)


def _polydata(pv, surf, values: np.ndarray | None, name: str):
    n_el, n_u, n_v, _ = surf.points.shape
    poly = pv.PolyData(surf.points.reshape(-1, 3), quad_faces(n_el, n_u, n_v))
    if values is not None:
        poly.point_data[name] = values.reshape(-1)
    return poly


def _clim(name: str, values: list[np.ndarray], clim) -> tuple[float, float]:
    if clim is not None:
        return float(clim[0]), float(clim[1])
    lo = min(float(np.min(v)) for v in values)
    hi = max(float(np.max(v)) for v in values)
    if name in _DIVERGING:  # white at zero: tension and compression read at a glance
        m = max(abs(lo), abs(hi)) or 1.0
        return -m, m
    return (lo, hi) if hi > lo else (lo - 0.5, hi + 0.5)


def _extras(pv, plotter, extras: Sequence, planar: bool) -> list:
    """Draw pulleys and bodies; returns their actors (animations move them)."""
    actors = []
    for item in extras:
        if isinstance(item, Pulley):
            if planar:  # just behind the plane of the belt, so the belt stays on top
                c = np.asarray(item.centre, dtype=float) - [0.0, 0.0, 0.01 * item.radius]
                shape = pv.Disc(center=c, inner=0.0, outer=item.radius, normal=item.axis,
                                c_res=72)
            else:
                shape = pv.Cylinder(center=item.centre, direction=item.axis, radius=item.radius,
                                    height=max(item.width, 1e-3 * item.radius), resolution=72)
            actors.append(plotter.add_mesh(shape, color="lightgrey", opacity=0.7))
        elif isinstance(item, Body):
            box = pv.Cube(center=(0, 0, 0), x_length=item.size[0], y_length=item.size[1],
                          z_length=max(item.size[2], 1e-9))
            box = box.rotate_z(np.degrees(item.angle), inplace=False).translate(item.centre)
            actors.append(plotter.add_mesh(box, color="tan", opacity=0.8))
        else:
            raise IcadaError(f"cannot draw {type(item).__name__}: expected Pulley or Body")
    return actors


def _section_note(plotter, mesh) -> None:
    if mesh.element.size_width == 2:  # plates are drawn as their mid-surface: no section
        return
    h, w, scale = drawn_section(mesh)
    if scale != 1.0:
        plotter.add_text(f"section drawn at {scale:.2g} x its size", position="lower_right",
                         font_size=8, color="grey")


def set_camera(plotter, planar: bool, bounds=None) -> None:
    """Planar scenes: seen along z in parallel projection; 3-D: isometric; framed on ``bounds``."""
    if planar:
        plotter.view_xy()
        plotter.enable_parallel_projection()
    else:
        plotter.view_isometric()
    plotter.reset_camera(bounds=bounds)


def _finish(plotter, planar: bool, out, title: str | None, bounds=None) -> np.ndarray:
    if title:
        plotter.add_text(title, position="upper_left", font_size=10, color="black")
    set_camera(plotter, planar, bounds)
    img = plotter.screenshot(None, return_img=True)
    plotter.close()
    if out is not None:
        _write_png(img, Path(out))
    return img


def _write_png(img: np.ndarray, out: Path) -> None:
    from PIL import Image

    if not out.parent.is_dir():
        raise IcadaError(f"{out}: directory {out.parent} does not exist")
    tmp = out.with_name(f"{out.name}.tmp-{os.getpid()}")
    try:
        Image.fromarray(img).save(tmp, format="PNG", optimize=True)
        os.replace(tmp, out)
    finally:
        if tmp.exists():
            tmp.unlink()


def _scalar_bar(info) -> dict:
    return {"title": info.plain_title, "color": "black", "vertical": False, "n_labels": 5,
            "fmt": "%.3g", "position_x": 0.25, "position_y": 0.04, "width": 0.5, "height": 0.08}


def render_configurations(
    mesh,
    configurations: Sequence[np.ndarray],
    field: str = "exx",
    out: str | os.PathLike | None = None,
    magnify: float = 1.0,
    n_samples: int = 9,
    clim: tuple[float, float] | None = None,
    title: str | None = None,
    extras: Sequence = (),
    window_size: tuple[int, int] = (800, 500),
    cmap: str | None = None,
    bounds: tuple[float, ...] | None = None,
    parts: Sequence = (),
) -> np.ndarray:
    """Draw one or several configurations of ``mesh`` on one picture, coloured by ``field``.

    Parameters
    ----------
    mesh : solver.mesh.Mesh
    configurations : sequence of ndarray, each (n_coordinates,)
        Mesh nodal coordinates (SI), e.g. snapshots at several times (thesis Figs. 12–13).
    field : str
        A field of :data:`icada.viz._fields.FIELDS` (strains, ``area_ratio``, ``disp``, ...).
    out : path, optional
        PNG to write (atomically).
    magnify : float
        Displacement magnification (thesis Figs. 49–50); fields are those of the true motion.
    n_samples : int
        Points per element axis.
    clim : (float, float), optional
        Colour range; default: the range over all configurations (symmetric about 0 for strains
        and signed displacements).
    title : str, optional
        Text in the upper left corner.
    extras : sequence of Pulley or Body
    window_size : (int, int)
        Picture width and height in pixels.
    cmap : str, optional
        Matplotlib colour map name (default ``coolwarm`` for signed fields, ``viridis`` otherwise).
    bounds : (xmin, xmax, ymin, ymax, zmin, zmax), optional
        Region the camera frames (default: what is drawn); fixed bounds keep animations steady.
    parts : sequence of (mesh, configurations)
        More flexible parts drawn on the same picture and colour scale (configurations at the
        same times as ``configurations``).

    Returns
    -------
    ndarray, shape (height, width, 3), uint8
    """
    pv = pyvista()
    info = check_field(mesh.element, field)
    if len(configurations) == 0:
        raise IcadaError("render: no configuration to draw")
    surfs, values = [], []
    for m, confs in ((mesh, configurations), *parts):
        check_field(m.element, field)
        ss = [element_surface(m, np.asarray(e), n_samples, magnify) for e in confs]
        values += [s.values(m, e, field) for s, e in zip(ss, confs, strict=True)]
        surfs += ss
    lo_hi = _clim(field, values, clim)
    planar = all(is_planar(m, surfs) for m in (mesh, *(m for m, _ in parts)))
    plotter = pv.Plotter(off_screen=True, window_size=list(window_size))
    plotter.set_background(_BACKGROUND)
    cmap = cmap or ("coolwarm" if field in _DIVERGING else "viridis")
    for k, (s, v) in enumerate(zip(surfs, values, strict=True)):
        plotter.add_mesh(_polydata(pv, s, v, info.name), scalars=info.name, cmap=cmap,
                         clim=lo_hi, lighting=not planar, show_scalar_bar=k == 0,
                         scalar_bar_args=_scalar_bar(info))
    _extras(pv, plotter, extras, planar)
    _section_note(plotter, mesh)
    return _finish(plotter, planar, out, title, bounds)


def _joint_markers(pv, plotter, mesh, planar: bool) -> None:
    """Markers at the joints where the mesh is not C¹ (one colour and legend entry per kind)."""
    r = mesh.element.node_kinds.index("r")
    colours = {"pin": "red", "spherical": "red", "spatial_pin": "darkorange", "eb_pin": "magenta",
               "rigid": "black", "belt": "blue"}
    entries = []
    for kind in DISCONTINUOUS_JOINTS:
        joints = [j for j in mesh.joints if j.kind == kind and j.nodes]
        if not joints:
            continue
        # Copies of one point coincide: mark each place once.
        nodes = sorted({j.nodes[0] for j in joints})
        pts = np.zeros((len(nodes), 3))
        pts[:, : mesh.element.dim] = mesh.nodes[nodes, r]
        plotter.add_mesh(pv.PolyData(pts), color=colours[kind], point_size=14,
                         render_points_as_spheres=True, lighting=not planar)
        entries.append((f"{kind} joints: {len(joints)}", colours[kind]))
    width, height = plotter.window_size
    for k, (text, colour) in enumerate(entries):  # a text legend: VTK's legend box clips labels
        plotter.add_text(text, position=(int(0.7 * width), int(height - 24 * (k + 1.5))),
                         font_size=10, color=colour)


def render_mesh(
    mesh,
    out: str | os.PathLike | None = None,
    n_samples: int = 9,
    title: str | None = None,
    window_size: tuple[int, int] = (800, 500),
) -> np.ndarray:
    """Draw the reference configuration of ``mesh`` coloured by element, with markers where joints
    make it less than C¹ (kinks, junctions: :data:`DISCONTINUOUS_JOINTS`).

    Returns the picture ``(height, width, 3)`` uint8 (and writes the PNG ``out`` when given).
    """
    pv = pyvista()
    info = check_field(mesh.element, "element")
    surf = element_surface(mesh, mesh.e0, n_samples)
    vals = surf.values(mesh, mesh.e0, "element")
    planar = is_planar(mesh, [surf])
    plotter = pv.Plotter(off_screen=True, window_size=list(window_size))
    plotter.set_background(_BACKGROUND)
    n = mesh.n_elements
    # Neighbours get different colours of a qualitative map; the index itself needs no bar.
    plotter.add_mesh(_polydata(pv, surf, vals % 20, info.name), scalars=info.name, cmap="tab20",
                     n_colors=20, clim=(-0.5, 19.5), lighting=not planar, show_scalar_bar=False)
    plotter.add_text(f"{n} elements, coloured by element", position="lower_left", font_size=9,
                     color="black")
    _joint_markers(pv, plotter, mesh, planar)
    _section_note(plotter, mesh)
    return _finish(plotter, planar, out, title)
