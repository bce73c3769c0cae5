"""The thesis's model (1) of the half vehicle (samples/vehicle/half_vehicle_rigid.toml): 64 rigid
links on revolute joints, the loop closed by a stiff bushing — counts by hand and a few steps;
and its ground contact (``[contacts.X] type = "ground"`` with ``links``): a link hinged at one
end with its other end's pin on the ground carries half its weight there, δ = m g / (2 k), and
the key's misuse is refused in one line."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from icada.errors import SceneError
from icada.scenes import load_scene
from icada.scenes.builder import build, run

HERE = Path(__file__).resolve().parents[1] / "samples" / "vehicle"
sys.path.insert(0, str(HERE))

import make_vehicle  # noqa: E402

M, K, G = 18.0, 2e6, 9.81

# a body-only scene: a rigid link hinged at one end, its other end on the ground
SCENE = """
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
    ('pins = [[0.075, 0.0], [0.0, 0.0]]\n', "give pin .* or pins .*, not both"),
    ('weights = [1.0, 2.0]\n', r"weights must be 1 positive numbers"),
])
def test_misuse_is_refused(tmp_path, extra, message):
    with pytest.raises(SceneError, match=message):
        build(load_scene(_scene(tmp_path, extra)))


def test_pins_must_be_one_point_per_link(tmp_path):
    text = SCENE.replace("EXTRA", "").replace("pin = [0.075, 0.0]\n",
                                                "pins = [[0.075, 0.0], [0.0, 0.0]]\n")
    (tmp_path / "link.toml").write_text(text)
    with pytest.raises(SceneError, match=r"contacts.ground.*pins must be 1 \[x, y\] points"):
        build(load_scene(tmp_path / "link.toml"))


@pytest.fixture(scope="module")
def rigid():
    return build(load_scene(HERE / "half_vehicle_rigid.toml",
                            {"output.t_end": 0.01, "output.dt": 0.01}))


def test_the_rigid_scene_is_what_the_generator_writes():
    assert make_vehicle.rigid_scene_text() == (HERE / "half_vehicle_rigid.toml").read_text()


def test_counts_of_the_rigid_links(rigid):
    """By hand: 14 vehicle bodies + 64 links = 78 planar bodies (234 coordinates); 13 vehicle
    joints + 63 revolute pins = 76 joints, 152 equations with multipliers; one driver: 81 DOF.
    No mesh (a scene of bodies only). Contacts: the teeth, and a wheel and a ground table per
    Gauss point of model (3)'s belt and ground laws."""
    s = rigid.model
    links = [b for b in s.bodies if b.name.startswith("link")]
    assert (len(s.bodies), len(links)) == (78, 64)
    assert s.model is None and s.n_full == 3 * 78 and s.n == s.n_full - 1
    pins = [j for j in s.joints if j.name.startswith("track pin ")]
    assert (len(s.joints), len(pins), s.n_constraints) == (76, 63, 152)
    assert s.n_full - s.n_constraints - len(s.drivers) == 81
    n = make_vehicle.BELT_POINTS
    assert {c.name for c in s.contacts} == {"sprocket_teeth", *(f"rollers_g{j + 1}" for j in
                                            range(n)), *(f"ground_g{j + 1}" for j in range(n))}


@pytest.fixture(scope="module")
def flexible():
    return build(load_scene(HERE / "half_vehicle.toml", {"output.t_end": 0.01}))


def _tables(system):
    """Per contact of the built system at t = 0: its points' world positions, its law and its
    per-point weights."""
    q0, v0 = system.initial_state()
    x = system.expand(0.0, q0, v0)
    return {c.name: (c.state(system.view, 0.0, *x).points, c.law, c.weights)
            for c in system.contacts}


def test_the_rigid_links_touch_where_the_flexible_links_do(rigid, flexible):
    """Model (1) is model (3) with rigid links: at t = 0 its start pins are the mesh's link
    starts (1e-12 m) and its Gauss-point tables' points are the belt's quadrature points on the
    mesh (1e-12 m), each table's law the belt's (or the mesh ground's) pressure law with the
    point's contact area as its weight."""
    tables = _tables(rigid.model)
    mesh = flexible.model.models[0].mesh
    starts = mesh.e0.reshape(mesh.n_nodes, -1, 2)[0::2, 0]
    np.testing.assert_allclose(tables["sprocket_teeth"][0], starts, atol=1e-12)
    flex = {c.name: c for c in flexible.model.contacts}
    e = mesh.e0[mesh.dof_map].reshape(mesh.n_elements, -1, 2)
    for kind, item in (("rollers", flex["wheel1_belt"]), ("ground", flex["ground"])):
        points = np.einsum("eps,esi->epi", item.S, e)  # (64, n, 2) its points on the links
        for j in range(make_vehicle.BELT_POINTS):
            xy, law, weights = tables[f"{kind}_g{j + 1}"]
            np.testing.assert_allclose(xy, points[:, j], atol=1e-12)
            np.testing.assert_allclose(weights, item.area[:, j], rtol=1e-12)
            assert (law.stiffness, law.damping, law.slope) == (
                item.law.stiffness, item.law.damping, item.law.slope)


def test_the_rigid_chain_starts_closed_and_settles(rigid):
    """Every revolute joint and the bushing are closed at t = 0 (1e-12 m); two steps of the
    drive-free settle and the chassis has started down while the bottom span sinks into the
    ground."""
    s = rigid.model
    q0, v0 = s.initial_state()
    x0 = s.expand(0.0, q0, v0)
    for j in s.joints:
        if j.name.startswith("track pin "):
            assert np.abs(j.constraints(s.view, 0.0, x0[0])).max() < 1e-12
    cut = next(f for f in s.force_elements if f.name == "cut_spring")
    Q = np.zeros(s.n_full)
    cut.add_forces(s.view, 0.0, *x0, Q)
    assert np.abs(Q).max() < 1e10 * 1e-12
    res = run(rigid, report=None)
    assert res.success, res.message
    ch = res.probes["chassis"]
    assert ch[-1, 1] < ch[0, 1] - 1e-4
    ground = next(c for c in s.contacts if c.name == "ground_g2")
    state = ground.state(s.view, float(res.t[-1]), *s.expand(float(res.t[-1]), res.q[-1],
                                                              res.v[-1]))
    assert state.total[1] > 0


def test_the_rigid_scene_writes_results(tmp_path):
    """A wheel of several contacts (the Gauss-point tables) is drawn once."""
    import h5py

    from icada.cli import main

    out = tmp_path / "r.h5"
    assert main(["simulate", str(HERE / "half_vehicle_rigid.toml"), "-o", str(out), "-q",
                 "--set", "output.t_end=0.004", "--set", "output.dt=0.002"]) == 0
    with h5py.File(out, "r") as f:
        assert set(f["bodies"]) == {"sprocket", "idler", *(f"wheel{i}" for i in range(1, 6))}
