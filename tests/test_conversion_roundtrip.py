"""The way back: ANCF mesh (reference or deformed) -> exact B-spline; CAD -> mesh -> CAD files."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from icada.conversion import convert
from icada.conversion.inverse import to_bsplines, to_cad_model
from icada.errors import ConversionError
from icada.geometry import BSplineCurve
from icada.geometry.model import CadModel, Entity
from icada.io import read, write_json

RNG = np.random.default_rng(7)
KNOTS = np.array([0, 0, 0, 0, 0.15, 0.3, 0.3, 0.5, 0.7, 0.7, 0.7, 0.85, 1, 1, 1, 1]) * 4.0 + 1.0


def model(*curves, mpu=1.0, unit="m"):
    return CadModel(
        "rt", "json", unit, mpu, tuple(Entity(f"c{i}", c) for i, c in enumerate(curves))
    )


def curve(d):
    n = KNOTS.size - 4
    return BSplineCurve(3, KNOTS, np.cumsum(RNG.normal(size=(n, d)), axis=0))


@pytest.mark.parametrize(
    "d,kinks,element",
    [
        (2, "pin", "auto"),
        (2, "structural", "auto"),
        (3, "pin", "auto"),
        (3, "structural", "beam3d"),
    ],
)
def test_round_trip_is_exact_for_cubic_input(d, kinks, element):
    c = curve(d)
    conv = convert(model(c, mpu=0.001, unit="mm"), kinks=kinks, element=element)
    (back,) = to_bsplines(conv)
    np.testing.assert_allclose(back.knots, c.knots, rtol=0, atol=1e-14)  # u = u_a + x/c
    scale = np.abs(c.control_points).max()
    assert np.abs(back.control_points - c.control_points).max() < 1e-12 * scale


def test_round_trip_relaxed_c2_has_double_knots_and_same_curve():
    c = curve(2)
    conv = convert(model(c), relax_c2=True, kinks="pin")
    (back,) = to_bsplines(conv)
    _, mult = back.breakpoints()
    assert mult.tolist() == [2, 2, 2, 3, 2]
    u = np.linspace(*c.domain, 301)
    assert np.abs(back.evaluate(u) - c.evaluate(u)).max() < 1e-12 * np.abs(c.control_points).max()


def test_deformed_configuration_converts_back():
    c = curve(3)
    conv = convert(model(c), kinks="pin")
    mesh = conv.mesh
    rot = Rotation.from_rotvec([0.2, 0.4, -1.1]).as_matrix()
    (moved,) = to_bsplines(conv, mesh.rigidly_moved(rot, [1.0, 2.0, 3.0]))
    np.testing.assert_allclose(
        moved.control_points, c.control_points @ rot.T + [1, 2, 3], atol=1e-12
    )
    # any q (not just rigid motions): the spline space of the joints contains the deformed mesh
    q = mesh.q0 + 0.01 * RNG.normal(size=mesh.n_dof)
    (bent,) = to_bsplines(conv, mesh.constraints.expand(q))
    assert bent.n_control_points == c.n_control_points
    # and its control points are the inverse map of q
    np.testing.assert_allclose(
        bent.control_points.ravel(), np.linalg.solve(conv.map_q.toarray(), q), atol=1e-10
    )


def test_configuration_violating_c2_is_refused():
    c = curve(2)
    conv = convert(model(c), relax_c2=False, kinks="pin")
    e = conv.mesh.e0.copy()
    e[conv.mesh.constraints.slave_joint >= 0] += 0.1  # break the eliminated (C2) coordinates
    with pytest.raises(ConversionError, match="not continuous enough"):
        to_bsplines(conv, e)
    with pytest.raises(ConversionError, match="coordinates"):
        to_bsplines(conv, e[:-1])


def test_closed_periodic_belt_and_files(tmp_path):
    m = read("samples/belt.json")
    conv = convert(m)
    (back,) = to_bsplines(conv)
    orig = m.entities[0].geometry
    u = np.linspace(*orig.domain, 400)
    assert np.abs(back.evaluate(u) - orig.evaluate(u)).max() < 1e-13
    assert back.breakpoints()[1].tolist() == [1] * 7
    out = write_json(to_cad_model(conv), tmp_path / "belt_back.json")
    again = read(out).entities[0].geometry
    np.testing.assert_allclose(again.control_points, back.control_points, atol=1e-15)


@pytest.mark.parametrize("suffix", ["step", "3dm"])
def test_round_trip_through_cad_writers(tmp_path, suffix):
    from icada import io

    m = read("samples/chain.json")
    conv = convert(m, kinks="pin")
    writer = {"step": io.write_step, "3dm": io.write_3dm}[suffix]
    path = writer(to_cad_model(conv), tmp_path / f"chain.{suffix}")
    g0, g1 = m.entities[0].geometry, read(path).entities[0].geometry
    u = np.linspace(*g0.domain, 200)
    k0, k1 = g0.knots, g1.knots
    u1 = k1[0] + (u - k0[0]) * (k1[-1] - k1[0]) / (k0[-1] - k0[0])  # writers may renormalise
    assert np.abs(g1.evaluate(u1)[:, :2] - g0.evaluate(u)[:, :2]).max() < 1e-9


def test_structural_t_junction_has_no_bspline():
    through = BSplineCurve(3, [0, 0, 0, 0, 1, 1, 1, 1], [[0, 0], [1, 0.5], [2, 0.5], [3, 0]])
    foot = through.evaluate(0.4)
    branch = BSplineCurve(
        3, [0, 0, 0, 0, 1, 1, 1, 1], foot + np.array([[0, 0], [0, -0.5], [0, -1], [0, -1.5]])
    )
    conv = convert(model(through, branch))
    with pytest.raises(ConversionError, match="T-junction"):
        to_bsplines(conv)
    pinned = to_bsplines(convert(model(through, branch), junctions="pin"))
    u = np.linspace(0, 1, 50)
    assert np.abs(pinned[0].evaluate(u) - through.evaluate(u)).max() < 1e-14
    assert pinned[0].breakpoints()[0].tolist() == pytest.approx([0.4])


def test_simplify_gives_back_the_fewest_knots_after_a_rigid_motion():
    """A C2 cubic meshed with relaxed C2 comes back with double knots; ``tol`` removes them."""
    inner = np.array([0.1, 0.25, 0.4, 0.55, 0.7, 0.9]) * 4.0 + 1.0
    knots = np.concatenate([np.full(4, 1.0), inner, np.full(4, 5.0)])
    c = BSplineCurve(3, knots, np.cumsum(RNG.normal(size=(inner.size + 4, 3)), axis=0))
    conv = convert(model(c, mpu=0.001, unit="mm"), relax_c2=True, kinks="pin")
    rot = Rotation.from_rotvec([0.3, -0.2, 0.9]).as_matrix()
    e = conv.mesh.rigidly_moved(rot, [0.01, -0.02, 0.03])  # metres
    (exact,) = to_bsplines(conv, e)
    assert exact.breakpoints()[1].tolist() == [2] * inner.size
    (back,) = to_bsplines(conv, e, tol=1e-9)  # 1e-9 m = 1e-6 mm
    np.testing.assert_allclose(back.knots, knots, atol=1e-14)
    want = c.control_points @ rot.T + np.array([10.0, -20.0, 30.0])  # mm
    assert np.abs(back.control_points - want).max() < 1e-11 * np.abs(want).max()
    # a bending deformation: the same path keeps what the shape needs within tol
    mesh = conv.mesh
    bent_e = mesh.constraints.expand(mesh.q0 + 1e-4 * RNG.normal(size=mesh.n_dof))
    (bent_exact,) = to_bsplines(conv, bent_e)
    (bent,) = to_bsplines(conv, bent_e, tol=1e-4)
    u = np.linspace(*c.domain, 2001)
    assert np.abs(bent.evaluate(u) - bent_exact.evaluate(u)).max() <= 1e-4 / 0.001
    assert bent.n_control_points < bent_exact.n_control_points


def test_creased_fullplate_mesh_comes_back_with_its_crease_as_a_c0_knot_line():
    """samples/crease.json converts to fullplate (rigid crease); the way back is the mid-surface
    (r, r_x, r_y, r_xy), the crease a triple knot: the file's surface to 1e-12."""
    from icada.conversion.inverse import to_bspline_surface
    from solver.kinematics import position

    m = read("samples/crease.json")
    s = m.entities[0].geometry
    conv = convert(m)
    assert conv.mesh.element.name == "fullplate" and conv.constraint_counts() == {"rigid": 2}
    scale = np.abs(s.control_points).max()
    back = to_bspline_surface(conv)
    for k in range(2):
        np.testing.assert_allclose(back.knots[k], s.knots[k], atol=1e-15)
    assert back.breakpoints(0)[1].tolist() == [3]  # C0 at u = 0.5
    assert np.abs(back.control_points - s.control_points).max() < 1e-12 * scale
    rot = Rotation.from_rotvec([-0.4, 0.3, 1.2]).as_matrix()
    moved = to_bspline_surface(conv, conv.mesh.rigidly_moved(rot, [0.2, -0.1, 0.5]))
    want = s.control_points @ rot.T + [0.2, -0.1, 0.5]
    assert np.abs(moved.control_points - want).max() < 1e-12 * np.abs(want).max()
    # any configuration of the constrained mesh: its mid-surface, point by point
    mesh = conv.mesh
    e = mesh.constraints.expand(mesh.q0 + 0.01 * RNG.normal(size=mesh.n_dof))
    bent = to_bspline_surface(conv, e)
    assert bent.breakpoints(0)[1].tolist() == [3]
    st = RNG.random((9, 2))
    x = np.zeros((mesh.n_elements, 9, 3))
    x[..., :2] = st[None] * mesh.sizes[:, None, :]
    r = position(mesh.element, mesh.element_coordinates(e), mesh.sizes, x)
    bu, bv = conv.info["surface"].breaks
    eu, ev = np.divmod(np.arange(mesh.n_elements), bv.size - 1)
    u = bu[eu][:, None] + np.diff(bu)[eu][:, None] * st[None, :, 0]
    v = bv[ev][:, None] + np.diff(bv)[ev][:, None] * st[None, :, 1]
    assert np.abs(bent.evaluate(u.ravel(), v.ravel()) - r.reshape(-1, 3)).max() < 1e-12 * scale
