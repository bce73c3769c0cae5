"""BSplineSurface against geomdl, analytic surfaces (cylinder, plane) and finite differences."""

from __future__ import annotations

import numpy as np
import pytest
from geomdl import NURBS, BSpline
from scipy.special import comb

from icada.errors import GeometryError
from icada.geometry import BSplineCurve, BSplineSurface

SQ = np.sqrt(0.5)


def knot_vector(rng, p, n_cp, kind):
    if kind == "periodic":
        k = np.arange(n_cp + p + 1, dtype=float)
        return k / k[-1]
    inner = np.sort(rng.uniform(0.05, 0.95, n_cp - p - 1))
    return np.concatenate([np.zeros(p + 1), inner, np.ones(p + 1)])


def random_surface(rng, p, q, d, rational, kinds=("clamped", "clamped")):
    sizes = []
    for deg, kind in zip((p, q), kinds, strict=True):
        n = deg + 2 + int(rng.integers(0, 3))
        sizes.append(max(n, 2 * deg + 1) if kind == "periodic" else n)
    net = rng.normal(size=(sizes[0], sizes[1], d))
    w = rng.uniform(0.5, 2.0, sizes)
    for k, (deg, kind) in enumerate(zip((p, q), kinds, strict=True)):
        if kind == "periodic":  # make the last deg rows repeat the first deg rows
            m = sizes[k] - deg
            net = np.moveaxis(net, k, 0)
            net[m:] = net[:deg]
            net = np.moveaxis(net, 0, k)
            w = np.moveaxis(w, k, 0)
            w[m:] = w[:deg]
            w = np.moveaxis(w, 0, k)
    knots = tuple(
        knot_vector(rng, deg, n, kind) for deg, n, kind in zip((p, q), sizes, kinds, strict=True)
    )
    return BSplineSurface(
        (p, q), knots, net, w if rational else None, tuple(kind == "periodic" for kind in kinds)
    )


def geomdl_surface(s: BSplineSurface):
    g = NURBS.Surface() if s.rational else BSpline.Surface()
    g.degree_u, g.degree_v = s.degree
    g.ctrlpts_size_u, g.ctrlpts_size_v = s.n_control_points
    if s.rational:
        g.ctrlptsw = s.homogeneous.reshape(-1, s.dim + 1).tolist()
    else:
        g.ctrlpts = s.control_points.reshape(-1, s.dim).tolist()
    g.knotvector_u = s.knots[0].tolist()
    g.knotvector_v = s.knots[1].tolist()
    return g


def grid(s: BSplineSurface, nu=17, nv=19):
    (a, b), (c, d) = s.domain
    u, v = np.meshgrid(np.linspace(a, b, nu), np.linspace(c, d, nv), indexing="ij")
    return u.ravel(), v.ravel()


CASES = [
    (p, q, d, rat, kinds)
    for p, q in [(1, 1), (2, 3), (3, 2), (4, 5), (5, 1)]
    for d in (2, 3)
    for rat in (False, True)
    for kinds in [("clamped", "clamped"), ("periodic", "clamped"), ("clamped", "periodic")]
]


@pytest.mark.parametrize("p,q,d,rational,kinds", CASES)
def test_matches_geomdl(p, q, d, rational, kinds):
    rng = np.random.default_rng(1000 * p + 100 * q + 10 * d + rational)
    s = random_surface(rng, p, q, d, rational, kinds)
    g = geomdl_surface(s)
    (a, b), (c, e) = s.domain
    u = np.concatenate([rng.uniform(a, b, 6), [a, b]])
    v = np.concatenate([rng.uniform(c, e, 6), [e, c]])
    order = 3
    ref = np.moveaxis(
        np.array([g.derivatives(float(x), float(y), order) for x, y in zip(u, v, strict=True)]),
        0,
        2,
    )
    got = s.derivatives(u, v, order)
    assert got.shape == ref.shape == (order + 1, order + 1, u.size, d)
    for i in range(order + 1):
        for j in range(order + 1):
            scale = max(np.abs(ref[i, j]).max(), 1e-300)
            assert np.abs(got[i, j] - ref[i, j]).max() <= 1e-12 * scale + 1e-300, (i, j)
    assert np.abs(s.evaluate(u, v) - ref[0, 0]).max() < 1e-12 * np.abs(ref[0, 0]).max()


def test_mixed_partials_finite_differences():
    s = random_surface(np.random.default_rng(4), 3, 3, 3, True)
    u, v = np.array([0.3, 0.6]), np.array([0.45, 0.2])
    h = 1e-5
    D = s.derivatives(u, v, 2)
    Du = (s.derivatives(u + h, v, 2) - s.derivatives(u - h, v, 2)) / (2 * h)
    Dv = (s.derivatives(u, v + h, 2) - s.derivatives(u, v - h, 2)) / (2 * h)
    for i in range(2):
        for j in range(2):
            assert np.abs(Du[i, j] - D[i + 1, j]).max() < 1e-6 * np.abs(D[i + 1, j]).max()
            assert np.abs(Dv[i, j] - D[i, j + 1]).max() < 1e-6 * np.abs(D[i, j + 1]).max()


def cylinder(radius=1.5, height=2.0) -> BSplineSurface:
    """Quarter-circle arcs (u) extruded linearly (v): an exact cylinder patch."""
    arc = np.array([[1, 0], [1, 1], [0, 1]]) * radius
    net = np.zeros((3, 2, 3))
    net[:, :, :2] = arc[:, None, :]
    net[:, 1, 2] = height
    w = np.repeat(np.array([1, SQ, 1])[:, None], 2, axis=1)
    return BSplineSurface((2, 1), ([0, 0, 0, 1, 1, 1], [0, 0, 1, 1]), net, w, name="cyl")


def test_cylinder_points_and_normals():
    s = cylinder()
    u, v = grid(s)
    x = s.evaluate(u, v)
    assert np.abs(np.hypot(x[:, 0], x[:, 1]) - 1.5).max() < 1e-14
    assert np.abs(x[:, 2] - 2.0 * v).max() < 1e-14
    n = s.normals(u, v)
    radial = np.column_stack([x[:, :2] / 1.5, np.zeros(u.size)])
    assert np.abs(np.abs(np.sum(n * radial, axis=1)) - 1.0).max() < 1e-13
    assert np.abs(np.linalg.norm(n, axis=1) - 1).max() < 1e-14


@pytest.mark.parametrize(
    "kinds", [("clamped", "clamped"), ("periodic", "clamped"), ("clamped", "periodic")]
)
def test_knot_insertion_elevation_clamping_exact(kinds):
    s = random_surface(np.random.default_rng(9), 3, 2, 3, True, kinds)
    u, v = grid(s)
    ref = s.evaluate(u, v)
    (a, b), (c, d) = s.domain
    variants = [
        s.insert_knot(0, a + 0.4 * (b - a), 2),
        s.insert_knot(1, c + 0.7 * (d - c), 1),
        s.elevate_degree(0, 1),
        s.elevate_degree(1, 2),
        s.clamped(),
    ]
    for t in variants:
        assert np.abs(t.evaluate(u, v) - ref).max() < 1e-12 * np.abs(ref).max()
    assert variants[0].periodic == s.periodic and variants[1].periodic == s.periodic
    assert variants[0].n_control_points == (s.n_control_points[0] + 2, s.n_control_points[1])
    assert variants[2].degree == (4, 2) and variants[3].degree == (3, 4)
    for k in range(2):
        bu, mu = s.breakpoints(k)
        be, me = variants[2 + k].breakpoints(k)
        assert np.allclose(bu, be) and (me == mu + (1 if k == 0 else 2)).all()


@pytest.mark.parametrize(
    "kinds", [("clamped", "clamped"), ("periodic", "clamped"), ("clamped", "periodic")]
)
def test_bezier_patches_reproduce_surface(kinds):
    s = random_surface(np.random.default_rng(12), 2, 3, 3, True, kinds)
    su, sv, pts = s.bezier_patches()
    p, q = s.degree
    assert pts.shape == (su.shape[0], sv.shape[0], p + 1, q + 1, 4)
    t = np.linspace(0, 1, 7)
    Bu = (
        comb(p, np.arange(p + 1))
        * t[:, None] ** np.arange(p + 1)
        * (1 - t[:, None]) ** (p - np.arange(p + 1))
    )
    Bv = (
        comb(q, np.arange(q + 1))
        * t[:, None] ** np.arange(q + 1)
        * (1 - t[:, None]) ** (q - np.arange(q + 1))
    )
    for i, (ua, ub) in enumerate(su):
        for j, (va, vb) in enumerate(sv):
            h = np.einsum("ai,bj,ijm->abm", Bu, Bv, pts[i, j])
            x = (h[..., :-1] / h[..., -1:]).reshape(-1, 3)
            uu, vv = np.meshgrid(ua + t * (ub - ua), va + t * (vb - va), indexing="ij")
            assert np.abs(x - s.evaluate(uu.ravel(), vv.ravel())).max() < 1e-12


def test_isocurves():
    s = random_surface(np.random.default_rng(13), 3, 2, 3, True, ("clamped", "periodic"))
    (a, b), (c, d) = s.domain
    t0 = np.linspace(a, b, 31)
    t1 = np.linspace(c, d, 31)
    cu = s.isocurve(0, c + 0.3 * (d - c))
    cv = s.isocurve(1, a + 0.6 * (b - a))
    assert isinstance(cu, BSplineCurve) and cv.periodic and not cu.periodic
    assert np.abs(cu.evaluate(t0) - s.evaluate(t0, np.full(31, c + 0.3 * (d - c)))).max() < 1e-13
    assert np.abs(cv.evaluate(t1) - s.evaluate(np.full(31, a + 0.6 * (b - a)), t1)).max() < 1e-13


def test_transformed():
    s = cylinder()
    M = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1.0]])
    t = s.transformed(M, translation=[0, 0, 1.0], scale=2.0)
    u, v = grid(s)
    assert np.abs(t.evaluate(u, v) - (2 * s.evaluate(u, v) @ M.T + [0, 0, 1])).max() < 1e-13


def test_shapes_and_errors():
    s = cylinder()
    assert s.evaluate(0.5, 0.5).shape == (3,) and s.derivatives(0.5, 0.5, 2).shape == (3, 3, 3)
    with pytest.raises(GeometryError, match="^cyl: v = 1.5 outside the domain"):
        s.evaluate([0.5], [1.5])
    with pytest.raises(GeometryError, match="^cyl: u and v must have equal shapes"):
        s.evaluate([0.1, 0.2], [0.5])
    with pytest.raises(GeometryError, match="^cyl: derivative order must be"):
        s.derivatives(0.5, 0.5, -2)
    with pytest.raises(GeometryError, match="^cyl: direction must be 0"):
        s.breakpoints(2)
    with pytest.raises(GeometryError, match="^cyl: knot 0 would reach multiplicity 4"):
        s.insert_knot(0, 0.0)
    flat = BSplineSurface((1, 1), ([0, 0, 1, 1], [0, 0, 1, 1]), np.zeros((2, 2, 2)), name="flat")
    with pytest.raises(GeometryError, match="^flat: normals need a 3D surface"):
        flat.normals(0.5, 0.5)


BAD = [
    (dict(degree=(2,)), "must each be a pair"),
    (dict(degree=(0, 1)), "degree must be an integer >= 1"),
    (dict(knots=([0, 0, 0, 1, 1], [0, 0, 1, 1])), "knots[0] has 5 entries, expected 6"),
    (dict(knots=([0, 0, 0, 1, 1, 1], [0, 1, 0, 1])), "knots[1] must be non-decreasing"),
    (dict(weights=np.ones((3, 3))), "weights must have shape (3, 2)"),
    (dict(weights=-np.ones((3, 2))), "weights must be finite and > 0"),
    (dict(control_points=np.ones((3, 2))), "control points must have shape"),
    (dict(control_points=np.full((3, 2, 3), np.nan)), "control points must be finite"),
    (dict(periodic=(True, False)), "periodic in direction 0"),
]


@pytest.mark.parametrize("change,message", BAD)
def test_validation(change, message):
    args = dict(
        degree=(2, 1),
        knots=([0, 0, 0, 1, 1, 1], [0, 0, 1, 1]),
        control_points=np.random.default_rng(0).normal(size=(3, 2, 3)),
        name="patch9",
    )
    args.update(change)
    with pytest.raises(GeometryError) as info:
        BSplineSurface(**args)
    msg = str(info.value)
    assert msg.startswith("patch9: ") and message in msg and "\n" not in msg
    args.pop("name")
    with pytest.raises(GeometryError, match="^surface: "):
        BSplineSurface(**args)
