"""Curve tools (knot removal, split, reverse, reparametrise, hodograph, fit, bounding box, periodic
wrap-around) against geomdl and Splipy (independent implementations) and exact invariants."""

from __future__ import annotations

import numpy as np
import pytest
from geomdl import operations
from splipy import BSplineBasis, Curve
from splipy import curve_factory as scf

from icada.errors import GeometryError
from icada.geometry import BSplineCurve, chord_parameters, fit_points
from tests.test_geometry_curve import R, circle, geomdl_curve, random_curve

KINDS = [
    (p, rat, kind)
    for p in (1, 2, 3, 4)
    for rat in (False, True)
    for kind in ("clamped", "unclamped")
]


def splipy_curve(c: BSplineCurve) -> Curve:
    pts = c.homogeneous if c.rational else c.control_points
    return Curve(BSplineBasis(c.degree + 1, c.knots), pts, rational=c.rational)


def close(a: BSplineCurve, b: BSplineCurve, u: np.ndarray) -> float:
    return float(np.abs(a.evaluate(u) - b.evaluate(u)).max())


def inner_param(rng, c: BSplineCurve) -> float:
    a, b = c.domain
    return float(rng.uniform(a + 0.1 * (b - a), b - 0.1 * (b - a)))


# ------------------------------------------------------------------------------ knot removal
PERIODIC = [(p, rat, "periodic") for p in (2, 3) for rat in (False, True)]


@pytest.mark.parametrize("p,rational,kind", KINDS + PERIODIC)
def test_insert_then_remove_returns_the_original(p, rational, kind):
    rng = np.random.default_rng(10 * p + rational)
    c = random_curve(rng, p, 3, rational, kind)
    u = inner_param(rng, c)
    for times in range(1, p + 1):
        back = c.insert_knot(u, times).remove_knot(u, times)
        assert back.periodic == c.periodic
        assert np.abs(back.knots - c.knots).max() <= 1e-15
        assert np.abs(back.homogeneous - c.homogeneous).max() <= 1e-12 * np.abs(c.homogeneous).max()
    # simplified() finds the same: the inserted copies are exactly the removable ones
    assert c.insert_knot(u, p).simplified().n_control_points == c.n_control_points


@pytest.mark.parametrize("rational", [False, True])
def test_removal_is_undone_by_splipy_insertion(rational):
    """Splipy's knot insertion of the reduced curve gives back the curve before removal.

    (geomdl's ``operations.remove_knot`` is not used as a reference: it does not return the
    original after insertion, orbingol/NURBS-Python#135, #153, #176, open as #188.)
    """
    rng = np.random.default_rng(4)
    c = random_curve(rng, 3, 2, rational, "clamped")
    ci = c.insert_knot(0.5, 2)
    ours = ci.remove_knot(0.5, 2)
    s = splipy_curve(ours)
    s.insert_knot([0.5, 0.5])
    np.testing.assert_allclose(s.knots(0, with_multiplicities=True), ci.knots, atol=1e-15)
    np.testing.assert_allclose(s.controlpoints, ci.homogeneous if rational else ci.control_points,
                               atol=1e-12)


@pytest.mark.parametrize("rational", [False, True])
def test_needed_knot_is_refused_and_kept(rational):
    rng = np.random.default_rng(5)
    c = random_curve(rng, 3, 2, rational, "clamped", n_cp=8)
    u = float(c.breakpoints()[0][1])
    with pytest.raises(GeometryError, match=r"^curve: knot .* cannot be removed 1 time\(s\)"):
        c.remove_knot(u, tol=1e-6)
    assert c.simplified(1e-6).n_control_points == c.n_control_points
    with pytest.raises(GeometryError, match="is not an interior knot of multiplicity >= 2"):
        c.remove_knot(u, 2, tol=10.0)
    per = random_curve(rng, 3, 2, False, "periodic")
    with pytest.raises(GeometryError, match="is not an interior knot"):  # the seam stays
        per.remove_knot(per.domain[0], tol=10.0)


@pytest.mark.parametrize("rational", [False, True])
def test_periodic_simplification_stays_periodic_within_tol(rational):
    c = random_curve(np.random.default_rng(12), 3, 3, rational, "periodic")
    a, b = c.domain
    fine = c.refine(np.linspace(a, b, 9)[1:-1])
    m = fine.n_control_points - 3
    bump = 1e-4 * np.random.default_rng(2).normal(size=(m, 3))
    noisy = BSplineCurve(3, fine.knots, fine.control_points + np.vstack([bump, bump[:3]]),
                         fine.weights, periodic=True)
    u = np.linspace(a, b, 4001)
    assert fine.simplified().n_control_points == c.n_control_points
    for tol in (1e-5, 1e-2):
        s = noisy.simplified(tol)
        assert s.periodic and s.domain == noisy.domain
        assert close(s, noisy, u) <= tol
    assert noisy.simplified(1e-2).n_control_points < noisy.n_control_points


@pytest.mark.parametrize("rational", [False, True])
def test_removal_error_bound_holds(rational):
    """Accepted removals move the curve by at most tol (dense check); a loose tol removes."""
    rng = np.random.default_rng(6)
    base = random_curve(rng, 3, 3, rational, "clamped", n_cp=5)
    fine = base.refine(np.linspace(0.05, 0.95, 19))
    noisy = BSplineCurve(3, fine.knots, fine.control_points + 1e-4 * rng.normal(size=(24, 3)),
                         fine.weights)
    u = np.linspace(0, 1, 4001)
    for tol in (1e-5, 1e-3, 1e-2):
        s = noisy.simplified(tol)
        assert close(s, noisy, u) <= tol
    assert noisy.simplified(1e-2).n_control_points < 12 < noisy.n_control_points


# ------------------------------------------------------------------------------ split
@pytest.mark.parametrize("p,rational,kind", KINDS + [(3, True, "periodic"), (2, False, "periodic")])
def test_split_halves_are_the_original(p, rational, kind):
    rng = np.random.default_rng(20 + p)
    c = random_curve(rng, p, 3, rational, kind)
    a, b = c.domain
    u = inner_param(rng, c)
    left, right = c.split(u)
    assert left.domain == (a, u) and right.domain == (u, b)
    t = np.linspace(0, 1, 51)
    scale = np.abs(c.control_points).max()
    assert close(left, c, a + (u - a) * t) < 1e-13 * scale
    assert close(right, c, u + (b - u) * t) < 1e-13 * scale
    # a split at an existing knot snaps onto it
    k = c.breakpoints()[0]
    if k.size:
        assert c.split(float(k[0]))[0].domain[1] == float(k[0])


def test_split_matches_geomdl_and_splipy():
    rng = np.random.default_rng(8)
    c = random_curve(rng, 3, 2, True, "clamped")
    left, right = c.split(0.4)
    gl, gr = operations.split_curve(geomdl_curve(c), 0.4)  # geomdl normalises the knots
    np.testing.assert_allclose(np.array(gl.ctrlptsw), left.homogeneous, atol=1e-13)
    np.testing.assert_allclose(np.array(gr.ctrlptsw), right.homogeneous, atol=1e-13)
    np.testing.assert_allclose(np.array(gr.knotvector), right.reparametrized().knots, atol=1e-14)
    sl, sr = splipy_curve(c).split(0.4)
    np.testing.assert_allclose(sl.controlpoints, left.homogeneous, atol=1e-13)
    np.testing.assert_allclose(sr.knots(0, with_multiplicities=True), right.knots, atol=1e-14)
    with pytest.raises(GeometryError, match="split parameter 1 must lie inside"):
        c.split(1.0)


# ------------------------------------------------------------------------------ reverse, reparam
@pytest.mark.parametrize("p,rational,kind", KINDS + [(3, True, "periodic")])
def test_reverse_and_reparametrise(p, rational, kind):
    rng = np.random.default_rng(30 + p)
    c = random_curve(rng, p, 2, rational, kind)
    a, b = c.domain
    r = c.reversed()
    rr = r.reversed()
    assert r.periodic == c.periodic and r.domain == c.domain
    assert np.abs(rr.knots - c.knots).max() < 1e-15
    assert np.array_equal(rr.homogeneous, c.homogeneous)
    u = np.linspace(a, b, 41)
    scale = np.abs(c.control_points).max()
    assert np.abs(r.evaluate(a + b - u) - c.evaluate(u)).max() < 1e-13 * scale
    m = c.reparametrized(-2.0, 3.0)
    t = np.linspace(0, 1, 41)
    assert m.domain == (-2.0, 3.0)
    np.testing.assert_allclose(m.evaluate(-2 + 5 * t), c.evaluate(a + (b - a) * t), atol=1e-13)
    d_m, d_c = m.derivatives(-2 + 5 * t, 2), c.derivatives(a + (b - a) * t, 2)
    f = (b - a) / 5.0
    np.testing.assert_allclose(d_m[2], d_c[2] * f**2, atol=1e-10 * np.abs(d_c[2]).max())


def test_reverse_and_reparam_match_splipy():
    c = random_curve(np.random.default_rng(9), 3, 3, True, "clamped")
    s = splipy_curve(c)
    s.reverse()
    np.testing.assert_allclose(s.controlpoints, c.reversed().homogeneous, atol=1e-15)
    np.testing.assert_allclose(s.knots(0, True), c.reversed().knots, atol=1e-15)
    s.reparam((2.0, 7.0))
    moved = c.reversed().reparametrized(2, 7)
    np.testing.assert_allclose(s.knots(0, True), moved.knots, atol=1e-14)


# ------------------------------------------------------------------------------ hodograph
HODO = [k for k in KINDS if k[0] > 1] + [(3, False, "periodic"), (2, True, "periodic")]


@pytest.mark.parametrize("p,rational,kind", HODO)
def test_hodograph_is_the_derivative(p, rational, kind):
    rng = np.random.default_rng(40 + p)
    c = random_curve(rng, p, 3, rational, kind)
    h = c.hodograph()
    u = np.linspace(*c.domain, 97)
    ref = c.derivatives(u, 2)
    assert np.abs(h.evaluate(u) - ref[1]).max() < 1e-12 * np.abs(ref[1]).max()
    assert np.abs(h.derivatives(u, 1)[1] - ref[2]).max() < 1e-9 * np.abs(ref[2]).max()
    assert h.periodic == (kind == "periodic" and not rational)
    assert h.degree == (2 * p if rational else p - 1)


def test_hodograph_against_geomdl_circle_and_refusals():
    c = random_curve(np.random.default_rng(11), 3, 2, False, "clamped")
    g = operations.derivative_curve(geomdl_curve(c))
    h = c.hodograph()
    np.testing.assert_allclose(np.array(g.ctrlpts), h.control_points, atol=1e-12)
    np.testing.assert_allclose(np.array(g.knotvector), h.knots, atol=1e-15)
    # the nine-point circle: homogeneous C0 knots, but its derivative is continuous
    u = np.linspace(0, 1, 101)
    circ = circle().hodograph()
    assert np.abs(circ.evaluate(u) - circle().derivatives(u, 1)[1]).max() < 1e-12
    # a C0 knot that is really smooth (inserted p times) still gives a hodograph
    smooth = c.insert_knot(0.5, 3)
    assert np.abs(smooth.hodograph().evaluate(u) - h.evaluate(u)).max() < 1e-11
    per = random_curve(np.random.default_rng(13), 3, 2, False, "periodic")
    u0 = float(np.mean(per.domain))
    hp = per.insert_knot(u0, 3).hodograph()
    assert hp.periodic and hp.n_control_points == per.hodograph().n_control_points + 2
    up = np.linspace(*per.domain, 51)
    ref = per.derivatives(up, 1)[1]
    assert np.abs(hp.evaluate(up) - ref).max() < 1e-12 * np.abs(ref).max()
    kinked = BSplineCurve(2, [0, 0, 0, 1, 1, 2, 2, 2], [[0, 0], [1, 0], [1, 1], [2, 1], [2, 2]])
    with pytest.raises(GeometryError, match="hodograph is discontinuous at the knot 1"):
        kinked.hodograph()
    with pytest.raises(GeometryError, match="degree-1 curve"):
        BSplineCurve(1, [0, 0, 1, 1], [[0, 0], [1, 0]]).hodograph()


# ------------------------------------------------------------------------------ bounding box
def test_bounding_box_of_the_circle_is_exact():
    c = circle()
    np.testing.assert_allclose(c.bounding_box(), [[-R, -R], [R, R]], atol=1e-13)
    quarter = c.split(0.25)[0]  # (R, 0) -> (0, R)
    np.testing.assert_allclose(quarter.bounding_box(), [[0, 0], [R, R]], atol=1e-13)


@pytest.mark.parametrize("p,rational,kind", KINDS + [(3, True, "periodic")])
def test_bounding_box_contains_samples_and_is_tight(p, rational, kind):
    rng = np.random.default_rng(50 + p)
    c = random_curve(rng, p, 3, rational, kind)
    box = c.bounding_box()
    X = c.evaluate(np.union1d(np.linspace(*c.domain, 20001), c.breakpoints()[0]))
    assert np.all(X >= box[0] - 1e-13) and np.all(X <= box[1] + 1e-13)
    # extremes are attained: dense samples come within the sampling error (h² · |C''| / 8)
    assert np.abs(np.stack([X.min(0), X.max(0)]) - box).max() < 1e-6 * np.abs(X).max()
    # never larger than the box of the control polygon (Splipy's bounding_box is that box)
    poly = np.array(splipy_curve(c).bounding_box()).T if not rational else c.control_points
    assert np.all(box[0] >= poly.min(0) - 1e-13) and np.all(box[1] <= poly.max(0) + 1e-13)


# ------------------------------------------------------------------------------ periodic
@pytest.mark.parametrize("rational", [False, True])
def test_periodic_wraps_around(rational):
    c = random_curve(np.random.default_rng(60), 3, 3, rational, "periodic")
    a, b = c.domain
    T = b - a
    u = np.linspace(a, b, 31)
    for k in (-2, -1, 1, 3):
        np.testing.assert_allclose(c.evaluate(u + k * T), c.evaluate(u), atol=1e-12)
        np.testing.assert_allclose(c.derivatives(u + k * T, 2), c.derivatives(u, 2), atol=1e-9)
    with pytest.raises(GeometryError, match="outside the domain"):
        random_curve(np.random.default_rng(61), 3, 3, rational, "clamped").evaluate(1.5)


# ------------------------------------------------------------------------------ fitting
def test_fit_recovers_a_spline_on_its_knots_and_matches_splipy():
    rng = np.random.default_rng(70)
    c = random_curve(rng, 3, 3, False, "clamped", n_cp=9)
    u = np.sort(np.concatenate([[0, 1], rng.uniform(0, 1, 60)]))
    x = c.evaluate(u)
    fit = fit_points(x, 3, knots=c.knots, params=u)
    assert np.abs(fit.control_points - c.control_points).max() < 1e-12 * np.abs(x).max()
    noisy = x + 1e-3 * rng.normal(size=x.shape)
    ours = fit_points(noisy, 3, knots=c.knots, params=u)
    ref = scf.least_square_fit(noisy, BSplineBasis(4, c.knots), u)
    np.testing.assert_allclose(ours.control_points, ref.controlpoints, atol=1e-11)


@pytest.mark.parametrize("tol", [1e-2, 1e-4, 1e-6])
def test_fit_within_tolerance_chooses_knots(tol):
    u = np.linspace(0, 1, 400)
    x = circle().split(0.5)[0].evaluate(u * 0.5)  # half circle, radius 2
    fit = fit_points(x, 3, tol=tol)
    err = np.linalg.norm(fit.evaluate(chord_parameters(x)) - x, axis=1)  # default parameters
    assert err.max() <= tol
    # the distance to the true circle is within tol too
    dense = fit.evaluate(np.linspace(0, 1, 5001))
    assert np.abs(np.linalg.norm(dense, axis=1) - R).max() <= 1.5 * tol
    assert fit.n_control_points < 60


def test_fit_errors():
    x = np.column_stack([np.linspace(0, 1, 5), np.zeros(5)])
    with pytest.raises(GeometryError, match="give exactly one of tol and knots"):
        fit_points(x)
    with pytest.raises(GeometryError, match="not determined by the 5 points"):
        fit_points(x, 3, knots=[0, 0, 0, 0, 0.2, 0.4, 0.6, 1, 1, 1, 1])
    with pytest.raises(GeometryError, match="not determined by the 4 points"):  # square case
        fit_points(np.zeros((4, 2)), 3, knots=[0, 0, 0, 0, 1, 1, 1, 1], params=np.zeros(4))
    wiggle = np.column_stack([np.linspace(0, 1, 6), [0, 1, -1, 1, -1, 0]])
    with pytest.raises(GeometryError, match="cannot fit 6 points within 1e-09"):
        fit_points(wiggle, 3, tol=1e-9)
