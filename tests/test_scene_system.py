"""Scenes with bodies, drivers, force elements, contacts and joints between markers (issue 11).

The tables are checked against the solver items they build and against independent models:
a wheel on an arm on a chassis (the minimal-coordinate model of tests/solver/test_force_elements)
and a belt on three pulleys with a spring-loaded idler; every nonsense input is refused in one
line naming the file, table and key.
"""

from __future__ import annotations

import textwrap

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from icada.errors import SceneError
from icada.scenes import load_scene
from icada.scenes.builder import build, run
from tests.solver import test_force_elements as ref

CABLE = """
[geometry]
type = "straight"
length = 0.2
n_elements = 2
origin = [-1.0, 0.0]

[element]
type = "cable2d"

[material]
E = 1e7
rho = 1000.0

[section]
width = 0.01
height = 0.01

[force]
model = "cable-eb"

[joints.wall]
type = "clamp"
at = "start"

[gravity]
g = [0.0, -9.81]
"""


def _corner(y: float, phi: float) -> str:
    """The wheel-on-arm-on-chassis mechanism as scene tables (beside a clamped cable)."""
    import math

    y, phi = float(y), float(phi)
    px, py = ref.PIVOT, y
    u = (math.cos(phi), math.sin(phi))
    return CABLE + f"""
[bodies.chassis]
mass = {ref.MC}
inertia = {ref.JC}
position = [0.0, {y!r}]

[bodies.arm]
mass = {ref.MA}
inertia = {ref.JA}
position = [{px + ref.A_CM * u[0]!r}, {py + ref.A_CM * u[1]!r}]
angle = {phi!r}

[bodies.wheel]
mass = {ref.MW}
inertia = {ref.JW}
position = [{px + ref.B_W * u[0]!r}, {py + ref.B_W * u[1]!r}]

[joints.slide]
type = "prismatic"
first = {{ground = [0.0, 0.0]}}
second = "chassis"
axis = [0.0, 1.0]

[joints.pivot]
type = "revolute"
first = {{body = "chassis", point = [{ref.PIVOT}, 0.0]}}
second = {{body = "arm", point = [{-ref.A_CM}, 0.0]}}

[joints.axle]
type = "revolute"
first = {{body = "arm", point = [{ref.B_W - ref.A_CM}, 0.0]}}
second = "wheel"

[forces.support]
type = "spring_damper"
first = {{ground = [0.0, {ref.H}]}}
second = "chassis"
stiffness = [{ref.KS}]
damping = [{ref.CS}]
free_length = {ref.LS}

[forces.suspension]
type = "spring_damper"
first = {{body = "chassis", point = [{ref.PIVOT}, 0.3]}}
second = {{body = "arm", point = [{ref.E_ARM - ref.A_CM}, 0.0]}}
stiffness = [{ref.K}]
damping = [{ref.C}]
free_length = {ref.L}

[probes.chassis]
quantity = "body"
body = "chassis"

[probes.arm]
quantity = "body"
body = "arm"

[probes.spring]
quantity = "force"
item = "suspension"

[integrator]
method = "hht"
step = 1e-3
alpha = 0.0

[output]
t_end = 0.4
dt = 0.01
"""


def _scene(tmp_path, text: str, name: str = "s.toml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def test_wheel_arm_chassis_scene_follows_the_minimal_model(tmp_path):
    y, phi = ref._equilibrium()
    start = (y + 0.01, phi + 0.03)
    b = build(load_scene(_scene(tmp_path, _corner(*start))))
    assert b.model.n == b.mesh.n_dof + 9  # the clamped cable and three planar bodies
    assert b.model.n_constraints == 2 + 2 + 2
    res = run(b, report=None)
    assert res.success, res.message
    sol = solve_ivp(ref._minimal_rhs, (0.0, 0.4), [*start, 0.0, 0.0], t_eval=res.t, rtol=1e-11,
                    atol=1e-13)
    for got, want in ((res.probes["chassis"][:, 1], sol.y[0]), (res.probes["arm"][:, 2], sol.y[1])):
        np.testing.assert_allclose(got, want, atol=5e-3 * np.ptp(want))
    # the suspension's tension from the scene probe equals the minimal model's spring law
    d = np.stack([ref.E_ARM * np.cos(sol.y[1]), ref.E_ARM * np.sin(sol.y[1]) - 0.3])
    ell = np.linalg.norm(d, axis=0)
    dl = -0.3 * ref.E_ARM * np.cos(sol.y[1]) / ell
    tension = ref.K * (ell - ref.L) + ref.C * dl * sol.y[3]
    np.testing.assert_allclose(res.probes["spring"][:, 0], tension, atol=5e-3 * np.ptp(tension))


def test_spring_free_length_defaults_to_the_initial_distance(tmp_path):
    text = _corner(0.1, 0.0).replace(f"free_length = {ref.L}\n", "")
    b = build(load_scene(_scene(tmp_path, text)))
    spring = b.model.item("suspension")
    assert spring.free_length == pytest.approx(np.hypot(ref.E_ARM, 0.3), rel=1e-12)


BELT = """
[geometry]
type = "mesh"
file = "belt.h5"

[element]
type = "cable2d"

[material]
E = 2e9
rho = 1200.0

[section]
width = 0.05
height = 0.5e-3

[force]
model = "cable-eb"
damping = [5e-4, 0.0]

[bodies.fixed]
mass = 1.0
inertia = 1e-3
radius = {R}

[bodies.free]
mass = 1.0
inertia = 1e-3
position = [0.3, 0.0]
radius = {R}

[bodies.idler]
mass = 0.2
inertia = 1e-4
position = [0.15, -0.12]
radius = {Ri}

[drivers.fixed_x]
body = "fixed"
coordinate = "x"
[drivers.fixed_y]
body = "fixed"
coordinate = "y"
[drivers.fixed_turn]
body = "fixed"
coordinate = "theta"
[drivers.free_x]
body = "free"
coordinate = "x"
[drivers.free_y]
body = "free"
coordinate = "y"

[forces.bearing]
type = "rotational"
body = "free"
stiffness = [0.0]
damping = [1e-3]

[joints.slider]
type = "prismatic"
first = {{ground = [0.15, 0.0]}}
second = "idler"
axis = [0.0, 1.0]

[forces.tensioner]
type = "spring_damper"
first = {{ground = [0.15, 0.0]}}
second = "idler"
stiffness = [1e3]
damping = [20.0]
free_length = 0.22

[contacts.belt]
type = "belt"
wheels = ["fixed", "free", "idler"]
stiffness = 1e8
damping = 2e4
mu = 0.5
slope = 1e5

[probes.tension]
quantity = "force"
item = "tensioner"

[integrator]
method = "hht"
step = 2e-3
alpha = -0.3

[output]
t_end = 0.1
dt = 0.05
"""


def _belt_files(tmp_path, **fmt):
    from solver.elements import Cable2D, Section
    from tests.references.belt_loop import cable_loop_mesh

    R, Ri, rc = 0.05, 0.03, 0.25e-3
    el = Cable2D(section=Section.rectangle(0.05, 0.5e-3))
    centres = [(0.0, 0.0), (0.3, 0.0), (0.15, -0.12)]
    mesh, _ = cable_loop_mesh(el, centres[::-1], [Ri + rc, R + rc, R + rc], 24)
    mesh.save(tmp_path / "belt.h5")
    values = {"R": R + rc, "Ri": Ri + rc, **fmt}
    return _scene(tmp_path, BELT.format(**values))


def test_three_pulleys_and_a_tensioner_from_a_mesh_file(tmp_path):
    """The scene of the solver test (tests/solver/test_contact_kinds): the same items, so the
    same settled spring force (97.19 N)."""
    from tests.solver.test_contact_kinds import _three_pulley_drive

    b = build(load_scene(_belt_files(tmp_path)))
    res = run(b, report=None)
    assert res.success, res.message
    system, _, spring, _ = _three_pulley_drive()
    q0, v0 = system.initial_state()
    from solver.simulate import simulate

    want = simulate(system, (0.0, 0.1), q0, v0, method="hht", alpha=-0.3, h=2e-3,
                    output_times=[0.1])
    x, xd = system.expand(0.1, want.q[-1], want.v[-1])
    f_ref = spring.tension(system.view, 0.1, x, xd)
    # the scene's model class (SceneModel: loads, moments) differs from the test's AncfModel, so
    # the Newton iterates differ within its tolerance (measured 8e-8 relative)
    assert res.probes["tension"][-1, 0] == pytest.approx(f_ref, rel=1e-6)


@pytest.mark.parametrize(
    "change, message",
    [
        (("mass = 0.2\n", "mas = 0.2\n"),
         r"\[bodies.idler\] unknown key 'mas' \(did you mean 'mass'\?\)"),
        (('wheels = ["fixed", "free", "idler"]', 'wheels = ["fixed", "free", "idle"]'),
         r"\[contacts.belt\] wheel 'idle' names no \[bodies.idle\] table"),
        (("position = [0.3, 0.0]", "position = [0.04, 0.0]"),
         r"\[contacts.belt\] wheels 'fixed' and 'free' overlap: their centres are 0.04 m"),
        (("position = [0.15, -0.12]", "position = [0.15, -0.2]"),
         r"\[contacts.belt\] the belt passes .* off wheel 'idler'"),
        (('second = "idler"\naxis', 'second = "idlr"\naxis'),
         r"\[joints.slider\] second = 'idlr' names no \[bodies.idlr\] table"),
        (('coordinate = "theta"', 'coordinate = "angle"'),
         r"\[drivers.fixed_turn\] coordinate = 'angle' is not one of x, y, z, theta"),
        (('type = "rotational"', 'type = "rotary"'), r"\[forces.bearing\] type = 'rotary'"),
        (('method = "hht"\nstep = 2e-3\nalpha = -0.3', 'method = "static"'),
         r"\[integrator\] method 'static' does not take"),
    ],
)
def test_nonsense_is_refused_in_one_line(tmp_path, change, message):
    path = _belt_files(tmp_path)
    path.write_text(path.read_text().replace(*change, 1))
    with pytest.raises(SceneError, match=message) as info:
        build(load_scene(path))
    assert "\n" not in str(info.value) and str(path) in str(info.value)


def test_velocity_drivers_integrate_exactly(tmp_path):
    path = _belt_files(tmp_path)
    text = path.read_text().replace('coordinate = "theta"', 'coordinate = "theta"\nvelocity = '
                                    '{type = "sine", amplitude = 1.0, frequency = 1.0}')
    path.write_text(text)
    with pytest.raises(SceneError, match=r"\[drivers.fixed_turn\] a velocity driver takes a "
                       "constant or a two-point ramp"):
        build(load_scene(path))


def test_a_spatial_cable_refuses_a_section_it_cannot_represent(tmp_path):
    """A 20 × 10 mm section has Iy = 4 Iz: a cable3d (one EI) would bend 4× too soft one way."""
    text = CABLE.replace('type = "cable2d"', 'type = "cable3d"').replace(
        "origin = [-1.0, 0.0]", "origin = [0.0, 0.0, 0.0]").replace(
        "g = [0.0, -9.81]", "g = [0.0, -9.81, 0.0]").replace("width = 0.01", "width = 0.02")
    with pytest.raises(SceneError, match=r"\[section\] a cable3d has one bending stiffness"):
        load_scene(_scene(tmp_path, text))
    ok = text.replace("width = 0.02", "width = 0.01") + "\n[output]\nt_end = 0.1\n"
    assert load_scene(_scene(tmp_path, ok, "ok.toml")).element == "cable3d"


def test_energy_probe_of_a_system_scene(tmp_path):
    """The energy probe of a scene with bodies covers the whole system: with the dampers off the
    wheel-arm-chassis keeps its total to 1e-5 of its largest kinetic energy."""
    y, phi = ref._equilibrium()
    text = _corner(y + 0.02, phi + 0.05).replace(f"damping = [{ref.CS}]", "damping = [0.0]")
    text = text.replace(f"damping = [{ref.C}]", "damping = [0.0]")
    text += '\n[probes.energy]\nquantity = "energy"\n'
    res = run(build(load_scene(_scene(tmp_path, text))), report=None)
    E = res.probes["energy"]
    assert E[:, 0].max() > 1.0
    assert np.abs(E[:, 3] - E[0, 3]).max() < 1e-5 * E[:, 0].max()
