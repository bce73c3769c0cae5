"""Curve conversion B-spline -> ANCF: DOF counts, invertible maps, reproduction, joints, mass."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from icada.conversion import convert
from icada.errors import ConversionError
from icada.geometry import BSplineCurve
from icada.geometry.model import CadModel, Entity
from solver import kinematics as kin
from solver.elements import Section

RNG = np.random.default_rng(20141)
# cubic, interior multiplicities 1 (C2), 2 (C1), 1, 3 (C0 kink), 1
KNOTS = [0, 0, 0, 0, 0.15, 0.3, 0.3, 0.5, 0.7, 0.7, 0.7, 0.85, 1, 1, 1, 1]
N_CP = len(KNOTS) - 4


def model(*curves, mpu=1.0, unit="m"):
    return CadModel(
        "test", "json", unit, mpu, tuple(Entity(f"c{i}", c) for i, c in enumerate(curves))
    )


def wiggly(d, knots=KNOTS):
    n = len(knots) - 4
    t = np.linspace(0, 1, n)
    pts = np.column_stack([t * 3, np.sin(3 * t)] + ([np.cos(2 * t)] if d == 3 else []))
    return BSplineCurve(3, knots, pts + 0.2 * RNG.random((n, d)))


def mesh_points(conv, k, n=7):
    """Mesh positions (element by element) and the matching curve parameters u = u_a + x/c."""
    m, mesh = conv.entities[k], conv.mesh
    sl = slice(conv.element_offset[k], conv.element_offset[k] + m.conn.shape[0])
    t = np.linspace(0, 1, n)
    x = np.zeros((m.sizes.size, n, 3))
    x[..., 0] = m.sizes[:, None] * t
    r = kin.position(mesh.element, mesh.element_coordinates()[sl], m.sizes, x)
    x_start = np.concatenate([[0.0], np.cumsum(m.sizes)[:-1]])
    u = m.segments.breaks[0] + (x_start[:, None] + x[..., 0]) / m.scale
    return r.reshape(-1, r.shape[-1]), u.ravel()


@pytest.mark.parametrize("d", [2, 3])
def test_exact_cubic_dof_equal_control_points_and_invertible_map(d):
    c = wiggly(d)
    conv = convert(model(c, mpu=1e-3, unit="mm"), kinks="pin")
    assert conv.element == ("cable2d" if d == 2 else "cable3d")
    assert conv.mesh.n_dof == N_CP * d
    a = conv.map_q.toarray()
    assert a.shape == (N_CP * d, N_CP * d)
    assert np.linalg.matrix_rank(a) == N_CP * d
    # rows mix positions (m) and gradients (1): equilibrate before judging the conditioning
    assert np.linalg.cond(a / np.linalg.norm(a, axis=1, keepdims=True)) < 1e3
    p = c.control_points.ravel()
    np.testing.assert_allclose(conv.map_e @ p, conv.mesh.e0, atol=1e-15)
    np.testing.assert_allclose(np.linalg.solve(a, conv.mesh.q0), p, atol=1e-12)
    r, u = mesh_points(conv, 0, 21)
    assert np.abs(r - 1e-3 * c.evaluate(u)).max() < 1e-12 * 1e-3 * np.ptp(p)
    assert conv.exact and conv.geometry_error < 1e-15
    counts = conv.constraint_counts()
    assert counts == {"c1": 1, "c2": 3, "pin" if d == 2 else "spherical": 1}


def test_scale_gives_mean_unit_gradient_and_shared_gradients():
    c = wiggly(2)
    conv = convert(model(c), kinks="pin")
    m = conv.entities[0]
    assert m.scale == pytest.approx(c.length() / 1.0, rel=1e-12)
    np.testing.assert_allclose(m.sizes.sum(), c.length(), rtol=1e-12)
    # r_x at each element's start node is C'(u)/c (right-sided at the kink, as the curve evaluates)
    starts = m.segments.breaks[:-1]
    np.testing.assert_allclose(
        m.rx[m.conn[:, 0]], c.derivatives(starts, 1)[1] / m.scale, atol=1e-12
    )
    # c = length / parameter length makes the length-average of |r_x| exactly one
    xg, wg = np.polynomial.legendre.leggauss(12)
    x = np.zeros((m.sizes.size, 12, 3))
    x[..., 0] = m.sizes[:, None] * (xg + 1) / 2
    rx = kin.gradient(conv.mesh.element, conv.mesh.element_coordinates(), m.sizes, x)[..., 0]
    mean = np.sum(np.linalg.norm(rx, axis=-1) * wg * m.sizes[:, None] / 2) / m.sizes.sum()
    assert mean == pytest.approx(1.0, rel=1e-9)


def test_relax_c2_gives_shared_c1_nodes_and_structural_kink_count():
    c = wiggly(2)
    conv = convert(model(c), kinks="structural", relax_c2=True)
    n_el = conv.mesh.n_elements
    assert n_el == 6
    assert conv.mesh.n_dof == 4 * (n_el + 1)  # rigid kink joint: two node copies, one set of DOF
    assert conv.constraint_counts() == {"c1": 4, "rigid": 1}
    strict = convert(model(c), kinks="structural")
    assert strict.mesh.n_dof == conv.mesh.n_dof - 2 * 3  # three C2 conditions of Eq. 2.10


def test_kink_chain_with_pins_in_3d_has_3_dof_per_control_point():
    pts = RNG.random((10, 3))
    knots = [0, 0, 0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3, 3]
    conv = convert(model(BSplineCurve(3, knots, pts)), kinks="pin")
    assert conv.mesh.n_dof == 3 * 10
    assert conv.constraint_counts() == {"spherical": 2}


def test_lower_degree_is_elevated_exactly():
    quad = BSplineCurve(2, [0, 0, 0, 0.4, 1, 1, 1], [[0, 0], [1, 2], [2, -1], [3, 0.5]])
    conv = convert(model(quad))
    assert conv.mesh.n_dof == 2 * quad.elevate_degree().n_control_points
    r, u = mesh_points(conv, 0, 15)
    assert np.abs(r - quad.evaluate(u)).max() < 1e-13
    line = BSplineCurve(1, [0, 0, 1, 2, 3, 3], [[0, 0, 0], [1, 0, 0], [1, 1, 0], [1, 1, 1]])
    conv = convert(model(line), kinks="pin")
    assert (
        conv.element == "cable3d" and conv.mesh.n_dof == 3 * line.elevate_degree(2).n_control_points
    )
    r, u = mesh_points(conv, 0, 5)
    assert np.abs(r - line.evaluate(u)).max() < 1e-14


def circle(radius=1.0):
    s = np.sqrt(0.5)
    pts = (
        np.array([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1], [1, 0]])
        * radius
    )
    return BSplineCurve(
        2, [0, 0, 0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1, 1, 1], pts, [1, s, 1, s, 1, s, 1, s, 1]
    )


def radial_error(conv, radius):
    r, _ = mesh_points(conv, 0, 201)
    return np.abs(np.linalg.norm(r, axis=1) - radius).max()


def test_nurbs_circle_error_rate_is_fourth_order():
    from icada.conversion import approximate_segments

    errs, bounds = [], []
    for n in (16, 32, 64, 128):
        seg = approximate_segments(circle(2.0), tol=10.0, splits=np.arange(1, n) / n)
        assert seg.n_segments == n
        errs.append(seg.error)
        bounds.append(seg.bound)
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all((ratios > 14.0) & (ratios < 17.0)), ratios
    assert ratios[-1] == pytest.approx(16.0, rel=0.03)
    assert np.all(np.array(errs) <= np.array(bounds))


@pytest.mark.parametrize("tol", [1e-3, 1e-5, 1e-7])
def test_nurbs_circle_within_tolerance_independent_radial_check(tol):
    radius = 2.0
    conv = convert(model(circle(radius)), tol=tol)
    err = radial_error(conv, radius)
    assert err <= tol
    assert conv.geometry_error <= tol and not conv.exact
    assert err == pytest.approx(conv.geometry_error, rel=0.02)
    # as few elements as reach it: one bisection fewer (per quarter) misses the tolerance
    assert conv.mesh.n_elements % 4 == 0
    n = conv.mesh.n_elements
    from icada.conversion import approximate_segments

    coarse = approximate_segments(circle(radius), tol=10.0, splits=np.arange(1, n // 2) / (n // 2))
    assert coarse.error > tol
    assert conv.mesh.n_dof == 4 * n  # closed C1 chain: one shared node per element


def test_degree_four_curve_refines_only_where_needed():
    pts = np.array([[0, 0], [1, 0], [2, 0], [3, 0], [4, 0], [4.2, 1.5], [4, 3]], dtype=float)
    c = BSplineCurve(4, [0, 0, 0, 0, 0, 0.5, 0.7, 1, 1, 1, 1, 1], pts)
    conv = convert(model(c), tol=1e-6)
    sizes = conv.entities[0].sizes
    assert sizes.max() / sizes.min() >= 4  # straight part coarse, bend fine
    r, _ = mesh_points(conv, 0, 9)
    dist = max(c.closest_point(x)[2] for x in r[::5])
    assert dist <= 1e-6


def rotation(d):
    if d == 2:
        a = 0.7
        return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    return Rotation.from_rotvec([0.3, -0.8, 0.5]).as_matrix()


CASES = [
    # (dimension, element, kinks, extra, expected joint kinds)
    (2, "cable2d", "structural", {}, {"rigid", "c2"}),
    (2, "cable2d", "pin", {}, {"pin", "c2"}),
    (3, "cable3d", "pin", {}, {"spherical", "c2"}),
    (3, "beam3d", "structural", {}, {"rigid", "c2"}),
    (3, "beam3d", "spatial_pin", {"axis": (0.3, 0.2, 0.9)}, {"spatial_pin", "c2"}),
    (3, "cable3d", "eb_pin", {"axis": (2,)}, {"eb_pin", "c2"}),
    (2, "beam2d", "belt", {}, {"belt", "c2"}),
    (2, "beam2d", "structural", {}, {"rigid", "c2"}),
]


@pytest.mark.parametrize("d,element,kinks,extra,kinds", CASES)
def test_constraints_and_strain_invariant_under_rigid_motion(d, element, kinks, extra, kinds):
    curve = wiggly(d)
    rot, t = rotation(d), RNG.normal(size=d)
    if kinks == "eb_pin":
        # Eq. 4.2 equates one global component of r_x: a planar chain pinned about z, invariant
        # under the motions of its plane (rotations about z)
        curve = BSplineCurve(
            3, curve.knots, np.column_stack([curve.control_points[:, :2], np.zeros(N_CP)])
        )
        rot = np.eye(3)
        rot[:2, :2] = rotation(2)
        element = "cable3d"
    conv = convert(model(curve), element=element, kinks=kinks, **extra)
    mesh = conv.mesh
    assert {j.kind for j in mesh.joints} == kinds
    e = mesh.rigidly_moved(rot, t)
    scale = np.abs(e).max()
    assert mesh.constraints.residual(e) < 1e-13 * scale
    x = np.array([[0.0, 0, 0], [0.37, 0, 0], [0.81, 0, 0]])
    xs = x[None] * np.concatenate([mesh.sizes[:, None, None], np.ones((mesh.n_elements, 1, 2))], 2)
    strain = kin.green_lagrange(
        mesh.element, mesh.element_coordinates(e), mesh.element_coordinates(), mesh.sizes, xs
    )
    assert np.abs(strain).max() < 1e-12
    # a non-rigid change of one independent coordinate does strain it
    q = mesh.q0.copy()
    q[3] += 0.05
    e_def = mesh.constraints.expand(q)
    strain = kin.green_lagrange(
        mesh.element, mesh.element_coordinates(e_def), mesh.element_coordinates(), mesh.sizes, xs
    )
    assert np.abs(strain).max() > 1e-4


def test_g1_break_of_3d_cable_is_tangent_pin():
    # C0 knot with collinear one-sided tangents of different speed
    pts = np.array(
        [[0, 0, 0], [1, 0, 0.1], [2, 0.5, 0.2], [3, 1, 0.3], [5, 2, 0.5], [6, 3, 1], [7, 3, 2]]
    )
    conv = convert(model(BSplineCurve(3, [0, 0, 0, 0, 1, 1, 1, 2, 2, 2, 2], pts)), kinks="error")
    assert conv.element == "cable3d" and [j.kind for j in conv.mesh.joints] == ["spatial_pin"]
    # r_x,j = s r_x,i with the reference speed ratio s: three conditions, one more than the
    # B-spline's G1 knot has (its speeds are free)
    assert conv.mesh.n_dof == 3 * 7 - 3
    e = conv.mesh.rigidly_moved(rotation(3), np.ones(3))
    assert conv.mesh.constraints.residual(e) < 1e-12


def test_mass_matrix_closed_form_and_control_point_form():
    c = wiggly(2)
    rho, sec = 7850.0, Section.rectangle(0.02, 0.05)
    conv = convert(model(c), kinks="pin", relax_c2=True, section=sec)
    mesh = conv.mesh
    m = mesh.mass_matrix(rho).toarray()
    # closed form: rho A l/420 [[156, 22l, 54, -13l], ...] per element, ⊗ I2
    ref = np.zeros_like(m)
    for k, l in enumerate(mesh.sizes):
        mh = (
            rho
            * sec.area
            * l
            / 420
            * np.array(
                [
                    [156, 22 * l, 54, -13 * l],
                    [22 * l, 4 * l * l, 13 * l, -3 * l * l],
                    [54, 13 * l, 156, -22 * l],
                    [-13 * l, -3 * l * l, -22 * l, 4 * l * l],
                ]
            )
        )
        idx = mesh.dof_map[k]
        ref[np.ix_(idx, idx)] += np.kron(mh, np.eye(2))
    np.testing.assert_allclose(m, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
    # control-point coordinates: AᵀMA = ρA c ∫ N_i N_j du ⊗ I (x = c u), Gauss 4 points per span
    a = conv.map_e.toarray()
    xg, wg = np.polynomial.legendre.leggauss(4)
    br = np.unique(c.knots)
    u = ((br[:-1, None] + br[1:, None]) / 2 + np.diff(br)[:, None] / 2 * xg).ravel()
    w = (np.diff(br)[:, None] / 2 * wg).ravel()
    n = c.basis_matrix(u).toarray()
    mp = rho * sec.area * conv.entities[0].scale * np.kron(n.T @ (w[:, None] * n), np.eye(2))
    np.testing.assert_allclose(a.T @ m @ a, mp, rtol=1e-10, atol=1e-11 * np.abs(mp).max())


def test_periodic_closed_curve_shares_the_seam():
    k = np.arange(-3, 12) / 8.0
    base = np.array([[np.cos(t), 0.6 * np.sin(t)] for t in np.arange(8) * np.pi / 4])
    pts = np.vstack([base, base[:3]])
    conv = convert(model(BSplineCurve(3, k, pts, periodic=True)))
    assert conv.mesh.n_nodes == 8 and conv.mesh.n_dof == 2 * 8
    assert conv.constraint_counts() == {"c2": 8}


def test_t_junction_splits_the_through_curve():
    through = BSplineCurve(3, [0, 0, 0, 0, 1, 1, 1, 1], [[0, 0], [1, 0.5], [2, 0.5], [3, 0]])
    u = 0.37
    foot = through.evaluate(u)
    branch = BSplineCurve(
        3, [0, 0, 0, 0, 1, 1, 1, 1], foot + np.array([[0, 0], [0.1, -0.5], [0.2, -1], [0, -1.5]])
    )
    for option, joint in (("structural", "rigid"), ("pin", "pin")):
        conv = convert(model(through, branch), junctions=option)
        m0 = conv.entities[0]
        assert m0.segments.breaks.tolist() == pytest.approx([0, u, 1], abs=1e-12)
        assert [j["joint"] for j in conv.junctions] == [joint]
        tangent = through.derivatives(u, 1)[1]
        away = branch.control_points[1] - branch.control_points[0]
        cos = abs(tangent @ away) / np.linalg.norm(tangent) / np.linalg.norm(away)
        assert conv.junctions[0]["angle_deg"] == pytest.approx(np.degrees(np.arccos(cos)), abs=1e-7)
        gi, gj = conv.junctions[0]["nodes"]
        np.testing.assert_allclose(conv.mesh.nodes[gi, 0], foot, atol=1e-14)
        assert conv.exact
        assert conv.mesh.n_dof == 2 * 6 + 2 * 4 - 2 - (2 if joint == "rigid" else 0)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"element": "truss"}, "element 'truss' is unknown"),
        ({"tol": -1.0}, "tolerance must be a positive"),
        ({"kinks": "glue"}, "kinks 'glue' is unknown"),
        ({"kinks": "error"}, "kink discontinuity"),
        ({"element": "cable3d"}, "use --element beam3d"),
        ({"element": "plate"}, "is for surfaces"),
    ],
)
def test_malformed_or_impossible_requests(kwargs, match):
    with pytest.raises(ConversionError, match=match) as info:
        convert(model(wiggly(2)), **kwargs)
    assert "\n" not in str(info.value)


def test_nurbs_needs_a_tolerance_and_3d_curve_refuses_cable2d():
    with pytest.raises(ConversionError, match="give a tolerance"):
        convert(model(circle()))
    with pytest.raises(ConversionError, match="needs planar curves"):
        convert(model(wiggly(3)), element="cable2d")
    with pytest.raises(ConversionError, match="rounding floor"):
        convert(model(circle()), tol=1e-300)


def test_long_c2_chain_constraints_stay_accurate():
    # eliminating r_x at the far node instead made B grow like 3.73^n (root -2-sqrt(3));
    # convert refuses (asks for --relax-c2) whenever the reference residual is lost
    n = 40
    knots = np.concatenate([[0.0] * 4, np.linspace(0, 1, n - 2)[1:-1], [1.0] * 4])
    c = BSplineCurve(3, knots, np.cumsum(RNG.normal(size=(n, 2)), axis=0))
    conv = convert(model(c))
    mesh = conv.mesh
    assert mesh.n_dof == 2 * n
    assert mesh.constraints.residual(mesh.e0) < 1e-10 * np.abs(mesh.e0).max()
    np.testing.assert_allclose(conv.map_q @ c.control_points.ravel(), mesh.q0, atol=1e-12)
    assert np.linalg.cond(conv.map_q.toarray()) < 1e4 * n


def test_beam_cross_section_gradients():
    conv = convert(model(wiggly(2)), element="beam2d", kinks="pin")
    nodes = conv.mesh.nodes  # (r, r_x, r_y)
    t = nodes[:, 1] / np.linalg.norm(nodes[:, 1], axis=1, keepdims=True)
    np.testing.assert_allclose(nodes[:, 2], np.column_stack([-t[:, 1], t[:, 0]]), atol=1e-15)
    # a planar curve in space: the rotation-minimising frame keeps r_z on the plane normal
    planar = wiggly(2)
    rot = rotation(3)
    pts = np.column_stack([planar.control_points, np.zeros(N_CP)]) @ rot.T
    conv = convert(model(BSplineCurve(3, KNOTS, pts)), element="beam3d", kinks="pin")
    nodes = conv.mesh.nodes
    normal = rot[:, 2]
    assert np.abs(np.abs(nodes[:, 3] @ normal) - 1).max() < 1e-12
    np.testing.assert_allclose(np.linalg.norm(nodes[:, 2], axis=1), 1.0, atol=1e-14)
    assert np.abs(np.einsum("nd,nd->n", nodes[:, 2], nodes[:, 1])).max() < 1e-12


def test_plane_normal_sense_is_the_points_circulation_not_the_svds():
    """The converter's plane normal (beam3d r_y, link pin axes) takes its sense from the curve's
    circulation (right-hand rule): either sign the SVD returns gives the same normal, and the
    same curve moved along its normal keeps it (the vehicle's two tracks came out with opposite
    senses when round-off flipped the SVD's sign)."""
    from icada.conversion.frames import oriented_normal

    a = np.linspace(0.0, 2 * np.pi, 40, endpoint=False)
    ccw_xy = np.stack([np.cos(a), 2 * np.sin(a), np.zeros_like(a)], axis=1)  # about +z
    z = np.array([0.0, 0.0, 1.0])
    for pts, want in ((ccw_xy, z), (ccw_xy[::-1], -z)):
        for n in (z, -z):
            assert np.array_equal(oriented_normal(n, pts - pts.mean(axis=0)), want)
    # tilted plane: the area vector decides, for any point count and start
    R = np.linalg.qr(np.random.default_rng(3).normal(size=(3, 3)))[0]
    pts = np.roll(ccw_xy, 7, axis=0) @ R.T + 5.0
    n = oriented_normal(-R @ z, pts - pts.mean(axis=0))
    assert np.allclose(n, R @ z, atol=1e-15)
    line = np.stack([a, -a, np.zeros_like(a)], axis=1)  # no area: the largest component > 0
    assert np.array_equal(oriented_normal(-z, line - line.mean(axis=0)), z)
