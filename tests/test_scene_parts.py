"""Several flexible parts in one scene: ``[parts.<name>]`` (issue 11).

References: two cable parts joined by a revolute joint between their end markers against the
same chain as one mesh with the pin eliminated (a polyline with a pin corner, ``e = B q``);
the issue's scene (two parts, three bodies, a spring-damper, two contacts, drivers) against the
static weight balance of every part and body (ρ A L g from the tables, in the test); the
results file draws every part; nonsense is refused in one line naming the file and table.
"""

from __future__ import annotations

import numpy as np
import pytest
import tomllib

from icada.errors import SceneError
from icada.scenes import load_scene, parse_scene
from icada.scenes.builder import build, run

G = 9.81
CABLE = """
[element]
type = "cable2d"
[material]
E = 1.0e7
rho = 1000.0
[section]
width = 0.02
height = 0.01
[force]
model = "cable-eb"
"""
RUN = """
[gravity]
g = [0.0, -9.81]
[integrator]
method = "hht"
step = 2.0e-3
newton_tol = 1.0e-10
[output]
t_end = 0.16
n_outputs = 5
"""
ONE_MESH = """
[geometry]
type = "polyline"
points = [[0.0, 0.0], [0.4, 0.0], [0.8, 0.0]]
n_per_segment = 2
corner = "pin"
""" + CABLE + RUN + """
[joints.root]
type = "pin"
at = "start"
[probes.tip]
quantity = "position"
at = "end"
"""
SECOND = CABLE.replace("\n[", "\n[parts.b.")  # the same tables for the second part
TWO_PARTS = """
[geometry]
type = "straight"
length = 0.4
n_elements = 2
""" + CABLE + RUN + """
[joints.root]
type = "pin"
at = "start"
[parts.b.geometry]
type = "straight"
length = 0.4
n_elements = 2
origin = [0.4, 0.0]
""" + SECOND + """
[joints.mid]
type = "revolute"
first = {at = "end"}
second = {part = "b", at = "start"}
[probes.tip]
quantity = "position"
part = "b"
at = "end"
[probes.start_b]
quantity = "position"
part = "b"
at = "start"
[probes.end_a]
quantity = "position"
at = "end"
"""


def test_second_part_is_validated_by_the_first_parts_tables():
    assert SECOND.startswith('\n[parts.b.element]\ntype = "cable2d"\n[parts.b.material]')
    s = load_scene_text(TWO_PARTS)
    (b,) = s.parts
    assert (b.name, b.element, b.geometry.origin, b.material["rho"]) == ("b", "cable2d",
                                                                         (0.4, 0.0), 1000.0)
    assert s.probes[0].part == "b" and s.probes[0].location.part == "b"
    assert s.system.joints["mid"]["second"].location.part == "b"


def load_scene_text(text: str, path: str = "parts.toml"):
    return parse_scene(tomllib.loads(text), path)


def test_two_parts_joined_by_a_revolute_joint_equal_one_mesh_with_the_pin_eliminated():
    one, two = build(load_scene_text(ONE_MESH)), build(load_scene_text(TWO_PARTS))
    assert two.q0.size == one.q0.size + 2  # the doubled middle node, held by a multiplier
    assert two.n_constraints_eliminated == one.n_constraints_eliminated - 2 == 2  # the root pin
    assert [name for name, *_ in two.parts] == ["b"]
    r1, r2 = run(one), run(two)
    assert r1.success and r2.success
    tip1, tip2 = r1.probes["tip"], r2.probes["tip"]
    drop = abs(tip1[-1, 1])
    assert drop > 0.05  # the chain swings down
    np.testing.assert_allclose(tip2, tip1, atol=1e-10 * drop)  # measured 4e-15 (round-off)
    # the joint holds the parts together
    np.testing.assert_allclose(r2.probes["start_b"], r2.probes["end_a"], atol=1e-10)


ISSUE = """
[geometry]
type = "straight"
length = 0.4
n_elements = 2
""" + CABLE + """
[gravity]
g = [0.0, -9.81]
[parts.belt.geometry]
type = "straight"
length = 0.4
n_elements = 2
origin = [0.6, 0.0]
[parts.belt.element]
type = "cable2d"
[parts.belt.material]
E = 2.0e7
rho = 2000.0
[parts.belt.section]
width = 0.03
height = 0.01
[parts.belt.force]
model = "cable-eb"
[bodies.hub]
mass = 0.2
inertia = 1.0e-3
position = [1.5, 0.5]
gravity = false
[bodies.weight]
mass = 0.1
inertia = 1.0e-4
position = [1.5, 0.3]
[bodies.bob]
mass = 0.05
inertia = 1.0e-5
position = [1.5, 0.25]
[drivers.hub_x]
body = "hub"
coordinate = "x"
position = 1.5
[drivers.hub_y]
body = "hub"
coordinate = "y"
position = 0.5
[forces.spring]
type = "spring_damper"
first = "hub"
second = "weight"
stiffness = [300.0]
damping = [13.4]
[joints.hang]
type = "revolute"
first = "weight"
second = {body = "bob", point = [0.0, 0.05]}
[contacts.floor]
type = "ground"
stiffness = 1.0e6
damping = 50.0
mu = 0.3
slope = 1.0e3
point = [0.0, FLOOR]
offset = 0.005
[contacts.shelf]
type = "ground"
part = "belt"
stiffness = 1.0e6
damping = 50.0
mu = 0.3
slope = 1.0e3
point = [0.0, SHELF]
offset = 0.005
[integrator]
method = "hht"
step = 2.0e-3
[output]
t_end = 0.3
n_outputs = 4
[probes.floor]
quantity = "contact"
item = "floor"
[probes.shelf]
quantity = "contact"
item = "shelf"
[probes.hub_y]
quantity = "driver"
item = "hub_y"
[probes.spring]
quantity = "force"
item = "spring"
[probes.belt_end]
quantity = "displacement"
part = "belt"
at = "end"
[probes.bob]
quantity = "body"
body = "bob"
"""


def _issue_scene() -> str:
    """Each cable starts at the penetration that carries its weight (k δ b = ρ A g per metre),
    so its floor holds it from the start; the weight and the bob start with the spring
    unstretched and settle (critically damped, ω = √(k/m) = 44.7 rad/s)."""
    floor = -0.005 + 1000.0 * 2e-4 * G / (1e6 * 0.02)
    shelf = -0.005 + 2000.0 * 3e-4 * G / (1e6 * 0.03)
    return ISSUE.replace("FLOOR", repr(floor)).replace("SHELF", repr(shelf))


def test_two_parts_three_bodies_a_spring_two_contacts_and_drivers_balance_their_weight():
    b = build(load_scene_text(_issue_scene()))
    system = b.model
    assert len(system.models) == 2 and len(system.bodies) == 3 and len(system.contacts) == 2
    # the shelf acts on the second part, the floor on the first
    assert system.item("shelf").mesh is system.models[1].mesh
    assert system.item("floor").mesh is system.models[0].mesh
    r = run(b)
    assert r.success, r.message
    first, belt = G * 1000.0 * 2e-4 * 0.4, G * 2000.0 * 3e-4 * 0.4  # ρ A L g [N]
    hung = G * (0.1 + 0.05)
    floor, shelf = r.probes["floor"][-1], r.probes["shelf"][-1]
    assert floor[1] == pytest.approx(first, rel=1e-6)
    assert shelf[1] == pytest.approx(belt, rel=1e-6)  # its own ρ and section
    assert r.probes["spring"][-1, 0] == pytest.approx(hung, rel=1e-3)
    # every weight is carried by the floors and the driven hub
    total = floor[1] + shelf[1] + r.probes["hub_y"][-1, 0]
    assert total == pytest.approx(first + belt + hung, rel=1e-4)
    assert abs(r.probes["hub_y"][1, 0] - hung) > 1e-2 * hung  # it was moving on the way
    assert np.abs(r.probes["belt_end"]).max() < 1e-6
    from icada.commands.simulate import scene_probe_info

    info = scene_probe_info(b.scene, 2)["bob"]
    assert len(info["components"]) == r.probes["bob"].shape[1] == 6 and info["unit"]


def test_the_results_file_draws_every_part(tmp_path):
    from icada.cli import main
    from icada.viz.data import load_run
    from icada.viz.render import render_configurations

    scene = tmp_path / "two.toml"
    # the end of part b shaken: its prescribed b(t) must reach the pictures
    shake = ('[parts.b.joints.shake]\ntype = "prescribed"\nat = "end"\n'
             'y = {type = "sine", amplitude = 0.01, frequency = 20.0}\n')
    scene.write_text(TWO_PARTS.replace("t_end = 0.16", "t_end = 0.02") + shake)
    out = tmp_path / "two.h5"
    assert main(["simulate", str(scene), "-o", str(out), "-q"]) == 0
    r = load_run(out)
    (part,) = r.parts
    assert part.name == "b" and part.mesh.n_elements == 2 and r.mesh.n_elements == 2
    assert part.e.shape == (r.times.size, part.mesh.n_coordinates)
    # each part's tip (its last node's r) is what its probe recorded
    np.testing.assert_allclose(part.e[:, -4:-2], r.probes["tip"][1], atol=1e-12)
    np.testing.assert_allclose(r.e[:, -4:-2], r.probes["end_a"][1], atol=1e-12)
    np.testing.assert_allclose(part.e[:, -3], 0.01 * np.sin(40.0 * np.pi * r.times), atol=1e-15)
    assert main(["plot", str(out), "-o", str(tmp_path / "two.png"), "--field", "uy", "-q"]) == 0
    both = render_configurations(r.mesh, [r.e[-1]], "uy", window_size=(200, 120),
                                 parts=[(part.mesh, [part.e[-1]])])
    first = render_configurations(r.mesh, [r.e[-1]], "uy", window_size=(200, 120))
    assert np.abs(both.astype(int) - first.astype(int)).sum() > 0  # the second part is drawn
    assert main(["plot", str(out), "-o", str(tmp_path / "two.gif"), "--max-frames", "2",
                 "-q"]) == 0
    import meshio

    vtu = tmp_path / "two.vtu"
    assert main(["export", str(out), "-o", str(vtu), "--samples", "2", "-q"]) == 0
    m = meshio.read(vtu)
    part_of = m.point_data["part"]
    assert part_of.shape == (2 * 2 * 2,) and set(part_of) == {0.0, 1.0}  # 2 elements × 2 points
    # the last point of part b is its tip
    np.testing.assert_allclose(m.points[part_of == 1][-1, :2], r.probes["tip"][1][-1],
                               atol=1e-12)


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        (lambda t: t.replace('part = "b"\nat = "end"', 'part = "c"\nat = "end"'),
         "[probes.tip] part = 'c' names no [parts.c] table (parts: b)"),
        (lambda t: t.replace('{part = "b", at = "start"}', '{part = "bb", at = "start"}'),
         "[joints.mid] [second] part = 'bb' names no [parts.bb] table (did you mean 'b'?)"),
        (lambda t: t.replace("[parts.b.geometry]\ntype", "[parts.b.geom]\ntype"),
         "missing required table [parts.b.geometry]"),
        (lambda t: t.replace("rho = 1000.0\n[parts.b.section]", "rh0 = 1.0\n[parts.b.section]"),
         "[parts.b.material] unknown key 'rh0' (did you mean 'rho'?)"),
        (lambda t: t.replace('[parts.b.element]\ntype = "cable2d"',
                             '[parts.b.element]\ntype = "cable3d"'),
         "[parts.b.element] type 'cable3d' is 3-D, the first part ([element]) is 2-D"),
        (lambda t: t + '[parts.b.joints.hinge]\ntype = "revolute"\nfirst = "x"\nsecond = "y"\n',
         "[parts.b.joints.hinge] type 'revolute' joins markers"),
        (lambda t: t + '[parts.b.joints.hold]\ntype = "pin"\nat = "middle"\n',
         "[parts.b.joints.hold] at = 'middle' is not one of start, end"),
        (lambda t: t + "[bodies.b]\nmass = 1.0\ninertia = 1.0\n",
         "[parts.b] the name 'b' is also a [bodies.b] table"),
        (lambda t: t + '[loads.push]\ntype = "force"\npart = "a"\nat = "end"\nvalue = [1.0, 0.0]\n',
         "[loads.push] part = 'a' names no [parts.a] table"),
        (lambda t: t + '[contacts.floor]\ntype = "ground"\nstiffness = 1e5\npart = "x"\n',
         "[contacts.floor] part = 'x' names no [parts.x] table (parts: b)"),
        (lambda t: t.replace('method = "hht"\nstep = 2.0e-3', 'method = "static"'),
         "method 'static' does not take bodies, drivers, forces, contacts or parts"),
    ],
)
def test_nonsense_is_refused_in_one_line(change, expected):
    with pytest.raises(SceneError) as info:
        load_scene_text(change(TWO_PARTS))
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith("parts.toml:") and expected in msg, msg


def test_a_part_declared_twice_and_an_index_outside_a_part_are_refused(tmp_path):
    scene = tmp_path / "twice.toml"
    scene.write_text(TWO_PARTS + '[parts.b.geometry]\ntype = "straight"\n')
    with pytest.raises(SceneError, match=r"twice.toml: not valid TOML: .*parts"):
        load_scene(scene)
    bad = TWO_PARTS.replace('part = "b"\nat = "end"', 'part = "b"\nnode = 7')
    with pytest.raises(SceneError, match=r"\[probes.tip\] node 7 is not in the mesh \(0..2\)"):
        build(load_scene_text(bad))
    bad = TWO_PARTS + '[parts.b.joints.hold]\ntype = "pin"\nnode = 9\n'
    with pytest.raises(SceneError, match=r"\[parts.b.joints.hold\] node 9 is not in the mesh"):
        build(load_scene_text(bad))
    bad = TWO_PARTS.replace("origin = [0.4, 0.0]", "origin = [0.4, 0.0]\nn_per_segment = 2")
    with pytest.raises(SceneError, match=r"\[parts.b.geometry\] key 'n_per_segment' does not "
                       "apply to type 'straight'"):
        load_scene_text(bad)
