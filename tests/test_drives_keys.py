"""The keys the drive scenes added to the one scene language, checked on their own: the smooth
time function against its closed form, a reference point located on the mesh, axis frames,
prestretch, the tension probe at a fixed point against EA·ε, and one-line refusals naming the
file, the table and the key."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from icada.errors import SceneError
from icada.scenes import load_scene
from icada.scenes.builder import build
from icada.scenes.scene import TimeFunction

ROOT = Path(__file__).resolve().parents[1]
DRIVES = ROOT / "samples" / "drives"
CABLE = DRIVES / "belt_drive_cable.toml"


def test_smooth_function_is_the_cubic_step_with_its_derivatives():
    f = TimeFunction("smooth", times=(0.1, 0.3), values=(1.0, -2.0))
    t = np.linspace(0.0, 0.4, 41)
    tau = np.clip((t - 0.1) / 0.2, 0.0, 1.0)
    inside = (t >= 0.1) & (t < 0.3)
    np.testing.assert_allclose(f(t), 1.0 - 3.0 * (3 * tau**2 - 2 * tau**3), atol=1e-15)
    np.testing.assert_allclose(f(t, 1), np.where(inside, -3.0 * 6 * tau * (1 - tau) / 0.2, 0.0),
                               atol=1e-12)
    np.testing.assert_allclose(f(t, 2), np.where(inside, -3.0 * (6 - 12 * tau) / 0.04, 0.0),
                               atol=1e-9)
    # rate by central differences of the value (an independent check of the closed form)
    h = 1e-6
    ti = np.array([0.15, 0.2, 0.27])
    np.testing.assert_allclose(f(ti, 1), (f(ti + h) - f(ti - h)) / (2 * h), rtol=1e-7)


def test_smooth_position_driver_moves_the_axis_exactly():
    """The driving pulley's x follows the smooth function with its exact rate (no differences)."""
    b = build(load_scene(DRIVES / "belt_drive_planar.toml"))
    s = b.model
    for t in (0.05, 0.1, 0.15):
        x, xd = s.body_coordinates("driving", t, b.q0, np.zeros_like(b.q0))
        tau = t / 0.2
        assert x[0] == pytest.approx(-0.06 * (3 * tau**2 - 2 * tau**3), abs=1e-15)
        assert xd[0] == pytest.approx(-0.06 * 6 * tau * (1 - tau) / 0.2, rel=1e-12)


def test_point_location_is_the_material_point_there():
    """A probe at a reference point of the T's stem sits at the exact element coordinate."""
    b = build(load_scene(DRIVES / "t_junction.toml", {"probes.point_c.point": [0.2, -0.55]}))
    p = b.probes["point_c"](0.0, b.q0, b.v0)
    np.testing.assert_allclose(p, [0.2, -0.55], atol=1e-13)


def test_axis_frames_are_orthonormal_with_y_along_the_axis():
    mesh = build(load_scene(DRIVES / "belt_drive_c1.toml")).mesh
    rx, ry, rz = mesh.nodes[:, 1], mesh.nodes[:, 2], mesh.nodes[:, 3]
    np.testing.assert_allclose(ry, np.tile([0.0, 0.0, 1.0], (mesh.n_nodes, 1)), atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(rx, axis=1), 1.0, rtol=1e-14)
    np.testing.assert_allclose(rz, np.cross(rx, ry), atol=1e-15)
    # r_z points away from the pulleys: outward from the loop's centre
    out = mesh.nodes[:, 0, :2] - mesh.nodes[:, 0, :2].mean(axis=0)
    assert np.all(np.einsum("ij,ij->i", rz[:, :2], out) > 0)


def test_prestretch_scales_the_reference_not_the_initial_state():
    """The initial belt is the CAD loop; the reference is it scaled by 1/(1 + p)."""
    plain = build(load_scene(CABLE, {"initial.prestretch": 0.0}))
    b = build(load_scene(CABLE))
    ms = b.model.mesh_slice
    np.testing.assert_allclose(b.mesh.nodes[:, 0] * 1.02, plain.mesh.nodes[:, 0], rtol=1e-14)
    np.testing.assert_allclose(b.mesh.sizes * 1.02, plain.mesh.sizes, rtol=1e-14)
    e = b.model.model.coordinates(0.0, b.q0[ms])[0].reshape(b.mesh.n_nodes, 2, 2)
    np.testing.assert_allclose(e[:, 0], plain.mesh.nodes[:, 0], rtol=1e-14, atol=1e-16)


def test_tension_at_a_fixed_point_is_EA_eps_on_a_prestretched_belt():
    """quantity = "tension_field" at a point of the lower span: EA·½((1 + p)² − 1) (EA = 2 kN)."""
    over = {"probes.low": {"quantity": "tension_field", "point": [0.1, -0.05]},
            "probes.low_node": {"quantity": "tension", "point": [0.1, -0.05]}}
    b = build(load_scene(CABLE, over))
    eps = 0.5 * (1.02**2 - 1.0)
    assert b.probes["low"](0.0, b.q0, b.v0)[0] == pytest.approx(2.0e3 * eps, rel=1e-12)
    assert b.probes["low_node"](0.0, b.q0, b.v0)[0] == pytest.approx(2.0e3 * eps, rel=0.05)


@pytest.mark.parametrize(
    "scene, overrides, match",
    [
        (DRIVES / "belt_drive_c0c1.toml", {"geometry.axis": [0.0, 0.0]},
         r"\[geometry\] axis must be a non-zero \[x, y, z\]"),
        (DRIVES / "belt_drive_planar.toml", {"geometry.axis": [0.0, 0.0, 1.0]},
         r"\[geometry\] axis sets the frames of beam3d elements, not beam2d"),
        (DRIVES / "belt_drive_c1.toml", {"geometry.axis": [0.3, 0.0, 0.0]},
         r"\[geometry\] axis .* is along the centre line"),
        (DRIVES / "belt_drive_c1.toml", {"probes.strains.quantity": "strain_profil"},
         r"\[probes.strains\] quantity = 'strain_profil' is not one of .* \(did you mean "
         r"'strain_profile'\?\)"),
        (CABLE, {"probes.driven_torque.body": "idler"},
         r"\[probes.driven_torque\] body = 'idler' is not a wheel of \[contacts.belt\]"),
        (CABLE, {"probes.tight_tension.between": ["driving", "idler"]},
         r"\[probes.tight_tension\] between names 'idler', no \[bodies.idler\]"),
        (CABLE, {"probes.tight_tension.point": [0.1, 0.05]},
         r"\[probes.tight_tension\] quantity 'tension' needs point = \[x, y\] or between"),
        (CABLE, {"probes.max_slip.item": "belts"},
         r"\[probes.max_slip\] item = 'belts' names no \[contacts.belts\] \(did you mean "
         r"'belt'\?\)"),
        (CABLE, {"drivers.driving_x.position": {"type": "smooth", "times": [0.0, 0.1, 0.2],
                                                "values": [0.0, 1.0, 2.0]}},
         r"\[drivers.driving_x.position\] a smooth function has times = \[t0, t1\]"),
        (DRIVES / "belt_drive_c1.toml", {"forces.spring": {"type": "spring_damper",
                                                           "first": "driving",
                                                           "second": {"at": "start"},
                                                           "stiffness": [1.0]}},
         r"\[forces.spring\] in a 3-D scene the force elements are torques"),
        (DRIVES / "t_junction.toml", {"joints.t_junction.node": 3},
         r"\[joints.t_junction\] give one of at, node, element, fraction, point"),
    ],
)
def test_new_keys_refuse_nonsense_in_one_line(scene, overrides, match):
    with pytest.raises(SceneError, match=match) as info:
        build(load_scene(scene, overrides))
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith(str(scene))
