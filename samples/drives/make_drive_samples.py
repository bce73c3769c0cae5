"""Write the CAD files of the drive scenes.

``python samples/drives/make_drive_samples.py [OUTDIR]`` (default: this directory).


t_mechanism   §2.6.2: six straight cubic curves (links L1–L4, the T's stem and its 1.1 m crossbar,
              which the stem meets in the middle), in the plane z = 0.
belt          §3.4: the closed belt centre line around two pulleys (radius 0.058 m, span 0.12 m) as
              a clamped cubic B-spline with double interior knots (C¹): one Bézier segment per
              belt element, knot spans equal to the element lengths, so the converter reproduces
              the 20-element mesh exactly. The C¹ and C⁰/C¹ belt scenes both start from it.
belt_cable    the Exudyn peer belt (benchmarks/peers/belt_drive.py): centre line on circles of
              radius 0.05 m (pulleys 0.048 m + half the 4 mm belt), span 0.2 m, 16 elements.
chain         §3.4: the chain centre line, a closed polygon of 20 straight links (span 0.128 m) as a
              cubic B-spline with triple interior knots (a kink at every joint).

Each is written as JSON and STEP (through :mod:`icada.io`).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from icada.geometry.curve import BSplineCurve
from icada.geometry.model import CadModel, Entity
from icada.io import write_json, write_step

__all__ = ["belt", "belt_cable", "chain", "generate", "stadium_loop", "t_mechanism"]

L = 0.55  # m, every element of the T mechanism


def _model(name: str, entities: list[Entity]) -> CadModel:
    return CadModel(name, "json", "m", 1.0, tuple(entities), None)


def _line(a, b, name: str) -> Entity:
    """Straight cubic with control points at thirds (uniform speed)."""
    t = np.linspace(0.0, 1.0, 4)[:, None]
    cp = (1 - t) * np.asarray(a, dtype=float) + t * np.asarray(b, dtype=float)
    return Entity(name, BSplineCurve(3, np.r_[0, 0, 0, 0, 1, 1, 1, 1.0], cp, name=name))


def t_mechanism() -> CadModel:
    """The reference configuration of tests/references/t_mechanism.py."""
    z = 0.0
    ents = [
        _line([0, 0, z], [0, -L, z], "L1"),
        _line([0, -L, z], [L, -L, z], "stem"),
        _line([L, -2 * L, z], [L, 0, z], "crossbar"),
        _line([L, 0, z], [2 * L, 0, z], "L2"),
        _line([L, -2 * L, z], [2 * L, -2 * L, z], "L3"),
        _line([2 * L, -2 * L, z], [2 * L, -3 * L, z], "L4"),
    ]
    return _model("t_mechanism", ents)


def _hermite_bspline(
    r: np.ndarray, tA: np.ndarray, tB: np.ndarray, lengths: np.ndarray, name: str, smooth: bool
) -> BSplineCurve:
    """Closed chain of cubic Hermite elements → clamped cubic B-spline (knot spans = lengths).

    Element k runs from ``r[k]`` to ``r[k+1]`` (cyclic) with end slopes ``l_k tA[k]``,
    ``l_k tB[k]``; its Bézier points are ``r_A, r_A + l tA/3, r_B − l tB/3, r_B``. ``smooth``:
    double interior knots (C¹; the joint points are the knot-weighted means of their neighbours
    and drop out), else triple knots (C⁰, every Bézier point kept).
    """
    n = r.shape[0]
    rb = np.roll(r, -1, axis=0)
    inner = [[r[k] + lengths[k] * tA[k] / 3, rb[k] - lengths[k] * tB[k] / 3] for k in range(n)]
    cp = [r[0]]
    for k in range(n):
        cp += inner[k] if smooth and k < n - 1 else inner[k] + [rb[k]]
    u = np.concatenate([[0.0], np.cumsum(lengths)])
    knots = np.concatenate([[0.0] * 4, np.repeat(u[1:-1], 2 if smooth else 3), [u[-1]] * 4])
    return BSplineCurve(3, knots, np.array(cp), name=name)


def _stadium(rc: float, span: float, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points and unit tangents ``(k, 2)`` at arc lengths ``s`` along a counter-clockwise stadium.

    Starts at the bottom of the driving pulley (centre ``(0, 0)``), bottom span toward the driven
    pulley at ``(span, 0)``.
    """
    arc = math.pi * rc
    L = 2 * span + 2 * arc
    s = np.mod(s, L)
    p, t = np.zeros((s.size, 2)), np.zeros((s.size, 2))
    seg = [(0.0, span), (span, span + arc), (span + arc, 2 * span + arc), (2 * span + arc, L)]
    for k, (a, b) in enumerate(seg):
        m = (s >= a) & (s < b) if k < 3 else (s >= a)
        u = s[m] - a
        if k == 0:
            p[m] = np.c_[u, np.full(u.size, -rc)]
            t[m] = [1.0, 0.0]
        elif k == 2:
            p[m] = np.c_[span - u, np.full(u.size, rc)]
            t[m] = [-1.0, 0.0]
        else:
            cx = span if k == 1 else 0.0
            phi = -0.5 * math.pi + u / rc + (0.0 if k == 1 else math.pi)
            p[m] = np.c_[cx + rc * np.cos(phi), rc * np.sin(phi)]
            t[m] = np.c_[-np.sin(phi), np.cos(phi)]
    return p, t


def _hermite_lengths(pts: np.ndarray, tan: np.ndarray) -> np.ndarray:
    """Element lengths of cubic Hermite segments with unit end tangents whose arc length equals
    the length (fixed point), so that ``|r_x| ≈ 1`` along each element."""
    a, b = pts, np.roll(pts, -1, axis=0)
    ta, tb = tan, np.roll(tan, -1, axis=0)
    xi, w = np.polynomial.legendre.leggauss(8)
    xi, w = 0.5 * (xi + 1), 0.5 * w
    l = np.linalg.norm(b - a, axis=1)
    for _ in range(20):
        dh = [6 * xi**2 - 6 * xi, 3 * xi**2 - 4 * xi + 1, -6 * xi**2 + 6 * xi, 3 * xi**2 - 2 * xi]
        dr = (
            dh[0][None, :, None] * a[:, None]
            + dh[1][None, :, None] * (l[:, None, None] * ta[:, None])
            + dh[2][None, :, None] * b[:, None]
            + dh[3][None, :, None] * (l[:, None, None] * tb[:, None])
        )
        l = np.einsum("q,eq->e", w, np.linalg.norm(dr, axis=-1))
    return l


def stadium_loop(rc: float, span: float, n: int, chain: bool = False):
    """The closed loop of ``n`` elements around two pulleys ``span`` apart (thesis §3.4).

    Belts: nodes equally spaced in arc length on the stadium of centre-line radius ``rc``, exact
    tangents, Hermite lengths. Chain (``chain``): straight links, the chords between those
    points, on a stadium enlarged so that the chord midpoints keep the radius ``rc``.

    Returns
    -------
    r, tA, tB : ndarray (n, 2)
        Start point and unit end tangents of element ``k: r[k] → r[k + 1]`` [m, -].
    lengths : ndarray (n,)
        Element lengths [m].
    """
    if chain:  # chords over an arc of angle α sag by rc(1 − cos(α/2)): lift the circle
        L = 2 * span + 2 * math.pi * rc
        rc = rc / math.cos(0.5 * (L / n) / rc)
    L = 2 * span + 2 * math.pi * rc
    pts, tan = _stadium(rc, span, (np.arange(n) + 0.5) * L / n)  # no node on a junction
    if chain:
        chord = np.roll(pts, -1, axis=0) - pts
        lengths = np.linalg.norm(chord, axis=1)
        unit = chord / lengths[:, None]
        return pts, unit, unit, lengths
    return pts, tan, np.roll(tan, -1, axis=0), _hermite_lengths(pts, tan)


def _from_loop(name: str, rc: float, span: float, n: int, chain: bool) -> CadModel:
    r, tA, tB, lengths = stadium_loop(rc, span, n, chain)
    z = np.zeros((n, 1))
    curve = _hermite_bspline(np.c_[r, z], np.c_[tA, z], np.c_[tB, z], lengths, name, not chain)
    return _model(name, [Entity(name, curve)])


#: Belt centre line on the pulleys of §3.4: radius 0.058 m + half the 4 mm belt + a 0.2 mm gap.
RC = 0.058 + 0.5 * 0.004 + 2.0e-4


def belt() -> CadModel:
    """Belt centre line of §3.4 (C¹, 20 elements, span 0.12 m)."""
    return _from_loop("belt", RC, 0.12, 20, False)


def belt_cable() -> CadModel:
    """Centre line of the peer cable belt (C¹, 16 elements, radius 0.05 m, span 0.2 m)."""
    return _from_loop("belt_cable", 0.048 + 0.5 * 0.004, 0.2, 16, False)


def chain() -> CadModel:
    """Chain centre line of §3.4 (20 straight links, span 0.128 m)."""
    return _from_loop("chain", RC, 0.128, 20, True)


def generate(outdir: str | Path) -> list[Path]:
    """Write every drive sample as JSON and STEP into ``outdir``; return the paths."""
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for model in (t_mechanism(), belt(), belt_cable(), chain()):
        written.append(write_json(model, out / f"{model.file}.json"))
        written.append(write_step(model, out / f"{model.file}.step"))
    return written


if __name__ == "__main__":
    for p in generate(sys.argv[1] if len(sys.argv) > 1 else Path(__file__).parent):
        print(p)
