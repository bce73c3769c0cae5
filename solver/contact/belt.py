"""Compliant belt/chain–pulley contact with regularised Coulomb friction (thesis §3.4).

Contact points sit on the belt's inner surface: at Gauss points ``x`` along each element, at the
surface offset ``s`` along the thickness axis (local ``y`` or ``z``; ``r = S(x, y, z) e`` uses the
cross-section gradients of fully parameterised elements) and at Gauss points across the belt width
(the other section axis). Each point
carries the reference area ``dA = |R_x| w_x · w_z``. For a point ``p`` and a pulley with centre
``c``, unit axis ``a``, radius ``R``, width ``w`` and angular velocity ``ω``:

.. math::

    d = p - c, \\quad s = a·d, \\quad ρ = |d - s a|, \\quad n = (d - s a)/ρ, \\quad δ = R - ρ,

    v = \\dot p - \\dot c - ω\\, a × d, \\quad \\dot δ = -n·v, \\quad
    p_n = k δ + c_d \\dot δ \\;(\\text{active if } δ > 0,\\ |s| ≤ w/2,\\ p_n > 0),

    v_t = v - n (n·v), \\quad
    f = dA\\,[p_n n - μ p_n \\tanh(σ)\\, v_t/|v_t|], \\quad σ = c_t |v_t| / (μ p_n),

with ``k`` [N/m³] and ``c_d`` [N·s/m³] the compliant pressure law, ``μ`` the dry friction
coefficient and ``c_t`` [N·s/m³] the slope of the smooth transition (``f_t ≈ −dA c_t v_t``
near sticking, ``|f_t| → μ dA p_n`` when sliding). The pulley receives ``−f`` at ``p``: torque
``τ = −(a × d)·f`` about its axis. The pairs (elements, points, pulleys) are evaluated by the
compiled kernels of :mod:`solver.contact._belt_jit`, and
:meth:`BeltContact.evaluate` returns the exact derivatives with respect to the point positions,
velocities and the pulley angular velocities, assembled on the mesh coordinates.

The wheel's motion enters as ``ω a × d = W d`` with the velocity gradient ``W = ω [a]ₓ``: a
wheel on a spatial body (:mod:`solver.contact.wheels`) has ``W = Ȧ Aᵀ``, ``a = A a_b``, ``c = r +
A s_c`` and takes ``G(s)ᵀ(−f)`` on its natural coordinates; the same kernels serve both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from solver.contact._belt_jit import (
    belt_forces,
    belt_jacobian,
    belt_pair_axis_jacobian,
    belt_pair_jacobian,
    belt_pairs,
    belt_points,
)
from solver.contact.base import Contact, ContactLaw, state_key
from solver.contact.wheels import WheelBodies, reaction
from solver.errors import SolverError
from solver.fastsparse import add_csr, square_constructor
from solver.items import SystemView
from solver.kinematics import skew
from solver.quadrature import gauss_legendre

__all__ = ["BeltContact", "ContactResult"]

@dataclass(frozen=True)
class ContactResult:
    """Contact state and generalized forces on the mesh coordinates.

    Attributes
    ----------
    points : ndarray (n_el, n_pts, dim)
        Contact point positions [m].
    force : ndarray (n_el, n_pts, dim)
        Force on the belt at each point [N] (sum over pulleys).
    pressure, slip : ndarray (n_el, n_pts, n_pulleys)
        Normal pressure [Pa] (0 where inactive) and tangential slip speed ``|v_t|`` [m/s].
    Q : ndarray (n_coordinates,)
        Generalized contact force on the mesh coordinates [N].
    torque : ndarray (n_pulleys,)
        Reaction torque of the belt on each pulley about its axis [N·m].
    tangential : ndarray (n_pulleys,)
        ``Σ ρ (a × n)·(−f)``: tangential force on each pulley times the lever [N·m] — equals
        ``torque`` (a check that the normal pressure carries no moment).
    wheel_force : ndarray (n_pulleys, 3)
        Resultant force of the belt on each wheel ``−Σ f`` [N].
    dQ_de, dQ_dedot : scipy.sparse.csr_matrix (n_coordinates, n_coordinates) or None
    dQ_domega : ndarray (n_coordinates, n_pulleys) or None
    dtau_de, dtau_dedot : ndarray (n_pulleys, n_coordinates) or None
    dtau_domega : ndarray (n_pulleys, n_pulleys) or None
        Exact derivatives (when requested).
    centre : dict or None
        Derivatives with respect to the wheel centres ``c`` and their velocities ``ċ`` (when
        requested and a wheel is carried by a body): ``dQ_dc``, ``dQ_dcd`` ``(n_pulleys, 3,
        n_coordinates)`` (mesh force), ``dF_de``, ``dF_dedot`` ``(n_pulleys, 3, n_coordinates)``,
        ``dF_dc``, ``dF_dcd`` ``(n_pulleys, 3, 3)``, ``dF_domega`` ``(n_pulleys, 3)`` (wheel
        force), ``dtau_dc``, ``dtau_dcd`` ``(n_pulleys, 3)``. As ``f`` depends on ``p − c`` and
        ``ṗ − ċ`` only, each follows from the pair derivatives with respect to ``p``, ``ṗ``.
    pairs : dict or None
        The per-pair arrays of the evaluation (``f (n_el, n_pts, n_pulleys, 3)``, the padded
        points ``p``, ``pd``, the wheel state; with the derivatives ``Fp``, ``Fpd``, ``idx``):
        spatial wheels' generalized forces and blocks are assembled from them.
    """

    points: np.ndarray
    force: np.ndarray
    pressure: np.ndarray
    slip: np.ndarray
    Q: np.ndarray
    torque: np.ndarray
    tangential: np.ndarray
    wheel_force: np.ndarray | None = None
    dQ_de: sp.csr_matrix | None = None
    dQ_dedot: sp.csr_matrix | None = None
    dQ_domega: np.ndarray | None = None
    dtau_de: np.ndarray | None = None
    dtau_dedot: np.ndarray | None = None
    dtau_domega: np.ndarray | None = None
    centre: dict | None = None
    pairs: dict | None = None


@dataclass(frozen=True)
class Wheel:
    """A pulley, sprocket, road wheel or idler: a circle of ``radius`` about the origin of a
    planar body of the system, turning with its angle θ about +z, in the plane ``z``; or a
    circle about ``centre`` of a spatial body, in the plane normal to its body-frame ``axis``
    (:mod:`solver.contact.wheels`).

    The body may be carried by others (pinned to an arm, on a slider) or have its coordinates
    prescribed by drivers (a pulley on a fixed or moving axis, a driven sprocket): the contact
    sees the body's full coordinates either way.

    Parameters
    ----------
    body : str
        Name of a :class:`~solver.bodies.PlanarBody` (coordinates ``x, y, θ``) or a
        :class:`~solver.bodies.SpatialBody` (``r, u, v, w``).
    radius : float
        Contact radius [m].
    width : float
        Contact width along the axis [m] (3-D belts).
    z : float
        Plane of the wheel [m] (3-D belts): the centre's offset along the body's z axis.
    axis : (3,) array_like
        The axis in the body's frame (normalised; default the body's third axis; a planar
        body's wheel turns about z).
    centre : (3,) array_like
        The centre in a spatial body's frame [m] (added to ``z`` along the third axis;
        a planar body's wheel is centred on its origin).
    """

    body: str
    radius: float
    width: float = math.inf
    z: float = 0.0
    axis: tuple = (0.0, 0.0, 1.0)
    centre: tuple = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.radius) and self.radius > 0):
            raise SolverError(f"wheel {self.body!r}: radius must be positive, got {self.radius!r}")
        if not self.width > 0:
            raise SolverError(f"wheel {self.body!r}: width must be positive, got {self.width!r}")
        for key in ("axis", "centre"):
            x = np.asarray(getattr(self, key), dtype=float).reshape(-1)
            if x.shape != (3,) or not np.isfinite(x).all() or (key == "axis" and not x.any()):
                raise SolverError(f"wheel {self.body!r}: {key} must be 3 finite numbers"
                                  f"{' (nonzero)' if key == 'axis' else ''}, got {x.tolist()}")
            object.__setattr__(self, key, tuple(x / np.linalg.norm(x) if key == "axis" else x))

    @property
    def body_centre(self) -> np.ndarray:
        """``s_c = centre + z e_3`` ``(3,)`` [m] in the body's frame."""
        return np.asarray(self.centre) + (0.0, 0.0, self.z)

    @property
    def name(self) -> str:
        """The body's name."""
        return self.body


class BeltContact(Contact):
    """Contact between the inner surface of a line-element mesh and a set of wheels.

    Parameters
    ----------
    mesh : solver.mesh.Mesh
        Line-element mesh (``beam3d``, ``beam2d``; cables with ``surface = 0``).
    wheels : sequence of Wheel
        Pulleys, sprockets, idlers: circles of planar bodies.
    law : ContactLaw
    surface : float
        Offset of the contact surface along the thickness axis [m], e.g. ``−h/2`` when that
        gradient points away from the pulleys.
    n_points : int
        Gauss points per element along the axis.
    n_width : int
        Gauss points across the belt width (3-D).
    thickness_axis : {1, 2}
        Local axis (y or z) across the thickness; the width runs along the other one (its extent
        from the section: ``height`` along y, ``width`` along z). Planar meshes: 1.
    name : str
        The contact's name in the system (probes refer to it).
    """

    def __init__(
        self,
        mesh,
        wheels,
        law: ContactLaw | None = None,
        surface: float = 0.0,
        n_points: int = 5,
        n_width: int = 1,
        thickness_axis: int = 1,
        name: str = "belt",
    ) -> None:
        el = mesh.element
        self.name = name
        self.mesh, self.law = mesh, ContactLaw() if law is None else law
        self.wheels = tuple(wheels)
        self.dim = el.dim
        if not self.wheels or not all(isinstance(r, Wheel) for r in self.wheels):
            raise SolverError("BeltContact: wheels must be a non-empty sequence of Wheel")
        if thickness_axis not in (1, 2) or (self.dim == 2 and thickness_axis != 1):
            raise SolverError(
                f"BeltContact: thickness_axis must be 1 or 2 (planar: 1), got {thickness_axis!r}"
            )
        grad = ("r_y", "r_z")[thickness_axis - 1]
        if grad not in el.node_kinds and surface != 0.0:
            raise SolverError(
                f"BeltContact: {el.name} has no {grad} gradient; use surface = 0 and "
                "add the half thickness to the pulley radius"
            )
        if n_points < 1 or n_width < 1:
            raise SolverError(
                f"BeltContact: n_points, n_width must be >= 1, got {n_points}, {n_width}"
            )
        self.dof_map = mesh.dof_map  # (n_el, n_coords), cached: the mesh recomputes it per call
        self._patterns: dict = {}  # active-element set -> CSR pattern (see _block_pattern)
        self._last = None  # the last evaluation (_forces_at): key, points, pairs, sums
        # Wheel is frozen: the axis, radius and width arrays are built once
        self._axes = np.array([r.axis for r in self.wheels], dtype=float)
        self._radii = np.array([r.radius for r in self.wheels], dtype=float)
        self._widths = np.array([r.width for r in self.wheels], dtype=float)
        self._z = np.array([r.z for r in self.wheels], dtype=float)
        self._skew = skew(self._axes)  # [a]ₓ of the fixed axes: W = ω [a]ₓ
        self._set_points(surface, int(n_points), int(n_width), int(thickness_axis))

    def _set_points(self, surface: float, n_points: int, n_width: int, axis: int) -> None:
        mesh, el = self.mesh, self.mesh.element
        sec = el.section
        width = (sec.width if axis == 1 else sec.height) or 1.0  # extent across the belt
        xi, wx = gauss_legendre(n_points)  # on [0, 1]
        if self.dim == 3:
            zi, wz = gauss_legendre(n_width)
            zi, wz = width * (zi - 0.5), width * wz
        else:  # planar: the whole width at z = 0
            zi, wz = np.zeros(1), np.array([width])
        l = mesh.sizes
        x = np.zeros((l.size, xi.size * zi.size, 3))
        x[..., 0] = l[:, None] * np.repeat(xi, zi.size)[None]
        x[..., axis] = surface
        x[..., 3 - axis] = np.tile(zi, xi.size)[None]
        self.x = x
        self.S = el.shape(x, l)  # (n_el, n_pts, n_shape)
        e0 = mesh.element_coordinates().reshape(l.size, el.n_shape, el.dim)
        rx0 = np.einsum("eps,esi->epi", el.shape_derivatives(x, l)[:, :, 0], e0)
        w = l[:, None] * (np.repeat(wx, zi.size) * np.tile(wz, xi.size))[None]
        self.area = w * np.linalg.norm(rx0, axis=-1)  # (n_el, n_pts) [m²]

    # -- the force-item protocol -------------------------------------------------------------------
    def bind(self, view: SystemView) -> None:
        """The mesh must be the system's and the wheels planar or spatial bodies of it; records
        each planar wheel's coordinates: the angle and the centre where they are system
        coordinates (or follow one through a relative driver), None where a driver prescribes
        them (:class:`~solver.contact.wheels.WheelBodies`: the spatial ones)."""
        if view.model is None or self.mesh is not view.model.mesh:
            raise SolverError(f"contact {self.name!r}: the contact must use the model's mesh")
        self._last = None  # state() keys by the system state: a new binding starts afresh
        self._bodies = WheelBodies(view, [r.body for r in self.wheels],
                                   [r.body_centre for r in self.wheels], self._axes,
                                   f"contact {self.name!r}")
        index, centres, full = [], [], []
        for k, idx in enumerate(self._bodies.index):
            if k in self._bodies.spatial:  # no angle: its blocks are WheelBodies.belt_blocks
                index.append(None)
                centres.append(None)
                continue
            full.append(idx)
            index.append(int(idx[2]) if view.is_free(int(idx[2])) else None)
            free = view.is_free(int(idx[0])) or view.is_free(int(idx[1]))
            centres.append(idx[:2] if free else None)
        self._index, self._centres = index, centres
        self._full = np.array(full, dtype=np.intp).reshape(-1, 3)  # the planar wheels' bodies
        self._carried = [k for k, c in enumerate(centres) if c is not None]
        self._free = [(k, i) for k, i in enumerate(index) if i is not None]  # free rotors
        # per planar wheel: (wheel, θ, x, y) of its body, for the residual's scalar adds
        self._wheel_rows = [(k, int(i[2]), int(i[0]), int(i[1]))
                            for k, i in zip(self._bodies.planar, self._full.tolist(), strict=True)]

    def omegas(self, view: SystemView, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Angular velocities of the wheels about their axes ``(n_wheels,)`` [rad/s] from full
        velocities (a spatial wheel's: ``a · vee(W)``)."""
        return self._rates(v, *self._bodies.frames(q, v)[2:])

    def _rates(self, v: np.ndarray, a: np.ndarray, W: np.ndarray) -> np.ndarray:
        """The wheels' rates about their axes from the axes and velocity gradients."""
        if not self._bodies.spatial:  # planar wheels only: the angle rates themselves
            return self._bodies.planar_rates(v)
        om = 0.5 * np.stack([W[:, 2, 1] - W[:, 1, 2], W[:, 0, 2] - W[:, 2, 0],
                             W[:, 1, 0] - W[:, 0, 1]], axis=-1)
        om = np.einsum("ki,ki->k", om, a)
        om[self._bodies.planar] = v[self._full[:, 2]]
        return om

    def centres(self, view: SystemView, t: float, q: np.ndarray, v: np.ndarray):
        """Wheel centres and their velocities ``(n_wheels, 3)`` each [m, m/s]."""
        return self._bodies.frames(q, v)[:2]

    def frames(self, view: SystemView, t: float, q: np.ndarray, v: np.ndarray):
        """Wheel axes ``(n_wheels, 3)`` and velocity gradients ``W`` ``(n_wheels, 3, 3)``
        [1/s] (:meth:`~solver.contact.wheels.WheelBodies.frames`)."""
        return self._bodies.frames(q, v)[2:]

    def energy(self, view: SystemView, t: float, q: np.ndarray) -> tuple[float, float]:
        """``(½ k Σ dA δ₊², 0)`` [J] over the pairs within the wheels' widths: the penalty
        springs' stored energy (elastic), whose negative gradient is the normal force with the
        damper off; damper and friction store nothing."""
        e = view.mesh_coordinates(t, q)
        p = self._points(e, e)[0]
        c, _, a, _ = self._bodies.frames(q, np.zeros_like(q))
        d = p[:, :, None, :] - c[None, None]  # (n_el, n_pts, n_wheels, 3)
        s = np.einsum("epki,ki->epk", d, a)
        rho = np.linalg.norm(d - s[..., None] * a, axis=-1)
        delta = np.where(np.abs(s) <= 0.5 * self._widths, self._radii - rho, 0.0)
        delta = np.maximum(delta, 0.0)
        return 0.5 * self.law.stiffness * float((self.area[..., None] * delta**2).sum()), 0.0

    def state(self, view: SystemView, t: float, q: np.ndarray, v: np.ndarray,
              jacobian: bool = False) -> ContactResult:
        """The :class:`ContactResult` at system state ``(t, q, v)``."""
        r = self._result(self._evaluation(view, t, q, v), jacobian)
        # the spatial wheels' body states (r, A, ṙ, Ȧ) for their forces and blocks
        r.pairs["bodies"] = {k: self._bodies.body_state(k, q, v) for k in self._bodies.spatial}
        return r

    def _evaluation(self, view: SystemView, t: float, q: np.ndarray, v: np.ndarray) -> tuple:
        """The evaluation (:meth:`_forces_at`) at system state ``(t, q, v)``, keyed by ``(t, q,
        v)`` themselves (:func:`~solver.contact.base.state_key`): the tangent's call at the state
        of the residual's skips the mesh coordinates, the wheel frames and the pair forces, and
        reuses that call's (the same numbers)."""
        law = self.law
        key = state_key(t, q, v, params=("state", law.stiffness, law.damping, law.mu, law.slope))
        hit = self._last
        if hit is None or hit[0] != key:
            e, ed = view.mesh_state(t, q, v)
            wb = self._bodies
            if wb.spatial:
                c, cd, a, W = wb.frames(q, v)
                wheel = self._wheel_state(self._rates(v, a, W), (c, cd), (a, W))
            else:  # planar wheels (fixed axes): W = ω [a]ₓ follows in _pairs
                wheel = (*wb.planar_centres(q, v), self._axes, self._radii, self._widths,
                         wb.planar_rates(v))
            hit = self._forces_at(key, e, ed, wheel)
        return hit

    def add_forces(self, view, t, q, v, Q) -> None:
        """``Bᵀ Q_c`` on the mesh, the reaction forces and torques on the wheels (from the
        evaluation's sums and pairs: no :class:`ContactResult`)."""
        _, (p, _), _, pairs, (_, Qc, torque, _, wheel_force) = self._evaluation(view, t, q, v)
        Q[view.mesh_slice] += view.mesh_Bt(Qc)
        # on every wheel, driven ones included: the system drops (or folds onto a master) what
        # falls on driven coordinates, and a driver's reaction is read from them (scalar adds:
        # a 2-D fancy-index update costs ≈10 µs; two wheels on one body both count)
        for k, ith, ix, iy in self._wheel_rows:
            Q[ith] += torque[k]
            Q[ix] += wheel_force[k, 0]
            Q[iy] += wheel_force[k, 1]
        for k in self._bodies.spatial:  # the body-point Jacobian of every pair's point
            rb, A = self._bodies.body_state(k, q, v)[:2]
            Q[self._bodies.index[k]] += reaction((p.reshape(-1, 3) - rb) @ A,
                                                 pairs["f"][:, :, k].reshape(-1, 3))

    def add_tangent_parts(self, view, t, q, v, parts_K, parts_C) -> None:
        """Entries of ``−∂/∂(q, v)`` of the contact forces and torques, as pattern parts: the
        mesh block through ``B`` (skipped when ``B`` is the identity), dense rotor rows and
        columns at cached pattern positions."""
        ms, B = view.mesh_slice, view.model.B
        r = self.state(view, t, q, v, jacobian=True)
        eye = view.mesh_B_is_identity()
        for A, parts in ((r.dQ_de, parts_K), (r.dQ_dedot, parts_C)):
            A = sp.csr_matrix(A if eye else view.model.Bt @ A @ B)
            if A.nnz:
                rows = np.repeat(np.arange(A.shape[0]), np.diff(A.indptr)) + ms.start
                parts.append((view.lookup(rows, A.indices + ms.start), -A.data))
        free = self._free
        for k, i in free:  # a free rotor couples to every mesh coordinate: dense row, column
            one = slice(i, i + 1)
            tau_e, tau_ed, q_w = r.dtau_de[k], r.dtau_dedot[k], r.dQ_domega[:, k]
            if not eye:
                tau_e, tau_ed, q_w = B.T @ tau_e, B.T @ tau_ed, B.T @ q_w
            row = view.block_positions(("rotor row", self.name, i), one, ms)
            parts_K.append((row, -tau_e))
            parts_C.append((row, -tau_ed))
            parts_C.append((view.block_positions(("rotor column", self.name, i), ms, one), -q_w))
        if free:
            ks, idx = [k for k, _ in free], np.array([i for _, i in free])
            pos = view.lookup(np.repeat(idx, idx.size), np.tile(idx, idx.size))
            parts_C.append((pos, -r.dtau_domega[np.ix_(ks, ks)].ravel()))
        for rows_, cols_, kb, cb in self._centre_blocks(view, r):
            pos = view.lookup(np.repeat(rows_, cols_.size), np.tile(cols_, rows_.size))
            parts_K.append((pos, kb.ravel()))
            parts_C.append((pos, cb.ravel()))

    def add_dense_tangent(self, view, t, q, v, K, C) -> None:
        """Add ``−∂/∂(q, v)`` of the contact forces and torques to dense ``K, C`` in place."""
        ms = view.mesh_slice
        r = self.state(view, t, q, v, jacobian=True)
        Bd = view.mesh_B_dense()
        Kmm, Cmm = K[ms, ms], C[ms, ms]  # views
        if Bd is None:  # CSR blocks (_on_pattern): solver.items.add_block's compiled path
            add_csr(Kmm, r.dQ_de, -1.0)
            add_csr(Cmm, r.dQ_dedot, -1.0)
        else:
            Kmm -= Bd.T @ (r.dQ_de @ Bd)
            Cmm -= Bd.T @ (r.dQ_dedot @ Bd)
        free = self._free
        if free:
            ks = [k for k, _ in free]
            if Bd is None:  # the wheels' rows and columns themselves (no fancy-index copies)
                tau_e, tau_ed, q_w = r.dtau_de, r.dtau_dedot, r.dQ_domega
            else:
                tau_e, tau_ed, q_w = r.dtau_de[ks] @ Bd, r.dtau_dedot[ks] @ Bd, \
                    Bd.T @ r.dQ_domega[:, ks]
                ks = range(len(free))
            # a row and a column per rotor by basic indexing: a few rotors, and each fancy-index
            # update costs ≈10 µs
            for j, (k, i) in zip(ks, free, strict=True):
                K[i, ms] -= tau_e[j]
                C[i, ms] -= tau_ed[j]
                C[ms, i] -= q_w[:, j]
                for k2, i2 in free:
                    C[i, i2] -= r.dtau_domega[k, k2]
        for rows_, cols_, kb, cb in self._centre_blocks(view, r):
            K[np.ix_(rows_, cols_)] += kb
            C[np.ix_(rows_, cols_)] += cb

    def _centre_blocks(self, view: SystemView, r: ContactResult) -> list:
        """Dense blocks ``(rows, cols, K, C)`` of ``−∂/∂(q, v)`` that couple the centres of
        wheels carried by bodies to the mesh, to themselves and to their angles."""
        if not self._carried:
            return self._spatial_blocks(view, r)
        c, Bt = r.centre, None if view.mesh_B_is_identity() else view.model.Bt
        mesh = np.arange(view.mesh_slice.start, view.mesh_slice.stop)

        def on_mesh(X):  # (k, n_coordinates) rows -> (k, n_mesh) through the sparse B
            return X if Bt is None else (Bt @ X.T).T

        out = []
        for k in self._carried:
            ic, ia = self._centres[k], np.array([self._index[k]])
            z = np.zeros((2, 1))
            out += [
                (ic, mesh, -on_mesh(c["dF_de"][k, :2]), -on_mesh(c["dF_dedot"][k, :2])),
                (mesh, ic, -on_mesh(c["dQ_dc"][k, :2]).T, -on_mesh(c["dQ_dcd"][k, :2]).T),
                (ic, ic, -c["dF_dc"][k, :2, :2], -c["dF_dcd"][k, :2, :2]),
                (ic, ia, z, -c["dF_domega"][k, :2, None]),
                (ia, ic, -c["dtau_dc"][k, None, :2], -c["dtau_dcd"][k, None, :2]),
            ]
        return out + self._spatial_blocks(view, r)

    def _spatial_blocks(self, view: SystemView, r: ContactResult) -> list:
        """Dense blocks ``(rows, cols, K, C)`` of ``−∂/∂(q, v)`` that couple spatial wheels'
        bodies to the mesh and to themselves (:meth:`WheelBodies.belt_blocks`, the mesh rows
        and columns through the pairs' shape functions and ``B``)."""
        k_ = r.pairs
        if not self._bodies.spatial or not k_["idx"][0].size:
            return []
        ie, ip, ik = k_["idx"]
        c, cd, a, R, _ = k_["wheel"]
        law, d, nc = self.law, self.dim, self.mesh.n_coordinates
        B = view.mesh_B_dense()

        def on_mesh(X, dofs, S, rows):  # Σ_pairs Sᵀ X (m, 3, n) -> (rows, n), through B
            n = X.shape[2]
            vals = S[:, :, None, None] * X[:, None, :d, :]  # (m, ns, d, n): dofs (s, i)
            at = (dofs.reshape(-1, 1) * n + np.arange(n)).ravel()
            out = np.bincount(at, weights=vals.ravel(), minlength=nc * n).reshape(nc, n)
            return out[rows] if B is None else B[:, rows].T @ out

        def touched(dofs):  # the system's mesh coordinates the pairs' elements depend on
            e = np.unique(dofs)
            return e if B is None else np.flatnonzero(np.any(B[e] != 0.0, axis=0))

        out = []
        for k in self._bodies.spatial:
            sel = np.flatnonzero(ik == k)
            if not sel.size:
                continue
            e_, p_ = ie[sel], ip[sel]
            Fa = belt_pair_axis_jacobian(k_["p"], k_["pd"], c, cd, a, R, k_["W"], self.area,
                                         e_, p_, ik[sel], law.stiffness, law.damping, law.mu,
                                         law.slope)
            pts = np.stack([k_["p"][e_, p_], k_["pd"][e_, p_]])
            Jq, Jv, Hq, Hv, Bq, Bv = self._bodies.belt_blocks(
                k, k_["bodies"][k], pts, k_["Fp"][sel], k_["Fpd"][sel], Fa, k_["f"][e_, p_, k])
            dofs, S, idx = self.dof_map[e_], self.S[e_, p_], self._bodies.index[k]
            Hq, Hv = (np.swapaxes(H, 1, 2) for H in (Hq, Hv))
            rows = touched(dofs)  # only these rows and columns couple to the wheel
            mesh = view.mesh_slice.start + rows
            out += [
                (mesh, idx, -on_mesh(Jq, dofs, S, rows), -on_mesh(Jv, dofs, S, rows)),
                (idx, mesh, -on_mesh(Hq, dofs, S, rows).T, -on_mesh(Hv, dofs, S, rows).T),
                (idx, idx, -Bq, -Bv),
            ]
        return out

    # -- geometry of the point set -----------------------------------------------------------------
    def _points(self, e: np.ndarray, edot: np.ndarray) -> np.ndarray:
        """Contact points and velocities ``(2, n_el, n_pts, 3)`` of mesh coordinates and
        velocities ``(n_coordinates,)`` (planar meshes padded with z = 0)."""
        return belt_points(np.ascontiguousarray(e, dtype=float),
                           np.ascontiguousarray(edot, dtype=float), self.S, self.dof_map)

    def _wheel_state(self, omega: np.ndarray, centres, frames=None):
        """``c, ċ, a, R, w`` and the wheels' rates: ``omega (n_wheels,)`` about the fixed axes,
        or, with ``frames = (a, W)``, the axes and velocity gradients ``W (n_wheels, 3, 3)``."""
        n = len(self.wheels)
        c, cd = (np.ascontiguousarray(x, dtype=float).reshape(n, 3) for x in centres)
        if frames is None:
            return (c, cd, self._axes, self._radii, self._widths,
                    np.asarray(omega, dtype=float).reshape(-1))
        a, W = (np.ascontiguousarray(x, dtype=float) for x in frames)
        return c, cd, a.reshape(n, 3), self._radii, self._widths, W.reshape(n, 3, 3)

    def evaluate(
        self,
        t: float,
        e: np.ndarray,
        edot: np.ndarray,
        omega: np.ndarray,
        jacobian: bool = False,
        centres: tuple[np.ndarray, np.ndarray] = None,
        frames: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> ContactResult:
        """Contact forces at time ``t``.

        Parameters
        ----------
        t : float
            Time [s] (rotor centre motions).
        e, edot : ndarray (n_coordinates,)
            Mesh coordinates and velocities.
        omega : ndarray (n_wheels,)
            Angular velocities of the wheels about their axes [rad/s].
        jacobian : bool
            Also return the exact derivatives.
        centres : (ndarray (n_wheels, 3), ndarray (n_wheels, 3))
            Wheel centres and their velocities [m, m/s].
        frames : (ndarray (n_wheels, 3), ndarray (n_wheels, 3, 3)) or None
            Axes and velocity gradients ``W`` [1/s] of wheels that turn in space (spatial
            bodies: ``W = Ȧ Aᵀ``; ``omega`` is then only reported); None: the fixed axes and
            ``W = ω [a]ₓ``.
        """
        if centres is None:
            raise SolverError("BeltContact.evaluate: the wheel centres and velocities are needed")
        om = np.asarray(omega, dtype=float).reshape(-1)
        if om.shape != (len(self.wheels),):
            raise SolverError(f"BeltContact: omega must have {len(self.wheels)} values")
        wheel = self._wheel_state(om, centres, frames)
        c, cd, a, _, _, om = wheel
        # The Newton matrix is built at the state whose residual was just evaluated: the pair
        # forces and their sums of that call are reused (the same inputs to the last bit, the
        # same numbers).
        law = self.law
        key = state_key(e, edot, om, c, cd, a,
                        params=(law.stiffness, law.damping, law.mu, law.slope))
        hit = self._last
        if hit is None or hit[0] != key:
            hit = self._forces_at(key, e, edot, wheel)
        return self._result(hit, jacobian)

    def _forces_at(self, key, e, edot, wheel) -> tuple:
        """Points, pair forces and their sums (:func:`~solver.contact._belt_jit.belt_forces`)
        at mesh state ``e, edot`` and wheel state ``wheel`` (:meth:`_wheel_state`), kept as the
        last evaluation under ``key``: ``(key, points, wheel, pairs, sums)``."""
        c, cd, a, R, w, om = wheel
        pts = self._points(e, edot)
        k = self._pairs(pts[0], pts[1], c, cd, a, R, w, om, False)
        # the cached dof map: Mesh.dof_map is recomputed per access
        sums = belt_forces(k["f"], k["wv"], k["rho"], k["a"], k["n"], self.S, self.dof_map,
                           self.mesh.n_coordinates, self.dim)
        self._last = (key, pts, wheel, k, sums)
        return self._last

    def _pairs(self, p, pd, c, cd, a, R, w, om, jacobian, forces=None):
        """Per (element, point, pulley) forces and, on the active pairs, their derivatives
        ``Fp = ∂f/∂p``, ``Fpd = ∂f/∂ṗ`` ``(m, 3, 3)`` with the axis matrices ``ax = [a]ₓ`` and the
        pair indices ``idx`` (C order): the compiled kernels of :mod:`solver.contact._belt_jit`.
        ``forces``: this call's pair forces from an earlier call at the same inputs (a new dict
        is returned; that one is not modified)."""
        law = self.law
        args = (np.ascontiguousarray(p), np.ascontiguousarray(pd), c, cd, a, R)
        lw = (law.stiffness, law.damping, law.mu, law.slope)
        out = forces
        if out is None:
            W = om if np.ndim(om) == 3 else om[:, None, None] * self._skew  # ω [a]ₓ, fixed axes
            f, pn, slip, wv, n, rho, active = belt_pairs(*args, w, W, self.area, *lw)
            out = {"f": f, "pn": pn, "slip": slip, "wv": wv, "n": n, "rho": rho, "a": a,
                   "W": W, "active": active}
        if jacobian:
            idx, Fp, Fpd, ax = belt_pair_jacobian(*args, out["W"], self.area, out["active"], *lw)
            out = {**out, "Fp": Fp, "Fpd": Fpd, "ax": ax, "idx": tuple(idx)}
        return out

    def _result(self, hit: tuple, jacobian: bool) -> ContactResult:
        """The :class:`ContactResult` of an evaluation (:meth:`_forces_at`) and, with
        ``jacobian``, the active pairs' derivatives summed onto the mesh coordinates and per wheel
        (:meth:`_assemble_jacobian`)."""
        _, (pp, ppd), wheel, k, (force, Q, torque, tang, wheel_force) = hit
        c, cd, a, R, w, om = wheel
        if jacobian:
            k = self._pairs(pp, ppd, c, cd, a, R, w, om, True, forces=k)
        k = {**k, "p": pp, "pd": ppd, "wheel": (c, cd, a, R, w)}
        res = dict(points=pp[..., : self.dim], force=force, pressure=k["pn"], slip=k["slip"],
                   Q=Q, torque=torque, tangential=tang, wheel_force=wheel_force, pairs=k)
        if jacobian:
            res.update(self._assemble_jacobian(k))
        return ContactResult(**res)

    def _block_pattern(self, uel: np.ndarray) -> tuple[sp.csr_matrix, np.ndarray]:
        """CSR template (zero data) of the union of the element blocks of the elements ``uel``
        (sorted, unique) and the data position of every block entry ``(len(uel), nn²)``.

        Cached for the last few active-element sets: the set is constant over the Newton
        iterations of a step and changes only when contact points enter or leave an element, so
        the per-call cost is the compiled scatter into these positions instead of a COO → CSR
        conversion (a sort).
        """
        key = uel.tobytes()
        hit = self._patterns.get(key)
        if hit is not None:
            return hit
        nc = self.mesh.n_coordinates
        dofs = self.dof_map[uel]
        nn = dofs.shape[1]
        lin = (dofs[:, :, None] * nc + dofs[:, None, :]).reshape(len(uel), nn * nn)
        uniq, inv = np.unique(lin, return_inverse=True)
        indptr = np.zeros(nc + 1, dtype=np.intp)
        np.cumsum(np.bincount(uniq // nc, minlength=nc), out=indptr[1:])
        indices = (uniq % nc).astype(np.int32)
        # a canonical template: per call only its data changes (scipy's constructor re-checks
        # the format, ≈0.1 ms per matrix on these small drives)
        tmpl = sp.csr_matrix((np.zeros(indices.size), indices, indptr), shape=(nc, nc))
        tmpl.has_canonical_format = True
        hit = (tmpl, inv.reshape(lin.shape))
        if len(self._patterns) >= 4:  # a few sets: belts entering/leaving on several pulleys
            self._patterns.pop(next(iter(self._patterns)))
        self._patterns[key] = hit
        return hit

    def _assemble_jacobian(self, k) -> dict:
        """Scatter the active-pair derivatives onto the mesh coordinates.

        One compiled pass (:func:`~solver.contact._belt_jit.belt_jacobian`) over the active pairs
        adds each pair's ``S_pᵀ F_p S_p`` into the data of the cached CSR pattern of the active
        elements (:meth:`_block_pattern`) and its rows ``Σ Sᵀ G`` per wheel.
        """
        ie, ip, ik = k["idx"]
        # np.nonzero is C-ordered: ie is sorted, so the active elements are its run starts
        start = np.ones(ie.size, dtype=bool)
        np.not_equal(ie[1:], ie[:-1], out=start[1:])
        uel = ie[start]
        tmpl, pos = self._block_pattern(uel)
        centre = bool(getattr(self, "_carried", None))
        dK, dC, R, dtau_w, W = belt_jacobian(
            ie, ip, ik, k["Fp"], k["Fpd"], k["ax"], k["wv"], k["f"], self.S, self.dof_map, pos,
            tmpl.nnz, len(self.wheels), self.mesh.n_coordinates, self.dim, centre)
        out = dict(
            dQ_de=_on_pattern(tmpl, dK),
            dQ_dedot=_on_pattern(tmpl, dC),
            dQ_domega=R[:, 0].T,
            dtau_de=R[:, 1],
            dtau_dedot=R[:, 2],
            dtau_domega=np.diag(dtau_w),
        )
        if centre:
            out["centre"] = self._centre_jacobian(R, W)
        return out

    @staticmethod
    def _centre_jacobian(R: np.ndarray, W: np.ndarray) -> dict:
        """Derivatives with respect to the wheel centres (see :class:`ContactResult`) from the
        rows ``R`` and wheel sums ``W`` of :func:`~solver.contact._belt_jit.belt_jacobian`: with
        ``∂f/∂c = −∂f/∂p`` and ``∂f/∂ċ = −∂f/∂ṗ`` per pair, summed per wheel."""
        return dict(
            dQ_dc=R[:, 3:6],
            dQ_dcd=R[:, 6:9],
            dF_de=R[:, 9:12],
            dF_dedot=R[:, 12:15],
            dF_dc=W[:, :, 0:3],
            dF_dcd=W[:, :, 3:6],
            dF_domega=W[:, :, 6],
            dtau_dc=W[:, :, 7],
            dtau_dcd=W[:, :, 8],
        )


def _on_pattern(tmpl: sp.csr_matrix, data: np.ndarray) -> sp.csr_matrix:
    """The canonical CSR template ``tmpl`` with ``data``, sharing its index arrays (scipy's
    constructor re-checks the format at ≈10× the cost of the data here)."""
    return _csr(data, tmpl.indices, tmpl.indptr, tmpl.shape[0])


_csr = square_constructor("csr", canonical=True)
