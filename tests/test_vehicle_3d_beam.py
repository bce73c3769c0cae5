"""The full 3-D vehicle with fully parameterised track links (issue 12, docs/vehicle.md §9.5).

samples/vehicle/full_vehicle_3d_beam.toml (``make_vehicle_3d.py --element beam3d``): both
tracks of 64 beam3d links closed by spatial pins (thesis Eq. 3.10 about the pin axis z), the
real shoe section, the belts on the links' inner face. Checked here: the file against its
generator, the meshes against the CAD pin line and the cable3d links, the counts the thesis's
way (expected numbers derived from the element and joint definitions), zero elastic force of
every beam3d force model under rigid motion of the reference, the belt tables against the
cable3d scene's, and a 0.02 s settle against the planar half vehicle. About 40–50 s on the
shared 2-core machine (three short settles).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from icada.scenes import load_scene
from icada.scenes.builder import build, run
from solver.elements import Beam3D
from solver.forces import FORCE_MODELS, Material
from solver.mesh import Mesh
from tests.test_vehicle_3d import track_counts

HERE = Path(__file__).resolve().parents[1] / "samples" / "vehicle"
SCENE = HERE / "full_vehicle_3d_beam.toml"
sys.path.insert(0, str(HERE))

T_SETTLE = 0.02  # s: 10 steps of 2 ms, the chassis drops about 2.1 mm
SETTINGS = {"output.t_end": T_SETTLE, "output.dt": 0.01, "integrator.step": 2e-3}
BELTS = [f"{w}{s}" for s in ("_l", "_r") for w in [f"wheel{i + 1}" for i in range(5)] + ["idler"]]


def _on_centre_line() -> dict:
    """Overrides that put the beam scene's belts on the links' centre line with the cable3d
    scene's wheel radii and law per unit width (the shoe width is the beam section's)."""
    import make_track as mt
    import make_vehicle as mv

    kw, cw = mv.contact_pressure_stiffness("wheel")
    ov = {}
    for w in BELTS:
        ov.update({f"contacts.{w}_belt.surface": 0.0, f"contacts.{w}_belt.stiffness": kw,
                   f"contacts.{w}_belt.damping": cw, f"contacts.{w}_belt.slope": mv.SLOPE,
                   f"bodies.{w}.radius": (mt.IDLER_R if w.startswith("idler") else mt.WHEEL_R)
                   + mt.PIN_OFFSET})
    return ov


@pytest.fixture(scope="module")
def built():
    return build(load_scene(SCENE, SETTINGS))


def _settle(scene: Path, overrides: dict | None = None):
    res = run(build(load_scene(scene, {**SETTINGS, **(overrides or {})})), report=None)
    assert res.success, res.message
    return res


def _drop(res) -> np.ndarray:
    c = res.probes["chassis"]
    return c[0, 1] - c[:, 1]


def test_the_scene_is_what_the_generator_writes():
    import make_vehicle_3d

    assert make_vehicle_3d.scene_text("beam3d") == SCENE.read_text()
    assert make_vehicle_3d.scene_text() == (HERE / "full_vehicle_3d.toml").read_text()


@pytest.mark.parametrize("side", ["left", "right"])
def test_the_links_lie_on_the_cad_pin_line(tmp_path, side):
    """``icada convert track_SIDE.step --links 64 --element beam3d --link-joint spatial_pin``,
    rewritten, is the stored mesh; its pins lie on the STEP pin line (closest-point distance to
    the NURBS) and its r, r_x are the cable3d links' (which tests/test_vehicle_3d.py ties to
    the planar ones); the section frame is the shoe's: r_y the unit in-plane normal, r_z the
    pin axis ±z, and the two link ends at every pin share r and r_z."""
    import make_vehicle_3d as mv3

    summary = mv3.write_mesh(HERE / f"track_{side}.step", tmp_path / "links.h5", "beam3d")
    assert summary["constraints"] == {"spatial_pin": 64} and summary["n_elements"] == 64
    new, old = Mesh.load(tmp_path / "links.h5"), Mesh.load(HERE / f"track_{side}_beam_links.h5")
    np.testing.assert_array_equal(new.e0, old.e0)
    nodes = old.e0.reshape(old.n_nodes, 4, 3)
    cable = Mesh.load(HERE / f"track_{side}_links.h5").e0.reshape(-1, 2, 3)
    np.testing.assert_allclose(nodes[:, :2], cable, atol=1e-12)
    z = -mv3.TRACK_Z if side == "left" else mv3.TRACK_Z
    curve = mv3.track_model(z).entities[0].geometry
    dist = [curve.closest_point(p)[2] for p in nodes[::2, 0]]
    assert max(dist) < 1e-9
    ry, rz, rx = nodes[:, 2], nodes[:, 3], nodes[:, 1]
    np.testing.assert_allclose(np.linalg.norm(ry, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.einsum("ni,ni->n", ry, rx), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.abs(rz), np.tile([0.0, 0.0, 1.0], (old.n_nodes, 1)),
                               atol=1e-12)
    a, b = np.arange(1, 128, 2), np.arange(2, 129, 2) % 128  # end of link k, start of k+1
    np.testing.assert_allclose(nodes[a][:, [0, 3]], nodes[b][:, [0, 3]], atol=1e-12)


def test_the_spatial_pins_hold_and_leave_the_rotation_about_z_free(built):
    """Any reduced state ``x = B y + b`` keeps every pin's r and r_z shared (Eq. 3.10 about z:
    the gradient along the pin axis is r_z for this frame) while r_x, r_y of the two link ends
    differ: the links turn against each other about the pin."""
    mesh = built.model.models[0].mesh
    cons = mesh.constraints
    y = np.random.default_rng(7).standard_normal(cons.B.shape[1])
    x = (cons.B @ y + cons.b).reshape(mesh.n_nodes, 4, 3)
    a, b = np.arange(1, 128, 2), np.arange(2, 129, 2) % 128
    np.testing.assert_allclose(x[a][:, [0, 3]], x[b][:, [0, 3]], atol=1e-12)
    assert np.abs(x[a][:, 1] - x[b][:, 1]).min(axis=1).min() > 1e-6


def test_counts_as_the_thesis_reports_them(built):
    """From the definitions: a beam3d node carries r, r_x, r_y, r_z (4 × 3), a link is one
    two-node element: 24 coordinates per link, 64 × 24 = 1536 per track. A spatial pin (Eq.
    3.10) shares r (3) and the gradient along the pin axis (3): 6 equations, 64 × 6 = 384 per
    track, 768 for both; 2 × (1536 − 384) = 2304 mesh coordinates left. 27 planar bodies add
    81, the two sprocket drivers eliminate 2: 2383. The joints with multipliers are the cable3d
    scene's: 26 (per side sprocket 1, arm–chassis 5, wheel–arm 5, idler 2), 2 equations each:
    52. DOF 2383 − 52 = 2331."""
    per_link = 2 * len(Beam3D.node_kinds) * 3
    per_pin = 3 + 3
    links, pins, bodies, drivers, joints = 64, 64, 27, 2, 26
    mesh_left = 2 * (links * per_link - pins * per_pin)
    n = mesh_left + 3 * bodies - drivers
    expected = {"links": [links, links], "coordinates per link": per_link,
                "coordinates per track": [links * per_link] * 2, "pin joints eliminated": 2 * pins,
                "pin equations eliminated": 2 * pins * per_pin, "drivers eliminated": drivers,
                "coordinates after elimination": n, "remaining joints": joints,
                "remaining equations": 2 * joints, "degrees of freedom": n - 2 * joints}
    model = built.model
    meshes = [m.mesh for m in model.models]
    counts = {**track_counts(built), "coordinates per link": int(meshes[0].dof_map.shape[1])}
    print("full vehicle 3-D, beam3d links:", counts)
    assert counts == expected
    assert expected["pin equations eliminated"] == 768 and expected["degrees of freedom"] == 2331
    assert {j.kind for m in meshes for j in m.constraints.joints} == {"spatial_pin"}
    assert [m.mesh.element.name for m in model.models] == ["beam3d", "beam3d"]


def _rotation(angles) -> np.ndarray:
    out = np.eye(3)
    for axis, a in enumerate(angles):
        c, s = np.cos(a), np.sin(a)
        i, j = [k for k in range(3) if k != axis]
        r = np.eye(3)
        r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
        out = r @ out
    return out


@pytest.mark.parametrize(("model", "options"), [
    ("continuum", {"rule": "full"}), ("continuum", {"rule": "522"}),
    ("continuum", {"rule": "422"}), ("elastic-line", {}), ("neo-hookean", {"rule": "422"}),
])
def test_rigid_motion_of_the_links_is_stress_free(built, model, options):
    """Each beam3d force model on the 64 links: zero elastic force at the reference (curved
    links on the arcs, straight ones on the spans) and after a large rigid rotation and
    translation of it. 1e-3 N is a strain of 3e-13 on EA = 3.05e9 N; a 1 nm stretch of one
    link would give 20 N."""
    mesh = built.model.models[0].mesh
    el, sec = mesh.element, mesh.element.section
    force = FORCE_MODELS[model](el, mesh.sizes, mesh.element_coordinates(),
                                Material(E=2.0e11, rho=7800.0), sec, **options)
    e0 = mesh.element_coordinates()
    R = _rotation((0.7, -1.1, 2.3))
    moved = np.einsum("ij,eaj->eai", R, e0.reshape(e0.shape[0], -1, 3))
    kinds = len(el.node_kinds)
    moved[:, ::kinds] += np.array([3.0, -1.0, 0.5])  # the positions r of both nodes
    for e in (e0, moved.reshape(e0.shape)):
        assert np.abs(force.forces(e)).max() < 1e-3
    stretched = e0.copy().reshape(e0.shape[0], -1, 3)
    stretched[0, kinds] += 1e-9 * stretched[0, 1] / np.linalg.norm(stretched[0, 1])
    assert np.abs(force.forces(stretched.reshape(e0.shape))).max() > 1.0  # the check can fail


def test_belts_act_on_the_inner_face(built):
    """The belt points sit h/2 inside the centre line along the section's y (the thickness:
    the converted frame's r_z is the pin axis), on the loop's inside on both tracks; a belt
    framed by ``[geometry] axis`` (its r_y along the pulleys' axis) keeps its surface on z."""
    import make_vehicle as mv

    drive = build(load_scene(HERE.parent / "drives" / "belt_drive_c1.toml"))
    (belt,) = [c for c in drive.model.contacts if c.name == "belt"]
    assert np.all(belt.x[..., 1] == 0.0) and np.all(belt.x[..., 2] == -0.002)

    for c in built.model.contacts:
        if c.name.endswith("_belt"):
            assert np.all(c.x[..., 2] == 0.0)  # one point across the 0.38 m width
            np.testing.assert_allclose(np.abs(c.x[..., 1]), mv.HEIGHT / 2, rtol=1e-15)
            e0 = c.mesh.e0.reshape(c.mesh.n_nodes, 4, 3)
            r = e0[:, 0] + c.x[0, 0, 1] * e0[:, 2]  # the face at the nodes
            centre = e0[:, 0].mean(axis=0)
            assert np.all(np.linalg.norm(r - centre, axis=1)
                          < np.linalg.norm(e0[:, 0] - centre, axis=1))


def test_a_road_wheel_on_straight_links_carries_the_cable_scenes_force(built):
    """Road wheel 3 (straight links) pushed 7.5 mm (the static sinkage of §4.3) into the
    track: the beam's inner-face belt with the secant law at R − h/2 carries the cable3d
    scene's force on the centre line to 1 % (measured 0.46 %: the leading-order Hertz-chord
    match and 4 Gauss points per link)."""
    cable = build(load_scene(HERE / "full_vehicle_3d.toml", SETTINGS))
    forces = []
    for b in (built, cable):
        s = b.model
        q = b.q0.copy()
        q[s.body_index["wheel3_l"][1]] -= 0.0075
        c = next(c for c in s.contacts if c.name == "wheel3_l_belt")
        forces.append(c.state(s.view, 0.0, *s.expand(0.0, q, np.zeros_like(q))).wheel_force)
    assert forces[1][0, 1] > 1e4  # N: a road wheel's load
    np.testing.assert_allclose(forces[0][0, 1], forces[1][0, 1], rtol=1e-2)


def test_the_settle_is_the_half_vehicles():
    """0.02 s from rest against the planar half vehicle (which the cable3d full vehicle
    follows to 4e-10 m, tests/test_vehicle_3d.py). With the belts on the centre line (the
    cable scene's contact) the drops agree to 6e-8 m of 2.15 mm (measured): the stiff
    fully parameterised links move as the cables do. As written (the belts on the inner face)
    the beam's drop is 7.8 µm (0.36 %) smaller: the face of a link curved at rest on the front
    and rear wheels' arcs and the idler is the element's own, its unit r_y at the ends
    interpolated linearly, so mid-link it lies up to (1 − cos(θ/2)) h/2 = 0.5–0.7 mm off the
    wheel and those links touch later (docs/vehicle.md §9.5). Bounds: 1e-6 m and 12 µm."""
    planar = _settle(HERE / "half_vehicle.toml")
    centre = _settle(SCENE, _on_centre_line())
    face = _settle(SCENE)
    ref = _drop(planar)
    assert ref[-1] > 2e-3
    np.testing.assert_allclose(_drop(centre), ref, atol=1e-6)
    diff = ref - _drop(face)
    print("drop planar, beam on the centre line, on the face [mm]:", 1e3 * ref[-1],
          1e3 * _drop(centre)[-1], 1e3 * _drop(face)[-1])
    assert np.all(np.abs(diff) < 1.2e-5) and diff[-1] > 2e-6
    left, right = face.probes["ground_l"], face.probes["ground_r"]
    scale = np.abs(left[:, 1]).max()
    np.testing.assert_allclose(left[:, :2], right[:, :2], atol=1e-6 * scale)  # the two halves
    np.testing.assert_allclose(left[:, 2], -right[:, 2], atol=1e-6 * scale)  # mirror
