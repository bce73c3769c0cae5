"""Linear joint constraints: DOF counts worked out by hand, invariance under rigid motions,
zero strain,
relative motions each joint must allow / forbid, refusals and redundancy."""

from __future__ import annotations

import numpy as np
import pytest

from solver.constraints import Joint
from solver.elements import Beam2D, Beam3D, Cable2D, Cable3D, CubicLinear, Plate, Section
from solver.errors import SolverError
from solver.kinematics import green_lagrange
from solver.mesh import Mesh
from solver.quadrature import tensor_rule

RNG = np.random.default_rng(11)
SEC = Section.rectangle(0.02, 0.04)


def rotation(dim, rng=RNG):
    if dim == 2:
        a = rng.uniform(0, 2 * np.pi)
        return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def axis_rotation(axis, angle):
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx


def strain_points(el, mesh):
    if el.size_width == 2:
        p, _ = tensor_rule(3, 3)
        x = np.zeros((mesh.n_elements, p.shape[0], 3))
        x[..., :2] = p[None] * mesh.sizes[:, None, :]
        return x
    p, _ = tensor_rule(4, 2, 2)
    x = np.zeros((mesh.n_elements, p.shape[0], 3))
    x[..., 0] = p[None, :, 0] * mesh.sizes[:, None]
    x[..., 1] = (p[None, :, 1] - 0.5) * 0.04
    x[..., 2] = (p[None, :, 2] - 0.5) * 0.02 if el.dim == 3 else 0.0
    return x


KINKED2 = np.array([[0.0, 0.0], [0.6, 0.1], [0.9, 0.7]])
KINKED3 = np.array([[0.0, 0.0, 0.0], [0.6, 0.1, 0.2], [0.9, 0.7, 0.1], [0.5, 1.0, 0.6]])
COLLINEAR3 = np.array([[0.0, 0.0, 0.0], [0.3, 0.2, 0.1], [1.2, 0.8, 0.4]])


def cases():
    """(id, mesh) for every joint kind with every element that can express it."""
    out = []
    for el in (Cable2D(SEC), Beam2D(SEC), CubicLinear(SEC, dim=2)):
        out += [
            (f"{el.name}-pin", Mesh.polyline(el, KINKED2, 2, corner="pin")),
            (f"{el.name}-rigid", Mesh.polyline(el, KINKED2, 2, corner="rigid")),
            (
                f"{el.name}-c1",
                Mesh.straight(el, 1.3, 3, direction=np.array([1.0, 2.0]), joint="c1"),
            ),
        ]
    for el in (Cable3D(SEC), Beam3D(SEC), CubicLinear(SEC, dim=3)):
        out += [
            (f"{el.name}-spherical", Mesh.polyline(el, KINKED3, 2, corner="spherical")),
            (f"{el.name}-c1", Mesh.polyline(el, COLLINEAR3, 2, corner="c1")),
        ]
    out.append(("beam3d-rigid", Mesh.polyline(Beam3D(SEC), KINKED3, 2, corner="rigid")))
    out.append(("beam3d-belt", Mesh.straight(Beam3D(SEC), 1.0, 3, joint="belt")))
    out.append(("cubiclinear3-belt", Mesh.straight(CubicLinear(SEC, dim=3), 1.0, 3, joint="belt")))
    out.append(("cable3d-eb_pin", Mesh.straight(Cable3D(SEC), 1.0, 3, joint="eb_pin")))
    line = Mesh.straight(Cable3D(SEC), 1.0, 3, direction=np.array([1.0, 2.0, 2.0]), joint="pin")
    along = tuple(Joint("spatial_pin", j.nodes, axis=(1 / 3, 2 / 3, 2 / 3)) for j in line.joints)
    out.append(
        (
            "cable3d-spatial_pin-axial",
            Mesh(line.element, line.nodes, line.connectivity, line.sizes, along),
        )
    )
    base = Mesh.polyline(Beam3D(SEC), KINKED3, 1, corner="pin")
    axis = tuple(np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5]))
    spj = tuple(Joint("spatial_pin", j.nodes, axis=axis) for j in base.joints)
    out.append(
        (
            "beam3d-spatial_pin-any",
            Mesh(base.element, base.nodes, base.connectivity, base.sizes, spj),
        )
    )
    for el in (Cable2D(SEC), Beam2D(SEC), Cable3D(SEC), Beam3D(SEC), CubicLinear(SEC, dim=3)):
        m = Mesh.polyline(
            el,
            np.array([[0.0] * el.dim, [0.25] + [0.0] * (el.dim - 1), [1.0] + [0.0] * (el.dim - 1)]),
            2,
            corner="c1",
        )
        out.append((f"{el.name}-c2", m.with_joints(c2_joints(m))))
    out.append(("plate-c1", plate_with_copies()))
    return out


def c2_joints(mesh):
    """C2 between consecutive elements of a chain (element e ends where e+1 starts)."""
    return [Joint("c2", elements=(e, e + 1)) for e in range(mesh.n_elements - 1)]


def plate_with_copies():
    m = Mesh.rectangle(Plate(thickness=0.01), 1.0, 0.5, 2, 1)
    # split node 1 (shared mid-edge node) into a copy used by element 1, joined by c1
    nodes = np.concatenate([m.nodes, m.nodes[[1]]])
    conn = m.connectivity.copy()
    conn[1][conn[1] == 1] = m.n_nodes
    return Mesh(m.element, nodes, conn, m.sizes, (Joint("c1", (1, m.n_nodes)),))


CASES = cases()


@pytest.mark.parametrize("mesh", [c[1] for c in CASES], ids=[c[0] for c in CASES])
def test_rigid_motion_satisfies_constraints_and_has_zero_strain(mesh):
    el = mesh.element
    assert mesh.constraints.residual(mesh.e0) < 1e-12
    np.testing.assert_allclose(mesh.constraints.expand(mesh.q0), mesh.e0, atol=1e-13)
    for _ in range(3):
        e = mesh.rigidly_moved(rotation(el.dim), RNG.normal(size=el.dim))
        assert mesh.constraints.residual(e) < 1e-12
        strain = green_lagrange(
            el,
            mesh.element_coordinates(e),
            mesh.element_coordinates(),
            mesh.sizes,
            strain_points(el, mesh),
        )
        assert np.abs(strain).max() < 1e-12
    # a random admissible motion does strain the mesh (the strain check can fail)
    q = mesh.q0 + 0.05 * RNG.normal(size=mesh.n_dof)
    strain = green_lagrange(
        el,
        mesh.element_coordinates(mesh.constraints.expand(q)),
        mesh.element_coordinates(),
        mesh.sizes,
        strain_points(el, mesh),
    )
    assert np.abs(strain).max() > 1e-4


def test_dof_counts_by_hand():
    # planar cable chain, n elements, pins: 2n nodes × 4 coordinates − 2 per pin = 4(n+1) + 2(n−1)
    for n in (1, 2, 5):
        assert Mesh.straight(Cable2D(SEC), 1.0, n, joint="pin").n_dof == 4 * (n + 1) + 2 * (n - 1)
        # shared nodes (C1): 4(n+1); rigid planar-cable kinks remove 4 per joint from 8n
        assert Mesh.straight(Cable2D(SEC), 1.0, n).n_dof == 4 * (n + 1)
        assert Mesh.straight(Cable2D(SEC), 1.0, n, joint="rigid").n_dof == 4 * (n + 1)
        # C2 cable chain = cubic C2 spline: n + 3 control points × 2
        m = Mesh.straight(Cable2D(SEC), 1.0, n)
        assert m.with_joints(c2_joints(m)).n_dof == 2 * (n + 3)
    # spatial: beam3d chain with spatial pins: 24n − 6(n−1); Euler–Bernoulli pins 12n − 4(n−1)
    assert Mesh.straight(Beam3D(SEC), 1.0, 4, joint="spatial_pin").n_dof == 24 * 4 - 6 * 3
    assert Mesh.straight(Cable3D(SEC), 1.0, 4, joint="eb_pin").n_dof == 12 * 4 - 4 * 3
    assert Mesh.straight(Beam3D(SEC), 1.0, 4, joint="belt").n_dof == 24 * 4 - 6 * 3
    assert Mesh.straight(Beam3D(SEC), 1.0, 4, joint="rigid").n_dof == 12 * 5
    # clamped end of a planar cable: 4 coordinates fixed
    m = Mesh.straight(Cable2D(SEC), 1.0, 3).with_joints([Joint("prescribed", (0,))])
    assert m.n_dof == 4 * 4 - 4
    np.testing.assert_array_equal(m.constraints.b[:4], [0.0, 0.0, 1.0, 0.0])  # r = 0, r_x = e_x
    assert np.count_nonzero(m.constraints.b) == 1


def test_eight_link_chain_of_thesis_2_6_1():
    """8 planar shear-deformable links pinned together: 96 − 2·7 = 82; the base pin leaves the
    80 DOF
    of the thesis (8 rigid relative rotations + 8 × 9 deformation modes)."""
    chain = Mesh.straight(Beam2D(Section.rectangle(0.01, 0.01)), 1.0, 8, joint="pin")
    assert chain.n_coordinates == 96 and chain.n_dof == 82
    based = chain.with_joints([Joint("prescribed", (0,), kinds=("r",), name="base")])
    assert based.n_dof == 80 == 8 * 1 + 8 * 9
    lc = based.constraints
    assert np.all(lc.slave_joint[:2] == len(based.joints) - 1)
    np.testing.assert_array_equal(lc.slaves_of(len(based.joints) - 1), [0, 1])
    assert lc.joint_elements[0] == (0, 1) and lc.joint_elements[-1] == (0,)
    kinds = lc.kind_of_coordinates()
    assert (kinds == "pin").sum() == 14 and (kinds == "prescribed").sum() == 2
    assert (kinds == "").sum() == 80


def _move_element_nodes(mesh, nodes, rot, pivot):
    """Rotate the nodal vectors of ``nodes`` about ``pivot`` (a relative rigid motion)."""
    x = mesh.nodes.copy()
    x[nodes] = x[nodes] @ rot.T
    x[nodes, 0] += pivot - pivot @ rot.T
    return x.reshape(-1)


def test_pins_allow_relative_rotation_rigid_joints_do_not():
    m = Mesh.polyline(Beam2D(SEC), KINKED2, 1, corner="pin")
    second = np.unique(m.connectivity[1])
    rot = np.array([[np.cos(0.4), -np.sin(0.4)], [np.sin(0.4), np.cos(0.4)]])
    e = _move_element_nodes(m, second, rot, KINKED2[1])
    assert m.constraints.residual(e) < 1e-12
    r = Mesh.polyline(Beam2D(SEC), KINKED2, 1, corner="rigid")
    assert r.constraints.residual(_move_element_nodes(r, second, rot, KINKED2[1])) > 1e-2


def test_moved_mesh_has_the_same_constraint_structure():
    mesh = next(c[1] for c in CASES if c[0] == "beam3d-spatial_pin-any")
    rot, t = rotation(3), np.array([0.3, -1.0, 2.0])
    moved = mesh.moved(rot, t)
    np.testing.assert_allclose(moved.e0, mesh.rigidly_moved(rot, t), atol=0)
    assert moved.n_dof == mesh.n_dof
    np.testing.assert_array_equal(moved.constraints.masters, mesh.constraints.masters)
    np.testing.assert_allclose(moved.joints[0].axis, rot @ np.array(mesh.joints[0].axis))
    with pytest.raises(SolverError, match="orthogonal"):
        mesh.moved(2 * np.eye(3), t)


def test_spatial_pin_allows_rotation_about_its_axis_only():
    mesh = next(c[1] for c in CASES if c[0] == "beam3d-spatial_pin-any")
    axis = np.array(mesh.joints[0].axis)
    second = np.unique(mesh.connectivity[1:])  # everything after the first joint
    pivot = KINKED3[1]
    ok = _move_element_nodes(mesh, second, axis_rotation(axis, 0.7), pivot)
    assert mesh.constraints.residual(ok) < 1e-12
    other = np.cross(axis, [0.0, 0.0, 1.0])
    bad = _move_element_nodes(mesh, second, axis_rotation(other, 0.7), pivot)
    assert mesh.constraints.residual(bad) > 1e-2


def test_belt_joint_keeps_r_y_continuous_only():
    m = Mesh.straight(Beam3D(SEC), 1.0, 2, joint="belt")
    x = m.nodes.copy()
    x[2, 1] += [0.0, 0.1, 0.0]  # r_x may jump
    x[2, 3] += [0.1, 0.0, 0.0]  # r_z may jump
    assert m.constraints.residual(x.reshape(-1)) < 1e-12
    x[2, 2] += [0.0, 0.0, 0.1]  # r_y may not
    assert m.constraints.residual(x.reshape(-1)) > 1e-2


def test_c2_reproduces_cubic_and_forbids_curvature_jump():
    m = Mesh.polyline(Cable2D(SEC), np.array([[0.0, 0], [0.25, 0], [1.0, 0]]), 2, corner="c1")
    m = m.with_joints(c2_joints(m))
    # a global cubic y = c x³ is C2 everywhere: its nodal data satisfy the joints
    c = 0.7
    x0 = m.nodes[:, 0, 0]
    x = m.nodes.copy()
    x[:, 0, 1] = c * x0**3
    x[:, 1, 1] = 3 * c * x0**2
    assert m.constraints.residual(x.reshape(-1)) < 1e-12
    # a kink in curvature (y = x² only for x > 0.25) does not
    x[:, 0, 1] = np.where(x0 > 0.25, (x0 - 0.25) ** 2, 0.0)
    x[:, 1, 1] = np.where(x0 > 0.25, 2 * (x0 - 0.25), 0.0)
    assert m.constraints.residual(x.reshape(-1)) > 1e-3


def test_refusals_name_the_element_that_can():
    with pytest.raises(SolverError, match="cable3d.*beam3d"):
        Mesh.polyline(Cable3D(SEC), KINKED3, 1, corner="rigid")
    with pytest.raises(SolverError, match="beam3d"):
        Mesh(
            Cable3D(SEC),
            Mesh.straight(Cable3D(SEC), 1.0, 1).nodes[[0, 1, 1]],
            np.array([[0, 1], [2, 1]]),
            np.array([1.0, 1.0]),
            (Joint("spatial_pin", (1, 2), axis=(0.0, 0.0, 1.0)),),
        )
    with pytest.raises(SolverError, match="beam3d"):
        Mesh.straight(Cable3D(SEC), 1.0, 2, joint="belt")
    with pytest.raises(SolverError, match="cubiclinear.*beam3d"):
        Mesh.polyline(CubicLinear(SEC, dim=3), KINKED3, 1, corner="rigid")


def test_redundant_and_unsatisfied_joints_are_reported():
    m = Mesh.straight(Cable2D(SEC), 1.0, 2, joint="pin")
    with pytest.raises(SolverError, match="joint again: 2 of its 2 equations are redundant"):
        m.with_joints([Joint("pin", m.joints[0].nodes, name="again")])
    with pytest.raises(SolverError, match="reference configuration does not satisfy"):
        Mesh.polyline(Cable2D(SEC), KINKED2, 1, corner="c1")
    with pytest.raises(SolverError, match="unknown kind"):
        Joint("weld", (0, 1))
    with pytest.raises(SolverError, match="out of range"):
        m.with_joints([Joint("pin", (0, 99))])


def test_prescribed_values_and_partial_components():
    m = Mesh.straight(Beam2D(SEC), 2.0, 2, origin=np.array([1.0, -1.0]))
    fixed = m.with_joints([Joint("prescribed", (2,), kinds=("r",), components=(1,))])
    assert fixed.n_dof == m.n_dof - 1
    row = 2 * 3 * 2 + 1  # node 2, kind r, component y
    assert fixed.constraints.b[row] == -1.0 and fixed.constraints.B[row].nnz == 0
    assert fixed.constraints.slave_joint[row] == 0


def test_euler_bernoulli_pin_allows_rotation_about_its_axis_only():
    m = Mesh.straight(Cable3D(SEC), 1.0, 2, joint="eb_pin")  # axis α = 2 (global z)
    second = np.unique(m.connectivity[1])
    pivot = np.array([0.5, 0.0, 0.0])
    assert (
        m.constraints.residual(_move_element_nodes(m, second, axis_rotation([0, 0, 1], 0.8), pivot))
        < 1e-12
    )
    assert (
        m.constraints.residual(_move_element_nodes(m, second, axis_rotation([0, 1, 0], 0.8), pivot))
        > 1e-2
    )
    s = Mesh.straight(Cable3D(SEC), 1.0, 2, joint="spherical")
    assert s.constraints.residual(_move_element_nodes(s, second, rotation(3), pivot)) < 1e-12


def test_rigid_plate_junction_is_refused_with_the_joints_that_work():
    m = plate_with_copies()
    with pytest.raises(SolverError, match="plate cannot express a rigid.*belt or pin") as info:
        m.with_joints([Joint("rigid", m.joints[0].nodes)])
    assert "\n" not in str(info.value)


def _long_c2_chain(n_el=40, seed=5, copies=False):
    """A straight cable2d chain of n_el elements of random lengths, C2 at every interior node;
    nodes shared (as conversions build them) or, with ``copies``, node copies joined by c1."""
    rng = np.random.default_rng(seed)
    x = np.concatenate([[0.0], np.cumsum(rng.uniform(0.2, 1.5, n_el))])
    pts = np.column_stack([x, 0 * x])
    if copies:
        m = Mesh.polyline(Cable2D(SEC), pts, 1, corner="c1")
        return m, c2_joints(m)
    nodes = np.stack([pts, np.tile([1.0, 0.0], (n_el + 1, 1))], axis=1)
    conn = np.column_stack([np.arange(n_el), np.arange(1, n_el + 1)])
    m = Mesh(Cable2D(SEC), nodes, conn, np.diff(x))
    return m, c2_joints(m)


def _spline_configuration(m, seed=1):
    """Nodal data of a C2 cubic spline y(x) through random ordinates (scipy, independent)."""
    from scipy.interpolate import CubicSpline

    e = m.nodes.copy()
    xs = m.nodes[:, 0, 0]
    order = np.argsort(xs, kind="stable")
    ys = np.random.default_rng(seed).normal(size=xs.size)
    keep = np.r_[True, np.diff(xs[order]) > 0]  # node copies share an abscissa
    spline = CubicSpline(xs[order][keep], ys[order][keep])
    e[:, 0, 1], e[:, 1, 1] = spline(xs), spline(xs, 1)
    return e


def test_c2_runs_eliminated_in_batch_equal_the_one_by_one_elimination(monkeypatch):
    import solver.constraints as sc

    m, joints = _long_c2_chain()
    batch = m.with_joints(joints).constraints
    monkeypatch.setattr(sc, "_BATCH_MIN", 10**9)  # the joint-by-joint path
    single = m.with_joints(joints).constraints
    monkeypatch.undo()
    n_el = m.n_elements
    assert batch.n_dof == single.n_dof == 2 * (n_el + 1 + 2)  # r per node + two end slopes
    np.testing.assert_array_equal(batch.masters, single.masters)
    np.testing.assert_array_equal(batch.slave_joint, single.slave_joint)
    scale = np.abs(single.B.toarray()).max()
    np.testing.assert_allclose(batch.B.toarray(), single.B.toarray(), rtol=0, atol=1e-13 * scale)
    e = _spline_configuration(m)
    assert batch.residual(e.reshape(-1)) < 1e-12
    e[5, 1, 1] += 1e-3  # a slope that breaks the curvature continuity
    assert batch.residual(e.reshape(-1)) > 1e-5


def test_c2_runs_in_any_joint_order_and_on_node_copies():
    m, joints = _long_c2_chain()
    ref = m.with_joints(joints).constraints
    shuffled = [joints[k] for k in np.random.default_rng(0).permutation(len(joints))]
    c = m.with_joints(shuffled).constraints  # equations re-sorted along the chain
    assert c.n_dof == ref.n_dof
    scale = np.abs(ref.B.toarray()).max()
    np.testing.assert_allclose(c.B.toarray(), ref.B.toarray(), rtol=0, atol=1e-13 * scale)
    assert c.residual(m.rigidly_moved(rotation(2), [0.3, -0.2])) < 1e-12
    # node copies joined by c1 first: the C2 slaves are the copies' free originals
    mc, jc = _long_c2_chain(copies=True)
    cc = mc.with_joints(jc).constraints
    assert cc.n_dof == ref.n_dof
    assert cc.residual(_spline_configuration(mc).reshape(-1)) < 1e-12
    assert cc.residual(mc.rigidly_moved(rotation(2), [1.0, 2.0])) < 1e-12
    with pytest.raises(SolverError, match="redundant with earlier joints"):
        m.with_joints(joints[:6] + [joints[3]] + joints[6:])


def test_closed_c2_ring_is_batched_and_equals_the_one_by_one_elimination(monkeypatch):
    """A periodic C2 ring (scipy periodic splines X(s), Y(s), s the element coordinate): the
    cyclic run is batched without its seam joint, which is then added alone."""
    from scipy.interpolate import CubicSpline

    import solver.constraints as sc

    n = 60  # 120 slave rows: the seam couples the first and last (not banded within 64)
    s = np.concatenate([[0.0], np.cumsum(np.random.default_rng(2).uniform(0.1, 0.3, n))])
    ang = 2 * np.pi * s / s[-1]
    xy = np.column_stack([np.cos(ang) + 0.2 * np.cos(3 * ang), np.sin(ang)])
    xy[-1] = xy[0]
    spline = CubicSpline(s, xy, bc_type="periodic")
    nodes = np.stack([spline(s[:-1]), spline(s[:-1], 1)], axis=1)
    conn = np.column_stack([np.arange(n), (np.arange(n) + 1) % n])
    m = Mesh(Cable2D(SEC), nodes, conn, np.diff(s))
    ring = [Joint("c2", elements=(e, (e + 1) % n)) for e in range(n)]
    batch = m.with_joints(ring).constraints
    monkeypatch.setattr(sc, "_BATCH_MIN", 10**9)
    single = m.with_joints(ring).constraints
    assert batch.n_dof == single.n_dof == 2 * n  # one r per node (the slopes follow)
    np.testing.assert_array_equal(batch.masters, single.masters)
    scale = np.abs(single.B.toarray()).max()
    np.testing.assert_allclose(batch.B.toarray(), single.B.toarray(), rtol=0, atol=1e-13 * scale)
    assert batch.residual(m.e0) < 1e-13
    assert batch.residual(m.rigidly_moved(rotation(2), [0.5, 0.1])) < 1e-12
