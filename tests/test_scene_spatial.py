"""Spatial rigid bodies in 3-D scenes: ``[bodies.X] type = "spatial"`` and the spatial joints.

Reference: a rigid pendulum about a tilted axis against its one-degree-of-freedom equation in
the joint angle, ``I_a θ̈ = a·(ρ(θ) × m g)`` with ``ρ(θ)`` the pivot-to-centre vector turned about
the axis (scipy, written here); a ball joint keeps the pivot point fixed; nonsense is refused
in one line.
"""

from __future__ import annotations

import numpy as np
import pytest
import tomllib
from scipy.integrate import solve_ivp

from icada.errors import SceneError
from icada.scenes import parse_scene
from icada.scenes.builder import build, run

M, J = 2.0, np.diag([0.01, 0.02, 0.03])  # kg, kg·m² about the world axes at rest
G = np.array([0.0, 0.0, -9.81])
SCENE = """[geometry]
type = "straight"
length = 0.2
n_elements = 1
origin = [0.0, 1.0, 0.0]
[element]
type = "cable3d"
[material]
E = 1.0e7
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
g = [0.0, 0.0, -9.81]
[bodies.rod]
type = "spatial"
mass = 2.0
inertia = [0.01, 0.02, 0.03]
position = [0.3, 0.0, 0.0]
[joints.hinge]
type = "revolute"
first = {ground = [0.0, 0.0, 0.0]}
second = {body = "rod", point = [-0.3, 0.0, 0.0]}
axis = [0.0, 1.0, 0.4]
[integrator]
method = "hht"
step = 1.0e-3
newton_tol = 1.0e-12
[output]
t_end = 0.6
n_outputs = 7
[probes.rod]
quantity = "body"
body = "rod"
[probes.momentum]
quantity = "momentum"
"""


def _scene(text: str = SCENE):
    return parse_scene(tomllib.loads(text), "spatial.toml")


def _rodrigues(a: np.ndarray, th: float) -> np.ndarray:
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


def _one_dof(a: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Centre of mass ``(k, 3)`` of the pendulum turning about the axis ``a`` through the
    pivot: ``I_a θ̈ = a·(ρ(θ) × m g)``, ``I_a = a·J a + m |ρ|²``."""
    rho0 = np.array([0.3, 0.0, 0.0])
    Ia = a @ J @ a + M * rho0 @ rho0

    def rhs(t, y):
        return [y[1], a @ np.cross(_rodrigues(a, y[0]) @ rho0, M * G) / Ia]

    ref = solve_ivp(rhs, (0.0, times[-1]), [0.0, 0.0], t_eval=times, rtol=1e-11, atol=1e-12)
    return np.array([_rodrigues(a, th) @ rho0 for th in ref.y[0]]), ref.y[0]


def test_pendulum_about_a_tilted_axis_follows_the_one_dof_equation():
    b = build(_scene())
    r = run(b)
    assert r.success, r.message
    a = np.array([0.0, 1.0, 0.4]) / np.linalg.norm([0.0, 1.0, 0.4])
    com_ref, angle = _one_dof(a, np.asarray(b.times))
    com = r.probes["rod"][:, :3]  # r, then the frame u, v, w, then the rates
    swing = np.linalg.norm(com_ref - com_ref[0], axis=1).max()
    assert swing > 0.1
    assert np.abs(com - com_ref).max() < 2e-3 * swing
    frame = r.probes["rod"][-1, 3:12].reshape(3, 3).T  # columns u, v, w
    np.testing.assert_allclose(frame, _rodrigues(a, angle[-1]), atol=1e-3)
    from icada.commands.simulate import scene_probe_info

    info = scene_probe_info(b.scene, 3)["rod"]  # what the results file labels the probe with
    assert info["components"][:4] == ["rx", "ry", "rz", "ux"]
    assert len(info["components"]) == r.probes["rod"].shape[1] == 24


def test_a_ball_joint_released_along_a_principal_axis_swings_as_the_planar_pendulum():
    """Released at rest along x (a principal axis), the body turns about y only."""
    text = SCENE.replace('type = "revolute"', 'type = "spherical"').replace(
        "axis = [0.0, 1.0, 0.4]\n", "").replace("t_end = 0.6", "t_end = 0.3")
    b = build(_scene(text))
    r = run(b)
    assert r.success, r.message
    com_ref, _ = _one_dof(np.array([0.0, 1.0, 0.0]), np.asarray(b.times))
    com = r.probes["rod"][:, :3]
    swing = np.linalg.norm(com_ref - com_ref[0], axis=1).max()
    assert swing > 0.1
    assert np.abs(com - com_ref).max() < 2e-3 * swing
    # the pivot (body point −0.3 x) stays at the origin
    frames = r.probes["rod"][:, 3:12].reshape(-1, 3, 3).transpose(0, 2, 1)
    assert np.abs(com + frames @ np.array([-0.3, 0.0, 0.0])).max() < 1e-8


def test_a_spatial_body_on_a_spring_oscillates_with_the_spring_mass_period():
    """Released with the spring unstretched: ``z(t) = z₀ − (m g / k)(1 − cos ω t)``,
    ``ω = √(k/m)``."""
    hinge = SCENE[SCENE.index("[joints.hinge]"):SCENE.index("[integrator]")]
    spring = ('[forces.spring]\ntype = "spring_damper"\nfirst = {ground = [0.0, 0.0, 0.5]}\n'
              'second = {body = "rod", point = [0.0, 0.0, 0.05]}\nstiffness = [200.0]\n')
    text = SCENE.replace(hinge, spring).replace("t_end = 0.6", "t_end = 0.3")
    b = build(_scene(text.replace("position = [0.3, 0.0, 0.0]", "position = [0.0, 0.0, 0.0]")))
    r = run(b)
    assert r.success, r.message
    t, k = np.asarray(b.times), 200.0
    z = -(M * 9.81 / k) * (1.0 - np.cos(np.sqrt(k / M) * t))
    amplitude = M * 9.81 / k
    np.testing.assert_allclose(r.probes["rod"][:, 2], z, atol=2e-3 * amplitude)
    np.testing.assert_allclose(r.probes["rod"][:, :2], 0.0, atol=1e-12)


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        (lambda t: t.replace("axis = [0.0, 1.0, 0.4]\n", ""),
         "[joints.hinge] a revolute joint in space needs axis = [x, y, z] (type 'spherical' "
         "for a ball joint)"),
        (lambda t: t.replace("inertia = [0.01, 0.02, 0.03]", "inertia = 0.01"),
         "[bodies.rod] inertia is one moment about z (kg·m²) for a planar body"),
        (lambda t: t.replace("point = [-0.3, 0.0, 0.0]", "point = [-0.3, 0.0]"),
         "[joints.hinge] second: a point is [x, y, z] (3 finite numbers)"),
        (lambda t: t + "[drivers.spin]\nbody = \"rod\"\ncoordinate = \"theta\"\nposition = 0.3\n",
         "[drivers.spin] body = 'rod' is a spatial body: drivers prescribe its centre of mass"),
        (lambda t: t.replace('type = "spatial"', 'type = "spatial"\nomega = 1.0'),
         "[bodies.rod] omega of a spatial body is"),
        (lambda t: t + '[bodies.wheel]\nmass = 1.0\ninertia = 1.0\n[joints.axle]\n'
                       'type = "spherical"\nfirst = "wheel"\nsecond = "rod"\n',
         "[joints.axle] first: body 'wheel' is planar"),
        (lambda t: t + '[bodies.wheel]\nmass = 1.0\ninertia = 1.0\n[forces.tie]\n'
                       'type = "spring_damper"\nfirst = "rod"\nsecond = "wheel"\n'
                       'stiffness = [1.0]\n',
         "[forces.tie] in a 3-D scene the force elements are torques"),
    ],
)
def test_nonsense_is_refused_in_one_line(change, expected):
    with pytest.raises(SceneError) as info:
        _scene(change(SCENE))
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith("spatial.toml:") and expected in msg, msg


def test_a_spatial_body_in_a_planar_scene_is_refused():
    text = SCENE.replace('type = "cable3d"', 'type = "cable2d"')
    with pytest.raises(SceneError, match=r"\[bodies.rod\] a spatial body moves in a 3-D scene"):
        _scene(text.replace("origin = [0.0, 1.0, 0.0]", "origin = [0.0, 1.0]").replace(
            "g = [0.0, 0.0, -9.81]", "g = [0.0, -9.81]"))
