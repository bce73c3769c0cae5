"""Closed-loop ANCF chain through the configuration where minimal coordinates are singular
(issue 7, thesis §4.7).

A parallelogram four-bar (crank = rocker = ``a``, coupler = ground = ``d``) is meshed as one
closed ring of cable elements: four links of ``n_per_link`` elements, joined at the corners by
pins, and the last node pinned back to the first. The ground corners ``A = (0, 0)``,
``D = (d, 0)`` and the crank pin ``B(t) = a (cos θ, sin θ)`` are prescribed (linear joints,
eliminated with the pins: ``e = B q + b(t)``). The crank turns from θ = π/2 to 3π/2 with zero
velocity at both ends; at θ = π every link lies on the x axis. There the loop-closure Jacobian of
the rigid four-bar in minimal coordinates (θ₃, θ₄) has determinant ``b c sin(θ₃ − θ₄)`` = 0 and
the parallelogram and anti-parallelogram branches cross; the ANCF model has no such Jacobian.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class FourBar:
    """Parallelogram four-bar (SI units)."""

    a: float = 0.5  # crank = rocker [m]
    d: float = 1.0  # coupler = ground [m]
    n_per_link: int = 2
    duration: float = 0.5  # θ: π/2 → π/2 + sweep [s]
    sweep: float = np.pi  # crank rotation [rad]
    side: float = 0.02  # square section [m]
    E: float = 2.07e11
    rho: float = 7800.0

    def theta(self, t):
        """Crank angle θ(t) = π/2 + sweep (τ − sin(2πτ)/(2π)), τ = t/T [rad]: zero angular
        velocity at both ends."""
        tau = np.asarray(t, dtype=float) / self.duration
        return 0.5 * np.pi + self.sweep * (tau - np.sin(2 * np.pi * tau) / (2 * np.pi))

    def crank_pin(self, t) -> np.ndarray:
        th = self.theta(t)
        return self.a * np.stack([np.cos(th), np.sin(th)], -1)


def build(fb: FourBar):
    """``(model, probes)``: the ring's :class:`~solver.model.AncfModel` and probes ``C``
    (rocker pin position, m) and ``pin_gap`` (largest distance between joined node copies, m)."""
    from solver.constraints import Joint
    from solver.elements import Cable2D, Section
    from solver.forces import Material
    from solver.mesh import Mesh
    from solver.model import AncfModel, PrescribedMotion

    A, B, C, D = (0.0, 0.0), (0.0, fb.a), (fb.d, fb.a), (fb.d, 0.0)
    el = Cable2D(Section.rectangle(fb.side, fb.side))
    ring = Mesh.polyline(el, np.array([A, B, C, D, A]), fb.n_per_link, corner="pin")
    # close the ring on itself: the last node (back at A) is pinned to the first
    last = ring.n_nodes - 1
    joints = list(ring.joints) + [Joint("pin", (last, 0), name="ring closure")]
    r = ring.nodes[:, 0]
    node = {
        k: np.flatnonzero(np.linalg.norm(r - np.array(p), axis=1) < 1e-12)
        for k, p in {"A": A, "B": B, "C": C, "D": D}.items()
    }
    for k in ("A", "D", "B"):
        joints.append(Joint("prescribed", (int(node[k][0]),), kinds=("r",), name=f"{k} prescribed"))
    mesh = Mesh(el, ring.nodes, ring.connectivity, ring.sizes, tuple(joints))
    kinds = el.node_kinds
    per = len(kinds) * 2
    # both node copies at B: the pin-joined copy of a prescribed node is eliminated with the
    # reference value, and a PrescribedMotion on one copy does not reach it (see the report)
    ib = (node["B"][:, None] * per + 2 * kinds.index("r") + np.arange(2)).ravel()
    crank = PrescribedMotion(
        tuple(int(i) for i in ib), lambda t: np.tile(fb.crank_pin(t), 2), name="crank pin B"
    )
    model = AncfModel(mesh, "cable-eb", Material(E=fb.E, nu=0.0, rho=fb.rho), prescribed=(crank,))
    ic = int(node["C"][0]) * per + 2 * kinds.index("r") + np.arange(2)
    pairs = np.array([j.nodes for j in joints if j.kind == "pin"])
    pos = lambda n: (n[:, None] * per + 2 * kinds.index("r") + np.arange(2)).ravel()  # noqa: E731

    def rocker_pin(t, q, v):
        return model.coordinates(t, q)[0][ic]

    def pin_gap(t, q, v):
        e = model.coordinates(t, q)[0]
        gap = (e[pos(pairs[:, 0])] - e[pos(pairs[:, 1])]).reshape(-1, 2)
        return np.array([np.abs(gap).max()])

    return model, {"C": rocker_pin, "pin_gap": pin_gap}


def rigid_jacobian(fb: FourBar, theta3: float, theta4: float) -> np.ndarray:
    """∂Φ/∂(θ₃, θ₄) of the minimal-coordinate loop closure
    ``Φ = a e(θ₂) + d e(θ₃) − a e(θ₄) − d x̂`` (coupler d, rocker a), e(θ) = (cos θ, sin θ)."""
    return np.array(
        [
            [-fb.d * np.sin(theta3), fb.a * np.sin(theta4)],
            [fb.d * np.cos(theta3), -fb.a * np.cos(theta4)],
        ]
    )


def rigid_position_analysis(
    fb: FourBar, theta2: np.ndarray, tol: float = 1e-12, max_iter: int = 50
):
    """Newton continuation of (θ₃, θ₄) along ``theta2`` from the parallelogram start (0, θ₂[0]).

    Returns ``(theta3, theta4, status)``: status ``"ok"``, or a message naming the crank angle
    where the Newton matrix was singular or Newton did not converge.
    """
    x = np.array([0.0, theta2[0]])
    out = np.full((theta2.size, 2), np.nan)
    for k, t2 in enumerate(theta2):
        for _ in range(max_iter):
            phi = np.array(
                [
                    fb.a * np.cos(t2) + fb.d * np.cos(x[0]) - fb.a * np.cos(x[1]) - fb.d,
                    fb.a * np.sin(t2) + fb.d * np.sin(x[0]) - fb.a * np.sin(x[1]),
                ]
            )
            if np.abs(phi).max() < tol:
                break
            try:
                x = x - np.linalg.solve(rigid_jacobian(fb, *x), phi)
            except np.linalg.LinAlgError:
                return out[:, 0], out[:, 1], f"singular loop-closure Jacobian at θ₂ = {t2:.9g} rad"
        else:
            return out[:, 0], out[:, 1], f"Newton did not converge at θ₂ = {t2:.9g} rad"
        out[k] = x
    return out[:, 0], out[:, 1], "ok"
