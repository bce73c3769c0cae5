"""The KD-tree junction search (issue 15: inspect was quadratic in the number of curves) finds
exactly the junctions of the brute-force definition, written out independently here."""

from __future__ import annotations

import numpy as np

from icada.analysis.junctions import curve_ends, find_junctions
from icada.geometry import BSplineCurve
from icada.geometry.model import CadModel, Entity


def _lattice_model(seed: int, n: int) -> CadModel:
    """Segments between points of a coarse lattice (many shared ends, some within a tolerance),
    plus branches that end on another segment's midpoint (T junctions)."""
    rng = np.random.default_rng(seed)
    ents = []
    for i in range(n):
        a = rng.integers(0, 6, 3).astype(float)
        b = a + np.eye(3)[rng.integers(0, 3)] * rng.choice([-1.0, 1.0])
        a = a + rng.normal(scale=1e-9, size=3)  # below the junction tolerance
        ents.append(Entity(f"s{i}", BSplineCurve(1, [0, 0, 1, 1], np.array([a, b]))))
        if i % 7 == 0:  # a branch from this segment's midpoint, off the lattice directions
            m = 0.5 * (a + b)
            ents.append(Entity(f"b{i}", BSplineCurve(1, [0, 0, 1, 1],
                                                     np.array([m + [0.3, 0.4, 0.5], m]))))
    return CadModel("lattice.json", "json", "m", 1.0, tuple(ents))


def _brute_groups(model: CadModel, tol: float) -> list[set[tuple[str, str]]]:
    """Greedy clustering by a scan of all groups, then a scan of all curves for interior hits."""
    ends = curve_ends(model.entities, 1e-12)
    groups: list[list] = []
    for e in ends:
        for g in groups:
            if np.linalg.norm(g[0].point - e.point) <= tol:
                g.append(e)
                break
        else:
            groups.append([e])
    out = []
    for g in groups:
        if len(g) == 2 and g[0].entity == g[1].entity:
            continue
        members = {(e.entity, e.at) for e in g}
        own = {e.entity for e in g}
        x = g[0].point
        for ent in model.entities:  # segments: the closest point by projection
            if ent.id in own:
                continue
            a, b = np.asarray(ent.geometry.control_points)
            u = float(np.dot(x - a, b - a) / np.dot(b - a, b - a))
            dist = np.linalg.norm(a + np.clip(u, 0, 1) * (b - a) - x)
            if dist <= tol and 1e-9 < u < 1 - 1e-9:
                members.add((ent.id, "interior"))
        if len(members) >= 2:
            out.append(members)
    return out


def test_indexed_junctions_equal_the_brute_force_definition():
    model = _lattice_model(3, 100)
    tol = 1e-6
    got = [{(m.entity, m.at) for m in j.members} for j in find_junctions(model, 1e-12, tol)]
    want = _brute_groups(model, tol)
    assert len(want) > 30 and any(any(at == "interior" for _, at in g) for g in want)
    assert got == want


def test_wide_range_of_curve_sizes_still_finds_interior_hits():
    """One long curve and many tiny ones ending on it: size classes must not hide the long one."""
    long = Entity("long", BSplineCurve(1, [0, 0, 1, 1], np.array([[0.0, 0, 0], [1e3, 0, 0]])))
    tiny = [Entity(f"t{i}", BSplineCurve(1, [0, 0, 1, 1],
                                         np.array([[x, 1e-3, 0], [x, 0.0, 0]])))
            for i, x in enumerate(np.linspace(1.0, 999.0, 40))]
    model = CadModel("w.json", "json", "m", 1.0, (long, *tiny))
    groups = find_junctions(model, 1e-12, 1e-9)
    assert len(groups) == 40
    assert all(j.kind == "T" and {m.entity for m in j.members if m.at == "interior"} == {"long"}
               for j in groups)
