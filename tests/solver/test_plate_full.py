"""The fully parameterised plate (``fullplate``: r, r_x, r_y, r_xy, r_z) and its forces
(``plate-director``): shape functions against polynomials and central differences, the mass
matrix against rigid-body inertia (rotary inertia of the thickness included), the analytic
tangent against central differences, rigid-motion invariance, the thin-plate answers of the
Kirchhoff–Love plate, and the rigid (Eq. 3.7) junction it allows."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.linalg as spla
from scipy.spatial.transform import Rotation

from solver.constraints import Joint
from solver.elements import ELEMENTS, FullPlate, Plate
from solver.errors import SolverError
from solver.forces import FORCE_MODELS, Material, PlateDirector
from solver.forces.plate_loads import Pressure
from solver.mesh import Mesh
from solver.model import AncfModel
from solver.plate_edges import edge_nodes, edge_supports, rectangle_supports

H, RHO = 0.02, 2700.0
MAT = Material(E=7.0e10, nu=0.3, rho=RHO)
SIZE = np.array([[0.7, 0.4], [1.1, 0.9]])


def field(x, y, z):
    """A bicubic mid-surface plus z times a bilinear director, and its nodal data."""
    P = np.stack([x + 0.3 * x**3 * y**2 - y**3, y + 0.2 * x * x * y**3, x**3 * y**3 - x * y], -1)
    Q = np.stack([0.1 + 0.2 * x - 0.3 * y + 0.5 * x * y, 0.4 * x * y - 0.2, 1 + 0.1 * x], -1)
    return P + z[..., None] * Q


def nodal(x, y):
    """(r, r_x, r_y, r_xy, r_z) of :func:`field` at a point, by exact differentiation."""
    r = field(x, y, 0.0 * x)
    rx = np.array([1 + 0.9 * x**2 * y**2, 0.4 * x * y**3, 3 * x**2 * y**3 - y])
    ry = np.array([0.6 * x**3 * y - 3 * y**2, 1 + 0.6 * x * x * y**2, 3 * x**3 * y**2 - x])
    rxy = np.array([1.8 * x**2 * y, 1.2 * x * y**2, 9 * x**2 * y**2 - 1])
    rz = np.array([0.1 + 0.2 * x - 0.3 * y + 0.5 * x * y, 0.4 * x * y - 0.2, 1 + 0.1 * x])
    return np.stack([r, rx, ry, rxy, rz])


def test_element_is_registered_and_fully_parameterised():
    el = FullPlate(thickness=H)
    assert ELEMENTS["fullplate"] is FullPlate and FORCE_MODELS["plate-director"] is PlateDirector
    assert el.n_coords == 60 and el.fully_parameterised and not el.gradient_deficient
    with pytest.raises(SolverError, match="fullplate: thickness must be a positive"):
        FullPlate(thickness=0.0)


def test_shape_functions_reproduce_bicubic_plus_z_bilinear_fields():
    el = FullPlate(thickness=H)
    a, b = SIZE[1]
    corners = [(0, 0), (a, 0), (a, b), (0, b)]
    e = np.concatenate([nodal(np.float64(cx), np.float64(cy)).ravel() for cx, cy in corners])
    pts = np.random.default_rng(1).random((9, 3)) * [a, b, H] - [0, 0, H / 2]
    r = el.shape(pts, SIZE[1:])[0] @ e.reshape(-1, 3)
    assert np.abs(r - field(pts[:, 0], pts[:, 1], pts[:, 2])).max() < 1e-14
    # first and second derivatives against central differences of the shape functions
    step = 1e-5
    d1, d2 = el.shape_derivatives(pts, SIZE, 1), el.shape_second(pts, SIZE)
    for ax in range(3):
        dp, dm = pts.copy(), pts.copy()
        dp[:, ax] += step
        dm[:, ax] -= step
        fd1 = (el.shape(dp, SIZE) - el.shape(dm, SIZE)) / (2 * step)
        fd2 = (el.shape_derivatives(dp, SIZE, 1) - el.shape_derivatives(dm, SIZE, 1)) / (2 * step)
        assert np.abs(fd1 - d1[:, :, ax]).max() < 1e-8
        assert np.abs(fd2 - d2[:, :, ax]).max() < 1e-5


def test_mass_matrix_carries_translation_and_rotary_inertia():
    a, b = 1.2, 0.8
    mesh = Mesh.rectangle(FullPlate(thickness=H), a, b, 3, 2)
    M = mesh.mass_matrix(RHO)
    m = RHO * H * a * b
    v = np.zeros(mesh.nodes.shape)
    v[:, 0] = [0.0, 0.0, 1.0]
    assert v.ravel() @ M @ v.ravel() == pytest.approx(m, rel=1e-13)
    # rotation ω e_x about the mid-surface line y = b/2: ṙ = ω × (r − c) for every nodal vector
    w = np.array([1.0, 0.0, 0.0])
    rel = mesh.nodes.copy()
    rel[:, 0] -= [0.0, b / 2, 0.0]
    v = np.cross(w, rel)
    # thick-plate moment of inertia m (b² + h²)/12: the h² part is the director's rotary inertia
    assert v.ravel() @ M @ v.ravel() == pytest.approx(m * (b * b + H * H) / 12, rel=1e-12)
    # the mid-surface block is the thin plate's mass matrix
    thin = Mesh.rectangle(Plate(thickness=H), a, b, 3, 2).mass_matrix(RHO).toarray()
    mid = np.flatnonzero(np.arange(mesh.n_coordinates) % 15 < 12)
    assert np.abs(M.toarray()[np.ix_(mid, mid)] - thin).max() < 1e-15 * np.abs(thin).max()


def curved(n: int = 2) -> Mesh:
    """A curved, stretched reference with a director that is neither unit nor normal."""
    m = Mesh.rectangle(FullPlate(thickness=H), 1.0, 0.8, n, n)
    nodes = np.array(m.nodes)
    x, y = nodes[:, 0, 0].copy(), nodes[:, 0, 1].copy()
    nodes[:, 0] = np.stack([1.3 * x, y, 0.2 * (1.69 * x * x - 0.5 * y * y)], 1)
    nodes[:, 1] = np.stack([1.3 + 0 * x, 0 * x, 0.676 * x], 1)
    nodes[:, 2] = np.stack([0 * x, 1 + 0 * x, -0.2 * y], 1)
    nodes[:, 4] = np.stack([0.1 + 0 * x, -0.05 * y, 1.2 + 0 * x], 1)
    return Mesh(m.element, nodes, m.connectivity, m.sizes)


def test_tangent_matches_central_differences_and_rigid_motion_is_force_free():
    mesh = curved()
    f = PlateDirector(mesh.element, mesh.sizes, mesh.element_coordinates(),
                      Material(E=1e3, nu=0.3))
    rng = np.random.default_rng(7)
    e = mesh.element_coordinates() + 0.05 * rng.standard_normal((4, 60))
    Q, K = f.forces(e), f.tangent(e)
    step = 1e-6
    Qfd, Kfd = np.zeros_like(Q), np.zeros_like(K)
    for k in range(60):
        dp, dm = e.copy(), e.copy()
        dp[:, k] += step
        dm[:, k] -= step
        Qfd[:, k] = -(f.energy(dp) - f.energy(dm)) / (2 * step)
        Kfd[:, :, k] = -(f.forces(dp) - f.forces(dm)) / (2 * step)
    assert np.abs(Q - Qfd).max() < 1e-8 * np.abs(Q).max()
    assert np.abs(K - Kfd).max() < 1e-8 * np.abs(K).max()
    R = Rotation.from_rotvec([-0.7, 0.4, 1.2]).as_matrix()
    moved = mesh.element_coordinates(mesh.rigidly_moved(R, [2.0, 0.0, -1.0]))
    g = PlateDirector(mesh.element, mesh.sizes, mesh.element_coordinates(), MAT)
    assert np.abs(g.forces(moved)).max() < 1e-13 * MAT.E * H
    # a director that turns away from the normal is resisted (transverse shear)
    sheared = mesh.element_coordinates().copy()
    sheared[:, 12:15] += [0.1, 0.0, 0.0]
    assert g.energy(sheared)[0] > 1e-6 * MAT.E * H


def test_thin_plate_answers_equal_the_kirchhoff_love_plate():
    # the nodal transverse strains vanish for a Kirchhoff deformation with r_z = nodal normal, so
    # the directors follow and the deflection is the thin plate's to round-off
    w = {}
    for el, model in ((Plate(thickness=H), "plate-kl"), (FullPlate(thickness=H), "plate-director")):
        m = Mesh.rectangle(el, 1.0, 1.0, 4, 4)
        edges = [(edge_nodes(m, 1, v), "r_x", "clamped") for v in (0.0, 1.0)]
        edges += [(edge_nodes(m, 0, v), "r_y", "simply") for v in (0.0, 1.0)]
        m = m.with_joints(edge_supports(m, edges))
        model = AncfModel(m, model, MAT, loads=[Pressure(1.0e3)])
        q0 = m.q0
        K, _ = model.tangent(0.0, q0, np.zeros_like(q0))
        q = q0 + spla.spsolve(K.tocsc(), model.forces(0.0, q0, np.zeros_like(q0)))
        e = model.coordinates(0.0, q)[0].reshape(m.nodes.shape)
        w[el.name] = e[:, 0, 2]
    assert np.abs(w["fullplate"] - w["plate"]).max() < 1e-9 * np.abs(w["plate"]).max()


def test_rigid_junction_is_accepted_and_holds_the_angle_under_rigid_motion():
    # two elements meeting at 90° along x = 0.5, node copies joined rigidly (Eq. 3.7)
    el = FullPlate(thickness=H)
    nodes = np.zeros((8, 5, 3))
    ex, ey, ez = np.eye(3)
    for k, (x, y) in enumerate([(0, 0), (0.5, 0), (0.5, 1), (0, 1)]):
        nodes[k] = [(x, y, 0), ex, ey, 0 * ex, ez]
    for k, (z, y) in enumerate([(0, 0), (0.5, 0), (0.5, 1), (0, 1)]):
        nodes[4 + k] = [(0.5, y, z), ez, ey, 0 * ex, -ex]
    conn = [[0, 1, 2, 3], [4, 5, 6, 7]]
    joints = [Joint("rigid", (1, 4)), Joint("rigid", (2, 7))]
    mesh = Mesh(el, nodes, conn, [[0.5, 1.0], [0.5, 1.0]], joints)
    assert mesh.n_dof == 8 * 15 - 2 * 12
    R = Rotation.from_rotvec([0.3, 0.8, -0.5]).as_matrix()
    assert mesh.constraints.residual(mesh.rigidly_moved(R, [1, 2, 3])) < 1e-13
    # folding the second element about the junction line violates the joint
    folded = mesh.nodes.copy()
    turn = Rotation.from_rotvec(0.2 * ey).as_matrix()
    folded[4:, 1:] = folded[4:, 1:] @ turn.T
    assert mesh.constraints.residual(folded.ravel()) > 0.1


def test_continuum_plate_tangent_and_its_shear_locking():
    from solver.forces.plate_director import PlateContinuum

    mesh = curved()
    f = PlateContinuum(mesh.element, mesh.sizes, mesh.element_coordinates(),
                       Material(E=1e3, nu=0.3))
    rng = np.random.default_rng(11)
    e = mesh.element_coordinates() + 0.02 * rng.standard_normal((4, 60))
    K = f.tangent(e)
    step = 1e-6
    Kfd = np.zeros_like(K)
    for k in range(60):
        dp, dm = e.copy(), e.copy()
        dp[:, k] += step
        dm[:, k] -= step
        Kfd[:, :, k] = -(f.forces(dp) - f.forces(dm)) / (2 * step)
    assert np.abs(K - Kfd).max() < 1e-7 * np.abs(K).max()
    R = Rotation.from_rotvec([0.2, -0.4, 0.3]).as_matrix()
    moved = mesh.element_coordinates(mesh.rigidly_moved(R, [0.0, 1.0, 0.0]))
    assert np.abs(f.forces(moved)).max() < 1e-12 * np.abs(f.forces(e)).max()
    # thin (h/a = 0.01) simply supported plate, 4×4: the continuum locks, the director does not
    w = {}
    for model in (PlateContinuum, "plate-director"):
        m = Mesh.rectangle(FullPlate(thickness=0.01), 1.0, 1.0, 4, 4)
        am = AncfModel(m.with_joints(rectangle_supports(m, "simply")), model, MAT,
                       loads=[Pressure(1.0)])
        q0 = am.mesh.q0
        K, _ = am.tangent(0.0, q0, np.zeros_like(q0))
        q = q0 + spla.spsolve(K.tocsc(), am.forces(0.0, q0, np.zeros_like(q0)))
        w[model] = am.coordinates(0.0, q)[0].reshape(m.nodes.shape)[12, 0, 2]  # centre node
    D = MAT.E * 0.01**3 / (12 * (1 - MAT.nu**2))
    assert w["plate-director"] * D == pytest.approx(0.00406235, rel=1e-3)
    assert w[PlateContinuum] < 0.6 * w["plate-director"]
