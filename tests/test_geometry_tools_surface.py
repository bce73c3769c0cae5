"""Surface tools (split, reverse, bounding box, knot removal per direction, periodic wrap-around)
against Splipy and geomdl and exact invariants."""

from __future__ import annotations

import numpy as np
import pytest
from geomdl import operations
from splipy import BSplineBasis, Surface

from icada.errors import GeometryError
from icada.geometry import BSplineSurface
from tests.test_geometry_surface import geomdl_surface, random_surface


def splipy_surface(s: BSplineSurface) -> Surface:
    pts = s.homogeneous if s.rational else s.control_points
    flat = pts.transpose(1, 0, 2).reshape(-1, pts.shape[2])  # Splipy wants u running fastest
    bases = [BSplineBasis(p + 1, k) for p, k in zip(s.degree, s.knots, strict=True)]
    return Surface(*bases, flat, rational=s.rational)


def grid(s: BSplineSurface, n: int = 13):
    (a, b), (c, d) = s.domain
    U, V = np.meshgrid(np.linspace(a, b, n), np.linspace(c, d, n), indexing="ij")
    return U.ravel(), V.ravel()


@pytest.mark.parametrize("rational", [False, True])
@pytest.mark.parametrize("direction", [0, 1])
def test_split_pieces_are_the_original_and_match_splipy(rational, direction):
    s = random_surface(np.random.default_rng(3 + direction), 3, 2, 3, rational)
    left, right = s.split(direction, 0.45)
    scale = np.abs(s.control_points).max()
    for piece in (left, right):
        u, v = grid(piece)
        assert np.abs(piece.evaluate(u, v) - s.evaluate(u, v)).max() < 1e-13 * scale
    assert left.domain[direction] == (0.0, 0.45) and right.domain[direction] == (0.45, 1.0)
    ref = splipy_surface(s).split(0.45, direction=direction)
    for ours, theirs in zip((left, right), ref, strict=True):
        np.testing.assert_allclose(
            theirs.controlpoints, ours.homogeneous if rational else ours.control_points,
            atol=1e-13,
        )
    if direction == 0:  # geomdl splits too (knots normalised, so compare the control nets)
        gl, _ = operations.split_surface_u(geomdl_surface(s), 0.45)
        got = np.array(gl.ctrlptsw if rational else gl.ctrlpts)
        np.testing.assert_allclose(got, left.homogeneous.reshape(-1, 4) if rational
                                   else left.control_points.reshape(-1, 3), atol=1e-13)
    with pytest.raises(GeometryError, match="split parameter 0 must lie inside"):
        s.split(direction, 0.0)


@pytest.mark.parametrize("direction", [0, 1])
def test_reverse_per_direction(direction):
    s = random_surface(np.random.default_rng(7), 2, 3, 3, True, ("periodic", "clamped"))
    r = s.reversed(direction)
    assert r.periodic == s.periodic
    u, v = grid(s)
    (a, b), (c, d) = s.domain
    ur, vr = (a + b - u, v) if direction == 0 else (u, c + d - v)
    scale = np.abs(s.control_points).max()
    assert np.abs(r.evaluate(ur, vr) - s.evaluate(u, v)).max() < 1e-13 * scale
    assert np.array_equal(r.reversed(direction).homogeneous, s.homogeneous)
    ref = splipy_surface(s)
    ref.reverse(direction)
    np.testing.assert_allclose(ref.controlpoints, r.homogeneous, atol=1e-15)


@pytest.mark.parametrize("rational", [False, True])
def test_bounding_box_contains_the_surface(rational):
    s = random_surface(np.random.default_rng(11), 3, 3, 3, rational)
    box = s.bounding_box()
    X = s.evaluate(*grid(s, 81))
    assert np.all(X >= box[0] - 1e-13) and np.all(X <= box[1] + 1e-13)
    net = s.control_points.reshape(-1, 3)
    assert np.all(box[0] >= net.min(0) - 1e-13) and np.all(box[1] <= net.max(0) + 1e-13)
    corners = s.evaluate([0, 0, 1, 1], [0, 1, 0, 1])
    assert np.all(box[0] <= corners.min(0)) and np.all(box[1] >= corners.max(0))


@pytest.mark.parametrize("rational", [False, True])
@pytest.mark.parametrize("direction", [0, 1])
def test_insert_then_remove_per_direction(rational, direction):
    s = random_surface(np.random.default_rng(13), 3, 2, 3, rational)
    p = s.degree[direction]
    back = s.insert_knot(direction, 0.37, p).remove_knot(direction, 0.37, p)
    assert all(np.array_equal(a, b) for a, b in zip(back.knots, s.knots, strict=True))
    assert np.abs(back.homogeneous - s.homogeneous).max() < 1e-12 * np.abs(s.homogeneous).max()
    both = s.insert_knot(0, 0.61, 2).insert_knot(1, 0.2).simplified()
    assert both.n_control_points == s.n_control_points


def test_removal_refused_and_bounded():
    s = random_surface(np.random.default_rng(17), 3, 3, 3, False)
    u_in = s.breakpoints(0)[0]
    if u_in.size:
        with pytest.raises(GeometryError, match="of direction 0 cannot be removed 1 time"):
            s.remove_knot(0, float(u_in[0]), tol=1e-9)
    fine = s.insert_knot(0, 0.3).insert_knot(1, 0.6)
    rng = np.random.default_rng(1)
    noisy = BSplineSurface(fine.degree, fine.knots,
                           fine.control_points + 1e-4 * rng.normal(size=fine.control_points.shape))
    simple = noisy.simplified(1e-3)
    u, v = grid(noisy, 61)
    assert np.abs(simple.evaluate(u, v) - noisy.evaluate(u, v)).max() <= 1e-3
    assert sum(simple.n_control_points) < sum(noisy.n_control_points)


@pytest.mark.parametrize("rational", [False, True])
def test_periodic_direction_removal_stays_periodic(rational):
    s = random_surface(np.random.default_rng(23), 3, 2, 3, rational, ("periodic", "clamped"))
    (a, b), _ = s.domain
    u0 = a + 0.37 * (b - a)
    back = s.insert_knot(0, u0, 2).remove_knot(0, u0, 2)
    assert back.periodic == (True, False)
    assert np.abs(back.knots[0] - s.knots[0]).max() < 1e-15
    assert np.abs(back.homogeneous - s.homogeneous).max() < 1e-12 * np.abs(s.homogeneous).max()
    assert s.insert_knot(0, u0).simplified().n_control_points == s.n_control_points
    with pytest.raises(GeometryError, match="is not an interior knot"):  # the seam stays
        s.remove_knot(0, a, tol=10.0)


def test_periodic_direction_wraps_around():
    s = random_surface(np.random.default_rng(19), 3, 2, 3, True, ("periodic", "clamped"))
    u, v = grid(s)
    a, b = s.domain[0]
    for k in (-2, 1, 3):
        np.testing.assert_allclose(s.evaluate(u + k * (b - a), v), s.evaluate(u, v), atol=1e-12)
    with pytest.raises(GeometryError, match="v = 1.5 outside the domain"):
        s.evaluate(0.5, 1.5)
