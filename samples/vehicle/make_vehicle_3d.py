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

docs/vehicle.md §9 gives the counts and the measured settle.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import make_track as mt  # noqa: E402
import make_vehicle as mv  # noqa: E402

__all__ = ["SIDES", "TRACK_Z", "main", "scene_text", "track_model", "write_mesh"]

TRACK_Z = 1.0795  # m, the track centres' half spacing [F]
#: side suffix of the bodies and tables, the track's plane z [m] and its mesh part
SIDES = (("_l", -TRACK_Z, None), ("_r", TRACK_Z, "right"))
NAMES = {"_l": "left", "_r": "right"}
#: the links' bending moment of area about the pin axis [m⁴]: a cable3d has one EI (it bends
#: out of the plane as stiffly as in it; straight driving does not load that)
IZ = mv.WIDTH * mv.HEIGHT**3 / 12.0


def track_model(z: float):
    """The pin line in the solver frame: (x, y, z) = (CAD x, CAD z, ``z``), one entity."""
    from icada.geometry.curve import BSplineCurve
    from icada.geometry.model import CadModel, Entity

    c = mt.track_curve()
    cp = np.column_stack([c.control_points[:, 0], c.control_points[:, 2],
                          np.full(len(c.control_points), z)])
    curve = BSplineCurve(c.degree, c.knots, cp, c.weights, c.periodic, "track")
    return CadModel("track", "json", "m", 1.0, (Entity("track", curve),))


def write_mesh(step: Path, path: Path) -> dict:
    """``icada convert STEP --links 64 --element cable3d --link-joint eb_pin --tol 1e-3`` with
    the link section (a cable3d's: the shoe's area and its one bending moment ``IZ``); returns
    the summary."""
    from icada.conversion import convert
    from icada.io import read
    from solver.elements import Section

    conv = convert(read(str(step)), element="cable3d", tol=1e-3, links=mt.N_LINKS,
                   link_joint="eb_pin", section=Section(mv.WIDTH * mv.HEIGHT, IZ, IZ))
    conv.mesh.save(str(path))
    return conv.summary()


HEAD = """# The full vehicle of the thesis APC (Hamed 2014 §4.7) in 3-D, straight driving: two
# closed tracks of 64 spatial Euler-Bernoulli ANCF cable links (eb_pin, Eq. 4.2: all 128 pins
# eliminated), the chassis, per side a sprocket, 5 road arms and wheels, an idler on a
# tensioner, planar in the x-y plane. Written by samples/vehicle/make_vehicle_3d.py;
# docs/vehicle.md §9. Solver frame: x forward, y up, z lateral (left track z = -1.0795 m).

[scene]
name = "full_vehicle_3d"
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
type = "cable3d"

[{p}material]
E = {E!r}
rho = {rho!r}

[{p}section]  # the shoe 0.38 m (z) x h (y): A and Iz = w h³/12 (about the pin axis z)
A = {A!r}
I = {I!r}

[{p}force]
model = "cable-eb"
"""


def _part_tables(side: str, part: str | None) -> str:
    prefix = f"parts.{part}." if part else ""
    return PART.format(p=prefix, file=f"track_{NAMES[side]}_links.h5", E=mv.E_LINK,
                       rho=mv.RHO_LINK, A=mv.WIDTH * mv.HEIGHT, I=IZ)


def _side(side: str, z: float, part: str | None) -> str:
    """One side: sprocket, suspension, idler and tensioner (wheels of unbounded width: they
    turn in the x–y plane while their track runs at ``z``), the teeth, belts and ground."""
    s = mv._body(f"sprocket{side}", mv.SPROCKET, (0.0, 0.0), float(mt.SPROCKET_PITCH_RADIUS),
                 width=None)
    s += mv._revolute(f"sprocket{side}_axle", "chassis", mv._rel((0.0, 0.0), mv.CHASSIS_COM),
                      f"sprocket{side}", "[0.0, 0.0]")
    s += "".join(mv._suspension(i, side, width=None) for i in range(5))
    s += mv._tensioner(side, width=None) + mv._teeth(side, part)
    # an A-and-I section has no width: the belts integrate over 1 m across, so their laws
    # carry the shoe width (the same force per link as the planar belt's)
    s += "".join(mv._belt(f"{w}_belt", w, mv.MU_ROLLER, part, across=mv.WIDTH)
                 for w in [f"wheel{i + 1}{side}" for i in range(5)] + [f"idler{side}"])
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


def scene_text() -> str:
    """The whole ``full_vehicle_3d.toml``."""
    tables = "".join(_part_tables(side, part) for side, _, part in SIDES)
    s = HEAD.format(tables=tables, g=-mv.G)
    s += mv._body("chassis", (2 * mv.CHASSIS[0], 2 * mv.CHASSIS[1]), mv.CHASSIS_COM)
    s += "".join(_side(*side) for side in SIDES)
    return s + PROBES + mv.RUN


def main(outdir: Path = HERE) -> None:
    from icada.io import write_step

    outdir.mkdir(parents=True, exist_ok=True)
    for side, z, _ in SIDES:
        name = NAMES[side]
        write_step(track_model(z), outdir / f"track_{name}.step")
        summary = write_mesh(outdir / f"track_{name}.step", outdir / f"track_{name}_links.h5")
        print(f"track_{name}_links.h5: {summary['n_elements']} links, "
              f"{summary['n_coordinates']} coordinates, {summary['n_dof']} after the pins")
    (outdir / "full_vehicle_3d.toml").write_text(scene_text())
    print(f"full_vehicle_3d.toml written to {outdir}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE)
