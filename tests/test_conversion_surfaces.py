"""Surface conversion: bicubic plates, cubic×linear strips (cubiclinear, beam3d), creases."""

from __future__ import annotations

import numpy as np
import pytest
from geomdl import BSpline
from scipy.spatial.transform import Rotation

from icada.conversion import convert
from icada.errors import ConversionError
from icada.geometry import BSplineSurface
from icada.geometry.model import CadModel, Entity
from solver import kinematics as kin

RNG = np.random.default_rng(3)
KU = [0, 0, 0, 0, 0.4, 0.4, 1, 1, 1, 1]  # C1 knot
KV = [0, 0, 0, 0, 0.5, 1, 1, 1, 1]  # C2 knot (relaxed to C1 nodes)


def model(s, mpu=1.0):
    return CadModel("srf", "json", "m", mpu, (Entity("s", s),))


def plate_surface():
    u = np.linspace(0, 2, 6)[:, None]
    v = np.linspace(0, 1, 5)[None, :]
    net = np.stack(np.broadcast_arrays(u, v, 0.3 * np.sin(u + 2 * v)), axis=-1) + 0.05 * RNG.random(
        (6, 5, 3)
    )
    return BSplineSurface((3, 3), (KU, KV), net)


def geomdl_surface(s):
    g = BSpline.Surface()
    g.degree_u, g.degree_v = s.degree
    g.ctrlpts2d = s.control_points.tolist()
    g.knotvector_u, g.knotvector_v = [list(map(float, k)) for k in s.knots]
    return g


def mesh_vs_geomdl(conv, s, n=6):
    """Max |mesh − geomdl| at interior points of every element (plates)."""
    mesh = conv.mesh
    parts = conv.info["surface"]
    bu, bv = parts.breaks
    rng = np.random.default_rng(0)
    st = rng.random((n, 2))
    x = np.zeros((mesh.n_elements, n, 3))
    x[..., 0] = mesh.sizes[:, 0:1] * st[:, 0]
    x[..., 1] = mesh.sizes[:, 1:2] * st[:, 1]
    r = kin.position(mesh.element, mesh.element_coordinates(), mesh.sizes, x)
    eu, ev = np.divmod(np.arange(mesh.n_elements), bv.size - 1)
    u = bu[eu][:, None] + np.diff(bu)[eu][:, None] * st[:, 0]
    v = bv[ev][:, None] + np.diff(bv)[ev][:, None] * st[:, 1]
    ref = np.array(
        geomdl_surface(s).evaluate_list(np.column_stack([u.ravel(), v.ravel()]).tolist())
    )
    return np.abs(r.reshape(-1, 3) - ref).max()


def test_bicubic_plate_is_exact_against_geomdl():
    s = plate_surface()
    conv = convert(model(s))
    assert conv.element == "plate" and conv.exact
    assert conv.mesh.n_elements == 2 * 2
    assert mesh_vs_geomdl(conv, s) < 1e-12
    np.testing.assert_allclose(conv.map_e @ s.control_points.ravel(), conv.mesh.e0, atol=1e-14)
    # C1 in u and (relaxed) C2 in v: 3 × 3 shared nodes, 4 vectors of 3 components each
    assert conv.mesh.n_dof == 3 * 3 * 4 * 3
    assert any("C2 knot lines relaxed" in f for f in conv.flags)


def test_plate_mass_closed_form_and_control_point_form():
    s = plate_surface()
    rho, t = 2700.0, 0.004
    conv = convert(model(s), thickness=t)
    mesh = conv.mesh
    m = mesh.mass_matrix(rho)
    a, b = mesh.sizes[0]
    i = mesh.dof_map[0][0]
    # element 0 corner A is not shared with any other element: its (r, r) entry is the closed form
    assert m[i, i] == pytest.approx(169 / 1225 * rho * t * a * b, rel=1e-12)
    # AᵀMA = ρ t c_u c_v (∫N_i N_k du)(∫N_j N_l dv) ⊗ I3 (x = c_u u, y = c_v v)
    amat = conv.map_e.toarray()
    cu, cv = conv.info["surface"].scales
    gram = []
    for kn in s.knots:
        from icada.geometry import BSplineCurve

        curve = BSplineCurve(3, kn, np.zeros((len(kn) - 4, 2)))
        xg, wg = np.polynomial.legendre.leggauss(4)
        br = np.unique(kn)
        u = ((br[:-1, None] + br[1:, None]) / 2 + np.diff(br)[:, None] / 2 * xg).ravel()
        w = (np.diff(br)[:, None] / 2 * wg).ravel()
        n = curve.basis_matrix(u).toarray()
        gram.append(n.T @ (w[:, None] * n))
    ref = rho * t * cu * cv * np.kron(np.kron(gram[0], gram[1]), np.eye(3))
    got = amat.T @ m.toarray() @ amat
    np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-12 * np.abs(ref).max())


def ruled_strip(twist):
    u = np.linspace(0, 3, 5)
    a = np.column_stack([u, 0.4 * np.sin(u), 0 * u])
    g = np.array(
        [0, 1 / 6, 1 / 2, 5 / 6, 1]
    )  # Greville abscissae: these coefficients are linear in u
    width = np.column_stack([0 * u, 0 * u + 0.3, 0.3 * g])  # strip condition
    if twist:
        width = width + np.column_stack([0 * u, 0 * u, 0.2 * np.sin(2 * u)])
    net = np.stack([a, a + width], axis=1)
    return BSplineSurface((3, 1), ([0, 0, 0, 0, 0.5, 1, 1, 1, 1], [0, 0, 1, 1]), net)


def strip_error(conv, s):
    mesh, parts = conv.mesh, conv.info["surface"]
    bu, bv = parts.breaks
    st = np.random.default_rng(1).random((7, 2))
    x = np.zeros((mesh.n_elements, 7, 3))
    x[..., 0] = mesh.sizes[:, None] * st[:, 0]
    x[..., 1] = parts.width * (st[:, 1] - 0.5)
    r = kin.position(mesh.element, mesh.element_coordinates(), mesh.sizes, x)
    u = bu[:-1, None] + np.diff(bu)[:, None] * st[:, 0]
    v = np.broadcast_to(st[:, 1], u.shape)
    return np.abs(r - s.evaluate(u.ravel(), v.ravel()).reshape(r.shape)).max()


def test_strip_condition_selects_reduced_beam3d():
    s = ruled_strip(twist=False)
    conv = convert(model(s))
    assert conv.element == "beam3d" and conv.reduced
    assert any("reduced element" in f for f in conv.flags)
    assert strip_error(conv, s) < 1e-12
    twisted = ruled_strip(twist=True)
    conv = convert(model(twisted))
    assert conv.element == "cubiclinear" and not conv.reduced
    assert strip_error(conv, twisted) < 1e-12
    np.testing.assert_allclose(
        conv.map_e @ twisted.control_points.ravel(), conv.mesh.e0, atol=1e-14
    )
    with pytest.raises(ConversionError, match="r_y is not linear"):
        convert(model(twisted), element="beam3d")
    # the reduced beam misses the x²y, x³y terms: forcing it on the twisted strip would be wrong
    beam_like = convert(model(twisted), element="cubiclinear")
    assert beam_like.mesh.n_dof == 3 * 4 * 3


def creased_plate():
    u = np.array([0, 0.3, 0.6, 1.0, 1.3, 1.6, 2.0])[:, None]
    v = np.linspace(0, 1, 4)[None, :]
    z = np.where(u <= 1.0, 0.0, (u - 1.0) * 0.8) + 0 * v
    net = np.stack(np.broadcast_arrays(u, v, z), axis=-1)
    return BSplineSurface(
        (3, 3), ([0, 0, 0, 0, 0.5, 0.5, 0.5, 1, 1, 1, 1], [0, 0, 0, 0, 1, 1, 1, 1]), net
    )


def test_crease_pin_keeps_r_and_r_y_and_is_invariant():
    s = creased_plate()
    with pytest.raises(ConversionError, match="plate cannot express a structural crease") as info:
        convert(model(s), element="plate")
    assert "\n" not in str(info.value)
    conv = convert(model(s), kinks="pin")
    mesh = conv.mesh
    assert conv.constraint_counts() == {"belt": 2}
    assert mesh_vs_geomdl(conv, s) < 1e-12
    rot = Rotation.from_rotvec([0.5, -0.2, 0.9]).as_matrix()
    e = mesh.rigidly_moved(rot, [0.1, 0.2, 0.3])
    assert mesh.constraints.residual(e) < 1e-13
    x = np.array([[0.1, 0.2, 0], [0.3, 0.05, 0]])
    strain = kin.green_lagrange(
        mesh.element,
        mesh.element_coordinates(e),
        mesh.element_coordinates(),
        mesh.sizes,
        np.broadcast_to(x, (mesh.n_elements, 2, 3)),
    )
    assert np.abs(strain).max() < 1e-12


def test_surface_refusals():
    with pytest.raises(ConversionError, match="needs a cubic×linear strip"):
        convert(model(plate_surface()), element="cubiclinear")
    weights = np.ones((6, 5))
    rational = BSplineSurface((3, 3), (KU, KV), plate_surface().control_points, weights)
    with pytest.raises(ConversionError, match="rational"):
        convert(model(rational))


def test_plate_way_back_is_exact_and_strip_refuses():
    from icada.conversion.inverse import to_bspline_surface

    s = creased_plate()
    conv = convert(model(s), kinks="pin")
    back = to_bspline_surface(conv)
    for k in range(2):
        np.testing.assert_allclose(back.knots[k], s.knots[k], atol=1e-15)
    np.testing.assert_allclose(back.control_points, s.control_points, atol=1e-13)
    # a rigidly moved configuration comes back as the moved surface
    rot = Rotation.from_rotvec([0.1, 0.7, -0.3]).as_matrix()
    moved = to_bspline_surface(conv, conv.mesh.rigidly_moved(rot, [1.0, 0.0, -1.0]))
    np.testing.assert_allclose(
        moved.control_points, s.control_points @ rot.T + [1, 0, -1], atol=1e-13
    )
    # C2 knot lines come back as double knots (relaxed), same surface
    p = plate_surface()
    back = to_bspline_surface(convert(model(p)))
    assert back.breakpoints(1)[1].tolist() == [2]
    uv = np.random.default_rng(5).random((50, 2))
    assert np.abs(back.evaluate(uv[:, 0], uv[:, 1]) - p.evaluate(uv[:, 0], uv[:, 1])).max() < 1e-13
    with pytest.raises(ConversionError, match="lacks the x²y, x³y"):
        to_bspline_surface(convert(model(ruled_strip(twist=False))))


def test_plate_way_back_simplified_after_a_rigid_motion_has_the_original_knots():
    from icada.conversion.inverse import to_bspline_surface

    p = plate_surface()
    conv = convert(model(p))
    rot = Rotation.from_rotvec([0.4, -0.2, 0.5]).as_matrix()
    e = conv.mesh.rigidly_moved(rot, [0.5, 1.0, -2.0])
    assert to_bspline_surface(conv, e).breakpoints(1)[1].tolist() == [2]
    back = to_bspline_surface(conv, e, tol=1e-10)
    for k in range(2):
        np.testing.assert_allclose(back.knots[k], p.knots[k], atol=1e-15)
    np.testing.assert_allclose(back.control_points, p.control_points @ rot.T + [0.5, 1, -2],
                               atol=1e-12)


def _crease_pairs(conv):
    return [j.nodes for j in conv.mesh.joints]


def test_plate_has_no_invariant_linear_relation_that_stops_the_crease_rotation():
    """Why structural plate creases are refused: every scalar-coefficient relation (the only
    rotation-invariant linear ones) between the two nodes' gradients that the reference satisfies
    is still satisfied when patch j turns about the crease line."""
    s = creased_plate()
    with pytest.raises(ConversionError, match="span only the tangent plane.*--kinks pin") as info:
        convert(model(s), element="plate", kinks="structural")
    assert "\n" not in str(info.value)
    conv = convert(model(s), kinks="pin")
    nodes = conv.mesh.nodes
    for ni, nj in _crease_pairs(conv):
        g = np.stack([*nodes[ni, 1:], *nodes[nj, 1:]], axis=1)  # (3, 6): r_x r_y r_xy of i, j
        _, sv, vt = np.linalg.svd(g)
        null = vt[np.sum(sv > 1e-12 * sv[0]) :]
        assert null.shape[0] == 3  # relations exist (r_y,i = r_y,j, r_xy = 0 on flat sides) ...
        rot = axis_rotation(nodes[ni, 2], 0.6)
        moved = np.stack([*nodes[ni, 1:], *(nodes[nj, 1:] @ rot.T)], axis=1)
        # ... but none of them sees patch j turning about the crease (r_y) axis
        assert np.abs(moved @ null.T).max() < 1e-12
        assert np.abs(nodes[nj, 1] @ rot.T - nodes[nj, 1]).max() > 0.1


def axis_rotation(axis, angle):
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx


def creased_strip():
    """Cubic×linear strip with a crease at u = 0.5 (constant cross vector: strip condition)."""
    x = np.array([0.0, 0.2, 0.4, 0.6, 0.8, 1.0, 1.2])
    z = np.where(x <= 0.6, 0.05 * np.sin(3 * x), 0.05 * np.sin(1.8) + 0.7 * (x - 0.6))
    a = np.column_stack([x, 0 * x, z])
    net = np.stack([a, a + [0.0, 0.3, 0.0]], axis=1)
    return BSplineSurface(
        (3, 1), ([0, 0, 0, 0, 0.5, 0.5, 0.5, 1, 1, 1, 1], [0, 0, 1, 1]), net, name="strip"
    )


def _turn_second_patch(mesh, first_copy, pivot, rot):
    """Configuration with every node from ``first_copy`` on rotated about ``pivot``."""
    x = mesh.nodes.copy()
    x[first_copy:, 0] = (x[first_copy:, 0] - pivot) @ rot.T + pivot
    x[first_copy:, 1:] = x[first_copy:, 1:] @ rot.T
    return x.reshape(-1)


def test_structural_strip_crease_is_rigid_and_invariant_with_beam3d():
    s = creased_strip()
    with pytest.raises(ConversionError, match="cubiclinear cannot express.*--element beam3d"):
        convert(model(s), element="cubiclinear", kinks="structural")
    conv = convert(model(s), kinks="structural")
    mesh = conv.mesh
    assert conv.element == "beam3d" and conv.constraint_counts() == {"rigid": 1}
    assert strip_error(conv, s) < 1e-12
    # 2 nodes per side of the crease, 12 coordinates each, minus the 12 rigid equations
    assert mesh.n_dof == 4 * 12 - 12
    for seed in range(3):
        rng = np.random.default_rng(seed)
        rot = Rotation.random(random_state=rng).as_matrix()
        e = mesh.rigidly_moved(rot, rng.normal(size=3))
        assert mesh.constraints.residual(e) < 1e-13
        x = np.array([[0.1, 0.05, 0.0], [0.3, -0.1, 0.0]])
        strain = kin.green_lagrange(
            mesh.element,
            mesh.element_coordinates(e),
            mesh.element_coordinates(),
            mesh.sizes,
            np.broadcast_to(x, (mesh.n_elements, 2, 3)),
        )
        assert np.abs(strain).max() < 1e-12
    ni, nj = mesh.joints[0].nodes
    bend = _turn_second_patch(mesh, nj, mesh.nodes[ni, 0], axis_rotation(mesh.nodes[ni, 2], 0.3))
    assert mesh.constraints.residual(bend) > 1e-2  # rigid: the relative rotation is eliminated
    hinge = convert(model(s), kinks="pin").mesh
    assert [j.kind for j in hinge.joints] == ["belt"]
    assert hinge.constraints.residual(bend) < 1e-12  # the belt/hinge crease lets it turn


def test_crease_along_constant_v_is_converted_by_exchanging_u_and_v():
    from icada.conversion.inverse import to_bspline_surface
    from icada.conversion.surfaces import transposed

    s = creased_plate()
    t = transposed(s)  # the same crease, now at v = 0.5
    assert t.control_points.shape[:2] == (4, 7)
    ref = convert(model(s), kinks="pin")
    conv = convert(model(t), kinks="pin")
    assert any("u and v exchanged" in f for f in conv.flags)
    assert conv.constraint_counts() == {"belt": 2} and conv.exact
    assert conv.mesh.n_dof == ref.mesh.n_dof
    np.testing.assert_allclose(conv.mesh.e0, ref.mesh.e0, atol=1e-15)
    # the map acts on the file's own control-point order
    np.testing.assert_allclose(conv.map_e @ t.control_points.ravel(), conv.mesh.e0, atol=1e-14)
    # mesh points against geomdl evaluating the file's surface at (u, v) = (v', u')
    mesh, parts = conv.mesh, conv.info["surface"]
    st = np.random.default_rng(2).random((6, 2))
    x = np.zeros((mesh.n_elements, 6, 3))
    x[..., 0], x[..., 1] = mesh.sizes[:, 0:1] * st[:, 0], mesh.sizes[:, 1:2] * st[:, 1]
    r = kin.position(mesh.element, mesh.element_coordinates(), mesh.sizes, x)
    bu, bv = parts.breaks
    eu, ev = np.divmod(np.arange(mesh.n_elements), bv.size - 1)
    mesh_u = (bu[eu][:, None] + np.diff(bu)[eu][:, None] * st[:, 0]).ravel()
    mesh_v = (bv[ev][:, None] + np.diff(bv)[ev][:, None] * st[:, 1]).ravel()
    pts = geomdl_surface(t).evaluate_list(np.column_stack([mesh_v, mesh_u]).tolist())
    assert np.abs(r.reshape(-1, 3) - np.array(pts)).max() < 1e-12
    back = to_bspline_surface(conv)
    for k in range(2):
        np.testing.assert_allclose(back.knots[k], t.knots[k], atol=1e-15)
    np.testing.assert_allclose(back.control_points, t.control_points, atol=1e-13)
    with pytest.raises(ConversionError, match="structural crease"):
        convert(model(t), element="plate")


def test_creases_in_both_directions_are_refused():
    s = creased_plate()
    u = s.insert_knot(1, 0.5, 3)
    net = np.array(u.control_points)
    net[:, 4:, 2] += 0.3  # rows after the triple knot v = 0.5 lift: a second crease, along v
    bent = BSplineSurface(u.degree, u.knots, net)
    with pytest.raises(ConversionError, match="creases along both constant u and constant v"):
        convert(model(bent), kinks="pin")


def multi(*geometries):
    ents = tuple(Entity(f"e{k}", g) for k, g in enumerate(geometries))
    return CadModel("multi", "json", "m", 1.0, ents)


def test_several_plates_stack_into_one_mesh():
    a = plate_surface()
    b = a.transformed(np.eye(3), [0.0, 3.0, 0.0])
    ca, cb = convert(model(a)), convert(model(b))
    conv = convert(multi(a, b))
    mesh = conv.mesh
    assert conv.element == "plate" and conv.exact
    assert mesh.n_elements == ca.mesh.n_elements + cb.mesh.n_elements
    assert mesh.n_dof == ca.mesh.n_dof + cb.mesh.n_dof
    np.testing.assert_allclose(mesh.e0, np.concatenate([ca.mesh.e0, cb.mesh.e0]), atol=0)
    p = np.concatenate([a.control_points.ravel(), b.control_points.ravel()])
    np.testing.assert_allclose(conv.map_e @ p, mesh.e0, atol=1e-14)
    # the mass matrix is block diagonal: no coupling between the pieces
    m = mesh.mass_matrix(1000.0).toarray()
    n = ca.mesh.n_coordinates
    assert np.abs(m[:n, n:]).max() == 0
    np.testing.assert_allclose(m[:n, :n], ca.mesh.mass_matrix(1000.0).toarray(), rtol=1e-14)
    assert not any("touch" in f for f in conv.flags)
    # the two halves of the creased plate share the crease edge: stacked, flagged, not joined
    net, k = creased_plate().control_points, [0.0] * 4 + [1.0] * 4
    halves = [BSplineSurface((3, 3), (k, k), net[rows]) for rows in (slice(0, 4), slice(3, 7))]
    touching = convert(multi(*halves))
    assert any("e0 and e1 touch but are not joined" in f for f in touching.flags)
    assert touching.mesh.n_dof == 2 * 4 * 4 * 3 and not touching.mesh.joints


def test_creased_strip_and_plate_or_curve_mixtures():
    from icada.geometry import BSplineCurve

    strip = creased_strip()
    cps = [[0, 1, 0], [1, 1.5, 0], [2, 1, 0.5], [3, 1, 0]]
    curve = BSplineCurve(3, [0, 0, 0, 0, 1, 1, 1, 1], cps)
    conv = convert(multi(curve, strip), kinks="structural")
    alone_c = convert(multi(curve), element="beam3d", section=conv.mesh.element.section)
    alone_s = convert(model(strip), kinks="structural")
    assert conv.element == "beam3d" and conv.reduced
    assert conv.mesh.n_dof == alone_c.mesh.n_dof + alone_s.mesh.n_dof
    assert conv.constraint_counts() == {"rigid": 1}
    np.testing.assert_allclose(conv.mesh.e0, np.concatenate([alone_c.mesh.e0, alone_s.mesh.e0]))
    assert conv.geometry_error < 1e-12
    rot = Rotation.from_rotvec([0.2, 0.4, -0.6]).as_matrix()
    assert conv.mesh.constraints.residual(conv.mesh.rigidly_moved(rot, [1, 2, 3])) < 1e-13
    separately = r"surfaces become plate.*convert curves \(e0\) and surface e1 separately"
    with pytest.raises(ConversionError, match=separately) as info:
        convert(multi(curve, plate_surface()))
    assert "\n" not in str(info.value)
    with pytest.raises(ConversionError, match=r"different elements \(e0 -> plate, e1 -> beam3d\)"):
        convert(multi(plate_surface(), strip), kinks="structural")
    with pytest.raises(ConversionError, match="element cable3d cannot represent a surface"):
        convert(multi(curve, strip), element="cable3d")


R_CYL, H_CYL = 2.0, 1.5


def nurbs_cylinder():
    """Quarter cylinder of radius 2, height 1.5: quadratic rational arc in u × linear in v."""
    arc = np.array([[R_CYL, 0], [R_CYL, R_CYL], [0, R_CYL]])
    cps = np.stack([np.column_stack([arc, np.full(3, z)]) for z in (0.0, H_CYL)], axis=1)
    w = np.array([[1, 1], [np.sqrt(0.5)] * 2, [1, 1]])
    return BSplineSurface((2, 1), ([0, 0, 0, 1, 1, 1], [0, 0, 1, 1]), cps, w, name="cyl")


def radial_error(mesh, n=9):
    """Max |ρ − R| of mesh points (analytic distance to the cylinder)."""
    t = np.linspace(0, 1, n)
    s_, t_ = [g.ravel() for g in np.meshgrid(t, t, indexing="ij")]
    x = np.zeros((mesh.n_elements, s_.size, 3))
    x[..., 0], x[..., 1] = mesh.sizes[:, 0:1] * s_, mesh.sizes[:, 1:2] * t_
    r = kin.position(mesh.element, mesh.element_coordinates(), mesh.sizes, x)
    return np.abs(np.hypot(r[..., 0], r[..., 1]) - R_CYL).max()


def strip_radial_error(conv, n=9):
    """Max |ρ − R| of a strip mesh's points (y across the width w)."""
    mesh, w = conv.mesh, conv.info["surface"].width
    t = np.linspace(0, 1, n)
    s_, t_ = [g.ravel() for g in np.meshgrid(t, t, indexing="ij")]
    x = np.zeros((mesh.n_elements, s_.size, 3))
    x[..., 0], x[..., 1] = mesh.sizes[:, None] * s_, w * (t_ - 0.5)
    r = kin.position(mesh.element, mesh.element_coordinates(), mesh.sizes, x)
    assert np.abs(r[..., 2].min()) < 1e-12 and r[..., 2].max() == pytest.approx(H_CYL, abs=1e-12)
    return np.abs(np.hypot(r[..., 0], r[..., 1]) - R_CYL).max()


def test_nurbs_cylinder_patch_converges_at_rate_h4():
    from icada.conversion.surface_approx import approximate_plate
    from solver.elements import Plate
    from solver.mesh import Mesh

    s = nurbs_cylinder()
    errs, radial = [], []
    for n in (4, 8, 16):
        a = approximate_plate(s, 1.0, None, (np.pi, H_CYL), (np.linspace(0, 1, n + 1), [0, 1.0]))
        errs.append(a.error)
        radial.append(radial_error(Mesh(Plate(thickness=0.01), a.nodes, a.conn, a.sizes)))
        assert a.error <= a.bound
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all((ratios > 14) & (ratios < 18)), ratios  # O(h⁴): ×16 per halving
    # the closest-point error equals the analytic distance to the cylinder (to sampling)
    np.testing.assert_allclose(radial, errs, rtol=0.05)


def test_nurbs_and_high_degree_surfaces_refine_to_the_tolerance():
    from icada.conversion.inverse import to_bspline_surface

    s = nurbs_cylinder()
    with pytest.raises(ConversionError, match="rational.*give a tolerance"):
        convert(model(s))
    with pytest.raises(ConversionError, match="cubic×linear strips or bicubic plates, not cable3d"):
        convert(model(s), tol=1e-4, element="cable3d")
    for tol in (1e-4, 1e-6):
        conv = convert(model(s), tol=tol, element="plate")
        assert conv.element == "plate" and not conv.exact and conv.tolerance == tol
        assert conv.geometry_error <= tol and radial_error(conv.mesh) <= tol
        bu, bv = conv.info["surface"].breaks
        assert bv.tolist() == [0, 1]  # linear in v: only u is refined
        assert any("approximated by" in f for f in conv.flags)
        # auto: the cylinder is a ruled strip with r_y = axis constant -> the reduced beam3d,
        # on the same u breaks (its position equals the plate's), half the coordinates
        strip = convert(model(s), tol=tol)
        assert strip.element == "beam3d" and strip.reduced and strip.geometry_error <= tol
        assert strip.mesh.n_elements == bu.size - 1 and strip.mesh.n_dof == conv.mesh.n_dof // 2
        assert strip_radial_error(strip) == pytest.approx(radial_error(conv.mesh), rel=1e-9)
        cl = convert(model(s), tol=tol, element="cubiclinear")
        assert cl.element == "cubiclinear" and strip_radial_error(cl) <= tol
    # the way back gives the (polynomial) bicubic surface of the mesh, within tol of the cylinder
    back = to_bspline_surface(conv)
    uv = np.random.default_rng(4).random((40, 2))
    p = back.evaluate(uv[:, 0], uv[:, 1])
    assert np.abs(np.hypot(p[:, 0], p[:, 1]) - R_CYL).max() <= 1e-6
    # degree 4 (an elevated bicubic): the Hermite plate is exact on the surface's own grid
    cubic = plate_surface()
    conv = convert(model(cubic.elevate_degree(0)), tol=1e-9)
    assert conv.mesh.n_elements == 4 and conv.geometry_error < 1e-12
    assert mesh_vs_geomdl(conv, cubic) < 1e-12
