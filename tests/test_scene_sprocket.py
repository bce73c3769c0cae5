"""Scene tables ``[contacts.NAME] type = "sprocket"`` and ``"roller"``: a short chain lying on a
driven sprocket is carried by its teeth, a roller holds a rigid link up, and impossible or
contradictory tables are refused in one line (exit 2 from the command line)."""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest

from icada.cli import main
from icada.errors import SceneError
from icada.scenes import load_scene
from icada.scenes.builder import build, run

RS, P = 0.245326, 2 * 0.245326 * math.sin(math.pi / 10)  # pitch radius, chain pitch [m]
OMEGA, T_END = -2.0, 0.1  # clockwise: the top of the sprocket moves to +x

TEETH = """
[contacts.teeth]
type = "sprocket"
wheels = ["sprocket"]
teeth = 10
pin_radius = 0.0232
tip_radius = 0.2605
arc_radius = 0.035
stiffness = 2e6
damping = 5e3
mu = 0.15
slope = 1e6
"""


def _chain(pitch: float = P, contact: str = TEETH) -> str:
    """Eight cable links of one pitch lying across the top of a sprocket turned at ω."""
    return f"""
[geometry]
type = "straight"
length = {8 * pitch!r}
n_elements = 8
origin = [{-4 * pitch!r}, {RS!r}]

[element]
type = "cable2d"

[material]
E = 2e9
rho = 7800.0

[section]
width = 0.05
height = 0.01

[force]
model = "cable-eb"

[gravity]
g = [0.0, -9.81]

[bodies.sprocket]
mass = 20.0
inertia = 0.5
radius = {RS!r}

[drivers.spin]
body = "sprocket"
coordinate = "theta"
velocity = {OMEGA!r}

[drivers.hold_x]
body = "sprocket"
coordinate = "x"

[drivers.hold_y]
body = "sprocket"
coordinate = "y"
{contact}
[probes.torque]
quantity = "contact"
item = "teeth"

[integrator]
method = "hht"
step = 1e-3
alpha = -0.3

[output]
t_end = {T_END!r}
dt = 0.05
"""


def _scene(tmp_path, text: str):
    p = tmp_path / "s.toml"
    p.write_text(textwrap.dedent(text))
    return p


def test_a_chain_on_a_driven_sprocket_is_carried_by_its_teeth(tmp_path):
    """The pin seated in the top gap follows the gap round: after the sprocket turned by
    a = |ω| t it is still in that gap, less than the flank travel s behind its centre
    (x ≥ R_s sin a − s), below the tips."""
    b = build(load_scene(_scene(tmp_path, _chain())))
    contact = b.model.item("teeth")
    assert len(contact.points) == 9  # 8 link starts and the open chain's end
    k = (contact.wheels[0].phase - math.pi / 2) / (2 * math.pi / 10)
    assert k == pytest.approx(round(k), abs=1e-9)  # a gap on top, under the middle pin
    res = run(b, report=None)
    assert res.success, res.message
    e = b.model.model.coordinates(T_END, res.q[-1][b.model.mesh_slice])[0]
    top = e.reshape(-1, 4)[4, :2]  # node 4 (r, r_x per node): the pin that started on top
    a, travel = abs(OMEGA) * T_END, contact.wheels[0].flank_travel
    assert travel < 0.25 * RS * math.sin(a)
    assert RS * math.sin(a) - travel <= top[0] <= RS * math.sin(a)
    assert RS - 1e-3 <= np.hypot(*top) <= contact.wheels[0].tip_radius  # in the gap


def test_a_roller_holds_a_rigid_link_up(tmp_path):
    """A rigid link on a roller through its pin (``links`` and ``pin``): at rest the roller
    carries its weight, the pin F/k inside the roller's radius."""
    text = _chain(contact="""
[bodies.link]
mass = 18.0
inertia = 0.04
position = [2.0, 0.5]

[bodies.roller]
mass = 30.0
inertia = 1.0
position = [2.0, 0.1]
radius = 0.4
gravity = false

[drivers.roller_x]
body = "roller"
coordinate = "x"

[drivers.roller_y]
body = "roller"
coordinate = "y"

[joints.upright]
type = "prismatic"
first = {ground = [2.0, 0.0]}
second = "link"
axis = [0.0, 1.0]

[contacts.wheel]
type = "roller"
wheels = ["roller"]
links = ["link"]
pin = [0.0, 0.0]
stiffness = 2e6
damping = 1.2e4
""" + TEETH)  # critically damped: settled to 1e-5 by 0.06 s
    b = build(load_scene(_scene(tmp_path, text), {"output.t_end": 0.06, "output.dt": 0.03}))
    res = run(b, report=None)
    assert res.success, res.message
    y = res.q[-1][b.model.body_index["link"][1]]
    assert 0.5 - y == pytest.approx(18.0 * 9.81 / 2e6, rel=1e-3)


@pytest.mark.parametrize("change, message", [
    ("pitch", r"\[contacts.teeth\] wheel 'sprocket': chain pitch 0.17 m does not fit 10 teeth"),
    ("teeth", "type 'sprocket' needs key 'teeth'"),
    ("arc", "arc_radius 0.02 m must exceed the pin radius 0.0232 m"),
    ("both", "give links .* or points_per_element"),
    ("pin", "key 'pin' applies with links"),
    ("link", "link 'shoe' names no \\[bodies.shoe\\] table"),
])
def test_nonsense_is_refused_in_one_line(tmp_path, capsys, change, message):
    contact = {
        "teeth": TEETH.replace("teeth = 10\n", ""),
        "arc": TEETH.replace("arc_radius = 0.035", "arc_radius = 0.02"),
        "both": TEETH + 'links = ["sprocket"]\npoints_per_element = 2\n',
        "pin": TEETH + "pin = [0.0, 0.1]\n",
        "link": TEETH + 'links = ["shoe"]\n',
    }.get(change, TEETH)
    path = _scene(tmp_path, _chain(0.17 if change == "pitch" else P, contact))
    with pytest.raises(SceneError, match=message):
        build(load_scene(path))
    out = tmp_path / "r.h5"
    assert main(["simulate", str(path), "-o", str(out), "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("icada: error: ") and not out.exists()
