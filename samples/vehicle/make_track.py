"""The pin line of one track of the thesis vehicle (Hamed 2014 §4.7, M113 geometry of CH15).

Writes ``track.step`` and ``track.json`` next to this file with icada's own writers
(``python samples/vehicle/make_track.py [OUTDIR]``). The curve is what a designer draws: the belt
around the sprocket pitch circle, the five road wheels and the idler, with the pin line 0.04 m
outside the rims (reference sheet ``tracked-vehicle.md`` §1.3), tangent lines and circular arcs,
traversed in the direction the track moves when the vehicle drives forward (over the top towards
the sprocket, down, rearwards on the ground, up around the idler): clockwise seen with x to the
right and z up, i.e. positive rotation about +y.

Frame: x forward, z up, origin at the sprocket axis, the track in the plane y = 0 (the scene puts
the two tracks at y = ±1.0795 m). Lengths in metres.

Representation: one closed, clamped NURBS curve of degree 2. Lines are quadratic spans with the
middle control point at the midpoint; arcs are exact rational quadratic spans (weight
cos(Δ/2) at the middle control point) of at most 90°, so an arc is a circle to rounding and the
middle weight stays >= 0.707 (the usual CAD form; a cubic NURBS arc would need more control points
for the same exact circle). Interior knots are double (each span a Bézier piece, G¹ at every join);
the knot spacing of each span is its arc length, so the parameter is close to arc length.

Loop length: 64 links of pitch 0.15162 m close without initial strain when the pin line is
64 × 0.15162 = 9.70368 m long. With CH15's idler at x = −3.9645 the loop is longer (9.716 m in the
sheet), so the idler (the tensioner) is moved forward until the length is exactly 64 pitches
(:func:`idler_x`; the shift is printed and documented in docs/vehicle.md).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from icada.geometry.curve import BSplineCurve
from icada.geometry.model import CadModel, Entity
from icada.io import write_json, write_step

__all__ = ["CIRCLES_CH15", "N_LINKS", "PITCH", "circles", "idler_x", "loop_length", "track_model"]

PITCH = 0.15162  # m, CH15 TrackChain.cpp [F]
N_LINKS = 64  # links per track [T]
N_TEETH = 10  # sprocket teeth [F]
PIN_OFFSET = 0.04  # m, pin line outside the wheel rims (the sheet's loop check) [C]
SPROCKET_PITCH_RADIUS = PITCH / (2.0 * np.sin(np.pi / N_TEETH))  # 0.245326 m: decagon of pitch
WHEEL_X = (-0.6439, -1.3107, -1.9775, -2.6457, -3.3143)  # m, road wheel centres [F]
WHEEL_Z = -0.2172  # m [F]
WHEEL_R = 0.305  # m, rim [F]
IDLER_X_CH15 = -3.9645  # m [F]
IDLER_Z = -0.1344  # m [F]
IDLER_R = 0.255  # m, rim [F]
#: (centre x, centre z, pin-line radius) in belt order; idler at CH15's position
CIRCLES_CH15 = (
    ((0.0, 0.0, SPROCKET_PITCH_RADIUS),)
    + tuple((x, WHEEL_Z, WHEEL_R + PIN_OFFSET) for x in WHEEL_X)
    + ((IDLER_X_CH15, IDLER_Z, IDLER_R + PIN_OFFSET),)
)
_ZERO_SWEEP = 1e-12  # rad: an arc this short is a tangent point (the middle road wheels)


def circles(idler: float = IDLER_X_CH15) -> np.ndarray:
    """``(7, 3)`` rows (x, z, radius) in belt order with the idler centre at x = ``idler``."""
    c = np.array(CIRCLES_CH15, dtype=float)
    c[-1, 0] = idler
    return c


def _tangent_normals(c: np.ndarray) -> np.ndarray:
    """Outward unit normals ``(n, 2)`` of the tangent from circle k to circle k+1 (cyclic).

    Travel clockwise (interior on the right): the normal n at both touching points satisfies
    ``n · d = r_k − r_{k+1}`` (d the centre distance vector) and points to the left of d.
    """
    d = np.roll(c[:, :2], -1, axis=0) - c[:, :2]
    dist = np.linalg.norm(d, axis=1)
    u = d / dist[:, None]
    left = np.column_stack([-u[:, 1], u[:, 0]])
    a = (c[:, 2] - np.roll(c[:, 2], -1)) / dist
    return a[:, None] * u + np.sqrt(1.0 - a**2)[:, None] * left


def _pieces(c: np.ndarray) -> list[tuple]:
    """Belt pieces in order: ``("arc", centre, radius, n_start, sweep)`` / ``("line", a, b)``.

    The curve starts where the top span meets the sprocket (start of the sprocket arc).
    """
    n = _tangent_normals(c)
    out = []
    for k in range(c.shape[0]):
        n_in, n_out = n[k - 1], n[k]  # tangent arriving at circle k, tangent leaving it
        sweep = (np.arctan2(n_in[1], n_in[0]) - np.arctan2(n_out[1], n_out[0])) % (2 * np.pi)
        if sweep > 2 * np.pi - _ZERO_SWEEP:
            sweep = 0.0
        if sweep > _ZERO_SWEEP:
            out.append(("arc", c[k, :2], c[k, 2], n_in, sweep))
        nxt = (k + 1) % c.shape[0]
        out.append(("line", c[k, :2] + c[k, 2] * n_out, c[nxt, :2] + c[nxt, 2] * n_out))
    return out


def loop_length(idler: float = IDLER_X_CH15) -> float:
    """Length of the pin line (m), analytic: tangent lines plus r × sweep."""
    total = 0.0
    for p in _pieces(circles(idler)):
        total += p[2] * p[4] if p[0] == "arc" else float(np.linalg.norm(p[2] - p[1]))
    return total


def idler_x() -> float:
    """Idler centre x (m) at which the pin line is exactly ``N_LINKS × PITCH`` long."""
    target = N_LINKS * PITCH
    return float(brentq(lambda x: loop_length(x) - target, -4.2, -3.7, xtol=1e-14, rtol=1e-15))


def _rot(v: np.ndarray, angle: float) -> np.ndarray:
    """``v`` turned by ``angle`` (counter-clockwise positive) in the x–z drawing plane."""
    ca, sa = np.cos(angle), np.sin(angle)
    return np.array([ca * v[0] - sa * v[1], sa * v[0] + ca * v[1]])


def _spans(pieces: list[tuple]) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """Quadratic Bézier spans ``(points (3, 2), weights (3,), length)``; arcs split to <= 90°."""
    out = []
    for p in pieces:
        if p[0] == "line":
            a, b = p[1], p[2]
            out.append((np.array([a, (a + b) / 2, b]), np.ones(3), float(np.linalg.norm(b - a))))
            continue
        _, centre, r, n0, sweep = p
        m = int(np.ceil(sweep / (np.pi / 2) - 1e-12))
        step = sweep / m
        for i in range(m):
            na = _rot(n0, -i * step)  # clockwise: negative angles
            nb, nm = _rot(na, -step), _rot(na, -step / 2)
            half = step / 2
            pts = np.array([centre + r * na, centre + r / np.cos(half) * nm, centre + r * nb])
            out.append((pts, np.array([1.0, np.cos(half), 1.0]), r * step))
    return out


def track_curve(idler: float | None = None) -> BSplineCurve:
    """The closed pin line as a clamped degree-2 NURBS in 3-D (y = 0), metres."""
    spans = _spans(_pieces(circles(idler_x() if idler is None else idler)))
    lengths = np.array([s[2] for s in spans])
    edges = np.concatenate([[0.0], np.cumsum(lengths)])
    knots = np.concatenate([[0.0] * 3, np.repeat(edges[1:-1], 2), [edges[-1]] * 3])
    pts = [spans[0][0][0]] + [q for s in spans for q in s[0][1:]]
    w = [1.0] + [v for s in spans for v in s[1][1:]]
    xz = np.array(pts)
    cp = np.column_stack([xz[:, 0], np.zeros(len(xz)), xz[:, 1]])
    cp[-1] = cp[0]  # closed to the bit
    return BSplineCurve(2, knots, cp, np.array(w), False, "track")


def track_model(idler: float | None = None) -> CadModel:
    """One-entity model ``track`` (metres)."""
    return CadModel("track", "json", "m", 1.0, (Entity("track", track_curve(idler)),))


def main(outdir: Path) -> None:
    """Write track.step and track.json and print the loop numbers."""
    outdir.mkdir(parents=True, exist_ok=True)
    x = idler_x()
    model = track_model(x)
    print(write_step(model, outdir / "track.step"))
    print(write_json(model, outdir / "track.json"))
    print(f"CH15 idler x = {IDLER_X_CH15:.4f} m: loop {loop_length(IDLER_X_CH15):.6f} m "
          f"= {loop_length(IDLER_X_CH15) / PITCH:.4f} pitches")
    print(f"idler x = {x:.6f} m (shift {x - IDLER_X_CH15:+.6f} m): loop {loop_length(x):.6f} m "
          f"= {N_LINKS} x {PITCH} m; NURBS length {model.entities[0].geometry.length():.9f} m")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent)
