"""Models with several surfaces, or surfaces and curves: one mesh when the element types agree.

Each surface converts on its own (:func:`icada.conversion.surface_mesh.convert_surface`), the curves
together (:func:`icada.conversion.build.convert`); the pieces are stacked into one mesh (nodes,
elements and joints renumbered, ``map_e`` block diagonal in model order when every piece has one).
A solver mesh has a single element (one type, one section), so the pieces must agree: several
plates (one thickness), strips of one width, or reduced beam3d strips with beam3d curves. Pieces
are not joined to each other (no surface–surface or surface–curve junction model); pieces that
touch are flagged.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.sparse as sp

from icada.errors import ConversionError
from icada.geometry.model import CadModel
from icada.tolerances import EXACT_TOL, JUNCTION_TOL

if TYPE_CHECKING:
    from icada.conversion.build import Conversion

__all__ = ["convert_mixed"]

#: Elements a surface can become (icada.conversion.surface_mesh).
SURFACE_ELEMENTS = ("plate", "fullplate", "cubiclinear", "beam3d")


def _sub(model: CadModel, entities) -> CadModel:
    return CadModel(
        model.file, model.format, model.length_unit, model.metres_per_unit, tuple(entities)
    )


def _separately(curves, surfaces, why: str, label: str) -> ConversionError:
    parts = [f"curves ({', '.join(e.id for e in curves)})"] if curves else []
    parts += [f"surface {e.id}" for e in surfaces]
    return ConversionError(f"{label}: {why}; convert {' and '.join(parts)} separately")


def convert_mixed(
    model: CadModel, element: str, kinks: str, thickness: float, options: dict[str, Any]
) -> Conversion:
    """Convert a model with surfaces (several, or with curves) into one mesh.

    Parameters
    ----------
    model : CadModel
    element, kinks, thickness
        As for :func:`icada.conversion.convert`.
    options : dict
        The remaining keyword arguments of ``convert`` (``tol``, ``junctions``, ``relax_c2``,
        ``section``, ``axis``), used for the curves.

    Raises
    ------
    ConversionError
        The pieces need different elements or sections: names the entities to convert separately.
    """
    from icada.conversion.build import convert
    from icada.conversion.surface_mesh import convert_surface

    label = model.file or "model"
    curves = [e for e in model.entities if e.kind == "curve"]
    surfaces = [e for e in model.entities if e.kind != "curve"]
    if element not in ("auto",) + SURFACE_ELEMENTS:
        raise _separately(curves, surfaces, f"element {element} cannot represent a surface", label)
    if curves and element in ("plate", "fullplate", "cubiclinear"):
        raise _separately(curves, surfaces, f"curves cannot be {element} elements", label)
    tol = options.get("tol")
    pieces = [convert_surface(_sub(model, [e]), element, kinks, thickness, tol) for e in surfaces]
    kinds = {p.element for p in pieces}
    if len(kinds) > 1:
        got = ", ".join(f"{e.id} -> {p.element}" for e, p in zip(surfaces, pieces, strict=True))
        raise _separately([], surfaces, f"the surfaces need different elements ({got})", label)
    if curves:
        if pieces[0].element != "beam3d":
            why = (
                f"surfaces become {pieces[0].element} elements and curves cannot (only reduced "
                "beam3d strips and beam3d curves share an element)"
            )
            raise _separately(curves, surfaces, why, label)
        section = options.get("section")
        strip_section = pieces[0].mesh.element.section
        if section is not None and section != strip_section:
            why = f"the curves' section differs from the strips' ({strip_section})"
            raise _separately(curves, surfaces, why, label)
        opts = dict(options, section=strip_section)
        pieces.insert(0, convert(_sub(model, curves), "beam3d", kinks=kinks, **opts))
    first = pieces[0].mesh.element
    for ent, p in zip(surfaces, pieces[-len(surfaces) :], strict=True):
        if p.mesh.element != first:
            why = f"one mesh has one element section; {ent.id} needs {p.mesh.element}"
            raise _separately(curves, surfaces, why, label)
    return _stacked(model, pieces, curves, surfaces)


def _renumbered(joint, node_off: int, el_off: int):
    from solver.constraints import Joint

    return Joint(
        joint.kind,
        tuple(n + node_off for n in joint.nodes),
        tuple(e + el_off for e in joint.elements),
        joint.axis,
        joint.kinds,
        joint.components,
        joint.values,
        joint.name,
    )


def _stacked(model: CadModel, pieces, curves, surfaces) -> Conversion:
    """One Conversion from pieces (curves first, then the surfaces in model order)."""
    from icada.conversion.build import Conversion
    from solver.errors import SolverError
    from solver.mesh import Mesh

    meshes = [p.mesh for p in pieces]
    n_off = np.concatenate([[0], np.cumsum([m.n_nodes for m in meshes])]).astype(int)
    e_off = np.concatenate([[0], np.cumsum([m.n_elements for m in meshes])]).astype(int)
    joints = [
        _renumbered(j, int(n_off[k]), int(e_off[k])) for k, m in enumerate(meshes) for j in m.joints
    ]
    try:
        mesh = Mesh(
            meshes[0].element,
            np.concatenate([m.nodes for m in meshes]),
            np.concatenate([m.connectivity + n_off[k] for k, m in enumerate(meshes)]),
            np.concatenate([m.sizes for m in meshes]),
            tuple(joints),
        )
    except SolverError as exc:
        raise ConversionError(f"{model.file or 'model'}: {exc}") from None
    map_e = None
    if all(p.map_e is not None for p in pieces):  # pieces follow the model order (no curves)
        map_e = sp.block_diag([p.map_e for p in pieces], format="csr")
    err = max(p.geometry_error for p in pieces)
    lead = pieces[0] if curves else None
    flags = [f for p in pieces for f in p.flags] + _touching(model)
    info = dict(lead.info) if lead is not None else {"dims": [], "length_unit": model.length_unit}
    info["surfaces"] = [p.info["surface"] for p in (pieces[1:] if curves else pieces)]
    return Conversion(
        model.file,
        pieces[0].element,
        mesh,
        lead.entities if lead is not None else (),
        lead.node_offset if lead is not None else (0,),
        lead.element_offset if lead is not None else (0,),
        map_e,
        err,
        max(p.error_bound for p in pieces),
        all(p.exact for p in pieces) and err <= EXACT_TOL * max(model.diagonal_m, 1e-300),
        lead.tolerance if lead is not None else None,
        lead.junctions if lead is not None else (),
        tuple(flags),
        None,
        model.metres_per_unit,
        reduced=any(p.reduced for p in pieces),
        info=info,
    )


def _samples(ent) -> np.ndarray:
    """Boundary points of an entity (surfaces: 4 edges × 33; curves: 65 points), 3-D."""
    g = ent.geometry
    if ent.kind == "curve":
        a, b = g.domain
        pts = g.evaluate(np.linspace(a, b, 65))
    else:
        (u0, u1), (v0, v1) = g.domain
        tu, tv = np.linspace(u0, u1, 33), np.linspace(v0, v1, 33)
        side = np.ones(33)
        u = np.concatenate([tu, tu, u0 * side, u1 * side])
        v = np.concatenate([v0 * side, v1 * side, tv, tv])
        pts = g.evaluate(u, v)
    return np.pad(pts, ((0, 0), (0, 3 - pts.shape[1])))


def _touching(model: CadModel) -> list[str]:
    """Flags for entity pairs whose boundaries come within JUNCTION_TOL of each other."""
    tol = JUNCTION_TOL * max(model.diagonal, 1e-300)
    pts = [_samples(e) for e in model.entities]
    out = []
    for i in range(len(pts)):
        for j in range(i + 1, len(pts)):
            gap = np.linalg.norm(pts[i][:, None] - pts[j][None], axis=-1).min()
            if gap <= tol:
                a, b = model.entities[i].id, model.entities[j].id
                out.append(f"{a} and {b} touch but are not joined (no surface junction model)")
    return out
