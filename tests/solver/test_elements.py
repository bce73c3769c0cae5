"""ANCF element catalogue: shape functions, derivatives and constant mass matrices.

References: /work/shared/reference/ancf-reference.md §2 (Chrono 3243 mass file, Hermite M̂,
plate tensor
product, planar r_y blocks), thesis Eqs. 2.9 / 3.9, finite differences, and an independent
quadrature.
"""

from __future__ import annotations

import numpy as np
import pytest

from solver.elements import (
    ELEMENTS,
    KIND_DERIVATIVE,
    Beam2D,
    Beam3D,
    Cable2D,
    Cable3D,
    CubicLinear,
    Plate,
    Section,
)
from solver.errors import SolverError
from solver.quadrature import gauss_legendre, gauss_lobatto, tensor_rule

RNG = np.random.default_rng(7)
SEC = Section.rectangle(0.03, 0.05)


def catalogue():
    return [
        (Cable2D(SEC), np.array([0.7, 1.3])),
        (Beam2D(SEC), np.array([0.7, 1.3])),
        (Cable3D(SEC), np.array([0.7, 1.3])),
        (Beam3D(SEC), np.array([0.7, 1.3])),
        (CubicLinear(SEC, dim=2), np.array([0.7, 1.3])),
        (CubicLinear(SEC, dim=3), np.array([0.7, 1.3])),
        (Plate(thickness=0.01), np.array([[0.7, 0.4], [1.3, 0.9]])),
    ]


IDS = ["cable2d", "beam2d", "cable3d", "beam3d", "cubiclinear2", "cubiclinear3", "plate"]


def random_points(el, size, n=6):
    """Random interior points per element (n_el, n, 3) within the element and its section."""
    s = el.check_size(size)
    u = RNG.random((s.shape[0], n, 3))
    x = np.zeros_like(u)
    if el.size_width == 1:
        x[..., 0] = u[..., 0] * s[:, None]
        x[..., 1] = (u[..., 1] - 0.5) * 0.05
        x[..., 2] = (u[..., 2] - 0.5) * 0.03
    else:
        x[..., :2] = u[..., :2] * s[:, None, :]
    return x


def hermite_m_hat(l):
    return (
        np.array(
            [
                [156, 22 * l, 54, -13 * l],
                [22 * l, 4 * l**2, 13 * l, -3 * l**2],
                [54, 13 * l, 156, -22 * l],
                [-13 * l, -3 * l**2, -22 * l, 4 * l**2],
            ]
        )
        / 420.0
    )


#  rules
def test_quadrature_exactness():
    for n in range(1, 7):
        p, w = gauss_legendre(n)
        for k in range(2 * n):
            assert np.isclose(w @ p**k, 1.0 / (k + 1), rtol=1e-13, atol=0)
        assert not np.isclose(w @ p ** (2 * n), 1.0 / (2 * n + 1), rtol=1e-10)
    for n in range(2, 7):
        p, w = gauss_lobatto(n)
        assert p[0] == 0.0 and p[-1] == 1.0
        for k in range(2 * n - 2):
            assert np.isclose(w @ p**k, 1.0 / (k + 1), rtol=1e-13)
    p, w = tensor_rule(3, 2)
    assert np.isclose(w @ (p[:, 0] ** 5 * p[:, 1] ** 3), 1 / 6 * 1 / 4, rtol=1e-13)
    with pytest.raises(SolverError):
        gauss_legendre(0)


#  masses
def test_beam3d_mass_matches_chrono_3243():
    m = Beam3D(Section.rectangle(0.1, 0.1)).scalar_mass_matrix(1.0, 7850.0)[0]
    # compact order [r_A, r_xA, r_yA, r_zA, r_B, r_xB, r_yB, r_zB] (UT_ANCFBeam_3243_MassMatrix.txt)
    ref = {
        (0, 0): 29.1571428571429,
        (0, 1): 4.11190476190476,
        (0, 4): 10.0928571428571,
        (0, 5): -2.4297619047619,
        (1, 1): 0.747619047619048,
        (1, 5): -0.560714285714286,
        (2, 2): 0.0218055555555556,
        (2, 6): 0.0109027777777778,
        (3, 3): 0.0218055555555556,
        (3, 7): 0.0109027777777778,
        (2, 3): 0.0,
        (0, 2): 0.0,
        (1, 6): 0.0,
    }
    for (i, j), v in ref.items():
        assert m[i, j] == pytest.approx(v, rel=1e-12, abs=1e-13)
        assert m[j, i] == pytest.approx(v, rel=1e-12, abs=1e-13)


@pytest.mark.parametrize("cls", [Cable2D, Cable3D])
def test_cable_mass_is_hermite_kron_identity(cls):
    l = np.array([0.5, 2.0])
    rho = 1200.0
    el = cls(SEC)
    m = el.mass_matrix(l, rho)
    for k in range(2):
        ref = np.kron(rho * SEC.area * l[k] * hermite_m_hat(l[k]), np.eye(el.dim))
        np.testing.assert_allclose(m[k], ref, rtol=1e-13, atol=1e-15 * ref.max())


def test_beam2d_mass_blocks():
    w, h, l, rho = 0.02, 0.08, 1.7, 2700.0
    m = Beam2D(Section.rectangle(w, h)).scalar_mass_matrix(l, rho)[0]
    mass, inertia = rho * w * h * l, w * h**3 / 12
    rx = [0, 1, 3, 4]
    np.testing.assert_allclose(m[np.ix_(rx, rx)], mass * hermite_m_hat(l), rtol=1e-13)
    assert m[2, 2] == pytest.approx(rho * inertia * l / 3, rel=1e-13)
    assert m[5, 5] == pytest.approx(rho * inertia * l / 3, rel=1e-13)
    assert m[2, 5] == pytest.approx(rho * inertia * l / 6, rel=1e-13)
    assert np.abs(m[np.ix_([2, 5], rx)]).max() < 1e-15 * mass


def test_plate_mass_tensor_product():
    a, b, t, rho = 0.6, 1.1, 0.004, 7800.0
    m = Plate(thickness=t).scalar_mass_matrix(np.array([[a, b]]), rho)[0]
    assert m[0, 0] == pytest.approx(169 / 1225 * rho * t * a * b, rel=1e-13)
    assert m[3, 3] == pytest.approx(rho * t * a**3 * b**3 / 11025, rel=1e-13)
    mx, my = a * hermite_m_hat(a), b * hermite_m_hat(b)
    # plate column -> (Hermite index in x, in y): corners (0,0),(1,0),(1,1),(0,1); kinds
    # r,r_x,r_y,r_xy
    idx = [
        (2 * i + sx, 2 * j + sy)
        for i, j in ((0, 0), (1, 0), (1, 1), (0, 1))
        for sx, sy in ((0, 0), (1, 0), (0, 1), (1, 1))
    ]
    ix, iy = np.array(idx).T
    ref = rho * t * mx[np.ix_(ix, ix)] * my[np.ix_(iy, iy)]
    np.testing.assert_allclose(m, ref, rtol=1e-12, atol=1e-14 * np.abs(ref).max())


def independent_shape(name, xi, eta, zeta, l):
    """Thesis Eq. 2.9 / 3.9 shape functions (η = y/l, ζ = z/l), written out independently."""
    s1, s2 = 1 - 3 * xi**2 + 2 * xi**3, l * (xi - 2 * xi**2 + xi**3)
    s4, s5 = 3 * xi**2 - 2 * xi**3, l * (-(xi**2) + xi**3)
    if name == "beam2d":
        return np.stack([s1, s2, l * eta * (1 - xi), s4, s5, l * xi * eta], -1)
    if name == "beam3d":
        return np.stack(
            [
                s1,
                s2,
                l * (eta - xi * eta),
                l * (zeta - xi * zeta),
                s4,
                s5,
                l * xi * eta,
                l * xi * zeta,
            ],
            -1,
        )
    y = l * eta
    return np.stack([s1, s2, y * s1, y * s2, s4, s5, y * s4, y * s5], -1)  # cubiclinear


@pytest.mark.parametrize("name", ["beam2d", "beam3d", "cubiclinear"])
def test_shape_functions_and_mass_vs_independent_quadrature(name):
    w, h, l, rho = 0.03, 0.05, 1.3, 1000.0
    el = ELEMENTS[name](Section.rectangle(w, h))
    # independent rule: 7 Gauss points along x, 3×3 Gauss over the rectangle (numpy leggauss)
    gx, wx = np.polynomial.legendre.leggauss(7)
    gs, ws = np.polynomial.legendre.leggauss(3)
    X, Y, Z = np.meshgrid((gx + 1) / 2 * l, gs * h / 2, gs * w / 2, indexing="ij")
    W = np.einsum("i,j,k->ijk", wx * l / 2, ws * h / 2, ws * w / 2).ravel()
    pts = np.stack([X.ravel(), Y.ravel(), Z.ravel()], 1)
    s_ref = independent_shape(name, pts[:, 0] / l, pts[:, 1] / l, pts[:, 2] / l, l)
    s = el.shape(pts, l)[0]
    np.testing.assert_allclose(s, s_ref, atol=1e-14)
    m_ref = rho * np.einsum("q,qa,qb->ab", W, s_ref, s_ref)
    m = el.scalar_mass_matrix(l, rho)[0]
    np.testing.assert_allclose(m, m_ref, rtol=1e-12, atol=1e-14 * np.abs(m_ref).max())


@pytest.mark.parametrize(("el", "size"), catalogue(), ids=IDS)
def test_mass_invariants(el, size):
    rho = 900.0
    m = el.mass_matrix(size, rho)
    assert m.shape == (size.shape[0], el.n_coords, el.n_coords)
    np.testing.assert_allclose(m, np.swapaxes(m, 1, 2), atol=0)
    assert np.all(np.linalg.eigvalsh(m) > 0)
    # total mass = ρ·volume: Σ over value-shape rows/columns of the scalar matrix
    ms = el.scalar_mass_matrix(size, rho)
    value = [n * len(el.node_kinds) + el.node_kinds.index("r") for n in range(el.n_nodes)]
    total = ms[:, value][:, :, value].sum(axis=(1, 2))
    if el.size_width == 1:
        vol = el.section.area * size
    else:
        vol = el.thickness * size.prod(axis=1)
    np.testing.assert_allclose(total, rho * vol, rtol=1e-13)


@pytest.mark.parametrize(("el", "size"), catalogue(), ids=IDS)
def test_rigid_translation_partition_of_unity(el, size):
    x = random_points(el, size)
    s = el.shape(x, size)
    value = [n * len(el.node_kinds) + el.node_kinds.index("r") for n in range(el.n_nodes)]
    np.testing.assert_allclose(s[..., value].sum(-1), 1.0, atol=1e-14)
    others = np.setdiff1d(np.arange(el.n_shape), value)
    ds = el.shape_derivatives(x, size)
    np.testing.assert_allclose(ds[..., value].sum(-1), 0.0, atol=1e-12)
    assert np.abs(s[..., others]).max() > 1e-3  # the test sees gradient shape functions too


@pytest.mark.parametrize(("el", "size"), catalogue(), ids=IDS)
def test_derivatives_vs_finite_differences(el, size):
    x = random_points(el, size, n=5)
    h = 1e-6
    d1 = el.shape_derivatives(x, size)
    d2 = el.shape_second(x, size)
    for k in range(3):
        dx = np.zeros(3)
        dx[k] = h
        fd = (el.shape(x + dx, size) - el.shape(x - dx, size)) / (2 * h)
        np.testing.assert_allclose(d1[..., k, :], fd, atol=1e-7)
        fd2 = (el.shape_derivatives(x + dx, size) - el.shape_derivatives(x - dx, size)) / (2 * h)
        np.testing.assert_allclose(d2[..., :, k, :], fd2, atol=2e-6)
    np.testing.assert_allclose(d2, np.swapaxes(d2, 2, 3), atol=0)


@pytest.mark.parametrize(("el", "size"), catalogue(), ids=IDS)
def test_nodal_interpolation(el, size):
    """At each node, the shape function of (node, kind) has derivative KIND_DERIVATIVE[kind] = 1."""
    xn = el.node_points(size)
    s = el.shape(xn, size)
    d1 = el.shape_derivatives(xn, size)
    d2 = el.shape_second(xn, size)
    for n in range(el.n_nodes):
        for k, kind in enumerate(el.node_kinds):
            col = n * len(el.node_kinds) + k
            der = KIND_DERIVATIVE[kind]
            val = (
                s[:, :, col]
                if not der
                else (d1[:, :, der[0], col] if len(der) == 1 else d2[:, :, der[0], der[1], col])
            )
            expect = np.zeros(el.n_nodes)
            expect[n] = 1.0
            np.testing.assert_allclose(val, np.broadcast_to(expect, val.shape), atol=1e-12)


def test_cubiclinear_reproduces_complete_cubic_linear_basis():
    """Nodal data from any polynomial in 1, x, x², x³, y, xy, x²y, x³y reproduce it exactly."""
    el, l = CubicLinear(SEC, dim=2), 1.7
    c = RNG.normal(size=(4, 2, 2))  # c[i, j] coefficient of x^i y^j (2 components)

    def poly(x, y, dx=0, dy=0):
        out = 0.0
        for i in range(dx, 4):
            for j in range(dy, 2):
                f = np.prod(range(i - dx + 1, i + 1)) * np.prod(range(j - dy + 1, j + 1))
                out = out + f * c[i, j] * (x ** (i - dx) * y ** (j - dy))[..., None]
        return out

    e = np.concatenate(
        [
            poly(np.array(xn), np.array(0.0), *d).ravel()
            for xn in (0.0, l)
            for d in ((0, 0), (1, 0), (0, 1), (1, 1))
        ]
    )
    x = random_points(el, l)
    r = el.shape(x, l)[0] @ e.reshape(-1, 2)
    np.testing.assert_allclose(r, poly(x[0, :, 0], x[0, :, 1]), atol=1e-12)
    # the Omar–Shabana beam cannot: it lacks x²y, x³y
    beam = Beam2D(SEC)
    eb = np.concatenate(
        [
            poly(np.array(xn), np.array(0.0), *d).ravel()
            for xn in (0.0, l)
            for d in ((0, 0), (1, 0), (0, 1))
        ]
    )
    rb = beam.shape(x, l)[0] @ eb.reshape(-1, 2)
    assert np.abs(rb - poly(x[0, :, 0], x[0, :, 1])).max() > 1e-4


def test_plate_reproduces_bicubic_polynomials():
    el, size = Plate(thickness=0.01), np.array([[0.8, 0.5]])
    c = RNG.normal(size=(4, 4, 3))

    def poly(x, y, dx, dy):
        out = 0.0
        for i in range(dx, 4):
            for j in range(dy, 4):
                f = np.prod(range(i - dx + 1, i + 1)) * np.prod(range(j - dy + 1, j + 1))
                out = out + f * c[i, j] * (x ** (i - dx) * y ** (j - dy))[..., None]
        return out

    corners = el.node_points(size)[0]
    e = np.concatenate(
        [
            poly(np.array(p[0]), np.array(p[1]), dx, dy).ravel()
            for p in corners
            for dx, dy in ((0, 0), (1, 0), (0, 1), (1, 1))
        ]
    )
    x = random_points(el, size)
    np.testing.assert_allclose(
        el.shape(x, size)[0] @ e.reshape(-1, 3), poly(x[0, :, 0], x[0, :, 1], 0, 0), atol=1e-12
    )


def test_element_attributes_and_errors():
    assert (Cable2D().n_coords, Beam2D().n_coords, Cable3D().n_coords, Beam3D().n_coords) == (
        8,
        12,
        12,
        24,
    )
    assert Plate().n_coords == 48 and CubicLinear(dim=3).n_coords == 24
    assert Beam2D().fully_parameterised and Cable3D().gradient_deficient
    assert CubicLinear(dim=2).fully_parameterised and not CubicLinear(dim=3).fully_parameterised
    with pytest.raises(SolverError, match="sizes"):
        Cable2D().shape(np.zeros((1, 3)), [-1.0])
    with pytest.raises(SolverError, match="area"):
        Section(0.0, 1.0, 1.0)
    with pytest.raises(SolverError, match="thickness"):
        Plate(thickness=-1.0)
    with pytest.raises(SolverError, match="dim"):
        CubicLinear(dim=4)
    with pytest.raises(SolverError, match="rho"):
        Cable2D().mass_matrix(1.0, 0.0)


def test_cubiclinear_converts_a_cubic_by_linear_bspline_surface_exactly():
    """geomdl (independent evaluator) degree (3, 1) Bézier patch in 3-D → nodal data → same surface.

    Map x = l u, y = h (v − ½); at u = 0: r = ½(P00 + P01), r_x = 3(P10 − P00 + P11 − P01)/(2l),
    r_y = (P01 − P00)/h, r_xy = 3(P11 − P10 − P01 + P00)/(l h); mirrored at u = 1.
    """
    from geomdl import BSpline

    l, h = 1.4, 0.3
    p = RNG.normal(size=(4, 2, 3))
    surf = BSpline.Surface()
    surf.degree_u, surf.degree_v = 3, 1
    surf.ctrlpts2d = p.tolist()
    surf.knotvector_u = [0, 0, 0, 0, 1, 1, 1, 1]
    surf.knotvector_v = [0, 0, 1, 1]
    a0, a1, b0, b1 = p[0], p[1], p[2], p[3]  # rows along u, columns v = 0, 1
    node_a = [
        0.5 * (a0[0] + a0[1]),
        1.5 * (a1[0] - a0[0] + a1[1] - a0[1]) / l,
        (a0[1] - a0[0]) / h,
        3 * (a1[1] - a1[0] - a0[1] + a0[0]) / (l * h),
    ]
    node_b = [
        0.5 * (b1[0] + b1[1]),
        1.5 * (b1[0] - b0[0] + b1[1] - b0[1]) / l,
        (b1[1] - b1[0]) / h,
        3 * (b1[1] - b0[1] - b1[0] + b0[0]) / (l * h),
    ]
    e = np.concatenate(node_a + node_b)
    uv = RNG.random((20, 2))
    ref = np.array(surf.evaluate_list(uv.tolist()))
    x = np.c_[uv[:, 0] * l, (uv[:, 1] - 0.5) * h, np.zeros(20)]
    el = CubicLinear(Section.rectangle(0.01, h), dim=3)
    np.testing.assert_allclose(el.shape(x, l)[0] @ e.reshape(-1, 3), ref, atol=1e-12)


def test_plate_is_a_bicubic_bezier_patch():
    """Nodal data from geomdl corner derivatives (S, S_u/a, S_v/b, S_uv/(ab)) give the patch."""
    from geomdl import BSpline

    a, b = 0.9, 0.6
    surf = BSpline.Surface()
    surf.degree_u = surf.degree_v = 3
    surf.ctrlpts2d = RNG.normal(size=(4, 4, 3)).tolist()
    surf.knotvector_u = surf.knotvector_v = [0, 0, 0, 0, 1, 1, 1, 1]
    e = []
    for u, v in ((0, 0), (1, 0), (1, 1), (0, 1)):  # corners A, B, C, D
        d = np.array(surf.derivatives(u, v, order=1))
        e += [d[0, 0], d[1, 0] / a, d[0, 1] / b, d[1, 1] / (a * b)]
    uv = RNG.random((15, 2))
    ref = np.array(surf.evaluate_list(uv.tolist()))
    x = np.c_[uv[:, 0] * a, uv[:, 1] * b, np.zeros(15)]
    r = Plate(thickness=0.01).shape(x, [[a, b]])[0] @ np.concatenate(e).reshape(-1, 3)
    np.testing.assert_allclose(r, ref, atol=1e-12)
