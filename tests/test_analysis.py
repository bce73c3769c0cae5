"""Continuity analysis against hand-worked control-polygon geometry and independent evaluators.

At a knot of multiplicity p (a C0 Bezier joint P_i) the one-sided tangents are P_i - P_{i-1} and
P_{i+1} - P_i, so every expected kink angle below is atan of a slope ratio computed by hand.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.interpolate import BSpline

from icada.analysis import analyse, format_table
from icada.analysis._knots import breakpoints, insertion_matrix
from icada.analysis.continuity import angle_deg
from icada.geometry import BSplineCurve
from icada.geometry.model import CadModel, Entity, Vertex

S2 = math.sqrt(0.5)


def model(*entities, unit="m", mpu=1.0, vertices=None):
    ents = tuple(e if isinstance(e, Entity) else Entity(f"c{i}", e) for i, e in enumerate(entities))
    return CadModel("t.json", "json", unit, mpu, ents, vertices)


def line(a, b, degree=1):
    """A straight segment of the given degree (control points evenly spaced, clamped)."""
    pts = np.linspace(np.asarray(a, float), np.asarray(b, float), degree + 1)
    return BSplineCurve(degree, [0.0] * (degree + 1) + [1.0] * (degree + 1), pts)


# The kink chain: cubic, C0 joints at u = 1 (tangents (1,0) -> (1,2)) and u = 2 ((1,2) -> (-1,1)).
CHAIN_P = [[0, 0], [1, 0], [2, 0], [3, 0], [4, 2], [5, 4], [6, 6], [5, 7], [4, 8], [3, 9]]
CHAIN_K = [0, 0, 0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3, 3]
CHAIN_ANGLES = [math.degrees(math.atan(2.0)), math.degrees(math.atan(3.0))]  # 63.43..., 71.56...


def fd_kink(curve, u, h=1e-7):
    """Independent estimate: angle between the chords just left and just right of u."""
    x = curve.evaluate(np.array([u - h, u, u + h]))
    return float(angle_deg(x[1] - x[0], x[2] - x[1]))


@pytest.mark.parametrize("weights", [None, [1, 2, 0.5, 1, 3, 1, 0.7, 1, 1.5, 1]])
def test_kink_chain_angles(weights):
    c = BSplineCurve(3, CHAIN_K, np.array(CHAIN_P, float), weights=weights)
    rep = analyse(model(c)).entities[0]
    (bps,) = rep.knots
    assert [b.u for b in bps] == [1.0, 2.0]
    assert [(b.multiplicity, b.continuity, b.tangent_continuous) for b in bps] == [
        (3, 0, False)
    ] * 2
    # Positive weights scale the end derivatives of a rational Bezier segment, never turn them.
    np.testing.assert_allclose([b.kink_angle_deg for b in bps], CHAIN_ANGLES, rtol=0, atol=1e-10)
    np.testing.assert_allclose([fd_kink(c, 1.0), fd_kink(c, 2.0)], CHAIN_ANGLES, atol=1e-4)
    assert rep.n_bezier_segments == 3 and not rep.closed and rep.rational == (weights is not None)


def test_kink_chain_flags_and_json():
    c = BSplineCurve(3, CHAIN_K, np.array(CHAIN_P, float))
    report = analyse(model(Entity("chain", c)))
    sd = [f for f in report.flags if f.code == "structural-discontinuity"]
    assert [(f.entity, f.u, f.severity) for f in sd] == [
        ("chain", 1.0, "warning"),
        ("chain", 2.0, "warning"),
    ]
    assert "63.4349" in sd[0].message and "Eq. 3.7" in sd[0].message
    data = json.loads(json.dumps(report.to_json()))
    e = data["entities"][0]
    assert e["degree"] == [3] and e["breakpoints"][1]["kink_angle_deg"] == pytest.approx(
        CHAIN_ANGLES[1]
    )
    # Polygon legs 3, 3*sqrt(5), 3*sqrt(2) (straight cubic segments): length known exactly.
    assert e["length"] == pytest.approx(3 + 3 * math.sqrt(5) + 3 * math.sqrt(2), rel=1e-9)
    assert data["junctions"] == [] and data["format"] == "JSON"


def test_vanishing_first_derivative_uses_next_distinct_point():
    # P2 = P3: the left derivative vanishes at u = 1; the second derivative points along P3 - P1.
    pts = np.array([[0, 0], [1, 1], [2, 0], [2, 0], [3, 1], [4, 2], [5, 3]], float)
    c = BSplineCurve(3, [0, 0, 0, 0, 1, 1, 1, 2, 2, 2, 2], pts)
    (b,) = analyse(model(c)).entities[0].knots[0]
    assert b.kink_angle_deg == pytest.approx(90.0, abs=1e-10)  # (1,-1) against (1,1)
    assert fd_kink(c, 1.0, h=1e-5) == pytest.approx(90.0, abs=1e-3)


def test_collinear_c0_knot_is_not_a_kink_and_c2_knot():
    pts = np.array([[0, 0], [1, 0], [2, 0], [3, 0], [5, 0], [6, 1], [7, 3], [8, 3]], float)
    c = BSplineCurve(3, [0, 0, 0, 0, 1, 1, 1, 1.5, 2, 2, 2, 2], pts)
    report = analyse(model(c))
    b1, b2 = report.entities[0].knots[0]
    assert (b1.u, b1.continuity, b1.tangent_continuous, b1.kink_angle_deg) == (1.0, 0, True, 0.0)
    assert (b2.u, b2.multiplicity, b2.continuity, b2.tangent_continuous) == (1.5, 1, 2, True)
    assert not [f for f in report.flags if f.code == "structural-discontinuity"]


def nurbs_circle(r=2.0):
    pts = r * np.array(
        [[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1], [1, 0]], float
    )
    w = [1, S2, 1, S2, 1, S2, 1, S2, 1]
    return BSplineCurve(2, [0, 0, 0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1, 1, 1], pts, weights=w)


def test_nurbs_circle_double_knots_are_c0_but_tangent_continuous():
    report = analyse(model(Entity("circle", nurbs_circle()), unit="mm", mpu=1e-3))
    rep = report.entities[0]
    assert [(b.u, b.multiplicity, b.continuity, b.tangent_continuous) for b in rep.knots[0]] == [
        (0.25, 2, 0, True),
        (0.5, 2, 0, True),
        (0.75, 2, 0, True),
    ]
    assert max(b.kink_angle_deg for b in rep.knots[0]) < 1e-9
    assert rep.closed and rep.periodic is False and rep.seam_kink_deg == 0.0
    assert rep.length == pytest.approx(2 * math.pi * 2.0 * 1e-3, rel=1e-8)
    codes = {(f.code, f.severity) for f in report.flags}
    assert codes == {("unit", "info"), ("rational", "info"), ("degree", "info")}
    assert report.junctions == ()  # a closed curve's own seam is not a junction


def test_closed_polyline_seam_kink_and_declared_periodic():
    tri = BSplineCurve(1, [0, 0, 1, 2, 3, 3], np.array([[0, 0], [1, 0], [0, 1], [0, 0]], float))
    report = analyse(
        model(Entity("tri", tri, {"periodic": True}), Entity("open", line([5, 5], [6, 5])))
    )
    rep = report.entities[0]
    assert rep.periodic is True  # what the file declared wins over the kernel's flag
    np.testing.assert_allclose([b.kink_angle_deg for b in rep.knots[0]], [135.0, 135.0], atol=1e-10)
    assert rep.seam_kink_deg is None  # a periodic seam is not checked
    tri2 = analyse(model(Entity("tri", tri))).entities[0]
    assert tri2.closed and tri2.seam_kink_deg == pytest.approx(90.0, abs=1e-10)


def test_degree_and_unit_flags():
    quartic = BSplineCurve(
        4, [0] * 5 + [1] * 5, np.array([[0, 0], [1, 1], [2, 0], [3, 1], [4, 0]], float)
    )
    r = analyse(model(Entity("q", quartic), unit="", mpu=1.0))
    assert [(f.code, f.severity, f.entity) for f in r.flags] == [
        ("unit", "info", ""),
        ("degree", "warning", "q"),
    ]
    r = analyse(model(Entity("c", line([0, 0], [1, 0], degree=3))))
    assert r.flags == ()  # cubic, polynomial, metres: nothing to say


def junction_kinds(report):
    return [
        (j.kind, [(m.entity, m.at, round(m.u, 12)) for m in j.members]) for j in report.junctions
    ]


def test_t_frame_end_on_interior():
    a = Entity("beam", line([0, 0, 0], [2, 0, 0], degree=3))
    b = Entity("post", line([1, 0, 0], [1, 1, 0], degree=3))
    c = Entity("leg", line([2, 0, 0], [2, -1, 0]))
    report = analyse(model(a, b, c))
    assert junction_kinds(report) == [
        ("L", [("beam", "end", 1.0), ("leg", "start", 0.0)]),
        ("T", [("post", "start", 0.0), ("beam", "interior", 0.5)]),
    ]
    np.testing.assert_allclose(report.to_json()["junctions"][1]["point"], [1, 0, 0], atol=1e-12)
    t = [f for f in report.flags if f.code == "t-junction"]
    assert [(f.entity, f.u, f.severity) for f in t] == [("post", 0.0, "warning")]
    assert [(f.code, f.entity) for f in report.flags if f.severity == "info"] == [
        ("degree", "leg"),
        ("corner", "beam"),
    ]


def test_t_from_kernel_vertices_three_ends_two_collinear():
    a1, a2 = Entity("a1", line([0, 0], [1, 0])), Entity("a2", line([1, 0], [2, 0]))
    b = Entity("b", line([1, 0], [1.5, 1]))
    verts = (Vertex([1, 0, 0], (("a1", "end"), ("a2", "start"), ("b", "start"))),)
    report = analyse(model(a1, a2, b, vertices=verts))
    (j,) = report.junctions
    assert j.kind == "T" and [m.entity for m in j.branches] == ["b"]
    # Without vertices the same junction is found geometrically, plus the free ends make nothing.
    assert junction_kinds(analyse(model(a1, a2, b))) == junction_kinds(report)


@pytest.mark.parametrize(
    ("deg", "kind"),
    [(90, "L"), (46, "L"), (134, "L"), (44, "V"), (136, "V"), (10, "V"), (180, "smooth")],
)
def test_two_ends_corner_rule(deg, kind):
    th = math.radians(deg)
    a = Entity("a", line([0, 0], [1, 0], degree=3))  # away direction at its end: (-1, 0)
    b = Entity("b", line([1, 0], [1 - math.cos(th), math.sin(th)], degree=3))
    (j,) = analyse(model(a, b)).junctions
    assert j.kind == kind


def test_nearby_but_separate_ends_are_no_junction():
    gap = 1e-3  # relative to a diagonal of ~2: far above JUNCTION_TOL
    report = analyse(model(line([0, 0], [1, 0]), line([1 + gap, 0], [1 + gap, 1])))
    assert report.junctions == ()


def test_insertion_matrix_preserves_the_curve():
    knots = np.array([0, 0, 0, 0, 0.3, 0.3, 0.7, 1, 1, 1, 1.0])
    P = np.random.default_rng(1).normal(size=(7, 3))
    A, t = insertion_matrix(knots, 3, 0.5, 3)
    u = np.linspace(0, 1, 41)
    np.testing.assert_allclose(BSpline(t, A @ P, 3)(u), BSpline(knots, P, 3)(u), atol=1e-13)
    np.testing.assert_array_equal(breakpoints(t, 3)[1], [2, 3, 1])


def test_table_mentions_every_section():
    c = BSplineCurve(3, CHAIN_K, np.array(CHAIN_P, float))
    text = format_table(analyse(model(Entity("chain", c), Entity("post", line([3, 0], [3, -1])))))
    for word in ("chain", "breakpoints", "63.43", "junctions", "structural-discontinuity", "C0"):
        assert word in text


def test_periodic_curve_is_closed_and_smooth():
    ring = np.array([[1, 0], [0, 1], [-1, 0], [0, -1]], float)
    pts = np.vstack([ring, ring[:3]])  # unwrapped: the last p points repeat the first p
    c = BSplineCurve(3, np.arange(11.0), pts, periodic=True)
    report = analyse(model(Entity("ring", c)))
    rep = report.entities[0]
    assert rep.closed and rep.periodic is True and rep.n_bezier_segments == 4
    assert [(b.u, b.continuity, b.tangent_continuous) for b in rep.knots[0]] == [
        (4.0, 2, True),
        (5.0, 2, True),
        (6.0, 2, True),
    ]
    assert report.junctions == () and [f.code for f in report.flags] == []


# --- surfaces -------------------------------------------------------------------------------------


def _surface_class():
    return pytest.importorskip("icada.geometry.surface").BSplineSurface


def sheet(columns, v_knots, p=2, u_knots=(0, 0, 0, 1, 1, 2, 2, 2), weights=None):
    """Surface with u-profiles in the x-z plane (one per v column) swept along y."""
    BSplineSurface = _surface_class()

    prof = np.asarray([c for c, _ in columns], float)  # (nv+1, nu+1, 2)
    P = np.zeros((prof.shape[1], prof.shape[0], 3))
    P[..., 0], P[..., 2] = prof[..., 0].T, prof[..., 1].T
    P[..., 1] = np.array([y for _, y in columns])[None, :]
    return BSplineSurface(
        (p, 1), (np.asarray(u_knots, float), np.asarray(v_knots, float)), P, weights=weights
    )


FLAT = [[0, 0], [0.5, 0], [1, 0], [1.5, 0], [2, 0]]
FOLD = [[0, 0], [0.5, 0], [1, 0], [1.5, 0.5], [2, 1]]  # 45° fold at the C0 knot line u = 1


def test_surface_crease_along_a_knot_line():
    s = sheet([(FOLD, 0.0), (FOLD, 0.5), (FOLD, 1.0)], [0, 0, 0.5, 1, 1])
    report = analyse(model(Entity("sheet", s)))
    rep = report.entities[0]
    (ku,), (kv,) = rep.knots
    assert (ku.u, ku.multiplicity, ku.continuity, ku.tangent_continuous) == (1.0, 2, 0, False)
    assert ku.kink_angle_deg == pytest.approx(45.0, abs=1e-10)
    assert (kv.u, kv.continuity, kv.tangent_continuous, kv.kink_angle_deg) == (0.5, 0, True, 0.0)
    assert rep.n_bezier_segments == (2, 2) and rep.closed == (False, False)
    sd = [f for f in report.flags if f.code == "structural-discontinuity"]
    assert [(f.entity, f.u) for f in sd] == [("sheet", 1.0)] and "knot line u = 1" in sd[0].message
    e = report.to_json()["entities"][0]
    assert e["breakpoints_u"][0]["tangent_plane_continuous"] is False and e["degree"] == [2, 1]


def test_surface_crease_on_part_of_the_line_is_found_by_sampling():
    # Flat at v = 0, folded 45° at v = 1: the normal jump grows along the line, largest at v = 1.
    s = sheet([(FLAT, 0.0), (FOLD, 1.0)], [0, 0, 1, 1])
    (ku,) = analyse(model(s)).entities[0].knots[0]
    assert not ku.tangent_continuous and ku.kink_angle_deg == pytest.approx(45.0, abs=1e-10)
    # Flat at both ends: no crease anywhere along the line.
    s = sheet([(FLAT, 0.0), (FLAT, 1.0)], [0, 0, 1, 1])
    (ku,) = analyse(model(s)).entities[0].knots[0]
    assert ku.tangent_continuous and ku.kink_angle_deg == 0.0


def test_nurbs_cylinder_is_tangent_plane_continuous_and_closed_in_u():
    circ = nurbs_circle(1.0)
    P = np.zeros((9, 2, 3))
    P[:, :, :2] = circ.control_points[:, None, :]
    P[:, 1, 2] = 3.0
    BSplineSurface = _surface_class()
    s = BSplineSurface(
        (2, 1),
        (circ.knots, np.array([0, 0, 1, 1.0])),
        P,
        weights=np.repeat(circ.weights[:, None], 2, axis=1),
    )
    rep = analyse(model(Entity("cyl", s))).entities[0]
    assert [(k.u, k.continuity, k.tangent_continuous) for k in rep.knots[0]] == [
        (0.25, 0, True),
        (0.5, 0, True),
        (0.75, 0, True),
    ]
    assert max(k.kink_angle_deg for k in rep.knots[0]) < 1e-9
    assert rep.closed == (True, False) and rep.rational


def test_kink_angles_match_geometry_bezier_segments():
    # Independent route: the Bezier segments of icada.geometry (its own extraction) give the
    # one-sided tangents as the end legs of neighbouring segments.
    rng = np.random.default_rng(7)
    knots = np.array([0, 0, 0, 0, 0.2, 0.4, 0.4, 0.5, 0.5, 0.5, 0.7, 0.9, 0.9, 0.9, 1, 1, 1, 1])
    c = BSplineCurve(3, knots, rng.normal(size=(14, 3)), weights=rng.uniform(0.5, 2.0, 14))
    _, seg = c.bezier_segments()
    cart = seg[..., :-1] / seg[..., -1:]
    expected = angle_deg(cart[:-1, -1] - cart[:-1, -2], cart[1:, 1] - cart[1:, 0])
    (bps,) = analyse(model(c)).entities[0].knots
    assert [b.u for b in bps] == [0.2, 0.4, 0.5, 0.7, 0.9]
    assert [b.continuity for b in bps] == [2, 1, 0, 2, 0]
    np.testing.assert_allclose([b.kink_angle_deg for b in bps], expected, atol=1e-8)
    assert expected[2] > 1.0 and expected[4] > 1.0  # random C0 joints do kink
    assert [b.tangent_continuous for b in bps] == [True, True, False, True, False]


def test_crease_in_v_and_junction_point_in_metres():
    s = sheet([(FOLD, 0.0), (FOLD, 1.0)], [0, 0, 1, 1])
    t = _surface_class()(
        (1, 2),
        (s.knots[1], s.knots[0]),
        np.swapaxes(s.control_points, 0, 1),
    )
    rep = analyse(model(Entity("t", t))).entities[0]
    assert rep.knots[0] == () and len(rep.knots[1]) == 1
    assert rep.knots[1][0].kink_angle_deg == pytest.approx(45.0, abs=1e-10)
    report = analyse(
        model(line([0, 0], [1000, 0]), line([1000, 0], [1000, 500]), unit="mm", mpu=1e-3)
    )
    np.testing.assert_allclose(report.to_json()["junctions"][0]["point"], [1.0, 0.0, 0.0])


def test_package_doctest_and_record_validation():
    import doctest

    import icada.analysis
    from icada.analysis import Flag, KnotRecord

    assert doctest.testmod(icada.analysis).failed == 0
    with pytest.raises(ValueError, match="severity"):
        Flag("x", "fatal", "e", None, "m")
    with pytest.raises(ValueError, match="one line"):
        Flag("x", "info", "e", None, "two\nlines")
    with pytest.raises(ValueError, match="multiplicity"):
        KnotRecord(0.5, 0, 3, True, 0.0)
