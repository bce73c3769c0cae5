"""What a drive scene's probes measure: pulley speeds and torques, span tensions, slip, strains.

:func:`drive_probes` gives the probe callables of a built drive (:class:`~icada.scenes.drives.
DriveBuild`); :func:`span_tension` (at a node) and :func:`span_tension_point` (at a material point,
a recovered field) the axial force at the middle of a span, :func:`strain_profile` the strains
along the belt.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # the build module imports this one
    from icada.scenes.drives import DriveBuild

__all__ = ["drive_probes", "span_tension", "span_tension_point", "strain_profile"]


def drive_probes(b: DriveBuild) -> dict:
    """Probes: ``driving_omega``, ``driven_omega`` [rad/s], ``tight_tension``,
    ``slack_tension`` [N] (:func:`span_tension`, at a node), ``tight_tension_point``,
    ``slack_tension_point`` [N] (:func:`span_tension_point`, at a material point),
    ``driven_torque`` (contact torque on the driven pulley) and ``driving_torque`` (torque the
    drive applies) [N·m], ``max_slip`` [m/s] and ``strains`` (:func:`strain_profile`)."""
    sys_ = b.system

    def omega(name):
        return lambda t, q, v: np.array([sys_.rotor_state(name, t, q, v)[1]])

    def tension(side):
        return lambda t, q, v: np.array([span_tension(b, t, q, side, v)])

    def point_tension(side):
        return lambda t, q, v: np.array([span_tension_point(b, t, q, side, v)])

    def torque(t, q, v):
        return np.array([sys_.contact_state(t, q, v).torque[1]])

    def driving_torque(t, q, v):
        return np.array([sys_.driver_torque("driving", t, q, v)])

    def slip(t, q, v):
        r = sys_.contact_state(t, q, v)
        return np.array([float(np.max(np.where(r.pressure > 0, r.slip, 0.0)))])

    return {
        "driving_omega": omega("driving"),
        "driven_omega": omega("driven"),
        "tight_tension": tension(+1),
        "slack_tension": tension(-1),
        "tight_tension_point": point_tension(+1),
        "slack_tension_point": point_tension(-1),
        "driven_torque": torque,
        "driving_torque": driving_torque,
        "max_slip": slip,
        "strains": lambda t, q, v: strain_profile(b, t, q),
    }


def span_tension(
    b: DriveBuild, t: float, q: np.ndarray, side: int, v: np.ndarray | None = None
) -> float:
    """Axial force [N] in the belt at the middle of the upper (``side=+1``) or lower span.

    Taken at the element end node nearest the spatial mid-span point (between the current pulley
    centres, at ``y = ±r_c``) as ``N = −Q_B·t_B``: the element's elastic (+ viscous, when ``v``
    is given) generalized force on its end position, projected on the unit tangent there. Nodal
    forces are the consistent section forces of the discretisation; point values of the stress
    of fully parameterised elements oscillate within an element.
    """
    spec, mesh, model, sl = b.spec, b.mesh, b.model, b.system.mesh_slice
    e, ed = model.coordinates(t, q[sl], None if v is None else v[sl])
    ee, el, d = mesh.element_coordinates(e), mesh.element, spec.dim
    nk = len(el.node_kinds)
    rB = ee[:, nk * d : nk * d + 2]
    c1, c2 = b.centre(b.driving, t, q), b.centre(b.driven, t, q)
    target = 0.5 * (c1 + c2) + np.array([0.0, side * spec.centre_radius])
    k = int(np.argmin(np.linalg.norm(rB - target, axis=-1)))
    Q = model.elastic.forces(ee)[k]
    if ed is not None and model.damped:
        Q = Q + model.elastic.damping_forces(ee, mesh.element_coordinates(ed))[k]
    tB = ee[k, (nk + 1) * d : (nk + 2) * d]
    return float(-Q[nk * d : (nk + 1) * d] @ tB / np.linalg.norm(tB))


def span_tension_point(
    b: DriveBuild,
    t: float,
    q: np.ndarray,
    side: int,
    v: np.ndarray | None = None,
    at: np.ndarray | None = None,
) -> float:
    """Axial force [N] at the material point of the belt nearest the middle of a span.

    The target is the spatial mid-span point (between the current pulley centres, at
    ``y = ±r_c``) as in :func:`span_tension`, but the force is evaluated at the material point
    ``x*`` of the centre line closest to it, found inside its element (nearest of 9 samples per
    element, then Newton on ``(r(x) − p)·r_x(x) = 0``), so the value moves smoothly with the belt
    instead of jumping from node to node. The force field is the cable-eb axial force
    ``N = EA ε`` of the axial Green strain ``ε = ½(|r_x|²/|X_x|² − 1)`` from the element's shape
    functions (plus its viscous part ``η ε̇`` when ``v`` is given and the model is damped; for
    Neo-Hookean beam belts ``E = 3μ``, the small-strain modulus, and no viscous part), recovered
    as element means at element midpoints joined linearly along the loop (point values of a
    cubic cable's strain oscillate inside the element; see the comment in the code).

    Parameters
    ----------
    b : DriveBuild
    t : float
        Time [s] (pulley centres move with the driving pulley's motion).
    q, v : ndarray (n,)
        System coordinates and velocities (``v`` optional).
    side : {+1, −1}
        Upper or lower span.
    at : ndarray (2,), optional
        Spatial point [m] to probe instead of the mid-span point (``side`` is then unused).
    """
    from solver import kinematics as kin

    spec, mesh, model, sl = b.spec, b.mesh, b.model, b.system.mesh_slice
    e, ed = model.coordinates(t, q[sl], None if v is None else v[sl])
    ee, e0, el = mesh.element_coordinates(e), mesh.element_coordinates(), mesh.element
    sizes = mesh.sizes
    c1, c2 = b.centre(b.driving, t, q), b.centre(b.driven, t, q)
    target = 0.5 * (c1 + c2) + np.array([0.0, side * spec.centre_radius])
    if at is not None:
        target = np.asarray(at, dtype=float)[:2]
    x = np.zeros((mesh.n_elements, 9, 3))
    x[..., 0] = sizes[:, None] * np.linspace(0.0, 1.0, 9)
    dist = np.linalg.norm(kin.position(el, ee, sizes, x)[..., :2] - target, axis=-1)
    k0, j = np.unravel_index(np.argmin(dist), dist.shape)
    # Newton on the distance's stationarity in the nearest sample's element and both neighbours
    # (elements are numbered along the loop), each clipped to its element, then the closest:
    # a projection stuck at a clipped element end would freeze the point near element joints
    cand = (k0 + np.array([-1, 0, 1])) % mesh.n_elements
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
    k, xk, lk = int(cand[c]), xk[c : c + 1], lk[c : c + 1]
    # The pointwise strain of a cubic cable oscillates inside each element (measured on the
    # peer belt at 16 elements: EA·ε from 14 to 58 N along one span element at t = 0.17 s), so
    # a point value would follow that wiggle as the belt moves. Recovered field instead: the
    # element means of the axial force (5-point Gauss, per reference length) placed at element
    # midpoints and joined linearly across elements (elements are numbered along the loop), a
    # continuous field along the belt that equals EA ε wherever the strain is uniform.
    xq, wq = np.polynomial.legendre.leggauss(5)
    xg = np.zeros((mesh.n_elements, 5, 3))
    xg[..., 0] = sizes[:, None] * 0.5 * (xq + 1.0)
    rx0 = kin.gradient(el, e0, sizes, xg)[..., :, 0]
    c2 = np.einsum("eqi,eqi->eq", rx0, rx0)
    area = el.section.area
    if spec.cable:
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
        N = 3.0 * spec.mu * area * kin.axial_strain(el, ee, e0, sizes, xg)
    w = wq * np.sqrt(c2)  # per reference length
    mean = (w * N).sum(-1) / w.sum(-1)
    u = float(xk[0, 0, 0] / lk[0]) - 0.5  # position from the element midpoint, in elements
    nb = (k + (1 if u > 0 else -1)) % mesh.n_elements
    return float((1.0 - abs(u)) * mean[k] + abs(u) * mean[nb])


def strain_profile(b: DriveBuild, t: float, q: np.ndarray, n_samples: int = 5) -> np.ndarray:
    """Centre-line strains ``(n_el, n_samples, 5)``: ε_xx, ε_yy, ε_zz, ε_xz and the area ratio.

    Samples at ``x = l·linspace(0, 1, n_samples)`` of each element, so the first and last samples
    of neighbouring elements are the two one-sided values at a node (their difference is the jump).
    Green–Lagrange ``E = ½(FᵀF − I)`` with ``F = J J0⁻¹`` in the element's reference frame
    ``(t, n, b)`` at the node; area ratio (Nanson) ``da/dA = det F |F⁻ᵀ N|`` for the cross section
    with reference normal ``N`` (the reference tangent). Planar elements report ε_zz = ε_xz = 0.
    """
    from solver import kinematics as kin

    mesh, model, d = b.mesh, b.model, b.spec.dim
    e = model.coordinates(t, q[b.system.mesh_slice])[0]
    ee, e0, el = mesh.element_coordinates(e), mesh.element_coordinates(), mesh.element
    x = np.zeros((mesh.n_elements, n_samples, 3))
    x[..., 0] = mesh.sizes[:, None] * np.linspace(0.0, 1.0, n_samples)
    if b.spec.cable:
        # a cable has only its axial strain (no cross section): ε_xx, zeros, area ratio 1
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
