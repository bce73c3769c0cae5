"""The way back: a converted cubic cable/beam mesh (reference or deformed) -> exact B-spline curves.

Each element is a cubic Bézier segment (``P0 = r_A``, ``P1 = r_A + l r_xA/3``, ``P2 = r_B − l r_xB/3``,
``P3 = r_B``); the parameter is ``u = u_a + x/c``, so the breaks come back as the original knots.
Knot multiplicities follow the joints: C² joint -> 1, shared (C¹) node -> 2, any other joint -> 3.
The control points solve collocation at the Greville abscissae of that knot vector, which is exact
because the chain lies in the spline space whenever ``e`` satisfies the mesh constraints.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import NDArray

from icada.errors import ConversionError
from icada.geometry import basis as bs
from icada.geometry.curve import BSplineCurve
from icada.geometry.model import CadModel, Entity

__all__ = ["to_bsplines", "to_cad_model"]

FloatArray = NDArray[np.float64]
_MULT = {"c2": 1, "c1": 2, "g1": 3, "kink": 3}


def _check_invertible(conv) -> None:
    for j in conv.junctions:
        if j["kind"] == "T" and j["joint"] == "rigid":
            raise ConversionError(
                f"{conv.file}: structural T-junction {' / '.join(j['entities'])}: a gradient "
                "transformation across entities has no B-spline equivalent"
            )


def _chain(conv, k: int, nodes: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Breaks (curve parameter) ``(nseg+1,)`` and Bézier points ``(nseg, 4, d)`` of entity k."""
    m = conv.entities[k]
    off, el = conv.node_offset[k], conv.mesh.element
    ir, ix = el.node_kinds.index("r"), el.node_kinds.index("r_x")
    a, b = m.conn[:, 0] + off, m.conn[:, 1] + off
    l = m.sizes[:, None]
    ra, rb, xa, xb = nodes[a, ir], nodes[b, ir], nodes[a, ix], nodes[b, ix]
    bez = np.stack([ra, ra + l * xa / 3, rb - l * xb / 3, rb], axis=1)
    u0 = m.segments.breaks[0]
    breaks = u0 + np.concatenate([[0.0], np.cumsum(m.sizes)]) / m.scale
    return breaks, bez


def _knots(conv, k: int, breaks: FloatArray) -> FloatArray:
    m = conv.entities[k]
    kinds = [b.kind for b in m.breaks[: breaks.size - 2]]
    has_c2 = bool(m.c2_pairs)
    mult = [_MULT["c1"] if (kd == "c2" and not has_c2) else _MULT[kd] for kd in kinds]
    return np.concatenate([np.full(4, breaks[0]), np.repeat(breaks[1:-1], mult), np.full(4, breaks[-1])])


def _bezier_at(breaks: FloatArray, bez: FloatArray, u: FloatArray) -> FloatArray:
    s = np.clip(np.searchsorted(breaks, u, side="right") - 1, 0, bez.shape[0] - 1)
    t = (u - breaks[s]) / (breaks[s + 1] - breaks[s])
    basis = np.stack([(1 - t) ** 3, 3 * t * (1 - t) ** 2, 3 * t**2 * (1 - t), t**3], axis=1)
    return np.einsum("kj,kjd->kd", basis, bez[s])


def _fit(knots: FloatArray, breaks: FloatArray, bez: FloatArray, label: str) -> FloatArray:
    """Control points of the cubic spline on ``knots`` equal to the Bézier chain."""
    n1 = knots.size - 4
    grev = np.convolve(knots[1:-1], np.ones(3) / 3, mode="valid")
    spans = bs.find_spans(knots, 3, n1 - 1, grev)
    vals = bs.basis_functions(knots, 3, spans, grev)  # (p+1, k)
    cols = spans[None, :] + np.arange(-3, 1)[:, None]
    rows = np.broadcast_to(np.arange(n1)[None, :], cols.shape)
    mat = sp.csc_matrix((vals.ravel(), (rows.ravel(), cols.ravel())), shape=(n1, n1))
    cps = spla.splu(mat).solve(_bezier_at(breaks, bez, grev))
    # the chain must lie in the spline space: compare at points between the Greville abscissae
    mid = 0.5 * (breaks[:-1, None] + breaks[1:, None]) + np.diff(breaks)[:, None] * np.array([-0.3, 0.1, 0.35])
    got = BSplineCurve(3, knots, cps).evaluate(mid.ravel())
    want = _bezier_at(breaks, bez, mid.ravel())
    scale = max(float(np.abs(bez).max()), 1e-300)
    if np.abs(got - want).max() > 1e-9 * scale:
        raise ConversionError(f"{label}: the configuration is not continuous enough for the knot "
                              "multiplicities of its joints (does e satisfy the mesh constraints?)")
    return cps


def to_bsplines(conv, e: FloatArray | None = None) -> tuple[BSplineCurve, ...]:
    """Exact cubic B-spline of every entity of a converted mesh, in the model's length unit.

    Parameters
    ----------
    conv : Conversion
    e : (n_coordinates,) float, optional
        Nodal coordinates (metres); default the reference configuration.

    Returns
    -------
    tuple of BSplineCurve
        Clamped, knots in the original curve parameter (``u_a + x/c``); planar meshes of 3-D files
        get their plane's z back.

    Raises
    ------
    ConversionError
        Structural T-junctions across entities, or ``e`` of the wrong size / not satisfying the
        continuity of the joints.
    """
    _check_invertible(conv)
    mesh = conv.mesh
    e = mesh.e0 if e is None else np.asarray(e, dtype=float)
    if e.shape != (mesh.n_coordinates,):
        raise ConversionError(f"{conv.file}: configuration must have {mesh.n_coordinates} coordinates, got {e.shape}")
    nodes = e.reshape(mesh.nodes.shape)
    out = []
    for k, m in enumerate(conv.entities):
        breaks, bez = _chain(conv, k, nodes)
        knots = _knots(conv, k, breaks)
        cps = _fit(knots, breaks, bez, f"entity {m.id}") / conv.metres_per_unit
        dims = conv.info.get("dims", ())
        if conv.plane_z is not None and k < len(dims) and dims[k] == 3:
            cps = np.column_stack([cps, np.full(cps.shape[0], conv.plane_z)])
        out.append(BSplineCurve(3, knots, cps, name=m.id))
    return tuple(out)


def to_cad_model(conv, e: FloatArray | None = None) -> CadModel:
    """A :class:`CadModel` of :func:`to_bsplines` in the source model's length unit, ready for
    ``icada.io.write_json`` / ``write_step`` / ``write_3dm``."""
    curves = to_bsplines(conv, e)
    ents = tuple(Entity(c.name, c) for c in curves)
    unit = conv.info.get("length_unit", "m")
    return CadModel(conv.file, "json", unit, conv.metres_per_unit, ents)
