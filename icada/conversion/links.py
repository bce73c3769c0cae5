"""A closed curve -> a chain of N links of equal arc length, one element each, pins at the ends.

``convert(model, links=N, link_joint=..., tol=...)``: the curve is cut at the N parameters of equal
arc length ``s_k = k S / N`` (the pins). Each link is one cubic ANCF line element of size
``L = S / N``: end positions exactly on the curve, end gradients ``λ t`` along the unit tangents
``t`` with one scale λ per link chosen so that the element's own arc length is L (to 1e-12
relative; λ = 1 would leave the cubic shorter by ≈ θ²/48 for a link turning by θ). The element
follows the curve within ``tol`` (closest-point distance to the exact NURBS at 24 samples per link;
refused beyond it: a link is one element and cannot be refined). The two ends that meet at a pin
are separate node copies joined by the chosen joint, so the loop is closed by its N-th pin.

Joints (solver.constraints), the pin axis being the normal of the curve's plane:

==============  ==========================================================================
element         ``link_joint`` (default first)
==============  ==========================================================================
cable2d/beam2d  ``pin`` (Eq. 2.11, 2 equations)
cable3d         ``eb_pin`` (Eq. 4.2: r and the axis component of r_x, 4 equations; the axis
                must be a coordinate axis), ``pin`` (spherical, 3)
beam3d          ``spatial_pin`` (Eq. 3.10: r and r_α about the axis, 6), ``pin`` (spherical, 3)
==============  ==========================================================================

Planar 2-D elements use the solver's x–y plane: a curve in a plane z = const gives mesh (x, y)
= CAD (x, y); a curve in a plane y = const (the x–z drawing plane of a vehicle side view) gives
mesh (x, y) = CAD (x, z), flagged, so a scene of that mesh has its vertical along mesh y.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from icada.conversion.curves import Break, EntityMesh
from icada.conversion.frames import node_vectors, oriented_normal
from icada.conversion.segments import CubicSegments
from icada.errors import ConversionError
from icada.geometry.curve import BSplineCurve
from icada.tolerances import POINT_TOL

__all__ = ["LINK_JOINTS", "convert_links", "equal_arc_parameters"]

FloatArray = NDArray[np.float64]
#: ``link_joint`` choices; None picks the element's thesis pin.
LINK_JOINTS = ("pin", "eb_pin", "spatial_pin")
_DEFAULT_JOINT = {"cable2d": "pin", "beam2d": "pin", "cable3d": "eb_pin", "beam3d": "spatial_pin"}
_GAUSS = np.polynomial.legendre.leggauss(24)
#: Samples per link for the distance to the curve (a link is long: more than the 24 of segments).
N_ERROR_SAMPLES = 64


def _arc_from(curve: BSplineCurve, a: FloatArray, b: FloatArray) -> FloatArray:
    """Arc length from ``a`` to ``b`` (same knot span each, vectorised; 24-point Gauss)."""
    x, w = _GAUSS
    half = (b - a)[:, None] / 2
    u = (a[:, None] + half * (x[None, :] + 1.0)).ravel()
    speed = np.linalg.norm(curve.derivatives(u, 1)[1], axis=1).reshape(half.shape[0], -1)
    return np.sum(speed * w[None, :] * half, axis=1)


def equal_arc_parameters(curve: BSplineCurve, n: int) -> tuple[FloatArray, float]:
    """Parameters ``u (n+1,)`` at arc lengths ``k S / n`` and the total length ``S`` (metres).

    Newton on ``s(u) = s_k`` within the knot span holding the target (s(u) by Gauss per span).
    """
    spans, _ = curve.bezier_segments()
    lengths = _arc_from(curve, spans[:, 0], spans[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(lengths)])
    total = float(cum[-1])
    target = total * np.arange(n + 1) / n
    k = np.clip(np.searchsorted(cum, target, side="right") - 1, 0, spans.shape[0] - 1)
    lo, hi = spans[k, 0], spans[k, 1]
    u = lo + (hi - lo) * (target - cum[k]) / lengths[k]
    for _ in range(30):
        f = cum[k] + _arc_from(curve, lo, u) - target
        u = np.clip(u - f / np.linalg.norm(curve.derivatives(u, 1)[1], axis=1), lo, hi)
        if np.abs(f).max() <= 1e-14 * total:
            break
    u[0], u[-1] = curve.domain
    return u, total


def _bezier(p0, p3, t0, t3, lam, length) -> FloatArray:
    h = (lam * length / 3.0)[:, None]
    return np.stack([p0, p0 + h * t0, p3 - h * t3, p3], axis=1)


def _cubic_length(bez: FloatArray) -> FloatArray:
    x, w = _GAUSS
    t = (x + 1) / 2
    d = np.stack([3 * (1 - t) ** 2, 6 * t * (1 - t), 3 * t**2], axis=1)
    hod = np.einsum("mj,kjd->kmd", d, np.diff(bez, axis=1))
    return np.sum(np.linalg.norm(hod, axis=-1) * w, axis=1) / 2


def _link_cubics(
    curve: BSplineCurve, u: FloatArray, length: float
) -> tuple[FloatArray, FloatArray]:
    """Bézier points ``(n, 4, d)`` of the links and their tangent scales λ ``(n,)``.

    Newton from λ = 1 with a central-difference slope; a straight link (length independent of λ)
    keeps λ = 1.
    """
    d = curve.derivatives(u, 1)
    p, t = d[0], d[1] / np.linalg.norm(d[1], axis=1, keepdims=True)
    ell = np.full(u.size - 1, length)

    def arc(lam: FloatArray) -> FloatArray:
        return _cubic_length(_bezier(p[:-1], p[1:], t[:-1], t[1:], lam, ell))

    lam, h = np.ones(u.size - 1), 1e-5
    for _ in range(20):
        f = arc(lam) - length
        slope = (arc(lam + h) - arc(lam - h)) / (2 * h)
        move = (np.abs(f) > 1e-14 * length) & (np.abs(slope) > 1e-9 * length)
        if not move.any():
            break
        lam = np.where(move, lam - f / np.where(move, slope, 1.0), lam)
    return _bezier(p[:-1], p[1:], t[:-1], t[1:], lam, ell), lam


def _link_error(curve: BSplineCurve, u: FloatArray, bez: FloatArray) -> float:
    """Max closest-point distance from the link cubics to the exact curve (metres)."""
    t = (np.arange(N_ERROR_SAMPLES) + 0.5) / N_ERROR_SAMPLES
    basis = np.stack([(1 - t) ** 3, 3 * t * (1 - t) ** 2, 3 * t**2 * (1 - t), t**3], axis=1)
    x = np.einsum("mj,kjd->kmd", basis, bez).reshape(-1, bez.shape[2])
    lo, hi = np.repeat(u[:-1], t.size), np.repeat(u[1:], t.size)
    s = lo + (hi - lo) * np.tile(t, u.size - 1)
    for _ in range(12):  # Newton on C'(s)·(C(s) − x) = 0, kept inside the link's own range
        c = curve.derivatives(s, 2)
        r = c[0] - x
        f = np.einsum("kd,kd->k", c[1], r)
        df = np.einsum("kd,kd->k", c[2], r) + np.einsum("kd,kd->k", c[1], c[1])
        s = np.clip(s - f / np.where(df > 0, df, np.inf), lo, hi)
    return float(np.linalg.norm(curve.evaluate(s) - x, axis=1).max())


def _plane(label: str, cp: FloatArray, tol: float) -> tuple[FloatArray, int | None]:
    """Unit normal of the plane holding the control points and its coordinate axis (or None)."""
    centred = cp - cp.mean(axis=0)
    _, sv, vt = np.linalg.svd(centred, full_matrices=False)
    if sv.size < 3 or np.abs(centred @ vt[2]).max() > tol:
        raise ConversionError(f"{label}: --links needs a planar closed curve (the pins' axis is "
                              "the plane normal)")
    normal = oriented_normal(vt[2] / np.linalg.norm(vt[2]), centred)
    axis = int(np.argmax(np.abs(normal)))
    return normal, (axis if abs(abs(normal[axis]) - 1.0) <= 1e-12 else None)


def _joint_kind(label: str, element: str, joint: str | None, normal, axis) -> tuple[str, tuple]:
    """Solver joint kind and axis argument for the link pins."""
    joint = joint or _DEFAULT_JOINT[element]
    if joint not in LINK_JOINTS:
        raise ConversionError(f"{label}: link joint {joint!r} is unknown (expected one of "
                              f"{', '.join(LINK_JOINTS)})")
    dim = 2 if element in ("cable2d", "beam2d") else 3
    if joint == "pin":
        return ("pin" if dim == 2 else "spherical"), ()
    if dim == 2:
        raise ConversionError(f"{label}: link joint {joint} is spatial; {element} uses pin")
    if joint == "eb_pin":
        if axis is None:
            raise ConversionError(f"{label}: eb_pin (Eq. 4.2) needs the pin axis along a "
                                  "coordinate axis; the curve's plane normal is "
                                  f"{np.round(normal, 6).tolist()} (use beam3d with spatial_pin)")
        return "eb_pin", (axis,)
    if element != "beam3d":
        raise ConversionError(f"{label}: spatial_pin about the plane normal needs the fully "
                              f"parameterised beam3d, not {element} (cable3d: eb_pin)")
    return "spatial_pin", tuple(float(v) for v in normal)


def _checked_curve(model, n_links, tol) -> BSplineCurve:
    """The model's one closed curve in metres, 3-D (planar data padded with z = 0)."""
    label = model.file or "model"
    if isinstance(n_links, bool) or not isinstance(n_links, int | np.integer) or n_links < 2:
        raise ConversionError(f"{label}: --links must be an integer >= 2, got {n_links!r}")
    if len(model.entities) != 1 or model.entities[0].kind != "curve":
        raise ConversionError(f"{label}: --links converts one closed curve; the model has "
                              f"{len(model.entities)} entities")
    if tol is None:
        raise ConversionError(f"{label}: a link is one cubic element that follows the curve "
                              "only approximately; give a tolerance (--tol METRES)")
    ent = model.entities[0]
    c = ent.geometry
    cp = np.pad(c.control_points, ((0, 0), (0, 3 - c.dim))) * model.metres_per_unit
    curve = BSplineCurve(c.degree, c.knots, cp, c.weights, c.periodic, ent.id)
    if not curve.is_closed(POINT_TOL * max(model.diagonal_m, 1e-300)):
        raise ConversionError(f"{label}: entity {ent.id}: --links needs a closed curve (the chain "
                              "closes on itself)")
    return curve


def _mesh_columns(label: str, element: str, axis: int | None) -> list[int]:
    """CAD coordinates that become the mesh coordinates (2-D: the curve's coordinate plane)."""
    if element not in ("cable2d", "beam2d"):
        return [0, 1, 2]
    if axis not in (1, 2):
        raise ConversionError(f"{label}: {element} needs a curve in a plane z = const or "
                              "y = const; use cable3d or beam3d")
    return [0, 1] if axis == 2 else [0, 2]


def convert_links(model, n_links: int, element: str = "auto", link_joint: str | None = None,
                  tol: float | None = None, section=None):
    """Convert one closed planar curve into ``n_links`` links of equal arc length (module doc).

    Parameters
    ----------
    model : CadModel
        One closed planar curve entity.
    n_links : int
        Number of links (elements, and pins: the loop is closed).
    element : str
        ``auto`` (cable2d for a curve in z = const, else cable3d), ``cable2d``, ``beam2d``,
        ``cable3d``, ``beam3d``.
    link_joint : str, optional
        ``pin``, ``eb_pin`` or ``spatial_pin`` (None: the element's thesis pin, see module doc).
    tol : float
        Largest distance (m) between a link element and the curve.
    section : solver.elements.Section, optional

    Returns
    -------
    Conversion
        ``n_links`` elements of size ``S / n_links``, ``2 n_links`` nodes, ``n_links`` joints;
        ``geometry_error`` the largest link-to-curve distance; ``map_e`` None (not exact).

    Raises
    ------
    ConversionError
        Not one closed planar curve, no ``tol`` or the links deviate more, a joint the element
        cannot carry.
    """
    from icada.conversion.build import CURVE_ELEMENTS, Conversion
    from solver.constraints import Joint
    from solver.elements import ELEMENTS, Section
    from solver.mesh import Mesh

    label = model.file or "model"
    curve = _checked_curve(model, n_links, tol)
    normal, axis = _plane(label, curve.control_points, POINT_TOL * max(model.diagonal_m, 1e-300))
    name = element if element != "auto" else ("cable2d" if axis == 2 else "cable3d")
    if name not in CURVE_ELEMENTS:
        raise ConversionError(f"{label}: --links makes line elements, not {name}")
    kind, ax = _joint_kind(label, name, link_joint, normal, axis)
    cols = _mesh_columns(label, name, axis)
    u, total = equal_arc_parameters(curve, int(n_links))
    length = total / n_links
    bez3, lam = _link_cubics(curve, u, length)
    err = _link_error(curve, u, bez3)
    if not err <= tol:
        raise ConversionError(
            f"{label}: entity {curve.name}: {n_links} links of {length:.6g} m deviate up to "
            f"{err:.3g} m from the curve (tolerance {tol:g} m); a link is one element, so raise "
            "--tol or use more links")
    em = _entity_mesh(curve.name, bez3[..., cols], u, length, total, err)
    n = int(n_links)
    joints = tuple(Joint(kind, nodes=pair, axis=ax, name=f"{curve.name} pin {k + 1}")
                   for k, (pair, _) in enumerate((s[:2], s[2]) for s in em.split_pairs))
    el = ELEMENTS[name](section=section if section is not None else Section.rectangle(1.0, 1.0))
    mesh = Mesh(el, node_vectors(name, em), em.conn, em.sizes, joints)
    flags = [f"{curve.name}: {n} links of {length:.9g} m (loop {total:.9g} m), one element each, "
             f"{n} {kind} joints at the link ends close the loop "
             f"({mesh.n_coordinates - mesh.n_dof} equations eliminated)",
             f"{curve.name}: link end gradients r_x = λ t, λ in [{lam.min():.6f}, {lam.max():.6f}]"
             " (each element's arc length = the link length)"]
    if cols == [0, 2]:
        flags.append(f"{curve.name}: curve in the x-z plane mapped to the solver's x-y plane "
                     "(mesh y = CAD z)")
    return Conversion(
        model.file, name, mesh, (em,), (0,), (0,), None, err, err, False, float(tol),
        flags=tuple(flags), metres_per_unit=model.metres_per_unit,
        info={"dims": [curve.dim], "length_unit": model.length_unit, "links": n})


def _entity_mesh(eid: str, bez: FloatArray, u: FloatArray, length: float, total: float,
                 err: float) -> EntityMesh:
    """Node copies 2k (start of link k) and 2k+1 (its end); pins (2k+1, 2k+2 mod 2n)."""
    n = bez.shape[0]
    r = np.empty((2 * n, bez.shape[2]))
    rx = np.empty_like(r)
    r[0::2], r[1::2] = bez[:, 0], bez[:, 3]
    rx[0::2], rx[1::2] = 3 * (bez[:, 1] - bez[:, 0]) / length, 3 * (bez[:, 3] - bez[:, 2]) / length
    pins = [Break(float(v), "g1") for v in u[1:-1]] + [Break(float(u[0]), "g1")]
    split = tuple((2 * k + 1, (2 * k + 2) % (2 * n), pins[k]) for k in range(n))
    seg = CubicSegments(u, bez, np.full(n - 1, 3), None, False, err, err)
    conn = np.arange(2 * n).reshape(n, 2)
    return EntityMesh(eid, total / (u[-1] - u[0]), r, rx, conn, np.full(n, length), tuple(pins),
                      split, (), None, seg)
