"""The planar half vehicle of the thesis APC (one track) as a scene of the one scene language.

``python samples/vehicle/make_vehicle.py [OUTDIR]`` writes, next to this file (deterministic):

* ``track_links.h5`` — ``icada convert`` of ``track.step`` (Python API, the same call as
  ``icada convert track.step --links 64 --link-joint pin --element cable2d --tol 1e-3`` with the
  link section below): 64 cable2d links, the 64 pins of the closed loop eliminated;
* ``half_vehicle.toml`` — chassis, sprocket, five road arms and wheels, idler on a carrier, the
  suspension and tensioner spring-dampers, the sprocket driver, the sprocket's teeth, the wheels'
  belt contacts and the ground: the thesis's model (3), the closed ANCF loop (all 64 pins
  eliminated);
* ``half_vehicle_cut.toml`` — the thesis's model (2): the same with the loop cut at its last pin
  (``omit_joints``) and closed by a very stiff bushing between the two link ends;
* ``half_vehicle_rigid.toml`` — the thesis's model (1): 64 rigid links on the same pin line,
  63 revolute joints (multipliers) and one stiff bushing closing the loop; rigid-link pin
  contacts on the teeth, the wheels and idler (rollers) and the ground (docs/vehicle.md §7).

Frame: the solver's x–y plane = the CAD x–z plane (docs/vehicle.md §2.2): x forward, y up, origin
at the sprocket axis; body positions are centres of mass. Every number is from the parameter sheet
(``shared/reference/tracked-vehicle.md``: [T] thesis, [F] CH15) or chosen here; docs/vehicle.md §4
gives the reasons. A forward drive turns the sprocket clockwise in the x–y view: ω < 0.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import make_track as mt  # noqa: E402

__all__ = ["CUT_PIN", "K_CUT", "contact_pressure_stiffness", "main", "rigid_links",
           "rigid_scene_text", "scene_text", "write_mesh"]

G = 9.81  # m/s² [T]
# masses [kg] and in-plane (spin / pitch) inertias [kg m²], Table I [T]; chassis halved (§3)
CHASSIS = (5489.24 / 2, 10721.22 / 2)
CHASSIS_COM = (-2.0105, 0.4879)  # m [F]
SPROCKET = (436.67, 13.87)
IDLER = (429.57, 14.70)
CARRIER = (1.0, 0.01)  # chosen: a light slide carrying the idler axle (the idler must spin)
WHEEL = (561.07, 26.06)
ARM = (75.26, 0.77)  # the in-plane axis is across the arm: 0.77 [T]
ARM_PIVOT = (0.2034, 0.2271)  # m, pivot from the wheel centre [F]
SPRING_LEVER = 0.17  # m behind the pivot, chosen (docs/vehicle.md §3: lever ratio 1.20)
SPRING_LENGTH = 0.25  # m, vertical, design = free length, chosen
K_SUSP, C_SUSP = 1e6, 1.5e4  # N/m, N s/m [T]
K_TENS, C_TENS = 1e6, 1.4e4  # N/m, N s/m [T]
TENS_PRELOAD, TENS_LENGTH = 2e4, 0.75  # N, m at the design idler position, chosen (Chrono)
# link: E, rho [T]; section 0.38 m wide (CH15 shoe) x A/0.38 high, A = m / (rho L) [C]
E_LINK, RHO_LINK, LINK_MASS = 200e9, 7800.0, 18.02
AREA = LINK_MASS / (RHO_LINK * mt.PITCH)  # 0.015237 m² (sheet: 0.01524)
WIDTH = 0.38
HEIGHT = AREA / WIDTH
# contact, Table II [T]: per contact k [N/m], c [N s/m], mu
K_CONTACT, C_CONTACT = 2e6, 5e3
MU_SPROCKET, MU_ROLLER, MU_GROUND = 0.15, 0.10, 0.30
WHEEL_LOAD = 15.0e3  # N, a road wheel's static load (tests/references/vehicle_static: 14.7-16.6 kN)
SLOPE = 1e7  # N s/m³, friction transition (chosen: sticking creep mu p / c_t of mm/s)
# the sprocket's teeth (pin contact, docs/vehicle.md §4.3): 10 teeth [F], the CH15 pin radius,
# Chrono M113's addendum and gap arc [F]; the body radius (pitch radius) seats the pins
PIN_RADIUS, TIP_RADIUS, ARC_RADIUS = 0.0232, 0.2605, 0.089  # m
SLOPE_POINT = 1e6  # N s/m per contact point, friction transition: creep mu f_n / c_t ~ mm/s
# road wheels and idler: "belt" (pressure along the links) or "roller" (Table II per point)
WHEEL_CONTACT = "belt"
ROLLER_POINTS = 3  # points per link of the roller table (its ends and middle)
BELT_POINTS = 4  # Gauss points per link of the belt and ground pressure laws (model (1) uses them)
GROUND_OFFSET = HEIGHT / 2  # m, the link's lower face below the pin line
PIN_LINE_Y = mt.WHEEL_Z - (mt.WHEEL_R + mt.PIN_OFFSET)  # -0.5622 m: the bottom span
# sprocket speed relative to the chassis: rest to settle, ramp, cruise (shape of Fig. 41)
DRIVE_TIMES = (1.0, 3.5)  # s: 2.5 periods of the fore-aft mode (docs/vehicle.md §4.6.1)
DRIVE_OMEGA = -4.0  # rad/s (forward): 0.98 m/s at the pitch radius
# model (2): the loop cut at its closing pin (nodes 127 = end of link 63, 0 = start of link 0)
CUT_PIN, CUT_NODES = "track pin 64", (127, 0)
K_CUT = 1e10  # N/m per component, chosen: half a link's EA/L (2.0e10): 1 µm gap at 10 kN


def contact_pressure_stiffness(kind: str) -> tuple[float, float]:
    """The solver's pressure law ``p = k δ + c δ̇`` [N/m³, N s/m³] equivalent to Table II's
    per-contact ``k`` [N/m], ``c`` [N s/m].

    ``"ground"``: a link lying flat on the ground with penetration δ carries ``k_p w L δ``, so
    ``k_p = k / (w L)`` (exact, linear). ``"wheel"``: a straight link under a wheel of radius R
    penetrated δ at the centre carries ``F = k_p w (4/3) √(2R) δ^{3/2}`` (the pressure integrated
    over the chord); ``k_p`` is the secant match ``F = k δ`` at the static wheel load
    (δ = W/k = 7.5 mm): the settlement equals the linear law's there. ``c_p`` scales like ``k_p``.
    """
    if kind == "ground":
        factor = 1.0 / (WIDTH * mt.PITCH)
    else:
        r = mt.WHEEL_R + mt.PIN_OFFSET
        delta = WHEEL_LOAD / K_CONTACT
        factor = K_CONTACT * delta / (WIDTH * 4.0 / 3.0 * math.sqrt(2 * r) * delta**1.5) / K_CONTACT
    return K_CONTACT * factor, C_CONTACT * factor


def write_mesh(path: Path) -> dict:
    """``icada convert`` of track.step into 64 pinned cable2d links; returns the summary."""
    from icada.conversion import convert
    from icada.io import read
    from solver.elements import Section

    conv = convert(read(str(HERE / "track.step")), element="cable2d", tol=1e-3, links=mt.N_LINKS,
                   link_joint="pin", section=Section.rectangle(WIDTH, HEIGHT))
    conv.mesh.save(str(path))
    return conv.summary()


def _body(name: str, mi: tuple[float, float], pos, radius: float | None = None,
          angle: float = 0.0, width: float | None = WIDTH) -> str:
    """A planar body; a wheel (``radius``) has the contact ``width`` (None: unbounded, the 3-D
    scene's wheels that turn in the x–y plane while their track runs at z = ±1.0795 m)."""
    s = (f"\n[bodies.{name}]\nmass = {mi[0]!r}\ninertia = {mi[1]!r}\n"
         f"position = [{pos[0]!r}, {pos[1]!r}]\n" + (f"angle = {angle!r}\n" if angle else ""))
    return s + (f"radius = {radius!r}\n" + (f"width = {width!r}\n" if width else "")
                if radius else "")


def _rel(p, origin) -> str:
    return f"[{p[0] - origin[0]!r}, {p[1] - origin[1]!r}]"


def _revolute(name: str, a: str, pa, b: str, pb) -> str:
    return (f"\n[joints.{name}]\ntype = \"revolute\"\nfirst = {{body = \"{a}\", point = {pa}}}\n"
            f"second = {{body = \"{b}\", point = {pb}}}\n")


def _suspension(i: int, side: str = "", width: float | None = WIDTH, depth: float = 0.0) -> str:
    """Road arm i: pivot on the chassis, wheel on the arm end, vertical spring-damper (names
    ``arm{i+1}{side}``, ...; ``width`` of the wheel as :func:`_body`; its contact radius the pin
    line's less ``depth``, the contact surface's depth below the pin line [m])."""
    wx, wy = mt.WHEEL_X[i], mt.WHEEL_Z
    pivot = (wx + ARM_PIVOT[0], wy + ARM_PIVOT[1])
    arm = ((pivot[0] + wx) / 2, (pivot[1] + wy) / 2)
    f = SPRING_LEVER / ARM_PIVOT[0]
    attach = (pivot[0] + f * (wx - pivot[0]), pivot[1] + f * (wy - pivot[1]))
    anchor = (attach[0], attach[1] + SPRING_LENGTH)
    n = f"{i + 1}{side}"
    s = _body(f"arm{n}", ARM, arm) + _body(f"wheel{n}", WHEEL, (wx, wy),
                                           mt.WHEEL_R + mt.PIN_OFFSET - depth, width=width)
    s += _revolute(f"arm{n}_pivot", "chassis", _rel(pivot, CHASSIS_COM), f"arm{n}",
                   _rel(pivot, arm))
    s += _revolute(f"wheel{n}_axle", f"arm{n}", _rel((wx, wy), arm), f"wheel{n}", "[0.0, 0.0]")
    s += (f"\n[forces.spring{n}]\ntype = \"spring_damper\"\n"
          f"first = {{body = \"chassis\", point = {_rel(anchor, CHASSIS_COM)}}}\n"
          f"second = {{body = \"arm{n}\", point = {_rel(attach, arm)}}}\n"
          f"stiffness = [{K_SUSP!r}]\ndamping = [{C_SUSP!r}]\nfree_length = {SPRING_LENGTH!r}\n")
    return s


HEAD = """# The planar half vehicle of the thesis APC (Hamed 2014 §4.7): one track of 64 flexible
# ANCF links (closed loop, 64 pins eliminated), chassis, sprocket, 5 road arms and wheels,
# idler on a tensioner. Written by samples/vehicle/make_vehicle.py; reasons in docs/vehicle.md §4.
# Solver frame: x forward, y up (CAD z), origin at the sprocket axis.

[scene]
name = "half_vehicle"
description = "thesis APC, one track, settle under gravity then drive"

[geometry]
type = "mesh"
file = "track_links.h5"
{omit}
[element]
type = "cable2d"

[material]
E = {E!r}
rho = {rho!r}

[section]
width = {w!r}
height = {h!r}

[force]
model = "cable-eb"

[gravity]
g = [0.0, {g!r}]
"""


def _part(part: str | None) -> str:
    return f"part = \"{part}\"\n" if part else ""


def _belt(name: str, wheel: str, mu: float, part: str | None = None,
          scale: float = 1.0) -> str:
    """A wheel's belt contact with the wheel pressure law; ``scale`` multiplies k, c_d and c_t:
    the width [m] where the belt integrates over a unit width instead of the section's (a
    section of A and I only: make_vehicle_3d's cables pass the shoe width), or √(R/R') where
    the contact radius is R' instead of the pin line's R (make_vehicle_3d's beams)."""
    kw, cw = contact_pressure_stiffness("wheel")
    return (f"\n[contacts.{name}]\ntype = \"belt\"\nwheels = [\"{wheel}\"]\n{_part(part)}"
            f"stiffness = {kw * scale!r}\n"
            f"damping = {cw * scale!r}\nmu = {mu!r}\nslope = {SLOPE * scale!r}\n"
            f"points_per_element = {BELT_POINTS!r}\n")


def _teeth(side: str = "", part: str | None = None) -> str:
    """The sprocket's teeth: Table II's sprocket law per pin [N/m, N s/m] (``sprocket{side}``
    on the mesh ``part``)."""
    return (f"\n[contacts.sprocket{side}_teeth]\ntype = \"sprocket\"\n"
            f"wheels = [\"sprocket{side}\"]\n{_part(part)}"
            f"teeth = {mt.N_TEETH!r}\npin_radius = {PIN_RADIUS!r}\ntip_radius = {TIP_RADIUS!r}\n"
            f"arc_radius = {ARC_RADIUS!r}\nstiffness = {K_CONTACT!r}\ndamping = {C_CONTACT!r}\n"
            f"mu = {MU_SPROCKET!r}\nslope = {SLOPE_POINT!r}\n")


def _wheels(kind: str) -> str:
    """The road wheels' and the idler's contacts: one belt table per wheel, or one roller table
    (Table II's law at ``ROLLER_POINTS`` points per link; docs/vehicle.md §4.3)."""
    if kind == "belt":
        s = "".join(_belt(f"wheel{i + 1}_belt", f"wheel{i + 1}", MU_ROLLER) for i in range(5))
        return s + _belt("idler_belt", "idler", MU_ROLLER)
    names = ", ".join(f'"wheel{i + 1}"' for i in range(5))
    return (f"\n[contacts.rollers]\ntype = \"roller\"\nwheels = [{names}, \"idler\"]\n"
            f"points_per_element = {ROLLER_POINTS!r}\nstiffness = {K_CONTACT!r}\n"
            f"damping = {C_CONTACT!r}\nmu = {MU_ROLLER!r}\nslope = {SLOPE_POINT!r}\n")


def _contacts(kind: str) -> str:
    """The sprocket's teeth, the wheels' contacts (``kind``) and the ground."""
    kg, cg = contact_pressure_stiffness("ground")
    s = _teeth() + _wheels(kind)
    return s + f"""
[contacts.ground]
type = "ground"
normal = [0.0, 1.0]
point = [0.0, {PIN_LINE_Y - GROUND_OFFSET!r}]
offset = {GROUND_OFFSET!r}
stiffness = {kg!r}
damping = {cg!r}
mu = {MU_GROUND!r}
slope = {SLOPE!r}
points_per_element = {BELT_POINTS!r}
"""


def _tensioner(side: str = "", width: float | None = WIDTH, depth: float = 0.0) -> str:
    """The idler on its carrier, sliding on the chassis, and the tensioner (names
    ``carrier{side}``, ...; ``width`` and ``depth`` of the idler as :func:`_suspension`)."""
    ix = float(mt.idler_x())
    idler = (ix, mt.IDLER_Z)
    anchor = (ix + TENS_LENGTH, mt.IDLER_Z)
    return (_body(f"carrier{side}", CARRIER, idler)
            + _body(f"idler{side}", IDLER, idler, mt.IDLER_R + mt.PIN_OFFSET - depth,
                    width=width)
            + f"""
[joints.idler{side}_slide]
type = "prismatic"
first = {{body = "chassis", point = {_rel(idler, CHASSIS_COM)}}}
second = "carrier{side}"
axis = [1.0, 0.0]

[joints.idler{side}_axle]
type = "revolute"
first = "carrier{side}"
second = "idler{side}"

[forces.tensioner{side}]
type = "spring_damper"
first = {{body = "chassis", point = {_rel(anchor, CHASSIS_COM)}}}
second = "carrier{side}"
stiffness = [{K_TENS!r}]
damping = [{C_TENS!r}]
free_length = {TENS_LENGTH + TENS_PRELOAD / K_TENS!r}
""")


#: The integrator and output of every vehicle scene.
RUN = """
[integrator]
method = "hht"
step = 2e-3
alpha = -0.3
newton = "full"

[output]
t_end = 2.5
dt = 0.01
"""


def _drive_and_probes(kind: str | None, pin_force: bool = True) -> str:
    """The sprocket's drive and the probes; ``pin_force`` only where the links are a mesh
    (its joints are what the probe names); the idler's contact torque where one table holds
    the idler and the ground's where one table holds each (``kind`` "belt" or "roller"; None:
    the rigid links' Gauss-point tables)."""
    pin = '\n[probes.pin1]\nquantity = "pin_force"\njoint = "track pin 1"\n' if pin_force else ""
    idler = ("" if kind is None else '\n[probes.idler_torque]\nquantity = "contact"\n'
             f'item = "{"idler_belt" if kind == "belt" else "rollers"}"\nbody = "idler"\n'
             '\n[probes.ground]\nquantity = "contact"\nitem = "ground"\n')
    s = f"""
[drivers.sprocket_drive]
body = "sprocket"
coordinate = "theta"
relative_to = "chassis"
velocity = {{type = "ramp", times = [{DRIVE_TIMES[0]!r}, {DRIVE_TIMES[1]!r}], \
values = [0.0, {DRIVE_OMEGA!r}]}}

[probes.chassis]
quantity = "body"
body = "chassis"

[probes.chassis_height]  # the settlement: what `icada bench` measures errors on
quantity = "body"
body = "chassis"
coordinate = "y"

[probes.sprocket]
quantity = "body"
body = "sprocket"

[probes.carrier]
quantity = "body"
body = "carrier"

[probes.tensioner]
quantity = "force"
item = "tensioner"

[probes.sprocket_torque]
quantity = "contact"
item = "sprocket_teeth"
{idler}
[probes.drive]
quantity = "driver"
item = "sprocket_drive"
{pin}
[probes.energy]
quantity = "energy"
"""
    for i in range(5):
        s += f"\n[probes.spring{i + 1}]\nquantity = \"force\"\nitem = \"spring{i + 1}\"\n"
    return s


def _cut() -> str:
    """The stiff bushing that closes the cut loop, and its probe (model (2))."""
    a, b = CUT_NODES
    return f"""
[forces.cut_spring]
type = "bushing"
first = {{node = {a}}}
second = {{node = {b}}}
stiffness = [{K_CUT!r}, {K_CUT!r}]

[probes.cut_spring]
quantity = "force"
item = "cut_spring"
"""


def scene_text(cut: bool = False, wheels: str | None = None) -> str:
    """The whole ``half_vehicle.toml`` (``cut``: ``half_vehicle_cut.toml``; ``wheels``: the
    wheels' contact kind, default :data:`WHEEL_CONTACT`)."""
    kind = WHEEL_CONTACT if wheels is None else wheels
    omit = f"omit_joints = [\"{CUT_PIN}\"]\n" if cut else ""
    s = HEAD.format(E=E_LINK, rho=RHO_LINK, w=WIDTH, h=HEIGHT, g=-G, omit=omit)
    if cut:
        s = s.replace('name = "half_vehicle"', 'name = "half_vehicle_cut"').replace(
            "(closed loop, 64 pins eliminated)", "(loop cut at 1 pin, 63 eliminated)")
    s += _body("chassis", CHASSIS, CHASSIS_COM)
    s += _body("sprocket", SPROCKET, (0.0, 0.0), float(mt.SPROCKET_PITCH_RADIUS))
    s += _revolute("sprocket_axle", "chassis", _rel((0.0, 0.0), CHASSIS_COM), "sprocket",
                   "[0.0, 0.0]")
    s += "".join(_suspension(i) for i in range(5))
    s += _tensioner() + _contacts(kind) + _drive_and_probes(kind) + (_cut() if cut else "")
    return s + RUN


# model (1): rigid links of Table I [T] (mass, inertia about the pin axis)
LINK = (LINK_MASS, 0.04)
RIGID_HEAD = """# The planar half vehicle of the thesis APC (Hamed 2014 §4.7), model (1): one
# track of 64 rigid links on revolute joints (multipliers), the loop cut at one joint
# and closed by a stiff bushing; chassis, sprocket, road arms and wheels, idler and
# tensioner as half_vehicle.toml.
# Written by samples/vehicle/make_vehicle.py; reasons in docs/vehicle.md §7.

[scene]
name = "half_vehicle_rigid"
description = "thesis APC model (1), rigid links, settle under gravity then drive"

[gravity]
g = [0.0, {g!r}]
"""


def rigid_links(path: Path = HERE / "track_links.h5") -> dict:
    """The rigid counterparts of the flexible links of ``path`` (each at its link's reference
    shape, curved on the arcs): per link the centre of mass ``com (64, 2)`` and the chord angle
    ``angle (64,)`` (its frame), the start and end pins ``start, end (64, 2)``, the belt
    contact's Gauss points ``gauss (64, n, 2)`` in that frame and their contact areas
    ``area (64, n)`` [m²] (shoe width × element size × Gauss weight × |r_x|: the belt's and the
    mesh ground's quadrature, solver.contact.BeltContact)."""
    import numpy as np

    from solver.mesh import Mesh
    from solver.quadrature import gauss_legendre

    mesh = Mesh.load(str(path))
    el, l = mesh.element, mesh.sizes
    e = mesh.e0[mesh.dof_map].reshape(mesh.n_elements, el.n_shape, el.dim)

    def at(xi):  # positions and |r_x| of the links' reference shape at ξ (m,) in [0, 1]
        x = np.zeros((l.size, xi.size, 3))
        x[..., 0] = l[:, None] * xi[None]
        r = np.einsum("eps,esi->epi", el.shape(x, l), e)
        rx = np.einsum("eps,esi->epi", el.shape_derivatives(x, l)[:, :, 0], e)
        return r, np.linalg.norm(rx, axis=-1)

    ends, _ = at(np.array([0.0, 1.0]))
    xi_c, w_c = gauss_legendre(8)  # centroid: a cubic's |r_x| is smooth, 8 points are exact
    rc, sc = at(xi_c)
    com = np.einsum("ep,epi->ei", sc * w_c, rc) / (sc * w_c).sum(1)[:, None]
    chord = ends[:, 1] - ends[:, 0]
    angle = np.arctan2(chord[:, 1], chord[:, 0])
    c, s = np.cos(angle), np.sin(angle)

    def local(r):  # world points (64, m, 2) -> each link's frame
        d = r - com[:, None]
        return np.stack([c[:, None] * d[..., 0] + s[:, None] * d[..., 1],
                         -s[:, None] * d[..., 0] + c[:, None] * d[..., 1]], axis=-1)

    xi_g, w_g = gauss_legendre(BELT_POINTS)
    rg, sg = at(xi_g)
    pins = local(ends)
    return dict(com=com, angle=angle, start=pins[:, 0], end=pins[:, 1], gauss=local(rg),
                area=WIDTH * l[:, None] * w_g[None] * sg)


def _point(p) -> str:
    return f"[{float(p[0])!r}, {float(p[1])!r}]"


def _points(p) -> str:
    return "[" + ", ".join(_point(x) for x in p) + "]"


def _rigid_chain(links: dict) -> str:
    """64 link bodies at the flexible links' centres of mass, framed along their chords, their
    63 revolute joints ("track pin k", link k's end pin to link k+1's start pin) and the stiff
    bushing closing link 64 to link 1: the loop closes on the same pins as the flexible one."""
    s = ""
    for k in range(mt.N_LINKS):
        s += _body(f"link{k + 1}", LINK, tuple(float(x) for x in links["com"][k]),
                   angle=float(links["angle"][k]))
    pt, end = [_point(p) for p in links["start"]], [_point(p) for p in links["end"]]
    for k in range(mt.N_LINKS - 1):
        s += _revolute(f"\"track pin {k + 1}\"", f"link{k + 1}", end[k], f"link{k + 2}",
                       pt[k + 1])
    return s + f"""
[forces.cut_spring]
type = "bushing"
first = {{body = "link{mt.N_LINKS}", point = {end[-1]}}}
second = {{body = "link1", point = {pt[0]}}}
stiffness = [{K_CUT!r}, {K_CUT!r}]

[probes.cut_spring]
quantity = "force"
item = "cut_spring"
"""


def _rigid_contacts(links: dict) -> str:
    """The teeth on the start pins (Table II per pin, as model (3)); the wheels, idler and
    ground on the links' Gauss points of model (3)'s belt and ground quadrature, one table per
    Gauss point with model (3)'s pressure laws [N/m³, N s/m³] weighted by each point's contact
    area [m²]: the point law is then model (3)'s quadrature on the same material points."""
    names = '", "'.join(f"link{k + 1}" for k in range(mt.N_LINKS))
    links_key = f'links = ["{names}"]\n'
    law = f"stiffness = {K_CONTACT!r}\ndamping = {C_CONTACT!r}\n"
    s = (f"\n[contacts.sprocket_teeth]\ntype = \"sprocket\"\nwheels = [\"sprocket\"]\n"
         f"teeth = {mt.N_TEETH!r}\npin_radius = {PIN_RADIUS!r}\n"
         f"tip_radius = {TIP_RADIUS!r}\narc_radius = {ARC_RADIUS!r}\n{law}"
         f"mu = {MU_SPROCKET!r}\nslope = {SLOPE_POINT!r}\n{links_key}"
         f"pins = {_points(links['start'])}\n")
    wheels = '", "'.join([f"wheel{i + 1}" for i in range(5)] + ["idler"])
    kw, cw = contact_pressure_stiffness("wheel")
    kg, cg = contact_pressure_stiffness("ground")
    for j in range(links["area"].shape[1]):
        at = (f"{links_key}pins = {_points(links['gauss'][:, j])}\nweights = ["
              + ", ".join(f"{float(a)!r}" for a in links["area"][:, j]) + "]\n")
        s += (f"\n[contacts.rollers_g{j + 1}]\ntype = \"roller\"\nwheels = [\"{wheels}\"]\n"
              f"stiffness = {kw!r}\ndamping = {cw!r}\nmu = {MU_ROLLER!r}\nslope = {SLOPE!r}\n{at}")
        s += (f"\n[contacts.ground_g{j + 1}]\ntype = \"ground\"\nnormal = [0.0, 1.0]\n"
              f"point = [0.0, {PIN_LINE_Y - GROUND_OFFSET!r}]\noffset = {GROUND_OFFSET!r}\n"
              f"stiffness = {kg!r}\ndamping = {cg!r}\nmu = {MU_GROUND!r}\nslope = {SLOPE!r}\n"
              f"{at}")
    return s


def rigid_scene_text(mesh: Path = HERE / "track_links.h5") -> str:
    """The whole ``half_vehicle_rigid.toml`` (model (1)) from the links of ``mesh``."""
    s = RIGID_HEAD.format(g=-G)
    s += _body("chassis", CHASSIS, CHASSIS_COM)
    s += _body("sprocket", SPROCKET, (0.0, 0.0), float(mt.SPROCKET_PITCH_RADIUS))
    s += _revolute("sprocket_axle", "chassis", _rel((0.0, 0.0), CHASSIS_COM), "sprocket",
                   "[0.0, 0.0]")
    s += "".join(_suspension(i) for i in range(5))
    links = rigid_links(mesh)
    s += _tensioner() + _rigid_chain(links) + _rigid_contacts(links)
    return s + _drive_and_probes(None, pin_force=False) + RUN


def main(outdir: Path = HERE) -> None:
    outdir.mkdir(parents=True, exist_ok=True)
    summary = write_mesh(outdir / "track_links.h5")
    (outdir / "half_vehicle.toml").write_text(scene_text())
    (outdir / "half_vehicle_cut.toml").write_text(scene_text(cut=True))
    (outdir / "half_vehicle_rigid.toml").write_text(rigid_scene_text(outdir / "track_links.h5"))
    print(f"track_links.h5: {summary['n_elements']} links, {summary['n_coordinates']} coordinates,"
          f" {summary['n_dof']} after the pins; half_vehicle.toml, half_vehicle_cut.toml,"
          f" half_vehicle_rigid.toml written to {outdir}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE)
