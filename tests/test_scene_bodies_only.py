"""Scenes of rigid bodies only (no ``[geometry]``): analytic and minimal-coordinate references,
the results file without ``/mesh`` and the one-line refusals of what needs a mesh."""

from __future__ import annotations

import math

import h5py
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from icada.cli import main
from icada.errors import SceneError
from icada.scenes.builder import build, run
from icada.scenes.parse import parse_scene

M, K, G = 2.0, 78.95683520871486, 9.81  # ω = √(k/m) = 2π rad/s: period 1 s
SPRING = f"""
[scene]
name = "mass_on_spring"

[bodies.mass]
mass = {M}
inertia = 0.1

[forces.spring]
type = "spring_damper"
first = {{ground = [0.0, 1.0]}}
second = "mass"
stiffness = [{K}]
free_length = 1.0

[gravity]
g = [0.0, -{G}]

[integrator]
method = "hht"
step = 2e-3
alpha = 0.0

[output]
t_end = 0.5
dt = 0.01

[probes.y]
quantity = "body"
body = "mass"
coordinate = "y"

[probes.energy]
quantity = "energy"
"""


def _doc(text: str = SPRING, **tables) -> dict:
    import tomllib

    doc = tomllib.loads(text)
    doc.update(tables)
    return doc


def test_mass_on_spring_matches_the_analytic_solution():
    """Released unstretched under gravity: y(t) = −(mg/k)(1 − cos ωt), x and θ stay 0."""
    b = build(parse_scene(_doc(), "spring.toml"))
    assert b.mesh is None and b.q0.size == 3 and b.n_constraints_eliminated == 0
    res = run(b, report=None)
    t, y = res.t, res.probes["y"][:, 0]
    w = math.sqrt(K / M)
    amplitude = M * G / K
    exact = -amplitude * (1.0 - np.cos(w * t))
    assert np.max(np.abs(y - exact)) < 1e-4 * amplitude
    assert np.max(np.abs(res.q[:, [0, 2]])) < 1e-12  # no force across the spring's axis
    energy = res.probes["energy"]
    # trapezoidal HHT (alpha 0) conserves the energy of a linear oscillator to O(h²)
    assert np.max(np.abs(energy[:, 3])) < 1e-6 * M * G * amplitude


GROUND = f"""
[bodies.link]
mass = {M}
inertia = 0.1

[contacts.ground]
type = "ground"
links = ["link"]
pin = [0.0, 0.0]
stiffness = {K}

[gravity]
g = [0.0, -{G}]

[integrator]
method = "hht"
step = 2e-3
alpha = 0.0

[output]
t_end = 0.5
dt = 0.01

[probes.y]
quantity = "body"
body = "link"
coordinate = "y"

[probes.ground]
quantity = "contact"
item = "ground"

[probes.momentum]
quantity = "momentum"
"""


def test_a_rigid_link_on_the_ground_is_the_same_oscillator():
    """A link's pin released touching the ground (a linear point law, no damping): the pin
    sinks by −(mg/k)(1 − cos ωt), the ground pushes 2mg at the bottom (t = T/2), p = m v."""
    res = run(build(parse_scene(_doc(GROUND), "ground.toml")), report=None)
    amplitude, w = M * G / K, math.sqrt(K / M)
    exact = -amplitude * (1.0 - np.cos(w * res.t))
    assert np.max(np.abs(res.probes["y"][:, 0] - exact)) < 1e-4 * amplitude
    assert res.probes["ground"][-1] == pytest.approx([0.0, 2.0 * M * G], rel=1e-4, abs=1e-9)
    assert np.allclose(res.probes["momentum"][:, :2], M * res.v[:, :2], rtol=0, atol=1e-12)


PENDULUM = """
[bodies.bob]
mass = 3.0
inertia = 0.05
position = [{x}, {y}]
angle = {theta}

[joints.pivot]
type = "revolute"
first = {{ground = [0.0, 0.0]}}
second = {{body = "bob", point = [0.0, {L}]}}

[gravity]
g = [0.0, -9.81]

[integrator]
method = "hht"
step = 1e-3
alpha = 0.0

[output]
t_end = 0.5
dt = 0.05

[probes.theta]
quantity = "body"
body = "bob"
coordinate = "theta"

[probes.pivot]
quantity = "joint_force"
joint = "pivot"
"""


def test_pendulum_matches_its_minimal_coordinate_solution():
    """A body on a revolute joint (a multiplier): (J + mL²) θ̈ = −m g L sin θ, integrated here
    with scipy's DOP853 at rtol 1e-11."""
    m, J, L, th0 = 3.0, 0.05, 0.8, 0.6
    text = PENDULUM.format(x=L * math.sin(th0), y=-L * math.cos(th0), theta=th0, L=L)
    res = run(build(parse_scene(_doc(text), "pendulum.toml")), report=None)
    t, th = res.t, res.probes["theta"][:, 0]
    ref = solve_ivp(lambda _, s: [s[1], -m * 9.81 * L * math.sin(s[0]) / (J + m * L * L)],
                    (0.0, t[-1]), [th0, 0.0], method="DOP853", t_eval=t, rtol=1e-11, atol=1e-13)
    assert np.max(np.abs(th - ref.y[0])) < 1e-4 * th0
    # the pivot's force on the bob released from rest (t = 0): m (a − g) with the centre of
    # mass's tangential acceleration a = θ̈ L (cos θ0, sin θ0) and no centripetal part: 24.29 N
    # along the rod (m g cos θ0) and m g sin θ0 J/(J + mL²) = 0.42 N across it, which a check
    # of the norm alone would not see (the probe's multiplier, from the consistent start)
    f0 = res.probes["pivot"][0, :2]
    alpha = -m * 9.81 * L * math.sin(th0) / (J + m * L * L)
    exact = m * alpha * L * np.array([math.cos(th0), math.sin(th0)]) + m * 9.81 * np.array([0, 1])
    np.testing.assert_allclose(f0, exact, rtol=0, atol=1e-9 * m * 9.81)


def test_results_file_has_no_mesh_and_its_probes_plot(tmp_path, capsys):
    scene = tmp_path / "spring.toml"
    scene.write_text(SPRING.replace("t_end = 0.5", "t_end = 0.1"))
    out = tmp_path / "spring.h5"
    assert main(["simulate", str(scene), "-o", str(out), "-q"]) == 0
    with h5py.File(out, "r") as f:
        assert "mesh" not in f and len(f["parts"]) == 0 and f.attrs["status"] == "complete"
        assert f["q"].shape == (11, 3)  # x, y, θ of the body at the 11 outputs
        assert f["settings"].attrs["n_elements"] == "0"
        t, y = f["probes/y/t"][:], f["probes/y/value"][:, 0]
    w, a = math.sqrt(K / M), M * G / K
    assert np.max(np.abs(y + a * (1.0 - np.cos(w * t)))) < 1e-4 * a
    from icada.viz.data import load_run

    r = load_run(out)
    assert r.mesh is None and r.e.shape == (11, 0) and set(r.probes) == {"y", "energy"}
    assert main(["plot", str(out), "--probe", "y", "-o", str(tmp_path / "y.png"), "-q"]) == 0
    assert (tmp_path / "y.png").stat().st_size > 0
    for argv in (["plot", str(out), "-o", str(tmp_path / "c.png")],
                 ["plot", str(out), "-o", str(tmp_path / "c.gif")],
                 ["plot", str(out), "--along", "exx", "-o", str(tmp_path / "a.png")],
                 ["export", str(out), "-o", str(tmp_path / "x.xdmf")]):
        capsys.readouterr()
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "rigid bodies only" in err and "--probe" in err
    capsys.readouterr()
    assert main(["bench", str(scene), "--repeats", "1"]) == 2  # its ladders refine a mesh
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "a mesh is needed" in err


_MARKER = {"type": "spring_damper", "first": {"ground": [0.0, 1.0]}, "stiffness": [1.0]}
REFUSALS = [
    ({"material": {"E": 1e9, "rho": 1e3}}, "[material] needs a mesh"),
    ({"element": {"type": "cable2d"}}, "[element] needs a mesh"),
    ({"section": {"width": 0.01, "height": 0.01}}, "[section] needs a mesh"),
    ({"force": {"model": "cable-eb"}}, "[force] needs a mesh"),
    ({"initial": {"velocity": [0.0, 1.0]}}, "[initial] needs a mesh"),
    ({"forces": {"s": {**_MARKER, "second": {"node": 3}}}},
     "[forces.s] second: a point of the mesh needs a mesh"),
    ({"forces": {"s": {**_MARKER, "second": {"element": 0, "xi": 0.5}}}},
     "[forces.s] second: a point of the mesh needs a mesh"),
    ({"joints": {"j": {"type": "revolute", "first": "mass", "second": {"at": "end"}}}},
     "[joints.j] second: a point of the mesh needs a mesh"),
    ({"joints": {"c": {"type": "clamp", "at": "start"}}}, "[joints.c] type 'clamp'"),
    ({"loads": {"f": {"type": "force", "at": "end", "value": [0.0, 1.0]}}},
     "[loads.f] a load acts on the mesh and needs a mesh"),
    ({"probes": {"tip": {"quantity": "position", "at": "end"}}},
     "[probes.tip] quantity 'position' needs a mesh"),
    ({"contacts": {"b": {"type": "belt", "wheels": ["mass"], "stiffness": 1.0}}},
     "[contacts.b] type 'belt' needs a mesh"),
    ({"contacts": {"g": {"type": "ground", "stiffness": 1.0}}},
     "[contacts.g] type 'ground' on the mesh needs a mesh"),
    ({"integrator": {"method": "auto"}}, "[integrator] method 'auto'"),
    ({"gravity": {"g": [0.0, 0.0, -9.81]}}, "[gravity] g has 3 components, the bodies are 2-D"),
]


@pytest.mark.parametrize(("tables", "message"), REFUSALS)
def test_what_needs_a_mesh_is_refused_in_one_line(tables, message):
    doc = _doc(**tables)
    with pytest.raises(SceneError) as exc:
        parse_scene(doc, "s.toml")
    assert str(exc.value).startswith("s.toml: ") and message in str(exc.value)
    assert "needs a mesh" in str(exc.value) or "components" in message
    assert "\n" not in str(exc.value)


def test_a_scene_of_nothing_and_the_cli_exit_code(tmp_path, capsys):
    empty = tmp_path / "empty.toml"
    empty.write_text('[scene]\nname = "nothing"\n\n[output]\nt_end = 1.0\n')
    meshy = tmp_path / "meshy.toml"
    meshy.write_text(SPRING + '\n[probes.tip]\nquantity = "strain"\nat = "end"\n')
    for path, message in ((empty, "a scene needs [geometry] (a flexible part) or [bodies.*]"),
                          (meshy, "[probes.tip] quantity 'strain' needs a mesh")):
        capsys.readouterr()
        assert main(["simulate", str(path), "-o", str(tmp_path / "r.h5")]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and message in err and err.startswith("icada: error:")
    assert not (tmp_path / "r.h5").exists()


def test_spatial_bodies_make_a_3d_scene():
    doc = _doc("""
[bodies.b]
type = "spatial"
mass = 1.0
inertia = [0.1, 0.1, 0.1]

[gravity]
g = [0.0, 0.0, -9.81]

[integrator]
method = "hht"
step = 1e-3

[output]
t_end = 0.01
""")
    scene = parse_scene(doc, "s.toml")
    assert scene.dim == 3 and scene.bodies_only and scene.element is None
    res = run(build(scene), report=None)
    # free fall of the centre of mass: z = −g t²/2 (the spatial body's r is its first 3)
    assert abs(res.q[-1, 2] + 0.5 * 9.81 * 0.01**2) < 1e-9
