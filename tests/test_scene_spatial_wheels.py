"""Spatial bodies as contact wheels in a 3-D scene (docs/scenes.md): a road wheel on a sprung arm
pressed onto a clamped 3-D cable, once with spatial bodies (spatial revolute joints about z, a
spring-damper between the ground and the arm) and once with planar bodies (planar joints to a
driven frame body, a spring-damper between two planar bodies). The two systems are the same
mechanism in different coordinates and implementations: the wheel's motion and the arm's spring
force agree, and the spatial wheel stays in its plane."""

from __future__ import annotations

import numpy as np
import pytest
import tomllib

from icada.errors import SceneError
from icada.scenes import parse_scene
from icada.scenes.builder import build, run

R = 0.1  # wheel radius [m]
PIVOT, CENTRE = (-0.2, 0.16), (0.0, R - 2e-4)  # arm pivot, the wheel's centre at the start
ARM = (0.5 * (PIVOT[0] + CENTRE[0]), 0.5 * (PIVOT[1] + CENTRE[1]))

HEAD = """[geometry]
type = "straight"
length = 0.6
n_elements = 12
origin = [-0.3, 0.0, 0.0]
[element]
type = "cable3d"
[material]
E = 2.0e11
rho = 1000.0
[section]  # a cable's contact width is then 1 m: the pressure law per metre of cable
A = 5.0e-4
I = 1.0e-7
[force]
model = "cable-eb"
[joints.left]
type = "clamp"
at = "start"
[joints.right]
type = "clamp"
at = "end"
[gravity]
g = [0.0, -9.81, 0.0]
[contacts.tread]
type = "belt"
wheels = ["wheel"]
stiffness = 2.0e8
damping = 1.0e6
mu = 0.3
slope = 1.0e5
points_per_element = 4
[integrator]
method = "hht"
step = 2.0e-3
[output]
t_end = 0.1
n_outputs = 2
[probes.wheel]
quantity = "body"
body = "wheel"
[probes.spring]
quantity = "force"
item = "spring"
"""


def _spatial() -> str:
    return HEAD + f"""
[bodies.arm]
type = "spatial"
mass = 1.0
inertia = [0.002, 0.01, 0.01]
position = [{ARM[0]}, {ARM[1]}, 0.0]
[bodies.wheel]
type = "spatial"
mass = 3.0
inertia = [0.008, 0.008, 0.015]
position = [{CENTRE[0]}, {CENTRE[1]}, 0.0]
radius = {R}
width = 0.08
[joints.pivot]
type = "revolute"
first = {{ground = [{PIVOT[0]}, {PIVOT[1]}, 0.0]}}
second = {{body = "arm", point = [{PIVOT[0] - ARM[0]}, {PIVOT[1] - ARM[1]}, 0.0]}}
axis = [0.0, 0.0, 1.0]
[joints.axle]
type = "revolute"
first = {{body = "arm", point = [{CENTRE[0] - ARM[0]}, {CENTRE[1] - ARM[1]}, 0.0]}}
second = "wheel"
axis = [0.0, 0.0, 1.0]
[forces.spring]
type = "spring_damper"
first = {{ground = [0.0, 0.35, 0.0]}}
second = {{body = "arm", point = [0.05, 0.0, 0.0]}}
stiffness = [2.0e4]
damping = [200.0]
free_length = 0.25
"""


def _planar() -> str:
    return HEAD + f"""
[bodies.frame]
mass = 1.0
inertia = 1.0
[drivers.frame_x]
body = "frame"
coordinate = "x"
position = 0.0
[drivers.frame_y]
body = "frame"
coordinate = "y"
position = 0.0
[drivers.frame_theta]
body = "frame"
coordinate = "theta"
position = 0.0
[bodies.arm]
mass = 1.0
inertia = 0.01
position = [{ARM[0]}, {ARM[1]}]
[bodies.wheel]
mass = 3.0
inertia = 0.015
position = [{CENTRE[0]}, {CENTRE[1]}]
radius = {R}
width = 0.08
[joints.pivot]
type = "revolute"
first = {{body = "frame", point = [{PIVOT[0]}, {PIVOT[1]}]}}
second = {{body = "arm", point = [{PIVOT[0] - ARM[0]}, {PIVOT[1] - ARM[1]}]}}
[joints.axle]
type = "revolute"
first = {{body = "arm", point = [{CENTRE[0] - ARM[0]}, {CENTRE[1] - ARM[1]}]}}
second = "wheel"
[forces.spring]
type = "spring_damper"
first = {{body = "frame", point = [0.0, 0.35]}}
second = {{body = "arm", point = [0.05, 0.0]}}
stiffness = [2.0e4]
damping = [200.0]
free_length = 0.25
"""


def _run(tmp_path, text: str, name: str):
    built = build(parse_scene(tomllib.loads(text), tmp_path / f"{name}.toml"))
    return built, run(built, report=None)


def test_a_spatial_road_wheel_settles_as_the_planar_one(tmp_path):
    bs, rs = _run(tmp_path, _spatial(), "spatial")
    bp, rp = _run(tmp_path, _planar(), "planar")
    assert rs.success and rp.success
    ws, wp = rs.probes["wheel"][-1], rp.probes["wheel"][-1]
    # spatial: [r, u, v, w] and their rates; planar: x, y, θ and rates
    np.testing.assert_allclose(ws[:2], wp[:2], atol=1e-7)
    assert abs(ws[2]) < 1e-9  # in its plane
    np.testing.assert_allclose(ws[9:12], [0.0, 0.0, 1.0], atol=1e-8)  # the axis stays z
    fs, fp = rs.probes["spring"][-1], rp.probes["spring"][-1]
    np.testing.assert_allclose(fs, fp, rtol=1e-5)
    # the compressed spring pushes the arm down: the cable holds the wheel where it started
    assert abs(ws[1] - CENTRE[1]) < 1e-5 and abs(fs).max() > 100.0
    # what pictures draw (solver.results.picture_outputs): the disc in the world frame, from
    # the body's natural coordinates (its angle is the frame's turn about z from the start:
    # atan2 of u; the planar wheel's θ differs here, as the rolling under regularised friction
    # follows the two runs' different step sequences — equal steps give equal angles)
    from solver.results import picture_outputs

    discs = [{d.name: d for d in picture_outputs(b.model)["bodies"]}["wheel"] for b in (bs, bp)]
    state = [(r.t[-1], r.q[-1], r.v[-1]) for r in (rs, rp)]
    assert discs[0].axis == pytest.approx(discs[1].axis, abs=1e-15)
    np.testing.assert_allclose(discs[0].centre(*state[0]), ws[:3], atol=1e-15)
    np.testing.assert_allclose(discs[0].centre(*state[0]), discs[1].centre(*state[1]), atol=1e-7)
    turn = discs[0].angle(*state[0])
    assert turn == pytest.approx(np.arctan2(ws[4], ws[3]), abs=1e-12) and abs(turn) > 1e-4
    assert discs[1].angle(*state[1]) == pytest.approx(wp[2], abs=1e-15)


def test_a_spatial_wheel_needs_a_3d_scene_and_a_radius(tmp_path):
    text = _spatial().replace("radius = 0.1\n", "")
    with pytest.raises(SceneError, match=r"\[bodies.wheel\] is a wheel of \[contacts.tread\]"):
        _run(tmp_path, text, "noradius")


def test_an_axle_drive_turns_spatial_bodies_only(tmp_path):
    text = _planar() + """
[forces.motor]
type = "axle_drive"
first = "arm"
body = "wheel"
damping = [100.0]
value = [-4.0]
"""
    with pytest.raises(SceneError, match=r"\[forces.motor\] an axle drive turns spatial body"):
        _run(tmp_path, text, "planar_drive")
