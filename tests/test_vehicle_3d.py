"""The full vehicle with both tracks in 3-D for straight driving (issue 12, docs/vehicle.md §9).

samples/vehicle/full_vehicle_3d.toml (written by samples/vehicle/make_vehicle_3d.py) is checked
against its generator, counted the way the thesis counts (numbers derived here by hand), and
run for a short settle next to the planar half vehicle: the full vehicle under straight driving
is two mirror-image half vehicles. The sprocket's teeth act on the pins of a 3-D mesh in the
wheels' plane (solver.contact.PinContact): its tangent by central differences and its forces
against the planar cable's for the same geometry. About 40-50 s on the shared 2-core machine
(the two settles).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from icada.scenes import load_scene
from icada.scenes.builder import build, run
from solver.bodies import PlanarBody
from solver.contact import ContactLaw, PinContact, Roller, Sprocket
from solver.elements import Cable2D, Cable3D, Section
from solver.forces import Material
from solver.markers import MeshPoint
from solver.mesh import Mesh
from solver.model import AncfModel
from solver.multibody import MultibodySystem

HERE = Path(__file__).resolve().parents[1] / "samples" / "vehicle"
SCENE = HERE / "full_vehicle_3d.toml"
sys.path.insert(0, str(HERE))

T_SETTLE = 0.05  # s: 25 steps of 2 ms, the chassis drops about 12 mm
SETTINGS = {"output.t_end": T_SETTLE, "output.dt": 0.01, "integrator.step": 2e-3}


def track_counts(built) -> dict:
    """The counts the thesis reports of a built two-track scene (links, coordinates, pins and
    equations eliminated, remaining joints and equations, DOF)."""
    model = built.model
    meshes = [m.mesh for m in model.models]
    return {
        "links": [m.n_elements for m in meshes],
        "coordinates per track": [m.n_coordinates for m in meshes],
        "pin joints eliminated": sum(len(m.constraints.joints) for m in meshes),
        "pin equations eliminated": built.n_constraints_eliminated,
        "drivers eliminated": len(model.drivers),
        "coordinates after elimination": model.n,
        "remaining joints": len(model.joints),
        "remaining equations": model.n_constraints,
        "degrees of freedom": model.n - model.n_constraints,
    }


@pytest.fixture(scope="module")
def built():
    return build(load_scene(SCENE, SETTINGS))


@pytest.fixture(scope="module")
def settled(built):
    res = run(built, report=None)
    assert res.success, res.message
    return res


@pytest.fixture(scope="module")
def planar():
    res = run(build(load_scene(HERE / "half_vehicle.toml", SETTINGS)), report=None)
    assert res.success, res.message
    return res


def test_the_scene_is_what_the_generator_writes():
    import make_vehicle_3d

    assert make_vehicle_3d.scene_text() == SCENE.read_text()


@pytest.mark.parametrize("side", ["left", "right"])
def test_the_meshes_are_icada_convert_of_the_step_files(tmp_path, side):
    """Each track's links = ``icada convert track_SIDE.step --links 64 --element cable3d
    --link-joint eb_pin``, rewritten; the STEP pin line is make_track's in the solver frame
    (x, CAD z, ∓1.0795): its pins lie in that plane."""
    import make_vehicle_3d as mv3

    summary = mv3.write_mesh(HERE / f"track_{side}.step", tmp_path / "links.h5")
    assert summary["constraints"] == {"eb_pin": 64} and summary["n_elements"] == 64
    new, old = Mesh.load(tmp_path / "links.h5"), Mesh.load(HERE / f"track_{side}_links.h5")
    np.testing.assert_array_equal(new.e0, old.e0)
    nodes = old.e0.reshape(old.n_nodes, 2, 3)
    z = -mv3.TRACK_Z if side == "left" else mv3.TRACK_Z
    np.testing.assert_allclose(nodes[:, 0, 2], z, atol=1e-12)  # the pins in the track's plane
    np.testing.assert_allclose(nodes[:, 1, 2], 0.0, atol=1e-12)  # tangents in it
    planar = Mesh.load(HERE / "track_links.h5").e0.reshape(-1, 2, 2)  # the half vehicle's links
    np.testing.assert_allclose(nodes[:, :, :2], planar, atol=1e-9)


def test_counts_as_the_thesis_reports_them(built):
    """By hand, per track: 64 one-element cable3d links, 2 nodes each with r and r_x (3
    components): 64 × 2 × 6 = 768 coordinates; 64 eb_pins (Eq. 4.2: r and one gradient
    component, 4 equations) close the loop: 256 equations eliminated, 512 left. Both tracks: 128
    pins, 512 equations eliminated, 1024 mesh coordinates left. 27 planar bodies (chassis; per
    side sprocket, 5 arms, 5 wheels, idler carrier, idler) add 81; the two sprocket drivers
    eliminate 2: 1103. Remaining joints, the thesis's "152 → 26": per side 13 (sprocket 1,
    arm–chassis 5, wheel–arm 5, idler 2: 12 revolute, 1 prismatic), 2 equations each: 26
    joints, 52 equations. DOF 1103 − 52 = 1051."""
    model = built.model
    meshes = [m.mesh for m in model.models]
    counts = track_counts(built)
    print("full vehicle 3-D:", counts)
    assert counts == {
        "links": [64, 64], "coordinates per track": [768, 768], "pin joints eliminated": 128,
        "pin equations eliminated": 512, "drivers eliminated": 2,
        "coordinates after elimination": 1103, "remaining joints": 26,
        "remaining equations": 52, "degrees of freedom": 1051,
    }
    kinds = sorted(type(j).__name__ for j in model.joints)
    assert kinds.count("PrismaticJoint") == 2 and kinds.count("PinJoint") == 24
    # every pin an Euler–Bernoulli pin about the coordinate axis z (its gradient component 2)
    assert {(j.kind, j.axis) for m in meshes for j in m.constraints.joints} == {("eb_pin", (2,))}
    assert len(model.bodies) == 27
    assert model.body("chassis").mass == pytest.approx(5489.24, abs=1e-9)  # Table I, full


def test_the_settle_is_two_half_vehicles(settled, planar):
    """Straight driving loads the tracks in their planes only: the chassis's motion is the planar
    half vehicle's and each track carries the planar track's ground force. Measured (0.05 s,
    ``bench_vehicle_3d.py --t-end 0.05 --planar``): the drops agree to 4e-10 m of 12 mm, the
    pitch to 2e-10 rad, the ground forces to 5e-7 of the largest (left against right: 5e-9),
    the teeth torques to 5e-4 (left against right: 5e-7), the tracks' lateral ground force is
    0.24 N of 79 kN. Bounds about 100 × those: what differs is round-off, the Newton tolerance
    and the 3-D links' out-of-plane freedom, which the mirror symmetry leaves unloaded (the two
    tracks' lateral forces are equal and opposite)."""
    drop = settled.probes["chassis"][0, 1] - settled.probes["chassis"][:, 1]
    drop2 = planar.probes["chassis"][0, 1] - planar.probes["chassis"][:, 1]
    assert np.all(drop[1:] > 0) and drop[-1] > 5e-3  # the chassis goes down
    np.testing.assert_allclose(drop, drop2, atol=5e-8)
    np.testing.assert_allclose(settled.probes["chassis"][:, 2], planar.probes["chassis"][:, 2],
                               atol=2e-8)  # pitch
    left, right = settled.probes["ground_l"], settled.probes["ground_r"]
    half = planar.probes["ground"]
    scale = np.abs(half[:, 1]).max()
    assert scale > 5e4  # the vehicle is on the ground
    np.testing.assert_allclose(left[:, :2], right[:, :2], atol=5e-7 * scale)
    np.testing.assert_allclose(left[:, :2], half, atol=5e-5 * scale)
    np.testing.assert_allclose(left[:, 2], -right[:, 2], atol=1e-6 * scale)  # mirror
    assert np.abs(left[:, 2]).max() < 1e-4 * scale
    teeth = np.abs(planar.probes["sprocket_torque"][:, 0]).max()
    assert teeth > 100.0  # N m: the teeth carry the track
    np.testing.assert_allclose(settled.probes["sprocket_l"], settled.probes["sprocket_r"],
                               atol=5e-5 * teeth)
    np.testing.assert_allclose(settled.probes["sprocket_l"], planar.probes["sprocket_torque"],
                               atol=5e-2 * teeth)


# ---------------------------------------------------------------- the teeth on a 3-D mesh
RS, N, RP, RT, RA = 0.245326, 10, 0.0232, 0.2605, 0.089
PITCH = 2 * RS * math.sin(math.pi / N)
Z0 = 0.7  # m: the 3-D cable's plane


def _pin_system(dim: int, z: float = Z0):
    """A cable across the top of a free sprocket (pins every 2 cm where it crosses the rim) and
    a roller under its end; in 3-D the cable runs at ``z`` and is the second part (the first a
    short cable elsewhere)."""
    el = (Cable2D if dim == 2 else Cable3D)(section=Section.rectangle(0.05, 0.05))
    origin = np.array([-0.3, RS - 0.004] + ([z] if dim == 3 else []))
    model = AncfModel(Mesh.straight(el, 0.6, 6, origin=origin), "cable-eb",
                      Material(E=1e8, rho=1000.0))
    part = 0 if dim == 2 else 1
    pins = [MeshPoint(k, (x, 0.0, 0.0), part) for k in (2, 3) for x in (0.0, 0.02, 0.05, 0.08)]
    pins.append(MeshPoint(5, (0.05, 0.0, 0.0), part))
    bodies = [PlanarBody("sprocket", 20.0, 0.5, position=(0.0, 0.0), angle=0.03),
              PlanarBody("roller", 5.0, 0.1, position=(0.25, RS - 0.004 - 0.1 + 0.003))]
    law = ContactLaw(2e6, 5e3, 0.3, 1e5)
    contact = PinContact(pins, [Sprocket("sprocket", RS, N, RP, RT, RA, math.pi / 2),
                                Roller("roller", 0.1)], law, pitch=PITCH, name="teeth")
    models = [model]
    if dim == 3:
        other = AncfModel(Mesh.straight(el, 0.3, 2, origin=np.array([0.0, 2.0, -z])),
                          "cable-eb", Material(E=1e8, rho=1000.0))
        models = [other, model]
    return MultibodySystem(models, bodies, contacts=[contact]), contact


def _states(rng):
    """The same in-plane state for the planar and the 3-D cable (the 3-D one also moved out of
    its plane): ``(q2, v2), (q3, v3)``."""
    s2, c2 = _pin_system(2)
    s3, c3 = _pin_system(3)
    q2, _ = s2.initial_state()
    q2 = q2 + 1e-4 * rng.standard_normal(s2.n)
    v2 = 0.5 * rng.standard_normal(s2.n)
    q3, _ = s3.initial_state()
    v3 = np.zeros(s3.n)
    sl2, sl3 = s2.mesh_slice, s3.mesh_slices[1]
    mesh3 = q3[sl3].reshape(-1, 3)
    mesh3[:, :2] = q2[sl2].reshape(-1, 2)
    mesh3[:, 2] += 1e-3 * rng.standard_normal(mesh3.shape[0])  # out of plane: no effect
    q3[sl3] = mesh3.ravel()
    vel3 = v3[sl3].reshape(-1, 3)
    vel3[:, :2] = v2[sl2].reshape(-1, 2)
    vel3[:, 2] = 0.1 * rng.standard_normal(vel3.shape[0])
    v3[sl3] = vel3.ravel()
    for b in ("sprocket", "roller"):
        q3[s3.body_index[b]], v3[s3.body_index[b]] = q2[s2.body_index[b]], v2[s2.body_index[b]]
    return (s2, c2, q2, v2), (s3, c3, q3, v3)


def test_teeth_on_a_3d_mesh_act_as_on_the_planar_one():
    """Same x–y geometry and velocities: the same pair forces, the planar generalized force on
    the x, y coordinates and nothing on z (the teeth are wide); wheels' forces and torques equal."""
    (s2, c2, q2, v2), (s3, c3, q3, v3) = _states(np.random.default_rng(3))
    r2 = c2.state(s2.view, 0.0, *s2.expand(0.0, q2, v2))
    r3 = c3.state(s3.view, 0.0, *s3.expand(0.0, q3, v3))
    assert (r2.normal_force > 0).sum() >= 5
    np.testing.assert_allclose(r3.normal_force, r2.normal_force, rtol=1e-12, atol=1e-9)
    Q2, Q3 = s2.forces(0.0, q2, v2), s3.forces(0.0, q3, v3)
    # the contact alone: subtract the cable's own forces (elastic, damping: no gravity here)
    Q3c = Q3 - _without_contact(3, q3, v3)
    Q2c = Q2 - _without_contact(2, q2, v2)
    m3 = Q3c[s3.mesh_slices[1]].reshape(-1, 3)
    np.testing.assert_allclose(m3[:, :2].ravel(), Q2c[s2.mesh_slice], atol=1e-9 * np.abs(Q2c).max())
    np.testing.assert_allclose(m3[:, 2], 0.0, atol=1e-12 * np.abs(Q2c).max())
    for b in ("sprocket", "roller"):
        np.testing.assert_allclose(Q3c[s3.body_index[b]], Q2c[s2.body_index[b]],
                                   atol=1e-9 * np.abs(Q2c).max())


def _without_contact(dim: int, q, v):
    system, _ = _pin_system(dim)
    bare = MultibodySystem(list(system.models), list(system.bodies))
    return bare.forces(0.0, q, v)


def test_teeth_on_a_3d_mesh_tangent_is_exact():
    """K = −∂Q/∂q, C = −∂Q/∂v of the whole system (cables, teeth, roller) against central
    differences, at a perturbed state with pins in the gaps, on flanks and on the roller."""
    (_, _, _, _), (s3, c3, q3, v3) = _states(np.random.default_rng(5))
    v3 = 2e-2 * v3
    r = c3.state(s3.view, 0.0, *s3.expand(0.0, q3, v3))
    assert (r.normal_force[:, 0] > 0).sum() >= 4 and (r.normal_force[:, 1] > 0).any()
    Kt, Ct = (A.toarray() for A in s3.tangent(0.0, q3, v3))
    h = 1e-8
    fd = lambda f, x0: np.array([(f(x0 + h * e) - f(x0 - h * e)) / (2 * h)  # noqa: E731
                                 for e in np.eye(x0.size)]).T
    Kfd = -fd(lambda x: s3.forces(0.0, x, v3), q3)
    Cfd = -fd(lambda x: s3.forces(0.0, q3, x), v3)
    np.testing.assert_allclose(Kt, Kfd, atol=1e-6 * np.abs(Kfd).max())
    np.testing.assert_allclose(Ct, Cfd, atol=1e-6 * np.abs(Cfd).max())


def test_a_straight_3d_cable_with_round_off_curvature_is_stress_free():
    """The converter's straight links carry |r_x × r_xx| of round-off (κ0 L = 1e-17 … 1e-16);
    the reference must be stress-free, not the singular κ0/κ³ of a curved one at κ = 0."""
    from solver.forces.cable_eb import CableEB

    sec = Section.rectangle(0.05, 0.05)
    el = Cable3D(section=sec)
    mesh = Mesh.straight(el, 0.6, 4)
    e0 = mesh.e0.copy().reshape(mesh.n_nodes, 2, 3)
    e0[1::2, 1, 1] += 3e-17  # a round-off tilt of some end gradients
    e0 = e0.ravel()[mesh.dof_map].reshape(mesh.n_elements, -1)  # per element
    force = CableEB(el, mesh.sizes, e0, Material(E=2e11, rho=7800.0), sec)
    assert np.all(force.kappa0 == 0.0)
    Q = force.forces(e0)
    assert np.all(np.isfinite(Q)) and np.abs(Q).max() < 1e-3  # N, of an EA of 5e8 N


@pytest.mark.parametrize(
    ("overrides", "expected"),
    [
        ({"contacts.ground_l.normal": [0.0, 1.0]},
         "[contacts.ground_l] normal must have 3 components (3-D scene)"),
        ({"contacts.sprocket_r_teeth.part": "rigth"},
         "[contacts.sprocket_r_teeth] part = 'rigth' names no [parts.rigth] table"),
        ({"forces.tie": {"type": "spring_damper", "first": "chassis", "second": {"at": "start"},
                         "stiffness": [1.0]}},
         "[forces.tie] in a 3-D scene the force elements are torques"),
        ({"joints.hinge": {"type": "revolute", "first": "chassis", "second": {"at": "start"}}},
         "[joints.hinge] first: body 'chassis' is planar; joints in a 3-D scene join two "
         "planar bodies"),
    ],
)
def test_3d_vehicle_keys_refuse_nonsense_in_one_line(overrides, expected):
    from icada.errors import SceneError

    with pytest.raises(SceneError) as info:
        build(load_scene(SCENE, overrides))
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith(str(SCENE)) and expected in msg, msg
