"""A belt's centre line around circles (outer tangents and arcs), written for the tests alone."""

from __future__ import annotations

import numpy as np


def loop_path(centres, radii):
    """Spans and arcs of the loop wrapping the circles counter-clockwise, in the given order
    (a convex arrangement, every circle inside the loop).

    Returns
    -------
    pieces : list of ("line", p0, p1) and ("arc", centre, radius, angle0, sweep)
    """
    c, r = np.asarray(centres, dtype=float), np.asarray(radii, dtype=float)
    k = len(r)
    depart, arrive = [], []
    for i in range(k):
        j = (i + 1) % k
        d = c[j] - c[i]
        L = np.linalg.norm(d)
        dh, dperp = d / L, np.array([-d[1], d[0]]) / L
        a = (r[i] - r[j]) / L
        n = a * dh - np.sqrt(1.0 - a * a) * dperp  # outward normal, right of travel
        depart.append(c[i] + r[i] * n)
        arrive.append(c[j] + r[j] * n)
    pieces = []
    for i in range(k):
        j = (i + 1) % k
        pieces.append(("line", depart[i], arrive[i]))
        a0 = np.arctan2(*(arrive[i] - c[j])[::-1])
        a1 = np.arctan2(*(depart[j] - c[j])[::-1])
        pieces.append(("arc", c[j], r[j], a0, (a1 - a0) % (2 * np.pi)))
    return pieces


def sample_loop(pieces, n: int):
    """``n`` points and unit tangents at equal arc length along the loop, and the spacing [m]."""
    lengths = [np.linalg.norm(p[2] - p[1]) if p[0] == "line" else p[2] * p[4] for p in pieces]
    total = float(np.sum(lengths))
    s = np.arange(n) * total / n
    edges = np.concatenate([[0.0], np.cumsum(lengths)])
    pts, tans = np.zeros((n, 2)), np.zeros((n, 2))
    for m, sm in enumerate(s):
        i = min(int(np.searchsorted(edges, sm, side="right")) - 1, len(pieces) - 1)
        u = sm - edges[i]
        p = pieces[i]
        if p[0] == "line":
            t = (p[2] - p[1]) / lengths[i]
            pts[m], tans[m] = p[1] + u * t, t
        else:
            ang = p[3] + u / p[2]
            pts[m] = p[1] + p[2] * np.array([np.cos(ang), np.sin(ang)])
            tans[m] = np.array([-np.sin(ang), np.cos(ang)])
    return pts, tans, total / n, total


def cable_loop_mesh(element, centres, radii, n: int):
    """Closed cable2d mesh on the loop (shared nodes ``[r, t]``) and its total length [m]."""
    from solver.mesh import Mesh

    pts, tans, h, total = sample_loop(loop_path(centres, radii), n)
    conn = np.c_[np.arange(n), (np.arange(n) + 1) % n]
    return Mesh(element, np.stack([pts, tans], axis=1), conn, np.full(n, h)), total
