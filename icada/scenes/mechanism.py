"""The T mechanism of thesis §2.6.2 as one ANCF mesh from its CAD file (a ``[mechanism]`` scene)."""

from __future__ import annotations

import numpy as np

from icada.errors import SceneError

__all__ = ["T_CENTROID", "T_POINT_B", "t_mechanism_model"]

#: Reference centroid of the T (point C) and the free end of link L4 (point B) [m]; the CAD file
#: samples/drives/t_mechanism.* and tests/references/t_mechanism.py use the same layout.
T_CENTROID = (0.55 * 5 / 6, -0.55)
T_POINT_B = (1.1, -1.65)


def t_mechanism_model(
    path,
    E: float = 2.0e8,
    rho: float = 7200.0,
    side: float = 0.1,
    force_model: str = "elastic-line",
    gravity=(0.0, -9.81),
):
    """The §2.6.2 mechanism as one ANCF mesh from its CAD file.

    The converter joins every meeting point with a planar pin (``junctions="pin"``); the pin where
    the stem meets the middle of the crossbar is replaced by a rigid joint (the structural T
    junction, thesis Eq. 3.7), and the end of L1 at the origin is pinned to the ground.

    Returns
    -------
    model : solver.model.AncfModel
    probes : dict ``point_c``, ``point_b`` → callable ``(t, q, v) -> (2,)``
        Material points at the T's reference centroid (on the stem) and at L4's free end.
    """
    from dataclasses import replace

    from icada.conversion import convert
    from icada.io import read
    from solver.constraints import Joint
    from solver.elements import Section
    from solver.forces import Material
    from solver.mesh import Mesh
    from solver.model import AncfModel

    conv = convert(
        read(path), element="beam2d", junctions="pin", section=Section.rectangle(side, side)
    )
    mesh = conv.mesh
    r = mesh.nodes[:, 0]
    tj = np.array([0.55, -0.55])
    joints = [
        replace(j, kind="rigid", name="T junction")
        if j.kind == "pin" and np.allclose(r[list(j.nodes)], tj, atol=1e-9)
        else j
        for j in mesh.joints
    ]
    ground = np.flatnonzero(np.linalg.norm(r, axis=1) < 1e-9)
    if ground.size != 1 or not any(j.name == "T junction" for j in joints):
        raise SceneError(f"{path}: not the §2.6.2 T mechanism layout")
    joints.append(Joint("prescribed", (int(ground[0]),), kinds=("r",), name="ground pin"))
    mesh = Mesh(mesh.element, mesh.nodes, mesh.connectivity, mesh.sizes, tuple(joints))
    model = AncfModel(mesh, force_model, Material(E=E, rho=rho), gravity=gravity)
    probes = {
        "point_c": _material_point(model, T_CENTROID),
        "point_b": _material_point(model, T_POINT_B),
    }
    return model, probes


def _material_point(model, point) -> callable:
    """Probe of the material point of the mesh centre line at reference position ``point``."""
    from solver import kinematics as kin

    mesh = model.mesh
    el = mesh.element
    xi = np.linspace(0.0, 1.0, 1001)
    pts = np.zeros((mesh.n_elements, xi.size, 3))
    pts[..., 0] = mesh.sizes[:, None] * xi
    r0 = kin.position(el, mesh.element_coordinates(), mesh.sizes, pts)
    k, j = np.unravel_index(
        np.argmin(np.linalg.norm(r0 - np.asarray(point), axis=-1)), r0.shape[:2]
    )
    S = el.shape(pts[k : k + 1, j : j + 1], mesh.sizes[k : k + 1])[0, 0]
    rows = mesh.dof_map[k]

    def probe(t, q, v):
        e = model.coordinates(t, q)[0][rows].reshape(-1, el.dim)
        return S @ e

    return probe
