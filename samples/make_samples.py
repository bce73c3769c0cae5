"""Generate icada's sample CAD files with the real writers (OpenCascade, rhino3dm, ezdxf, JSON).

Shapes (lengths in metres unless the file says otherwise):

belt    closed belt centreline: periodic uniform cubic around two pulleys (radius 0.058 m,
        centre distance 0.18 m), 8 distinct control points, stored unwrapped (11).
chain   cubic chain with two kinks: interior knots of multiplicity 3 where the tangent turns.
tframe  T frame: three cubic line-like curves whose ends meet at the origin (a shared vertex in
        STEP/BREP).
circle  NURBS circle, quadratic, 9 control points, weights 1/sqrt(2) at the corners, double
        interior knots (nominally C0, geometrically tangent-continuous).
strip   cubic x linear strip surface (a wavy band).
crease  bicubic surface with a C0 knot line at u = 0.5 where the tangent plane jumps (a roof).
chain_mm.step  the chain in millimetres, to exercise unit handling.
sheet   two trimmed bicubic faces (IGES 144/142/126, STEP/BREP faces with wires) sharing the edge
        x = 0.3: a flat face and one rising at 36.87 deg (a C0 crease along the edge).
sheet_c1  the same with the second face leaving the edge tangentially (a C1 join).

Every shape is written in every format that supports it (DXF has no surfaces; the sheets only in
the formats with trimmed faces: STEP, IGES, BREP):
``python samples/make_samples.py [OUTDIR]`` (default: this directory).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from icada.geometry.curve import BSplineCurve
from icada.geometry.model import CadModel, Entity, Vertex
from icada.io import write_3dm, write_brep, write_dxf, write_iges, write_json, write_step

__all__ = ["CURVE_FORMATS", "SURFACE_FORMATS", "definitions", "generate", "sheet", "sheet_c1",
           "TRIMMED_FORMATS", "trimmed"]

CURVE_FORMATS = ("step", "iges", "brep", "3dm", "dxf", "json")
SURFACE_FORMATS = ("step", "iges", "brep", "3dm", "json")
TRIMMED_FORMATS = ("step", "iges", "brep")  # the writers that write trimmed faces
PULLEY_RADIUS = 0.058  # m
CENTRE_DISTANCE = 0.18  # m


def _model(name: str, entities: list[Entity], vertices: tuple[Vertex, ...] | None = None,
           unit: str = "m", mpu: float = 1.0) -> CadModel:
    return CadModel(f"{name}", "json", unit, mpu, tuple(entities), vertices)


def belt() -> CadModel:
    """Periodic uniform cubic around two pulleys, stored unwrapped."""
    r, c, p = PULLEY_RADIUS, CENTRE_DISTANCE, 3
    unique = np.array([[0.0, -r], [c / 2, -r], [c, -r], [c + r, 0.0],
                       [c, r], [c / 2, r], [0.0, r], [-r, 0.0]])
    unique = np.hstack([unique, np.zeros((8, 1))])
    n1 = unique.shape[0]
    cp = np.vstack([unique, unique[:p]])
    knots = np.arange(-p, n1 + p + 1) / n1  # domain [0, 1]
    return _model("belt", [Entity("belt", BSplineCurve(p, knots, cp, None, True, "belt"))])


def chain() -> CadModel:
    """Clamped cubic with kinks at the triple knots 1 and 2 (domain [0, 3])."""
    knots = np.array([0, 0, 0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3, 3], dtype=float)
    cp = np.array([[0.0, 0.0, 0.0], [0.05, 0.01, 0.0], [0.1, 0.01, 0.0], [0.15, 0.0, 0.0],
                   [0.2, 0.05, 0.0], [0.25, 0.1, 0.0], [0.3, 0.15, 0.0],
                   [0.35, 0.12, 0.0], [0.4, 0.09, 0.0], [0.45, 0.06, 0.0]])
    return _model("chain", [Entity("chain", BSplineCurve(3, knots, cp, name="chain"))])


def _line(a: list[float], b: list[float], name: str) -> Entity:
    """A cubic 'line-like' curve: straight, control points at thirds (uniform speed)."""
    t = np.linspace(0.0, 1.0, 4)[:, None]
    cp = (1 - t) * np.asarray(a) + t * np.asarray(b)
    knots = np.array([0, 0, 0, 0, 1, 1, 1, 1], dtype=float)
    return Entity(name, BSplineCurve(3, knots, cp, name=name))


def tframe() -> CadModel:
    """Three straight cubics meeting at the origin; the meeting point is a shared vertex."""
    # Lengths are multiples of 0.3 so the control points (at thirds) have short decimal forms,
    # which IGES (10 significant digits in OpenCascade's writer) keeps exactly.
    ents = [_line([-0.6, 0.0, 0.0], [0.0, 0.0, 0.0], "left"),
            _line([0.0, 0.0, 0.0], [0.6, 0.0, 0.0], "right"),
            _line([0.0, 0.0, 0.0], [0.0, -0.6, 0.0], "leg")]
    joint = Vertex([0.0, 0.0, 0.0], (("left", "end"), ("right", "start"), ("leg", "start")))
    return _model("tframe", ents, (joint,))


def circle() -> CadModel:
    """Quadratic NURBS circle of radius 0.058 m, 9 control points, double knots."""
    r, s = PULLEY_RADIUS, np.sqrt(0.5)
    cp = r * np.array([[1, 0, 0], [1, 1, 0], [0, 1, 0], [-1, 1, 0], [-1, 0, 0],
                       [-1, -1, 0], [0, -1, 0], [1, -1, 0], [1, 0, 0]], dtype=float)
    w = np.array([1, s, 1, s, 1, s, 1, s, 1])
    knots = np.array([0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4], dtype=float) / 4
    return _model("circle", [Entity("circle", BSplineCurve(2, knots, cp, w, False, "circle"))])


def strip() -> CadModel:
    """Cubic (along) x linear (across) wavy strip, 0.4 m long and 0.05 m wide."""
    from icada.geometry.surface import BSplineSurface

    x = np.array([0.0, 0.1, 0.2, 0.3, 0.4])
    z = np.array([0.0, 0.02, -0.02, 0.02, 0.0])
    cp = np.stack([np.stack([x, np.full(5, y), z], axis=1) for y in (0.0, 0.05)], axis=1)
    ku = np.array([0, 0, 0, 0, 0.5, 1, 1, 1, 1])
    kv = np.array([0, 0, 1, 1], dtype=float)
    geom = BSplineSurface((3, 1), (ku, kv), cp, name="strip")
    return _model("strip", [Entity("strip", geom)])


def crease() -> CadModel:
    """Bicubic roof: a C0 knot line at u = 0.5 (triple knot) where the tangent plane jumps."""
    from icada.geometry.surface import BSplineSurface

    x = np.array([-0.15, -0.1, -0.05, 0.0, 0.05, 0.1, 0.15])
    z = 0.1 - 0.5 * np.abs(x)  # control polygon of a ridge; the curve interpolates the apex
    y = np.array([0.0, 0.1, 0.2, 0.3])
    bend = np.array([0.0, 0.002, 0.005, 0.01])  # a little bend along v (short decimals, see tframe)
    cp = np.stack(np.broadcast_arrays(x[:, None], y[None, :], z[:, None] + bend), axis=-1)
    ku = np.array([0, 0, 0, 0, 0.5, 0.5, 0.5, 1, 1, 1, 1])
    kv = np.array([0, 0, 0, 0, 1, 1, 1, 1], dtype=float)
    return _model("crease", [Entity("crease", BSplineSurface((3, 3), (ku, kv), cp, name="crease"))])


def _face(name: str, x: list[float], z: list[float]) -> Entity:
    """A bicubic face over y in [0, 0.3] whose u control rows are at (x[i], z[i]), trimmed by its
    four boundary isocurves."""
    from icada.geometry.surface import BSplineSurface

    y = np.array([0.0, 0.1, 0.2, 0.3])
    cp = np.stack(np.broadcast_arrays(np.array(x)[:, None], y[None, :], np.array(z)[:, None]),
                  axis=-1)
    k = np.array([0, 0, 0, 0, 1, 1, 1, 1], dtype=float)
    s = BSplineSurface((3, 3), (k, k), cp, name=name)
    loop = [s.isocurve(0, 0.0), s.isocurve(1, 1.0), s.isocurve(0, 1.0), s.isocurve(1, 0.0)]
    return Entity(name, s, trim=tuple(Entity(f"{name}_b{i}", c) for i, c in enumerate(loop)))


def sheet() -> CadModel:
    """A flat face and a face rising at atan(0.6/0.8) = 36.87 deg, sharing the edge x = 0.3."""
    flat = _face("flat", [0.0, 0.1, 0.2, 0.3], [0.0] * 4)
    bent = _face("bent", [0.3, 0.38, 0.46, 0.54], [0.0, 0.06, 0.12, 0.18])
    return _model("sheet", [flat, bent])


def sheet_c1() -> CadModel:
    """The flat face and a face leaving the shared edge tangentially (equal spans: C1)."""
    flat = _face("flat", [0.0, 0.1, 0.2, 0.3], [0.0] * 4)
    rise = _face("rise", [0.3, 0.4, 0.5, 0.6], [0.0, 0.0, 0.02, 0.06])
    return _model("sheet_c1", [flat, rise])


def trimmed() -> dict[str, CadModel]:
    """The models of trimmed faces by name (written in :data:`TRIMMED_FORMATS` only)."""
    return {f.__name__: f() for f in (sheet, sheet_c1)}


def chain_mm() -> CadModel:
    """The chain in millimetres (for the STEP unit test)."""
    g = chain().entities[0].geometry
    mm = BSplineCurve(g.degree, g.knots, np.asarray(g.control_points) * 1000.0, name="chain")
    return _model("chain_mm", [Entity("chain", mm)], unit="mm", mpu=1e-3)


def definitions() -> dict[str, CadModel]:
    """The sample models by name (what the generator writes)."""
    return {f.__name__: f() for f in (belt, chain, tframe, circle, strip, crease)}



_WRITERS = {"step": write_step, "iges": write_iges, "brep": write_brep, "3dm": write_3dm,
            "dxf": write_dxf, "json": write_json}


def generate(outdir: str | Path) -> list[Path]:
    """Write every sample in every format that supports it into `outdir`; return the paths."""
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, model in definitions().items():
        surface = any(e.kind == "surface" for e in model.entities)
        for fmt in SURFACE_FORMATS if surface else CURVE_FORMATS:
            written.append(_WRITERS[fmt](model, out / f"{name}.{fmt}"))
    written.append(write_step(chain_mm(), out / "chain_mm.step"))
    for name, model in trimmed().items():
        for fmt in TRIMMED_FORMATS:
            written.append(_WRITERS[fmt](model, out / f"{name}.{fmt}"))
    return written


if __name__ == "__main__":
    target = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent
    for path in generate(target):
        print(path)
