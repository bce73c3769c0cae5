"""BSplineCurve against geomdl (an independent implementation), analytic circles and FD."""

from __future__ import annotations

import numpy as np
import pytest
from geomdl import NURBS, BSpline
from scipy.special import comb

from icada.errors import GeometryError
from icada.geometry import BSplineCurve

SQ = np.sqrt(0.5)
R = 2.0


def circle(radius: float = R) -> BSplineCurve:
    """Nine-point rational quadratic full circle (Piegl & Tiller §7.5)."""
    cp = np.array([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1], [1, 0]])
    w = np.array([1, SQ, 1, SQ, 1, SQ, 1, SQ, 1])
    knots = [0, 0, 0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1, 1, 1]
    return BSplineCurve(2, knots, cp * radius, w, name="circle")


def random_curve(rng, p, d, rational, kind, n_cp=None):
    """Random curve with knots in [0, 1] (geomdl's requirement) of the given kind."""
    n_cp = n_cp or p + 4 + int(rng.integers(0, 4))
    if kind == "periodic":
        m = max(n_cp - p, p + 1)
        n_cp = m + p
        base = rng.normal(size=(m, d))
        cps = np.vstack([base, base[:p]])
        wb = rng.uniform(0.5, 2.0, m)
        w = np.concatenate([wb, wb[:p]])
        knots = np.arange(n_cp + p + 1, dtype=float)
        knots /= knots[-1]
    else:
        cps = rng.normal(size=(n_cp, d))
        w = rng.uniform(0.5, 2.0, n_cp)
        inner = np.sort(rng.uniform(0.05, 0.95, n_cp - p - 1))
        if kind == "clamped":
            knots = np.concatenate([np.zeros(p + 1), inner, np.ones(p + 1)])
        else:  # unclamped: distinct end knots outside the domain
            ends_lo = np.sort(rng.uniform(0.0, 0.04, p))
            ends_hi = np.sort(rng.uniform(0.96, 1.0, p))
            knots = np.concatenate([[0.0], ends_lo, inner, ends_hi, [1.0]])
            knots = np.sort(knots)
    return BSplineCurve(p, knots, cps, w if rational else None, periodic=kind == "periodic")


def geomdl_curve(c: BSplineCurve):
    if c.rational:
        g = NURBS.Curve()
        g.degree = c.degree
        g.ctrlptsw = c.homogeneous.tolist()
    else:
        g = BSpline.Curve()
        g.degree = c.degree
        g.ctrlpts = c.control_points.tolist()
    g.knotvector = c.knots.tolist()
    return g


def rel_err(a, b):
    """Max error of each derivative order relative to that order's magnitude."""
    scale = np.maximum(np.abs(b).reshape(b.shape[0], -1).max(axis=1), 1e-300)
    return (np.abs(a - b).reshape(a.shape[0], -1).max(axis=1) / scale).max()


def dense(c: BSplineCurve, k: int = 401):
    return np.linspace(*c.domain, k)


CASES = [
    (p, d, rat, kind)
    for p in range(1, 6)
    for d in (2, 3)
    for rat in (False, True)
    for kind in ("clamped", "periodic", "unclamped")
]


@pytest.mark.parametrize("p,d,rational,kind", CASES)
def test_matches_geomdl(p, d, rational, kind):
    rng = np.random.default_rng(100 * p + 10 * d + rational)
    c = random_curve(rng, p, d, rational, kind)
    g = geomdl_curve(c)
    a, b = c.domain
    u = np.concatenate([rng.uniform(a, b, 12), [a, b]])
    order = p + 1
    ref = np.array([g.derivatives(float(x), order) for x in u]).transpose(1, 0, 2)
    assert rel_err(c.derivatives(u, order), ref) < 1e-12
    assert np.abs(c.evaluate(u) - ref[0]).max() < 1e-12 * np.abs(ref[0]).max()
    for m in range(order + 1):  # the sparse basis gives the same derivatives
        assert np.abs(c.basis_matrix(u, m) @ c.control_points - ref[m]).max() <= 1e-11 * max(
            np.abs(ref[m]).max(), 1.0
        )


def test_scalar_and_partition_of_unity():
    c = random_curve(np.random.default_rng(3), 3, 3, True, "clamped")
    assert c.evaluate(0.3).shape == (3,)
    assert c.derivatives(0.3, 2).shape == (3, 3)
    B = c.basis_matrix(np.linspace(0, 1, 50))
    assert np.allclose(B.sum(axis=1), 1.0, atol=1e-14)
    assert B.shape == (50, c.n_control_points)


@pytest.mark.parametrize("p", [2, 3, 5])
def test_derivatives_finite_differences(p):
    c = random_curve(np.random.default_rng(p), p, 3, True, "clamped")
    u = np.array([0.31, 0.47, 0.83])
    h = 1e-5
    D = c.derivatives(u, 3)
    Dp, Dm = c.derivatives(u + h, 3), c.derivatives(u - h, 3)
    for m in range(1, 4):
        fd = (Dp[m - 1] - Dm[m - 1]) / (2 * h)
        assert np.abs(fd - D[m]).max() < 1e-6 * np.abs(D[m]).max()


def test_outside_domain_raises():
    c = circle()
    with pytest.raises(GeometryError, match="circle: parameter 1.5 outside the domain"):
        c.evaluate([0.2, 1.5])
    with pytest.raises(GeometryError, match="circle"):
        c.derivatives(-0.1, 1)
    with pytest.raises(GeometryError, match="^circle: derivative order must be an integer >= 0"):
        c.derivatives(0.1, -1)
    with pytest.raises(GeometryError, match="^circle: derivative order"):
        c.basis_matrix(0.1, 1.5)


def test_domain_end_belongs_to_last_span():
    c = circle()
    assert np.allclose(c.evaluate(1.0), [R, 0.0], atol=1e-15)
    assert np.allclose(c.derivatives(1.0, 1)[1], c.derivatives(1.0 - 1e-9, 1)[1], atol=1e-6)


def test_breakpoints():
    c = BSplineCurve(3, [0, 0, 0, 0, 0.2, 0.5, 0.5, 0.5 + 1e-13, 1, 1, 1, 1], np.eye(8, 2))
    u, m = c.breakpoints()
    assert np.allclose(u, [0.2, 0.5]) and m.tolist() == [1, 3]
    u, m = circle().breakpoints()
    assert np.allclose(u, [0.25, 0.5, 0.75]) and m.tolist() == [2, 2, 2]


@pytest.mark.parametrize("kind", ["clamped", "periodic", "unclamped"])
def test_knot_insertion_is_exact(kind):
    c = random_curve(np.random.default_rng(7), 3, 3, True, kind)
    a, b = c.domain
    u = dense(c)
    for x, times in [(a + 0.37 * (b - a), 1), (a + 0.61 * (b - a), 3), (c.breakpoints()[0][0], 2)]:
        ci = c.insert_knot(x, times)
        assert ci.n_control_points == c.n_control_points + times
        assert ci.periodic == c.periodic and ci.domain == c.domain
        assert (
            np.count_nonzero(np.abs(ci.knots - x) < 1e-14)
            == np.count_nonzero(np.abs(c.knots - x) < 1e-14) + times
        )
        assert np.abs(ci.evaluate(u) - c.evaluate(u)).max() < 1e-12
    cr = c.refine([a + 0.1 * (b - a), a + 0.2 * (b - a), a + 0.2 * (b - a)])
    assert cr.n_control_points == c.n_control_points + 3
    assert np.abs(cr.evaluate(u) - c.evaluate(u)).max() < 1e-12


@pytest.mark.parametrize("p", [1, 2, 3, 5])
def test_periodic_insertion_at_seam_stays_periodic(p):
    c = random_curve(np.random.default_rng(30 + p), p, 3, True, "periodic")
    a, b = c.domain
    u = dense(c)
    for x in (a, b):  # the seam is one interior point of the closed curve
        ci = c.insert_knot(x, p - 1)
        assert ci.periodic and ci.is_closed()
        assert np.abs(ci.evaluate(u) - c.evaluate(u)).max() < 1e-12
    with pytest.raises(GeometryError, match="would reach multiplicity"):
        c.insert_knot(a, p)


def test_insertion_beyond_degree_raises():
    c = circle()
    with pytest.raises(GeometryError, match="circle: knot 0.25 would reach multiplicity 3"):
        c.insert_knot(0.25, 1)
    with pytest.raises(GeometryError, match="circle: cannot insert knot 2"):
        c.insert_knot(2.0)


def bezier_eval(points_h, t):
    """Rational Bézier segment by the Bernstein sum (independent of the B-spline code)."""
    p = points_h.shape[0] - 1
    i = np.arange(p + 1)
    B = comb(p, i) * t[:, None] ** i * (1 - t[:, None]) ** (p - i)
    h = B @ points_h
    return h[:, :-1] / h[:, -1:]


@pytest.mark.parametrize("kind", ["clamped", "periodic", "unclamped"])
@pytest.mark.parametrize("p", [2, 3, 4])
def test_bezier_segments_and_extraction(kind, p):
    c = random_curve(np.random.default_rng(11 + p), p, 2, True, kind)
    spans, bez = c.bezier_segments()
    C = c.bezier_extraction()
    assert bez.shape == (spans.shape[0], p + 1, 3) and C.shape == (spans.shape[0], p + 1, p + 1)
    t = np.linspace(0, 1, 41)
    for e, (ua, ub) in enumerate(spans):
        ref = c.evaluate(ua + t * (ub - ua))
        assert np.abs(bezier_eval(bez[e], t) - ref).max() < 1e-12
        s = int(np.searchsorted(c.knots, 0.5 * (ua + ub))) - 1
        local = c.homogeneous[s - p : s + 1]
        assert np.abs(C[e].T @ local - bez[e]).max() < 1e-12


def test_extraction_reference_example():
    # ancf-reference.md §1.2 (Borden et al. 2011): element 0 of knots [0^4, 0.2, 0.5, 0.55, 1^4].
    c = BSplineCurve(
        3, [0, 0, 0, 0, 0.2, 0.5, 0.55, 1, 1, 1, 1], np.random.default_rng(0).normal(size=(7, 2))
    )
    ref = [[1, 0, 0, 0], [0, 1, 0.6, 0.36], [0, 0, 0.4, 0.4945454545], [0, 0, 0, 0.1454545455]]
    C = c.bezier_extraction()
    assert np.allclose(C[0], ref, atol=1e-10)
    # 0.36 = (0.2/0.5)(... ) analytic: C^0[1,3] = 0.6^2, C^0[3,3] = 0.2^2/(0.55*0.5)
    assert abs(C[0][3, 3] - 0.04 / 0.275) < 1e-14
    assert np.allclose(C.sum(axis=1), 1.0)  # Bernstein and B-spline both partition unity


@pytest.mark.parametrize("kind", ["clamped", "periodic", "unclamped"])
@pytest.mark.parametrize("p,times", [(1, 1), (2, 1), (3, 2), (4, 1)])
def test_degree_elevation_is_exact(kind, p, times):
    c = random_curve(np.random.default_rng(20 + p), p, 3, True, kind)
    e = c.elevate_degree(times)
    u = dense(c)
    assert e.degree == p + times
    assert np.abs(e.evaluate(u) - c.evaluate(u)).max() < 1e-12 * np.abs(c.evaluate(u)).max()
    ub, mb = c.breakpoints()
    ue, me = e.breakpoints()
    assert np.allclose(ub, ue) and (me == mb + times).all()


def test_quadratic_arc_elevation_reference():
    # ancf-reference.md §1.3: for a single Bézier 2 -> 3, Q = [q0, q0/3 + 2q1/3, 2q1/3 + q2/3, q2].
    q = np.array([[1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    c = BSplineCurve(2, [0, 0, 0, 1, 1, 1], q, [1, SQ, 1])
    e = c.elevate_degree()
    w = np.array([1, SQ, 1])
    qh = np.hstack([q * w[:, None], w[:, None]])
    ref = np.array([qh[0], qh[0] / 3 + 2 * qh[1] / 3, 2 * qh[1] / 3 + qh[2] / 3, qh[2]])
    assert np.abs(e.homogeneous - ref).max() < 1e-14


@pytest.mark.parametrize("kind", ["periodic", "unclamped"])
def test_clamped_is_equal(kind):
    c = random_curve(np.random.default_rng(5), 3, 2, True, kind)
    k = c.clamped()
    assert (k.knots[:4] == c.domain[0]).all() and (k.knots[-4:] == c.domain[1]).all()
    assert np.abs(k.evaluate(dense(c)) - c.evaluate(dense(c))).max() < 1e-12
    assert not k.periodic


def test_circle_length_and_closest_point():
    c = circle()
    assert abs(c.length() - 2 * np.pi * R) < 1e-10
    assert abs(c.length(0.0, 0.25) - np.pi * R / 2) < 1e-10
    u, pt, dist = c.closest_point([0.3, 0.4])
    assert np.allclose(pt, [1.2, 1.6], atol=1e-12) and abs(dist - 1.5) < 1e-12
    assert abs(np.linalg.norm(c.evaluate(u)) - R) < 1e-12
    u, pt, dist = c.closest_point([-3.0, -4.0])
    assert np.allclose(pt, [-1.2, -1.6], atol=1e-12) and abs(dist - 3.0) < 1e-12


@pytest.mark.parametrize("kind", ["clamped", "periodic"])
def test_closest_point_matches_brute_force(kind):
    c = random_curve(np.random.default_rng(41), 3, 3, True, kind)
    u = np.linspace(*c.domain, 200001)
    pts = c.evaluate(u)
    for x in np.random.default_rng(42).normal(size=(5, 3)):
        ub, pt, dist = c.closest_point(x)
        d = np.linalg.norm(pts - x, axis=1)
        assert dist <= d.min() + 1e-12
        assert d.min() - dist < 1e-8  # the dense search is only close to the true minimum
        tangent = c.derivatives(ub, 1)[1]
        interior = c.domain[0] < ub < c.domain[1] or c.periodic
        if interior:  # first-order optimality: the offset is normal to the curve
            assert abs(tangent @ (pt - x)) < 1e-10 * np.linalg.norm(tangent) * max(dist, 1.0)


def test_length_polynomial_exact():
    # A straight line with non-uniform speed: length is the chord, whatever the parameterisation.
    c = BSplineCurve(
        3, [0, 0, 0, 0, 1, 1, 1, 1], [[0, 0, 0], [0.1, 0.2, 0.2], [0.5, 1, 1], [1, 2, 2]]
    )
    assert abs(c.length() - 3.0) < 1e-12


def test_transformed_and_closed():
    c = circle()
    th = 0.3
    M = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    t = c.transformed(M, translation=[1.0, -2.0], scale=3.0)
    u = dense(c)
    assert np.abs(t.evaluate(u) - (3.0 * c.evaluate(u) @ M.T + [1.0, -2.0])).max() < 1e-12
    assert abs(t.length() - 3.0 * c.length()) < 1e-9
    assert c.is_closed() and t.is_closed()
    open_arc = BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[1, 0], [1, 1], [0, 1]], [1, SQ, 1])
    assert not open_arc.is_closed()
    assert c.homogeneous.flags.writeable is False and c.knots.flags.writeable is False


BAD = [
    (dict(degree=0), "degree must be an integer >= 1"),
    (dict(degree=2.5), "degree must be an integer >= 1"),
    (dict(knots=[0, 0, 0, 0.5, 0.4, 1, 1, 1]), "knots must be non-decreasing"),
    (dict(knots=[0, 0, 0, np.nan, 1, 1, 1, 1]), "finite"),
    (dict(knots=[0, 0, 0, 1, 1, 1, 1]), "knots has 7 entries, expected 8"),
    (
        dict(knots=[0, 0, 0, 0.5, 0.5, 0.5, 1, 1, 1], control_points=np.eye(6, 2)),
        "interior knot 0.5 has multiplicity 3",
    ),
    (dict(knots=[0, 0, 0, 0, 1, 1, 1, 1]), "end knot has multiplicity"),
    (dict(weights=[1, 1, 0, 1, 1]), "weights must be finite and > 0"),
    (dict(weights=[1, 1, 1]), "weights must have shape (5,)"),
    (dict(control_points=np.ones((5, 4))), "shape (n+1, 2|3)"),
    (
        dict(control_points=[[0, 0], [1, np.inf], [2, 0], [3, 0], [4, 0]]),
        "control points must be finite",
    ),
    (dict(degree=5, knots=np.linspace(0, 1, 11)), "needs at least 6 control points"),
    (dict(periodic=True), "last 2 control points must repeat"),
]


@pytest.mark.parametrize("change,message", BAD)
def test_validation(change, message):
    args = dict(
        degree=2,
        knots=[0, 0, 0, 0.3, 0.6, 1, 1, 1],
        control_points=[[0, 0], [1, 1], [2, 0], [3, 1], [4, 0]],
        weights=None,
        name="arc7",
    )
    args.update(change)
    with pytest.raises(GeometryError) as info:
        BSplineCurve(**args)
    msg = str(info.value)
    assert msg.startswith("arc7: ") and message in msg and "\n" not in msg


def test_validation_periodic_knots_and_default_name():
    cps = np.array([[0, 0], [1, 0], [1, 1], [0, 0], [1, 0]], dtype=float)
    with pytest.raises(
        GeometryError, match="^curve: periodic curve: knot spacing is not periodic$"
    ):
        BSplineCurve(2, [0, 1, 2, 3, 4, 5, 6, 8], cps, periodic=True)
    with pytest.raises(GeometryError, match="^curve: periodic curve: last 2 weights"):
        BSplineCurve(2, np.arange(8.0), cps, [1, 2, 1, 1, 1], periodic=True)
    ok = BSplineCurve(2, np.arange(8.0), cps, periodic=True)
    assert ok.is_closed() and ok.domain == (2.0, 5.0)
