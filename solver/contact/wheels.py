"""The bodies that carry contact wheels: planar (``x, y, θ``) or spatial (``q = [r, u, v, w]``).

A wheel has a centre ``s_c`` and an axis ``a_b`` fixed in its body's frame. On a
:class:`~solver.bodies.SpatialBody` (rotation ``A = [u v w]``) the centre is ``c = r + A s_c``,
the axis ``a = A a_b``, and a material point of the wheel at ``p`` moves with

.. math::

    \\dot p_w = \\dot r + \\dot A\\, s, \\qquad s = A^T (p - r),

linear in the body's velocities (:class:`~solver.markers.SpatialBodyPoint`'s Jacobian
``G(s) = [I, s_x I, s_y I, s_z I]``). Written as ``ṗ_w = ċ + W (p − c)`` with the velocity gradient
``W = Ȧ Aᵀ`` and ``ċ = ṙ + W (c − r)``, a planar wheel is the special case ``A = R(θ)``:
``W = θ̇ [e_z]ₓ``. A contact force ``f`` on the other item at ``p`` gives the body the
generalized force ``G(s)ᵀ (−f)``: ``[−f, −s_x f, −s_y f, −s_z f]``.

The functions here are the spatial bodies' share of the contacts' forces and exact derivatives
(vectorised over the pairs); the planar bodies keep their ``x, y, θ`` assembly in the contacts.
"""

from __future__ import annotations

import numpy as np

from solver.errors import SolverError
from solver.items import SystemView
from solver.kinematics import skew

__all__ = ["WheelBodies", "body_jacobian", "reaction", "reaction_derivative"]


def body_jacobian(s: np.ndarray) -> np.ndarray:
    """``G(s) = ∂(r + A s)/∂[r, u, v, w] = [I, s_x I, s_y I, s_z I]`` ``(m, 3, 12)`` of body
    points ``s (m, 3)``."""
    s = np.asarray(s, dtype=float).reshape(-1, 3)
    G = np.zeros((s.shape[0], 3, 12))
    eye = np.eye(3)
    G[:, :, :3] = eye
    for j in range(3):
        G[:, :, 3 + 3 * j : 6 + 3 * j] = s[:, j, None, None] * eye
    return G


def reaction(s: np.ndarray, f: np.ndarray) -> np.ndarray:
    """``Σ G(s)ᵀ (−f)`` ``(12,)``: the body's generalized force from forces ``f (m, 3)`` [N] that
    it exerts at its points ``s (m, 3)`` [m] on another item."""
    F = -f.sum(axis=0)
    M = -np.einsum("mi,mj->ij", f, s)  # column j: Σ s_j (−f)
    return np.concatenate([F, M.T.ravel()])


def reaction_derivative(s: np.ndarray, f: np.ndarray, df: np.ndarray, ds: np.ndarray):
    """``∂[G(s)ᵀ (−f)]`` ``(m, 12, n)`` per pair from ``∂f (m, 3, n)`` and ``∂s (m, 3, n)``:
    ``−G(s)ᵀ ∂f`` and, on the rows of ``u_j``, ``−f ∂s_j``."""
    m, n = df.shape[0], df.shape[2]
    out = np.empty((m, 12, n))
    out[:, :3] = -df
    for j in range(3):
        out[:, 3 + 3 * j : 6 + 3 * j] = -(s[:, j, None, None] * df
                                         + f[:, :, None] * ds[:, j, None, :])
    return out


def _point_in_body(p: np.ndarray, r: np.ndarray, A: np.ndarray) -> tuple:
    """``s = Aᵀ (p − r)`` ``(m, 3)`` and ``∂s/∂[r, u, v, w]`` ``(m, 3, 12)`` at fixed ``p``
    (``∂s/∂p = Aᵀ``)."""
    d = p - r
    s = d @ A
    ds = np.zeros((p.shape[0], 3, 12))
    ds[:, :, :3] = -A.T
    for j in range(3):
        ds[:, j, 3 + 3 * j : 6 + 3 * j] = d
    return s, ds


class WheelBodies:
    """The bodies of a contact's wheels, resolved on a system view.

    Parameters
    ----------
    view : SystemView
    bodies : sequence of str
        The wheels' bodies.
    centres, axes : ndarray (n_wheels, 3)
        Each wheel's centre ``s_c`` [m] and unit axis ``a_b`` in its body's frame; a planar
        body's wheel has its centre on the body's z axis and its axis along it.
    who : str
        The contact, for messages.
    """

    def __init__(self, view: SystemView, bodies, centres, axes, who: str) -> None:
        self.index, self.spatial = [], []
        for k, name in enumerate(bodies):
            b = view.body(name, who)
            if getattr(b, "angle_index", None) == 2 and b.n_coordinates == 3:
                if np.any(centres[k][:2]) or not np.array_equal(axes[k], (0.0, 0.0, 1.0)):
                    raise SolverError(f"{who}: wheel {name!r} is on a planar body: its centre "
                                      "is the body's origin and its axis z")
            elif b.n_coordinates == 12 and hasattr(b, "rotation_matrix"):
                self.spatial.append(k)
            else:
                raise SolverError(f"{who}: wheel body {name!r} is not a planar or spatial body")
            self.index.append(np.asarray(view.body_index[name], dtype=np.intp))
        self.planar = [k for k in range(len(self.index)) if k not in self.spatial]
        self.s_c = np.asarray(centres, dtype=float).reshape(-1, 3)
        self.a_b = np.asarray(axes, dtype=float).reshape(-1, 3)
        # the planar wheels' centre and angle coordinates and axis matrices [a_b]ₓ, built once
        pl = np.array([self.index[k] for k in self.planar], dtype=np.intp).reshape(-1, 3)
        self._xy, self._theta = pl[:, :2], pl[:, 2]
        self.skew_axes = skew(self.a_b) if len(self.index) else np.zeros((0, 3, 3))

    def body_state(self, k: int, q: np.ndarray, v: np.ndarray) -> tuple:
        """``r, A, ṙ, Ȧ`` of spatial wheel ``k``'s body at full coordinates ``q, v``."""
        i = self.index[k]
        return q[i[:3]], q[i[3:12]].reshape(3, 3).T, v[i[:3]], v[i[3:12]].reshape(3, 3).T

    def frames(self, q: np.ndarray, v: np.ndarray) -> tuple:
        """Centres ``c``, their velocities ``ċ``, axes ``a`` ``(n, 3)`` and velocity gradients
        ``W`` ``(n, 3, 3)`` of all wheels at full coordinates ``q, v``."""
        if not self.spatial:  # planar wheels only: W = θ̇ [a_b]ₓ for all at once
            c, cd = self.planar_centres(q, v)
            return c, cd, self.a_b.copy(), self.planar_rates(v)[:, None, None] * self.skew_axes
        n = len(self.index)
        c, cd, a = np.zeros((n, 3)), np.zeros((n, 3)), self.a_b.copy()
        W = np.zeros((n, 3, 3))
        pl = self.planar
        c[pl, :2], cd[pl, :2], c[pl, 2] = q[self._xy], v[self._xy], self.s_c[pl, 2]
        W[pl] = v[self._theta][:, None, None] * self.skew_axes[pl]
        for k in self.spatial:
            r, A, rd, Ad = self.body_state(k, q, v)
            W[k] = Ad @ A.T
            c[k], a[k] = r + A @ self.s_c[k], A @ self.a_b[k]
            cd[k] = rd + W[k] @ (c[k] - r)
        return c, cd, a, W

    def planar_centres(self, q: np.ndarray, v: np.ndarray) -> tuple:
        """Centres ``c`` and their velocities ``ċ`` ``(n, 3)`` when every wheel is planar."""
        n = len(self.index)
        c, cd = np.zeros((n, 3)), np.zeros((n, 3))
        c[:, :2], cd[:, :2], c[:, 2] = q[self._xy], v[self._xy], self.s_c[:, 2]
        return c, cd

    def planar_rates(self, v: np.ndarray) -> np.ndarray:
        """The planar wheels' angular velocities θ̇ ``(n_planar,)`` [rad/s]."""
        return v[self._theta]

    def belt_blocks(self, k: int, body, pts, Fp, Fpd, Fa, f) -> tuple:
        """Blocks of the pairs of spatial wheel ``k`` on a belt.

        Inputs: the body's ``r, A, ṙ, Ȧ`` (``body``), the points ``p, ṗ`` (``pts (2, m, 3)``),
        the force on the belt ``f (m, 3)`` and its derivatives ``Fp = ∂f/∂p``, ``Fpd = ∂f/∂ṗ``,
        ``Fa = ∂f/∂a`` ``(m, 3, 3)`` at a fixed wheel state. Returns per pair ``∂f/∂x_b``,
        ``∂f/∂ẋ_b`` ``(m, 3, 12)``, ``∂Q_b/∂p``, ``∂Q_b/∂ṗ`` ``(m, 12, 3)``, and
        ``∂Q_b/∂x_b``, ``∂Q_b/∂ẋ_b`` ``(12, 12)`` summed over the pairs, of the body's
        generalized force ``Q_b = Σ G(s)ᵀ (−f)``.

        ``f`` depends on the body through ``d = p − r − A s_c``, ``a = A a_b`` and ``v = ṗ − ṙ −
        Ȧ s``: ``∂f/∂x_b = −F_d G(s_c) + F_a G₀(a_b) + F_ṗ ∂v/∂x_b`` with ``F_d = F_p + F_ṗ W``
        (``F_p`` holds ``∂v/∂p = −W``), ``∂v/∂r = W``, ``∂v/∂u_j = −u̇_j (p − r)ᵀ``;
        ``∂f/∂ẋ_b = −F_ṗ G(s)``.
        """
        r, A, rd, Ad = body
        p = pts[0]
        W = Ad @ A.T
        Gc = body_jacobian(self.s_c[k][None])[0]
        Ga = body_jacobian(self.a_b[k][None])[0]
        Ga[:, :3] = 0.0  # the axis does not move with r
        Fd = Fp + Fpd @ W
        dv = np.zeros((p.shape[0], 3, 12))
        dv[:, :, :3] = W
        d = p - r
        for j in range(3):
            dv[:, :, 3 + 3 * j : 6 + 3 * j] = -Ad[None, :, j, None] * d[:, None, :]
        s, ds = _point_in_body(p, r, A)
        G = body_jacobian(s)
        Jq = -Fd @ Gc + Fa @ Ga + Fpd @ dv
        Jv = -Fpd @ G
        ds_p = np.broadcast_to(A.T, p.shape[:1] + (3, 3))
        Hq = reaction_derivative(s, f, Fp, ds_p)
        Hv = reaction_derivative(s, f, Fpd, np.zeros_like(ds_p))
        Bq = reaction_derivative(s, f, Jq, ds).sum(axis=0)
        Bv = reaction_derivative(s, f, Jv, np.zeros_like(ds)).sum(axis=0)
        return Jq, Jv, Hq, Hv, Bq, Bv

    def pin_frame(self, k: int, body, P: np.ndarray, Pd: np.ndarray) -> tuple:
        """Pins ``P, Ṗ (n, 3)`` in the frame of spatial wheel ``k``'s body (``r, A, ṙ, Ȧ`` =
        ``body``): ``s = Aᵀ (p − r)`` and the relative velocity ``σ = Aᵀ (ṗ − ṙ − Ȧ s)``, where
        the planar tooth law acts on ``(s_x, s_y)``, ``(σ_x, σ_y)``."""
        r, A, rd, Ad = body
        s = (P - r) @ A
        return s, (Pd - rd - s @ Ad.T) @ A

    def pin_blocks(self, k: int, body, P, Pd, fl, Fs, Fv) -> tuple:
        """``∂Q_z/∂z``, ``∂Q_z/∂ż`` ``(m, 15, 15)`` of pins on spatial wheel ``k``, on ``z = (p,
        x_b)`` (the pin's position, the body's 12 coordinates) with ``Q_z = (f, G(s)ᵀ(−f))``,
        ``f = A E f_l`` the force on the pin from the planar law's ``f_l (m, 2)`` and its
        derivatives ``Fs = ∂f_l/∂s_xy``, ``Fv = ∂f_l/∂σ_xy`` ``(m, 2, 2)``.

        ``∂s/∂p = Aᵀ``; ``∂σ/∂p = −Aᵀ Ȧ Aᵀ``, ``∂σ_j/∂u_j ∋ (ṗ − ṙ − Ȧ s)ᵀ``, ``∂σ/∂x_b ∋
        −Aᵀ Ȧ ∂s/∂x_b``; ``∂σ/∂ṗ = Aᵀ``, ``∂σ/∂ẋ_b = −Aᵀ G(s)``; ``∂f/∂u_j ∋ (E f_l)_j I``.
        """
        r, A, rd, Ad = body
        m = P.shape[0]
        s, sd = self.pin_frame(k, body, P, Pd)
        vrel = Pd - rd - s @ Ad.T
        _, dsb = _point_in_body(P, r, A)
        ds = np.concatenate([np.broadcast_to(A.T, (m, 3, 3)), dsb], axis=2)  # (m, 3, 15)
        AtAd = A.T @ Ad
        dsig = -AtAd @ ds
        for j in range(3):
            dsig[:, j, 6 + 3 * j : 9 + 3 * j] += vrel
        dsig_d = np.concatenate([np.broadcast_to(A.T, (m, 3, 3)), -A.T @ body_jacobian(s)], 2)
        AE = A[:, :2]
        df = AE @ (Fs @ ds[:, :2] + Fv @ dsig[:, :2])
        for j in range(2):
            df[:, :, 6 + 3 * j : 9 + 3 * j] += fl[:, j, None, None] * np.eye(3)
        dfd = AE @ (Fv @ dsig_d[:, :2])
        f = fl @ AE.T
        Kz, Cz = np.empty((m, 15, 15)), np.empty((m, 15, 15))
        Kz[:, :3], Cz[:, :3] = df, dfd
        Kz[:, 3:] = reaction_derivative(s, f, df, ds)
        Cz[:, 3:] = reaction_derivative(s, f, dfd, np.zeros_like(ds))
        return Kz, Cz
