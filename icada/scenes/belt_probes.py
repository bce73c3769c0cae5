"""Probes of belts and chains (docs/scenes.md ``[probes.*]``): the axial force near a spatial
point (``tension`` at the nearest element-end node, ``tension_field`` a recovered field at the
nearest material point), the strains along the belt (``strain_profile``) and a belt contact's
largest slip (``slip``).

A probed point is fixed (``point``) or the midpoint of two bodies' current centres plus an
offset (``between``, ``offset``: the middle of a span between two pulleys, which moves with a
driven axis). The functions take the mesh part of the coordinates.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["slip_probe", "strain_profile", "tension", "tension_field", "tension_probe"]


def tension(model, t: float, e_q: np.ndarray, target: np.ndarray,
            v: np.ndarray | None = None) -> float:
    """Axial force [N] at the element end node nearest ``target`` (2,) [m].

    ``N = −Q_B·t_B``: the element's elastic (+ viscous, when ``v`` is given and the model is
    damped) generalized force on its end position, projected on the unit tangent there. Nodal
    forces are the consistent section forces of the discretisation; point values of the stress
    of fully parameterised elements oscillate within an element.

    Parameters
    ----------
    model : solver.model.AncfModel
    t : float
        [s].
    e_q, v : ndarray (n,)
        The mesh's reduced coordinates and velocities (``v`` optional).
    target : ndarray (2,)
        Spatial point [m] in the x–y plane.
    """
    mesh = model.mesh
    e, ed = model.coordinates(t, e_q, v)
    ee, el = mesh.element_coordinates(e), mesh.element
    nk, d = len(el.node_kinds), el.dim
    rB = ee[:, nk * d : nk * d + 2]
    k = int(np.argmin(np.linalg.norm(rB - target, axis=-1)))
    Q = model.element_forces(ee, None if ed is None else mesh.element_coordinates(ed))[k]
    tB = ee[k, (nk + 1) * d : (nk + 2) * d]
    return float(-Q[nk * d : (nk + 1) * d] @ tB / np.linalg.norm(tB))


def _nearest_point(el, ee, sizes, target) -> tuple[int, float, float]:
    """``(k, x, l_k)``: the element and local coordinate [m] of the centre line's point nearest
    ``target`` (nearest of 9 samples per element, then Newton on ``(r − p)·r_x = 0`` in that
    element and both neighbours, each clipped to its element, the closest of the three)."""
    from solver import kinematics as kin

    n_el = ee.shape[0]
    x = np.zeros((n_el, 9, 3))
    x[..., 0] = sizes[:, None] * np.linspace(0.0, 1.0, 9)
    dist = np.linalg.norm(kin.position(el, ee, sizes, x)[..., :2] - target, axis=-1)
    k0, j = np.unravel_index(np.argmin(dist), dist.shape)
    # the neighbours too (elements are numbered along the loop): a projection stuck at a
    # clipped element end would freeze the point near element joints
    cand = (k0 + np.array([-1, 0, 1])) % n_el
    ek, lk = ee[cand], sizes[cand]
    xk = np.zeros((3, 1, 3))
    xk[:, 0, 0] = [lk[0], x[k0, j, 0], 0.0]
    for _ in range(8):  # quadratic convergence: 2-3 iterations from a sample 1/8 element away
        d = kin.position(el, ek, lk, xk)[:, 0, :2] - target
        rx = kin.gradient(el, ek, lk, xk)[:, 0, :2, 0]
        rxx = kin.second_gradient(el, ek, lk, xk)[:, 0, :2, 0, 0]
        step = np.einsum("ci,ci->c", d, rx) / (
            np.einsum("ci,ci->c", rx, rx) + np.einsum("ci,ci->c", d, rxx)
        )
        xk[:, 0, 0] = np.clip(xk[:, 0, 0] - step, 0.0, lk)
    d = np.linalg.norm(kin.position(el, ek, lk, xk)[:, 0, :2] - target, axis=-1)
    c = int(np.argmin(d))
    return int(cand[c]), float(xk[c, 0, 0]), float(lk[c])


def _axial_force_means(model, ee, ed) -> np.ndarray:
    """Element means ``(n_el,)`` [N] of the axial force (5-point Gauss, per reference length).

    Cables: ``EA ε`` of the axial Green strain ``ε = ½(|r_x|²/|X_x|² − 1)`` plus ``η ε̇`` of a
    damped cable-eb law; fully parameterised beams: ``EA ε`` with the material's small-strain
    modulus E (for a Neo-Hookean belt, E = 3μ), elastic only.
    """
    from solver import kinematics as kin

    mesh = model.mesh
    el, e0, sizes = mesh.element, mesh.element_coordinates(), mesh.sizes
    xq, wq = np.polynomial.legendre.leggauss(5)
    xg = np.zeros((mesh.n_elements, 5, 3))
    xg[..., 0] = sizes[:, None] * 0.5 * (xq + 1.0)
    rx0 = kin.gradient(el, e0, sizes, xg)[..., :, 0]
    c2 = np.einsum("eqi,eqi->eq", rx0, rx0)
    area = el.section.area
    if not el.fully_parameterised:
        rx = kin.gradient(el, ee, sizes, xg)[..., :, 0]
        eps = 0.5 * (np.einsum("eqi,eqi->eq", rx, rx) / c2 - 1.0)
        N = model.material.E * area * eps
        eta = getattr(model.elastic, "eta", (0.0, 0.0))[0]
        if ed is not None and model.damped and eta:
            rxd = kin.gradient(el, mesh.element_coordinates(ed), sizes, xg)[..., :, 0]
            rate = np.einsum("eqi,eqi->eq", rx, rxd) / c2
            if getattr(model.elastic, "viscoelastic", False):
                rate = rate / (1.0 + 2.0 * eps)  # the law's rate (cable_eb viscoelastic option)
            N = N + eta * rate
    else:
        N = model.material.E * area * kin.axial_strain(el, ee, e0, sizes, xg)
    w = wq * np.sqrt(c2)  # per reference length
    return (w * N).sum(-1) / w.sum(-1)


def tension_field(model, t: float, e_q: np.ndarray, target: np.ndarray,
                  v: np.ndarray | None = None) -> float:
    """Axial force [N] at the material point of the centre line nearest ``target`` (2,) [m].

    The pointwise strain of a cubic cable oscillates inside each element (measured on the peer
    belt at 16 elements: EA·ε from 14 to 58 N along one span element at t = 0.17 s), so a point
    value would follow that wiggle as the belt moves. This is a recovered field instead: the
    element means of the axial force (:func:`_axial_force_means`) placed at element midpoints
    and joined linearly across elements (numbered along the loop), continuous along the belt
    and equal to EA ε wherever the strain is uniform. Arguments as :func:`tension`.
    """
    mesh = model.mesh
    e, ed = model.coordinates(t, e_q, v)
    ee = mesh.element_coordinates(e)
    k, x, lk = _nearest_point(mesh.element, ee, mesh.sizes, target)
    mean = _axial_force_means(model, ee, ed)
    u = x / lk - 0.5  # position from the element midpoint, in elements
    nb = (k + (1 if u > 0 else -1)) % mesh.n_elements
    return float((1.0 - abs(u)) * mean[k] + abs(u) * mean[nb])


def strain_profile(model, t: float, e_q: np.ndarray, n_samples: int = 5) -> np.ndarray:
    """Centre-line strains ``(n_el, n_samples, 5)``: ε_xx, ε_yy, ε_zz, ε_xz and the area ratio.

    Samples at ``x = l·linspace(0, 1, n_samples)`` of each element, so the first and last samples
    of neighbouring elements are the two one-sided values at a node (their difference is the jump).
    Green–Lagrange ``E = ½(FᵀF − I)`` with ``F = J J0⁻¹`` in the element's reference frame
    ``(t, n, b)`` at the node; area ratio (Nanson) ``da/dA = det F |F⁻ᵀ N|`` for the cross section
    with reference normal ``N`` (the reference tangent). Planar elements report ε_zz = ε_xz = 0;
    cables their axial strain ε_xx only (area ratio 1).
    """
    from solver import kinematics as kin

    mesh = model.mesh
    d = mesh.element.dim
    e = model.coordinates(t, e_q)[0]
    ee, e0, el = mesh.element_coordinates(e), mesh.element_coordinates(), mesh.element
    x = np.zeros((mesh.n_elements, n_samples, 3))
    x[..., 0] = mesh.sizes[:, None] * np.linspace(0.0, 1.0, n_samples)
    if not el.fully_parameterised:
        out = np.zeros(x.shape[:2] + (5,))
        out[..., 0] = kin.axial_strain(el, ee, e0, mesh.sizes, x)
        out[..., 4] = 1.0
        return out
    F = kin.deformation_gradient(el, ee, e0, mesh.sizes, x)
    J0 = kin.jacobian(el, e0, mesh.sizes, x)
    Q, _ = np.linalg.qr(J0)  # orthonormal reference frame (tangent first)
    Q = Q * np.sign(np.einsum("epii->epi", np.swapaxes(Q, -1, -2) @ J0))[..., None, :]
    E = 0.5 * (np.swapaxes(F, -1, -2) @ F - np.eye(d))
    El = np.swapaxes(Q, -1, -2) @ E @ Q  # strain in the local reference frame
    N = Q[..., :, 0]
    Finv_T_N = np.linalg.solve(np.swapaxes(F, -1, -2), N[..., None])[..., 0]
    area = np.linalg.det(F) * np.linalg.norm(Finv_T_N, axis=-1)
    out = np.zeros(F.shape[:2] + (5,))
    out[..., 0], out[..., 1] = El[..., 0, 0], El[..., 1, 1]
    if d == 3:
        out[..., 2], out[..., 3] = El[..., 2, 2], El[..., 0, 2]
    out[..., 4] = area
    return out


def tension_probe(spec, model, system=None) -> Callable:
    """The ``tension`` / ``tension_field`` probe ``(t, q, v) -> (1,)`` of ``spec``: with
    ``between`` on the system's coordinates, else on the mesh's."""
    fn = tension if spec.quantity == "tension" else tension_field
    offset = np.asarray(spec.offset, dtype=float)
    if not spec.between:
        return lambda t, q, v: np.array([fn(model, t, q, offset, v)])
    sl, (a, b) = system.mesh_slice, spec.between

    def probe(t, q, v):
        z = np.zeros_like(q)
        ca = system.body_coordinates(a, t, q, z)[0][:2]
        cb = system.body_coordinates(b, t, q, z)[0][:2]
        target = 0.5 * (ca + cb) + offset
        return np.array([fn(model, t, q[sl], target, None if v is None else v[sl])])

    return probe


def slip_probe(system, name: str) -> Callable:
    """Largest slip speed [m/s] over the pressed points of belt contact ``name``."""

    def probe(t, q, v):
        r = system.contact_state(t, q, v, name=name)
        return np.array([float(np.max(np.where(r.pressure > 0, r.slip, 0.0)))])

    return probe
