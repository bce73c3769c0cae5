"""Scene keys on the solver's joint forces, momentum, rigid mesh attachments and axial torques.

References: the static pivot force of a hanging body and cable (their weight), a free-falling
cable's momentum ``m (v0 + g t)``, a cable attached rigidly to a driven hub turning with it (the
ramp's exact angle), and a free beam3d's angular momentum growing at the torque rate.
"""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

from icada.errors import SceneError
from icada.scenes import load_scene
from icada.scenes.builder import build, run

RHO, A, LEN = 1000.0, 1e-4, 0.2  # kg/m³, m², m: the cable's mass is 0.02 kg

CABLE = f"""
[geometry]
type = "straight"
length = {LEN}
n_elements = 2
origin = [0.0, 0.0]
direction = [0.0, -1.0]

[element]
type = "cable2d"

[material]
E = 1e8
rho = {RHO}

[section]
width = 0.01
height = 0.01

[force]
model = "cable-eb"

[integrator]
method = "hht"
step = 1e-3

[output]
t_end = 0.1
n_outputs = 3
"""


def _run(tmp_path, text: str):
    path = tmp_path / "scene.toml"
    path.write_text(textwrap.dedent(text))
    b = build(load_scene(path))
    res = run(b, report=None)
    assert res.success, res.message
    return res


def test_pivot_force_of_a_hanging_body_and_cable_is_their_weight(tmp_path):
    res = _run(tmp_path, CABLE + """
[gravity]
g = [0.0, -9.81]

[bodies.hub]
mass = 0.5
inertia = 0.001
position = [0.0, 0.0]

[joints.pivot]
type = "revolute"
first = {ground = [0.0, 0.0]}
second = "hub"

[joints.hang]
type = "revolute"
first = "hub"
second = {at = "start"}

[probes.pivot]
quantity = "joint_force"
joint = "pivot"
""")
    weight = (0.5 + RHO * A * LEN) * 9.81
    f = res.probes["pivot"]
    # released unstretched, the cable first falls: the pivot holds the hub alone (0.5 g) ...
    np.testing.assert_allclose(f[0], [0.0, 0.5 * 9.81], atol=0.01)
    # ... then the hanging cable's weight too (its axial waves die out in HHT's dissipation):
    # the pivot holds the hub (its second marker) up with the whole weight
    np.testing.assert_allclose(f[1:], np.tile([0.0, weight], (2, 1)), rtol=1e-3, atol=1e-9)


def test_momentum_of_a_falling_cable(tmp_path):
    res = _run(tmp_path, CABLE + """
[gravity]
g = [0.0, -9.81]

[initial]
velocity = [0.3, 0.0]

[probes.p]
quantity = "momentum"
""")
    m = RHO * A * LEN
    t = res.t
    expected = np.stack([m * 0.3 + 0 * t, -m * 9.81 * t], axis=1)
    np.testing.assert_allclose(res.probes["p"][:, :2], expected, atol=1e-12)
    # L_z about the origin: the falling cable's centre at (0.3 t, −L/2 − g t²/2)
    Lz = m * (0.3 * t * (-9.81 * t) - (-LEN / 2 - 4.905 * t**2) * 0.3)
    np.testing.assert_allclose(res.probes["p"][:, 2], Lz, atol=1e-9)


def test_cable_attached_rigidly_turns_with_a_driven_hub(tmp_path):
    stiff = CABLE.replace("E = 1e8", "E = 1e11")  # bending under the spin-up: 1e-4 of L
    res = _run(tmp_path, stiff + """
[bodies.hub]
mass = 0.5
inertia = 0.001

[drivers.hub_x]
body = "hub"
coordinate = "x"
position = 0.0

[drivers.hub_y]
body = "hub"
coordinate = "y"
position = 0.0

[drivers.spin]
body = "hub"
coordinate = "theta"
velocity = {type = "ramp", times = [0.0, 0.05], values = [0.0, 4.0]}

[joints.root]
type = "fixed"
first = "hub"
second = {at = "start"}

[probes.root_angle]
quantity = "body"
body = "hub"
coordinate = "theta"

[probes.tip]
quantity = "position"
at = "end"
""")
    theta = 0.5 * 4.0 * 0.05 + 4.0 * (0.1 - 0.05)  # the ramp's integral at t = 0.1
    np.testing.assert_allclose(res.probes["root_angle"][-1], [theta], rtol=1e-12)
    tip = np.array([np.sin(theta), -np.cos(theta)]) * LEN  # the cable turned with the hub
    np.testing.assert_allclose(res.probes["tip"][-1], tip, atol=5e-4 * LEN)


def test_axial_torque_spins_a_free_beam(tmp_path):
    res = _run(tmp_path, """
[geometry]
type = "straight"
length = 0.5
n_elements = 2

[element]
type = "beam3d"

[material]
E = 1e7
rho = 1000.0

[section]
width = 0.02
height = 0.03

[force]
model = "continuum"

[forces.motor]
type = "axial_torque"
first = {at = "end"}
value = [1e-4]

[probes.L]
quantity = "momentum"

[integrator]
method = "hht"
step = 1e-3

[output]
t_end = 0.2
n_outputs = 3
""")
    np.testing.assert_allclose(res.probes["L"][:, 3], 1e-4 * res.t, atol=1e-6 * 2e-5)
    np.testing.assert_allclose(res.probes["L"][:, :3], 0.0, atol=1e-12)


@pytest.mark.parametrize(
    ("tables", "message"),
    [
        ('[joints.wall]\ntype = "clamp"\nat = "start"\n[probes.f]\nquantity = "joint_force"\n'
         'joint = "wall"\n', "is a joint of the mesh, eliminated"),
        ('[bodies.hub]\nmass = 1.0\ninertia = 1.0\n[joints.j]\ntype = "fixed"\nfirst = "hub"\n'
         'second = {at = "start"}\nangle = 0.2\n', "angle must be 0"),
        ('[joints.j]\ntype = "fixed"\nfirst = {at = "start"}\nsecond = {at = "end"}\n',
         "two points of the mesh are joined by the mesh's own joints"),
        ('[bodies.hub]\nmass = 1.0\ninertia = 1.0\n[forces.t]\ntype = "axial_torque"\n'
         'first = "hub"\nvalue = [1.0]\n', "first of an axial torque is a point of the mesh"),
    ],
)
def test_refusals_are_one_line(tmp_path, tables, message):
    path = tmp_path / "scene.toml"
    path.write_text(CABLE + tables)
    with pytest.raises(SceneError, match=message):
        build(load_scene(path))


BEAM3D = """
[geometry]
type = "straight"
length = 0.5
n_elements = 2

[element]
type = "beam3d"

[material]
E = 1e9
rho = 1000.0

[section]
width = 0.02
height = 0.03

[force]
model = "continuum"

[integrator]
method = "hht"
step = 1e-3

[output]
t_end = 0.2
n_outputs = 3
"""


def test_a_beam_spun_about_its_axis_turns_its_sections(tmp_path):
    w = 2.0  # rad/s about the beam's axis (x), through the origin on it
    res = _run(tmp_path, BEAM3D + f"""
[initial]
angular_velocity = [{w}, 0.0, 0.0]

[probes.section]
quantity = "gradients"
at = "end"

[probes.L]
quantity = "momentum"
""")
    g = res.probes["section"].reshape(-1, 3, 3)  # r_x, r_y, r_z at the free end
    th = w * res.t
    np.testing.assert_allclose(g[:, 0], np.tile([1.0, 0.0, 0.0], (3, 1)), atol=1e-6)
    np.testing.assert_allclose(g[:, 1], np.stack([0 * th, np.cos(th), np.sin(th)], 1), atol=1e-4)
    np.testing.assert_allclose(g[:, 2], np.stack([0 * th, -np.sin(th), np.cos(th)], 1), atol=1e-4)
    m = 1000.0 * 0.5 * 0.02 * 0.03
    Ix = m * (0.02**2 + 0.03**2) / 12  # the box about its axis
    np.testing.assert_allclose(res.probes["L"][0, 3], Ix * w, rtol=1e-12)  # the initial field
    np.testing.assert_allclose(res.probes["L"][:, 3], Ix * w, rtol=1e-5)  # HHT drift 1.5e-6


def test_a_spatial_body_keeps_its_spin(tmp_path):
    res = _run(tmp_path, BEAM3D + """
[bodies.top]
type = "spatial"
mass = 2.0
inertia = [0.1, 0.2, 0.3]
position = [0.0, 1.0, 0.0]
omega = [0.0, 0.0, 3.0]

[probes.L]
quantity = "momentum"
""")
    L = res.probes["L"][:, 3:]  # J ω about the centre of mass (it does not move)
    np.testing.assert_allclose(L[0], [0.0, 0.0, 0.9], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(L, np.tile([0.0, 0.0, 0.9], (3, 1)), rtol=1e-5, atol=1e-12)


@pytest.mark.parametrize(
    ("tables", "message"),
    [
        ("[initial]\nangular_velocity = 2.0\n", "in 3-D"),
        ('[bodies.top]\ntype = "spatial"\nmass = 1.0\ninertia = [1.0, 1.0, 1.0]\nomega = 2.0\n',
         "omega of a spatial body is"),
    ],
)
def test_rates_of_the_wrong_kind_are_refused(tmp_path, tables, message):
    path = tmp_path / "scene.toml"
    path.write_text(BEAM3D + tables)
    with pytest.raises(SceneError, match=message):
        build(load_scene(path))


def test_a_spatial_body_driven_along_x_and_held_in_z(tmp_path):
    res = _run(tmp_path, BEAM3D + """
[gravity]
g = [0.0, 0.0, -9.81]

[joints.wall]
type = "clamp"
at = "start"

[bodies.cart]
type = "spatial"
mass = 2.0
inertia = [0.1, 0.2, 0.3]
position = [0.0, 1.0, 0.0]

[drivers.push]
body = "cart"
coordinate = "x"
velocity = 0.5

[drivers.hold]
body = "cart"
coordinate = "z"
position = 0.0

[probes.cart]
quantity = "body"
body = "cart"

[probes.hold]
quantity = "driver"
item = "hold"
""")
    np.testing.assert_allclose(res.probes["cart"][:, 0], 0.5 * res.t, atol=1e-12)
    np.testing.assert_allclose(res.probes["cart"][:, 2], 0.0, atol=1e-12)
    np.testing.assert_allclose(res.probes["hold"][:, 0], 2.0 * 9.81, rtol=1e-9)  # its weight


def test_driver_coordinates_follow_the_body_kind(tmp_path):
    spatial = '[bodies.top]\ntype = "spatial"\nmass = 1.0\ninertia = [1.0, 1.0, 1.0]\n'
    for tables, message in (
        (spatial + '[drivers.d]\nbody = "top"\ncoordinate = "theta"\nposition = 0.0\n',
         "drivers prescribe its centre of mass x, y or z"),
    ):
        path = tmp_path / "scene.toml"
        path.write_text(BEAM3D + tables)
        with pytest.raises(SceneError, match=message):
            build(load_scene(path))
    path = tmp_path / "planar.toml"
    path.write_text(CABLE + '[bodies.hub]\nmass = 1.0\ninertia = 1.0\n[drivers.d]\nbody = "hub"\n'
                    'coordinate = "z"\nposition = 0.0\n')
    with pytest.raises(SceneError, match="its coordinates are x, y and theta"):
        build(load_scene(path))
