"""Rigid-link chain pins on the ground (``[contacts.X] type = "ground"`` with ``links``): a link
hinged at one end with its other end's pin on the ground carries half its weight there,
δ = m g / (2 k), and the key's misuse is refused in one line."""

from __future__ import annotations

import pytest

from icada.errors import SceneError
from icada.scenes import load_scene
from icada.scenes.builder import build, run

M, K, G = 18.0, 2e6, 9.81

# a short cable far from the ground: the scene language needs a mesh (docs/scenes.md)
SCENE = """
[geometry]
type = "straight"
length = 0.3
n_elements = 2
origin = [5.0, 1.0]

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

[bodies.link]
mass = 18.0
inertia = 0.04
position = [0.0, 0.0]

[joints.hinge]
type = "revolute"
first = {ground = [-0.075, 0.0]}
second = {body = "link", point = [-0.075, 0.0]}

[contacts.ground]
type = "ground"
links = ["link"]
pin = [0.075, 0.0]
stiffness = 2e6
damping = 1.2e4
mu = 0.3
slope = 1e6
EXTRA
[integrator]
method = "hht"
step = 1e-3
alpha = -0.3

[output]
t_end = 0.1
dt = 0.05
"""


def _scene(tmp_path, extra: str = ""):
    path = tmp_path / "link.toml"
    path.write_text(SCENE.replace("EXTRA", extra))
    return path


def test_a_hinged_link_rests_half_its_weight_on_its_pin(tmp_path):
    b = build(load_scene(_scene(tmp_path)))
    res = run(b, report=None)
    assert res.success, res.message
    x, y, th = res.q[-1][b.model.body_index["link"]]
    # the pin 0.15 m from the hinge sinks δ = (m g / 2) / k; the centre half of it
    assert -2 * y == pytest.approx(M * G / (2 * K), rel=1e-3)


@pytest.mark.parametrize("extra, message", [
    ('width = 0.3\n', "keys width and part do not apply with links"),
    ('points_per_element = 2\n', "give links .* or points_per_element"),
])
def test_misuse_is_refused(tmp_path, extra, message):
    with pytest.raises(SceneError, match=message):
        build(load_scene(_scene(tmp_path, extra)))
