"""The tracked vehicle's track pin line (samples/vehicle), its link mesh and the static reference.

References: the parameter sheet (shared/reference/tracked-vehicle.md §1.3) and geometric facts
that do not come from the generator: a belt around circles is convex, touches every circle at its
radius and stays outside all of them; 64 links of pitch 0.15162 m close a loop of 9.70368 m.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from icada.io import read

ROOT = Path(__file__).resolve().parents[1]
TRACK = ROOT / "samples" / "vehicle" / "track.step"
PITCH, N_LINKS = 0.15162, 64
#: sheet §1.3: sprocket pitch circle (10 teeth), road wheels and idler rims + 0.04 m pin offset
WHEELS = [(x, -0.2172, 0.345) for x in (-0.6439, -1.3107, -1.9775, -2.6457, -3.3143)]
SPROCKET = (0.0, 0.0, PITCH / (2 * np.sin(np.pi / 10)))


@pytest.fixture(scope="module")
def curve():
    return read(TRACK).entities[0].geometry


def _samples(curve, n=4001):
    a, b = curve.domain
    return curve.evaluate(np.linspace(a, b, n))


def test_track_is_a_closed_planar_loop_of_64_pitches(curve):
    assert curve.degree == 2 and curve.rational
    assert curve.is_closed(1e-12)
    x = _samples(curve)
    assert np.abs(x[:, 1]).max() == 0.0  # the plane y = 0
    assert curve.length() == pytest.approx(N_LINKS * PITCH, rel=1e-12)
    assert SPROCKET[2] == pytest.approx(0.2453, abs=5e-5)  # the sheet's pitch radius


def test_track_is_the_belt_around_sprocket_wheels_and_idler(curve):
    x = _samples(curve)[:, [0, 2]]
    idler_z, idler_r = -0.1344, 0.295
    # idler x is the design choice (tensioner); recover it from the curve's rearmost point
    idler_x = x[:, 0].min() + idler_r
    assert idler_x == pytest.approx(-3.9645, abs=0.01)
    for cx, cz, r, tol in [*(c + (1e-10,) for c in [SPROCKET, *WHEELS]),
                           (idler_x, idler_z, idler_r, 1e-6)]:  # idler centre from samples
        d = np.linalg.norm(x - [cx, cz], axis=1)
        assert d.min() >= r - 1e-12 - tol  # never inside a pin circle
        k = int(np.argmin(d))  # touches: resample around the nearest sample
        u = np.linspace(*np.linspace(*curve.domain, x.shape[0])[[max(k - 1, 0), k + 1]], 2001)
        near = np.linalg.norm(curve.evaluate(u)[:, [0, 2]] - [cx, cz], axis=1).min()
        assert near == pytest.approx(r, abs=tol)
    # convex and traversed clockwise in the (x right, z up) view: positive rotation about +y
    t = np.diff(x, axis=0)
    cross = t[:-1, 0] * t[1:, 1] - t[:-1, 1] * t[1:, 0]
    assert cross.max() <= 1e-15
    assert x[np.argmax(x[:, 1]), 0] < 0 and np.diff(x[:2, 0])[0] > 0  # top span runs forward


def test_track_arcs_are_exact_circles(curve):
    """Every rational span lies on one of the pin circles to rounding (exact quadratic arcs)."""
    spans, hom = curve.bezier_segments()
    idler_x = _samples(curve)[:, 0].min() + 0.295
    circles = np.array([SPROCKET, *WHEELS, (idler_x, -0.1344, 0.295)])
    n_arcs = 0
    for (a, b), h in zip(spans, hom, strict=True):
        if np.allclose(h[:, -1], 1.0):
            continue  # a line span
        p = curve.evaluate(np.linspace(a, b, 33))[:, [0, 2]]
        d = np.linalg.norm(p[:, None, :] - circles[None, :, :2], axis=2) - circles[None, :, 2]
        assert np.abs(d).max(axis=0).min() <= 1e-6  # idler centre recovered from samples
        k = int(np.argmin(np.abs(d).max(axis=0)))
        if k < len(circles) - 1:
            assert np.abs(d[:, k]).max() <= 1e-12
        n_arcs += 1
    assert n_arcs == 2 + 1 + 1 + 2  # sprocket 154° and idler 167° in two pieces, wheels 1 and 5
