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

import sys
from pathlib import Path

import numpy as np

from icada.geometry.curve import BSplineCurve
from icada.geometry.model import CadModel, Entity
from icada.io import write_json, write_step
from icada.scenes.drives import DriveSpec, drive_mesh

__all__ = ["belt", "belt_cable", "chain", "generate", "t_mechanism"]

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


def _from_mesh(spec: DriveSpec, name: str) -> CadModel:
    mesh = drive_mesh(spec)
    nodes, conn = mesh.nodes, mesh.connectivity
    rA, rB = nodes[conn[:, 0], 0], nodes[conn[:, 1], 0]
    assert np.allclose(np.roll(rA, -1, axis=0), rB)  # a closed chain of elements
    tA, tB = nodes[conn[:, 0], 1], nodes[conn[:, 1], 1]
    curve = _hermite_bspline(rA, tA, tB, mesh.sizes, name, spec.joint_model != "chain")
    return _model(name, [Entity(name, curve)])


def belt() -> CadModel:
    """Belt centre line of §3.4 (C¹, 20 elements)."""
    return _from_mesh(DriveSpec(joint_model="c1", dim=3), "belt")


def belt_cable() -> CadModel:
    """Centre line of the peer cable belt (C¹, 16 elements, no gap to the pulleys)."""
    spec = DriveSpec(joint_model="c1", dim=3, radius=0.048, span=0.2, gap=0.0, n_elements=16)
    return _from_mesh(spec, "belt_cable")


def chain() -> CadModel:
    """Chain centre line of §3.4 (20 straight links, span 0.128 m)."""
    return _from_mesh(DriveSpec(joint_model="chain", dim=3, span=0.128), "chain")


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
