"""The full thesis vehicle (both tracks) in 3-D for straight driving, as a scene.

``python samples/vehicle/make_vehicle_3d.py [OUTDIR]`` writes, next to this file
(deterministic but for the STEP header's time stamp):

* ``track_left.step``, ``track_right.step`` — the pin line of ``make_track`` in the solver frame
  (x forward, y up = CAD z, z lateral: the tracks in the planes z = ∓1.0795 m, the sheet's track
  centres; left is −z since z = x × y points to the right);
* ``track_left_links.h5``, ``track_right_links.h5`` — ``icada convert`` of each (Python API, the
  same call as ``icada convert track_left.step --links 64 --element cable3d --link-joint eb_pin
  --tol 1e-3`` with make_vehicle's link section, 0.38 m along z = the pin axis): 64 spatial
  Euler–Bernoulli cable links per track, the 64 pins (Eq. 4.2, 4 equations each) eliminated;
* ``full_vehicle_3d.toml`` — the chassis (full mass and pitch inertia, Table I [T]) and per side
  a sprocket, five road arms and wheels, an idler on its carrier, the springs and the
  tensioner (the planar bodies of make_vehicle, in the x–y plane: no roll or yaw), both
  sprockets driven with make_vehicle's profile, and per track the teeth, the wheels' and idler's
  belt contacts and the ground. The left track is the first part, the right one
  ``[parts.right]``.

``--element beam3d`` (``main(outdir, "beam3d")``) writes the fully parameterised variant from the
same STEP files and code: ``track_left_beam_links.h5``, ``track_right_beam_links.h5`` (``icada
convert ... --element beam3d --link-joint spatial_pin``: Eq. 3.10 about the pin axis z, 6
equations per pin, the real 0.38 m × h shoe section) and ``full_vehicle_3d_beam.toml`` (the
links' force model ``continuum`` with the 4×2×2 rule; the belts on the links' inner surface).

docs/vehicle.md §9 gives the counts and the measured settle.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import make_track as mt  # noqa: E402
import make_vehicle as mv  # noqa: E402

__all__ = ["SIDES", "TRACK_Z", "VARIANTS", "Variant", "inner_surface", "main", "scene_text",
           "section", "track_model", "write_mesh"]

TRACK_Z = 1.0795  # m, the track centres' half spacing [F]
#: side suffix of the bodies and tables, the track's plane z [m] and its mesh part
SIDES = (("_l", -TRACK_Z, None), ("_r", TRACK_Z, "right"))
NAMES = {"_l": "left", "_r": "right"}
#: the links' bending moment of area about the pin axis [m⁴]: a cable3d has one EI (it bends
#: out of the plane as stiffly as in it; straight driving does not load that)
IZ = mv.WIDTH * mv.HEIGHT**3 / 12.0


@dataclass(frozen=True)
class Variant:
    """One kind of track link: its element, pin joint (Eq. 4.2 or 3.10), the links' file suffix,
    the scene's file and name, the scene's force model table and its header's words."""

    element: str
    joint: str
    links: str
    scene: str
    force: str
    words: str


VARIANTS = {
    "cable3d": Variant("cable3d", "eb_pin", "_links.h5", "full_vehicle_3d",
                       'model = "cable-eb"\n',
                       "spatial Euler-Bernoulli ANCF cable links (eb_pin, Eq. 4.2: all 128 pins"),
    # continuum, 4x2x2 (Table III's CM422): docs/vehicle.md §9.5 gives the reasons
    "beam3d": Variant("beam3d", "spatial_pin", "_beam_links.h5", "full_vehicle_3d_beam",
                      'model = "continuum"\nrule = "422"\n',
                      "fully parameterised ANCF beam links (spatial_pin, Eq. 3.10: all 128 pins"),
}


def track_model(z: float):
    """The pin line in the solver frame: (x, y, z) = (CAD x, CAD z, ``z``), one entity."""
    from icada.geometry.curve import BSplineCurve
    from icada.geometry.model import CadModel, Entity

    c = mt.track_curve()
    cp = np.column_stack([c.control_points[:, 0], c.control_points[:, 2],
                          np.full(len(c.control_points), z)])
    curve = BSplineCurve(c.degree, c.knots, cp, c.weights, c.periodic, "track")
    return CadModel("track", "json", "m", 1.0, (Entity("track", curve),))


def section(element: str = "cable3d"):
    """The links' section: a cable3d's the shoe's area and its one bending moment ``IZ``; a
    beam3d's the shoe rectangle, 0.38 m along z (the pin axis) × h along y."""
    from solver.elements import Section

    if element == "beam3d":
        return Section.rectangle(mv.WIDTH, mv.HEIGHT)
    return Section(mv.WIDTH * mv.HEIGHT, IZ, IZ)


def write_mesh(step: Path, path: Path, element: str = "cable3d") -> dict:
    """``icada convert STEP --links 64 --element ELEMENT --link-joint JOINT --tol 1e-3`` (the
    variant's pin: eb_pin, spatial_pin) with the link :func:`section`; returns the summary."""
    from icada.conversion import convert
    from icada.io import read

    conv = convert(read(str(step)), element=element, tol=1e-3, links=mt.N_LINKS,
                   link_joint=VARIANTS[element].joint, section=section(element))
    conv.mesh.save(str(path))
    return conv.summary()


def inner_surface(path: Path) -> float:
    """The ``surface`` of a beam3d track's belt contacts: the links' inner face, h/2 from the
    centre line along the section's y, on the side of the loop's inside (the converter's r_y
    is the in-plane normal, outward or inward by the pin line's circulation: read from the
    mesh, not assumed)."""
    from solver.mesh import Mesh

    mesh = Mesh.load(path)
    e0 = mesh.e0.reshape(mesh.n_nodes, 4, 3)
    out = np.einsum("ni,ni->n", e0[:, 2], e0[:, 0] - e0[:, 0].mean(axis=0))
    if not (np.all(out > 0) or np.all(out < 0)):
        raise ValueError(f"{path}: the links' r_y turns from outward to inward along the loop")
    return float(-np.sign(out[0]) * mv.HEIGHT / 2)


HEAD = """# The full vehicle of the thesis APC (Hamed 2014 §4.7) in 3-D, straight driving: two
# closed tracks of 64 {words}
# eliminated), the chassis, per side a sprocket, 5 road arms and wheels, an idler on a
# tensioner, planar in the x-y plane. Written by samples/vehicle/make_vehicle_3d.py;
# docs/vehicle.md §9. Solver frame: x forward, y up, z lateral (left track z = -1.0795 m).

[scene]
name = "{name}"
description = "thesis APC, both tracks in 3-D, settle under gravity then drive"
{tables}
[gravity]
g = [0.0, {g!r}, 0.0]
"""

PART = """
[{p}geometry]
type = "mesh"
file = "{file}"

[{p}element]
type = "{element}"

[{p}material]
E = {E!r}
rho = {rho!r}
{section}
[{p}force]
{force}"""
SECTIONS = {
    "cable3d": """
[{p}section]  # the shoe 0.38 m (z) x h (y): A and Iz = w h³/12 (about the pin axis z)
A = {A!r}
I = {I!r}
""",
    "beam3d": """
[{p}section]  # the shoe: 0.38 m along z (the pin axis) x h along y
width = {w!r}
height = {h!r}
""",
}


def _part_tables(side: str, part: str | None, v: Variant) -> str:
    prefix = f"parts.{part}." if part else ""
    sec = SECTIONS[v.element].format(p=prefix, A=mv.WIDTH * mv.HEIGHT, I=IZ, w=mv.WIDTH,
                                     h=mv.HEIGHT)
    return PART.format(p=prefix, file=f"track_{NAMES[side]}{v.links}", element=v.element,
                       E=mv.E_LINK, rho=mv.RHO_LINK, section=sec, force=v.force)


def _belts(side: str, part: str | None, surface: float | None) -> str:
    """The road wheels' and the idler's belt contacts: on a cable's centre line (``surface``
    None; an A-and-I section has no width, so the belts integrate over 1 m across and their
    laws carry the shoe width) or on a beam's face ``surface`` (its section is 0.38 m wide;
    the wheels' contact radius R' = R − h/2, so the secant law of make_vehicle at R' instead of
    the pin line's R: k, c, c_t × √(R/R'), the same force per straight link as the cable's)."""
    s = ""
    r = mt.WHEEL_R + mt.PIN_OFFSET
    for w in [f"wheel{i + 1}{side}" for i in range(5)] + [f"idler{side}"]:
        if surface is None:
            s += mv._belt(f"{w}_belt", w, mv.MU_ROLLER, part, scale=mv.WIDTH)
        else:
            s += (mv._belt(f"{w}_belt", w, mv.MU_ROLLER, part,
                           scale=math.sqrt(r / (r - abs(surface))))
                  + f"surface = {surface!r}\n")
    return s


def _side(side: str, z: float, part: str | None, surface: float | None = None) -> str:
    """One side: sprocket, suspension, idler and tensioner (wheels of unbounded width: they
    turn in the x–y plane while their track runs at ``z``; their contact radius the pin line's
    less the belts' depth ``|surface|``), the teeth, belts and ground."""
    depth = abs(surface) if surface is not None else 0.0
    s = mv._body(f"sprocket{side}", mv.SPROCKET, (0.0, 0.0), float(mt.SPROCKET_PITCH_RADIUS),
                 width=None)
    s += mv._revolute(f"sprocket{side}_axle", "chassis", mv._rel((0.0, 0.0), mv.CHASSIS_COM),
                      f"sprocket{side}", "[0.0, 0.0]")
    s += "".join(mv._suspension(i, side, width=None, depth=depth) for i in range(5))
    s += mv._tensioner(side, width=None, depth=depth) + mv._teeth(side, part)
    s += _belts(side, part, surface)
    kg, cg = mv.contact_pressure_stiffness("ground")
    s += (f"\n[contacts.ground{side}]\ntype = \"ground\"\n{mv._part(part)}"
          f"normal = [0.0, 1.0, 0.0]\npoint = [0.0, {mv.PIN_LINE_Y - mv.GROUND_OFFSET!r}, {z!r}]\n"
          f"offset = {mv.GROUND_OFFSET!r}\nwidth = {mv.WIDTH!r}\n"
          f"stiffness = {kg!r}\ndamping = {cg!r}\n"
          f"mu = {mv.MU_GROUND!r}\nslope = {mv.SLOPE!r}\n"
          f"points_per_element = {mv.BELT_POINTS!r}\n")
    t0, t1 = mv.DRIVE_TIMES
    s += (f"\n[drivers.sprocket{side}_drive]\nbody = \"sprocket{side}\"\ncoordinate = \"theta\"\n"
          f"relative_to = \"chassis\"\nvelocity = {{type = \"ramp\", times = [{t0!r}, {t1!r}], "
          f"values = [0.0, {mv.DRIVE_OMEGA!r}]}}\n")
    for item in ("ground", "sprocket", "tensioner"):
        q = "contact" if item != "tensioner" else "force"
        it = {"ground": f"ground{side}", "sprocket": f"sprocket{side}_teeth",
              "tensioner": f"tensioner{side}"}[item]
        s += f"\n[probes.{item}{side}]\nquantity = \"{q}\"\nitem = \"{it}\"\n"
    return s


PROBES = """
[probes.chassis]
quantity = "body"
body = "chassis"

[probes.chassis_height]
quantity = "body"
body = "chassis"
coordinate = "y"
"""


def scene_text(element: str = "cable3d", folder: Path = HERE) -> str:
    """The whole scene of the ``element`` variant (``full_vehicle_3d.toml``,
    ``full_vehicle_3d_beam.toml``); a beam3d's belt surfaces are read from its links' files
    in ``folder`` (:func:`inner_surface`)."""
    v = VARIANTS[element]
    tables = "".join(_part_tables(side, part, v) for side, _, part in SIDES)
    s = HEAD.format(words=v.words, name=v.scene, tables=tables, g=-mv.G)
    s += mv._body("chassis", (2 * mv.CHASSIS[0], 2 * mv.CHASSIS[1]), mv.CHASSIS_COM)
    for side, z, part in SIDES:
        surface = (inner_surface(folder / f"track_{NAMES[side]}{v.links}")
                   if element == "beam3d" else None)
        s += _side(side, z, part, surface)
    return s + PROBES + mv.RUN


def main(outdir: Path = HERE, element: str = "cable3d") -> None:
    """Write the STEP pin lines, the ``element`` variant's links and its scene to ``outdir``."""
    from icada.io import write_step

    v = VARIANTS[element]
    outdir.mkdir(parents=True, exist_ok=True)
    for side, z, _ in SIDES:
        name = NAMES[side]
        write_step(track_model(z), outdir / f"track_{name}.step")
        summary = write_mesh(outdir / f"track_{name}.step", outdir / f"track_{name}{v.links}",
                             element)
        print(f"track_{name}{v.links}: {summary['n_elements']} links, "
              f"{summary['n_coordinates']} coordinates, {summary['n_dof']} after the pins")
    (outdir / f"{v.scene}.toml").write_text(scene_text(element, outdir))
    print(f"{v.scene}.toml written to {outdir}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description="the full 3-D vehicle scene (docs/vehicle.md §9)")
    ap.add_argument("outdir", nargs="?", type=Path, default=HERE)
    ap.add_argument("--element", choices=tuple(VARIANTS), default="cable3d",
                    help="the links: cable3d + eb_pin (default) or beam3d + spatial_pin")
    args = ap.parse_args()
    main(args.outdir, args.element)
