"""Post-processing of half-vehicle results (samples/vehicle/vehicle_results.py) and the
``pin_force`` probe (icada/scenes/probes.py) that gives the first pin joint's force.

The pins of the track are linear ANCF joints eliminated before the simulation (no multipliers):
the probe recovers a pin's force from the elastic force of each of its two elements on the
shared node. Checked on a static two-bar frame against the statics written here by hand, and
the results functions on configurations whose answers are known in closed form (a rigid motion:
no strain, the chassis frame undoes it; a uniform scaling: the Green strain ((1+s)² − 1)/2).
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from icada.errors import SceneError
from icada.scenes import load_scene
from icada.scenes.builder import build, run
from icada.viz.data import Run
from solver.elements import Cable2D, Section
from solver.mesh import Mesh

HERE = Path(__file__).resolve().parents[1] / "samples" / "vehicle"
sys.path.insert(0, str(HERE))

import vehicle_results as vr  # noqa: E402

P = 1000.0  # N, the frame's load

FRAME = """
[geometry]
type = "mesh"
file = "frame.h5"
[element]
type = "cable2d"
[material]
E = 200e9
rho = 7800.0
[section]
width = 0.1
height = 0.1
[force]
model = "cable-eb"
[joints.a]
type = "pin"
at = "start"
[joints.c]
type = "pin"
at = "end"
[loads.p]
type = "force"
element = 0
xi = 1.0
value = [0.0, -1000.0]
[integrator]
method = "static"
load_steps = 2
[probes.pin]
quantity = "pin_force"
joint = "{joint}"
"""


def _frame(tmp_path: Path, joint: str = "pin B") -> Path:
    """Bar AB (A = (0, 0) to B = (2, 0), two elements) pinned to the ground at A, bar BC (to
    C = (3, −1), two elements) pinned to the ground at C, the bars pinned together at B (an
    eliminated mesh joint named "pin B"), a downward load P at AB's middle node."""
    m = Mesh.polyline(Cable2D(section=Section.rectangle(0.1, 0.1)),
                      np.array([[0.0, 0.0], [2.0, 0.0], [3.0, -1.0]]), 2, corner="pin")
    m = replace(m, joints=(replace(m.joints[0], name="pin B"),))
    m.save(str(tmp_path / "frame.h5"))
    (tmp_path / "frame.toml").write_text(FRAME.format(joint=joint))
    return tmp_path / "frame.toml"


def test_pin_force_of_a_static_frame_is_the_hand_statics(tmp_path):
    """By hand: BC carries no load between its pins, so it is a two-force member and pushes on
    AB at B along C → B, f = s (−1, 1)/√2. Moments about A of the forces on AB: P × 1 m
    (clockwise, from the load at x = 1) = 2 m × f_y, so f = (−P/2, P/2) on AB, and on BC the
    opposite. Small deflections (EI = 1.7e6 N m², P L³ / 48 EI = 0.1 mm): geometric change of
    the lever arms ≈ 1e-4, hence rel 1e-3 (measured 1e-6)."""
    res = run(build(load_scene(_frame(tmp_path))), report=None)
    assert res.success, res.message
    f = res.probes["pin"][-1]
    np.testing.assert_allclose(f[:2], [-P / 2, P / 2], rtol=1e-3)  # the pin on AB
    np.testing.assert_allclose(f[2:], [P / 2, -P / 2], rtol=1e-3)  # the pin on BC
    # no load on either element at B: the two sides are equal and opposite (statics, exact)
    np.testing.assert_allclose(f[:2], -f[2:], atol=1e-8 * P)
    # half the load at half the load factor (linear statics at these deflections)
    np.testing.assert_allclose(res.probes["pin"][1], 0.5 * f, rtol=1e-3)


def test_pin_force_names_a_joint_of_the_mesh(tmp_path):
    with pytest.raises(SceneError, match=r"probes.pin.*'pin X' names no two-node joint.*pin B"):
        build(load_scene(_frame(tmp_path, "pin X")))
    text = (tmp_path / "frame.toml").read_text().replace('joint = "pin X"\n', "")
    (tmp_path / "frame.toml").write_text(text)
    with pytest.raises(SceneError, match="quantity 'pin_force' needs key 'joint'"):
        load_scene(tmp_path / "frame.toml")


# --------------------------------------------------------------------------- results functions
MESH = Mesh.load(HERE / "track_links.h5")
DESIGN = np.array([-2.0105, 0.4879])  # the chassis's design centre of mass (the scene's)
E = 200e9


def _rotation(a: float) -> np.ndarray:
    return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])


def _vehicle_run(configs: list[np.ndarray], poses: list[np.ndarray]) -> vr.VehicleRun:
    t = np.arange(len(configs), dtype=float)
    chassis = np.zeros((len(t), 6))
    chassis[:, :3] = poses
    run_ = Run(Path("synthetic.h5"), MESH, t, np.array(configs), {"chassis": (t, chassis)})
    return vr.VehicleRun(run_, E, MESH.element.section.area, DESIGN)


def test_a_rigid_motion_of_vehicle_and_chain_is_undone_in_the_chassis_frame():
    """Chain and chassis turned by 0.05 rad about the sprocket axis and moved by (1.3, −0.02):
    no strain, the link middles and a link point in the chassis frame are the design ones,
    the magnified deformation (× 1e5) is none, travel and drop are the translation."""
    rot, shift = _rotation(0.05), np.array([1.3, -0.02])
    moved = MESH.rigidly_moved(rot, shift)
    pose = np.array([*(rot @ DESIGN + shift), 0.05])
    r = _vehicle_run([MESH.e0, moved], [np.array([*DESIGN, 0.0]), pose])
    p0, p1 = vr.chain_profile(r, 0.0), vr.chain_profile(r, 1.0)
    assert np.max(np.abs(p1["strain"])) < 1e-13
    np.testing.assert_allclose(p1["middle"], p0["middle"], atol=1e-12)
    assert list(p1["region"]) == list(p0["region"])
    path = vr.link_point_trajectory(r, element=5, xi=0.3)
    np.testing.assert_allclose(path[1], path[0], atol=1e-12)
    lines = vr.magnified_links(MESH, moved, 1e5)
    ref = vr.magnified_links(MESH, MESH.e0, 1.0)
    np.testing.assert_allclose(lines, ref @ rot.T + shift, atol=1e-9)
    motion = vr.chassis_motion(r)
    np.testing.assert_allclose([motion["travel"][1], motion["drop"][1], motion["pitch"][1]],
                               [pose[0] - DESIGN[0], DESIGN[1] - pose[1], 0.05], atol=1e-15)


def test_a_uniform_stretch_gives_the_green_strain_and_the_magnified_stretch():
    """Every coordinate scaled by 1 + s (s = 1e-6; gradients too): r_x scales by 1 + s, the
    Green strain is ((1 + s)² − 1)/2 everywhere, the force EA ε, the stress E ε; each link
    drawn with its deformation × 1e5 is its reference shape scaled by 1 + 1e5 s about its chord
    midpoint, which itself moves to (1 + s) × its reference place."""
    s = 1e-6
    r = _vehicle_run([MESH.e0, (1 + s) * MESH.e0], [np.array([*DESIGN, 0.0])] * 2)
    p = vr.chain_profile(r, 1.0)
    green = ((1 + s) ** 2 - 1) / 2
    np.testing.assert_allclose(p["strain"], green, rtol=1e-7)
    np.testing.assert_allclose(p["stress"], E * green, rtol=1e-7)
    np.testing.assert_allclose(p["force"], E * MESH.element.section.area * green, rtol=1e-7)
    ref = vr.magnified_links(MESH, MESH.e0, 1.0)
    mid = 0.5 * (ref[:, :1] + ref[:, -1:])
    lines = vr.magnified_links(MESH, (1 + s) * MESH.e0, 1e5)
    np.testing.assert_allclose(lines, (1 + s) * mid + (1 + 1e5 * s) * (ref - mid), atol=1e-9)


def test_the_profile_runs_tight_sprocket_slack_ground_in_the_running_order():
    """The design chain: the profile starts at the top span's first link after the idler and
    follows the running order (element numbers increasing: top span → sprocket → front span →
    bottom); each region is one contiguous run, in that order; 26 of 64 links lie on the
    3.96 m top span (3.6 − 0.3 m of it inside the box: 21.8 pitches) and 18 … 15 on the ground."""
    r = _vehicle_run([MESH.e0], [np.array([*DESIGN, 0.0])])
    p = vr.chain_profile(r)
    assert np.all(np.diff(p["link"]) % 64 == 1)
    runs = [g for k, g in enumerate(p["region"]) if k == 0 or g != p["region"][k - 1]]
    named = [g for g in runs if g != "other"]
    assert named == ["tight", "sprocket", "slack", "ground"]
    counts = {g: int(np.sum(p["region"] == g)) for g in named}
    assert 20 <= counts["tight"] <= 22 and 15 <= counts["ground"] <= 18


def test_the_sprocket_balance_of_the_design_chain_by_hand():
    """The design chain stretched by s = 1e-5 about the sprocket axis (a uniform tension
    N = EA ((1+s)² − 1)/2 all round, so (T_tight − T_slack) R = 0): the segment on the sprocket
    is the links with a pin within 4 cm of its pitch circle: from link 63, whose end pin is
    where the pin line starts (the top span meets the sprocket), to the first link of the front
    span; the cuts at their outer pins lie on the tangent spans, so the arms are the radius;
    the weight moment is −m g Σ x of the links' centroids,
    each wrapped link an arc of angle θ = p/R whose centroid lies at R sin(θ/2)/(θ/2) on its
    middle radius, the two straight ones at their middles; with the teeth's torque given as that sum plus the cut moments, the residual is 0."""
    from icada.viz.data import Run

    s, R, g, rho = 1e-5, 0.15162 / (2 * np.sin(np.pi / 10)), 9.81, 7800.0
    e = (1 + s) * MESH.e0
    nodes = e.reshape(MESH.n_nodes, -1, 2)[:, 0]
    starts, ends = nodes[0::2], nodes[1::2]
    near = [np.abs(np.linalg.norm(p, axis=1) - (1 + s) * R) < 0.04 for p in (starts, ends)]
    on = np.flatnonzero(near[0] & near[1])  # both pins on the circle: wrapped links
    assert on[0] == 0 and np.all(np.diff(on) == 1) and 3 <= on.size <= 6
    seg = np.array([63, *on, on[-1] + 1])
    assert np.array_equal(np.flatnonzero(near[0] | near[1]), np.sort(seg))
    a = 0.5 * (np.arctan2(starts[on, 1], starts[on, 0]) + np.arctan2(ends[on, 1], ends[on, 0]))
    theta = MESH.sizes[0] / R
    x_com = (1 + s) * R * np.sin(theta / 2) / (theta / 2) * np.cos(a)  # the wrapped arcs
    x_com = np.append(x_com, 0.5 * (starts[[63, on[-1] + 1], 0] + ends[[63, on[-1] + 1], 0]))
    m = rho * MESH.element.section.area * MESH.sizes[0]
    m_weight = -m * g * x_com.sum()
    N = E * MESH.element.section.area * ((1 + s) ** 2 - 1) / 2
    t = np.array([0.0])
    chassis = np.zeros((1, 6))
    chassis[0, :2] = DESIGN
    teeth = m_weight + 1234.5
    run_ = Run(Path("synthetic.h5"), MESH, t, e[None],
               {"chassis": (t, chassis), "sprocket_torque": (t, np.array([[teeth]])),
                "drive": (t, np.array([[-teeth]]))},
               settings={"scene": {"material": {"E": E, "rho": rho}, "force": {"model": "cable-eb"},
                                   "gravity": {"g": [0.0, -g]},
                                   "bodies": {"sprocket": {"radius": R}}}},
               bodies={"sprocket": {"radius": 0.2605, "centre": np.zeros((1, 3))}})
    b = vr.sprocket_balance(vr.VehicleRun(run_, E, MESH.element.section.area, DESIGN))
    np.testing.assert_array_equal(b["links"], seg)
    assert b["tight"] == pytest.approx(N, rel=1e-9) and b["slack"] == pytest.approx(N, rel=1e-9)
    assert b["dT_R"] == pytest.approx(0.0, abs=1e-9 * N * R)
    assert b["arm_in"] == pytest.approx((1 + s) * R, rel=1e-9)
    # 6e-4 apart: the link leaving the arc straddles its tangent point (not straight)
    assert b["M_weight"] == pytest.approx(m_weight, rel=2e-3)
    # the tight side turns the segment forward (counter-clockwise), the slack side back
    assert b["M_cuts"] == pytest.approx(N * (b["arm_in"] - b["arm_out"]), abs=1e-9 * N * R)
    assert b["arm_out"] == pytest.approx((1 + s) * R, rel=1e-9)  # leaves at a tangent point too
    assert b["residual"] == pytest.approx(1234.5 - b["M_cuts"] + m_weight - b["M_weight"], rel=1e-9)
