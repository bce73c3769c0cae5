"""Chain pins on wheels: a sprocket's teeth, rollers and road wheels, acting at discrete points.

The points are markers (:class:`~solver.markers.MeshPoint` — e.g. the link ends of an ANCF
chain —, :class:`~solver.markers.BodyPoint` — the pins of a rigid-link chain); the wheels are
profiles carried by planar bodies (any body: a sprocket on a chassis, a road wheel on an arm):

* :class:`Roller` — a circle: a pin centre closer than ``radius`` to the wheel centre is pushed
  out, ``δ = R − |p − c|`` (the radius is the pin line's: rim plus the pin's offset);
* :class:`Sprocket` — ``teeth`` tooth gaps, each a circular arc (radius ``R_a``) that forms both
  flanks and the root, between teeth whose tips lie on the circle ``R_t``. The arc centres sit
  at ``R_c = R_s + R_a − r_p`` so a pin of radius ``r_p`` seats with its centre on the pitch
  radius ``R_s``. The pin centre's clearance to the tooth material (the disc ``R_t`` minus the
  gap discs) is ``max(|u| − R_t, R_a − |u − c_k|)`` for the nearest gap centre ``c_k``, so

.. math::

    δ = \\min(R_t + r_p - |p - c|,\\; |p - c - b_k| - (R_a - r_p)), \\qquad
    b_k = R_c\\,(\\cos ψ_k, \\sin ψ_k), \\quad ψ_k = θ + φ_0 + 2πk/N,

the first the tooth tip (convex: pushes outward), the second the gap's flanks and root
(concave: pushes towards the arc centre, so a pin under load rides up the driving flank).
Each pin–wheel pair is a point contact with the thesis's law (:class:`ContactLaw` in point
units: ``k`` [N/m], ``c_d`` [N·s/m], ``c_t`` [N·s/m]; Table II: 2e6 N/m, 5e3 N·s/m):

.. math::

    f_n = k δ + c_d \\dot δ \\;(δ > 0,\\ f_n > 0), \\quad
    v = \\dot p - \\dot c - ω\\, e_z × (p - c), \\quad \\dot δ = -n·v,

    f = f_n n - c_t h(σ)\\, v_t, \\quad σ = c_t |v_t| / (μ f_n),

on the pin at its centre; the wheel takes ``−f`` there (force on its centre, torque
``−(p − c) × f``). Both are evaluated for all pins × wheels at once, and the exact derivatives
with respect to the pins' and wheels' coordinates (the gap's curvature, the wheel's angle and the
rigid-body pins' rotation included) are returned as COO entries on the system coordinates.

On wheels of spatial bodies (:mod:`solver.contact.wheels`) the same law acts in the body's
frame: the pins' ``s = Aᵀ (p − r)`` and relative velocities ``Aᵀ (ṗ − ṙ − Ȧ s)``, their x–y
components on the profile about the body's origin (the teeth across its x–y plane), the force
``f = A (f_x, f_y, 0)`` on the pin and ``G(s)ᵀ(−f)`` on the body.

:class:`PinGround` puts the same points on a fixed ground half-plane (normal ``n``, through
``p₀``): ``δ = (p₀ − p)·n``, ``v = ṗ``, the same law, friction along the plane.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from solver.contact._pins_jit import (
    FIELDS,
    body_pin_kinematics,
    pin_add_forces,
    pin_ground_pairs,
    pin_ground_tangent,
    pin_wheel_pairs,
    pin_wheel_tangent,
)
from solver.contact.base import Contact, ContactLaw, state_key
from solver.contact.wheels import WheelBodies, reaction
from solver.errors import SolverError
from solver.items import SystemView
from solver.markers import BodyPoint, MeshPoint, kron_rows

__all__ = ["PinContact", "PinGround", "PinResult", "Roller", "Sprocket", "seat_phase"]

@dataclass(frozen=True)
class Roller:
    """A road wheel, idler or support roller: a circle of ``radius`` [m] about the origin of
    planar body ``body``, on which pin centres run (the rim plus the pins' offset from it)."""

    body: str
    radius: float

    teeth = 0
    # what pictures of the wheels read (solver.results.picture_outputs): a disc in the plane
    width, z, axis = math.inf, 0.0, (0.0, 0.0, 1.0)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.radius) and self.radius > 0):
            raise SolverError(f"roller {self.body!r}: radius must be positive, "
                              f"got {self.radius!r}")

    @property
    def reach(self) -> float:
        """Largest pin-centre distance from the wheel centre that touches [m]."""
        return self.radius


@dataclass(frozen=True)
class Sprocket:
    """A toothed wheel of planar body ``body`` (see the module docstring for the profile).

    Parameters
    ----------
    body : str
    pitch_radius : float
        ``R_s`` [m]: radius of a pin centre seated at the root of a gap.
    teeth : int
        ``N`` (>= 3).
    pin_radius : float
        ``r_p`` [m].
    tip_radius : float
        ``R_t`` [m]: the teeth's addendum circle.
    arc_radius : float
        ``R_a`` [m]: radius of the gap arc (flanks and root), > ``r_p``.
    phase : float
        ``φ₀`` [rad]: angle of the first gap centre in the body frame.
    """

    body: str
    pitch_radius: float
    teeth: int
    pin_radius: float
    tip_radius: float
    arc_radius: float
    phase: float = 0.0

    width, z, axis = math.inf, 0.0, (0.0, 0.0, 1.0)  # as Roller

    def __post_init__(self) -> None:
        who = f"sprocket {self.body!r}"
        for key in ("pitch_radius", "pin_radius", "tip_radius", "arc_radius"):
            v = float(getattr(self, key))
            if not (math.isfinite(v) and v > 0):
                raise SolverError(f"{who}: {key} must be positive [m], got {v!r}")
            object.__setattr__(self, key, v)
        if int(self.teeth) != self.teeth or self.teeth < 3:
            raise SolverError(f"{who}: teeth must be an integer >= 3, got {self.teeth!r}")
        object.__setattr__(self, "teeth", int(self.teeth))
        if not math.isfinite(self.phase):
            raise SolverError(f"{who}: phase must be finite [rad], got {self.phase!r}")
        Rc, Ra, Rt = self.arc_centre, self.arc_radius, self.tip_radius
        if not Ra > self.pin_radius:
            raise SolverError(f"{who}: arc_radius {Ra:g} m must exceed the pin radius "
                              f"{self.pin_radius:g} m (the gap holds the pin)")
        if not Rc - Ra < Rt < Rc + Ra:
            raise SolverError(f"{who}: tip_radius {Rt:g} m must lie between the gap's root "
                              f"{Rc - Ra:.4g} m and top {Rc + Ra:.4g} m (gaps open at the tips)")
        half = math.acos((Rc * Rc + Rt * Rt - Ra * Ra) / (2.0 * Rc * Rt))
        if not half < math.pi / self.teeth:
            raise SolverError(f"{who}: the gaps ({2 * half:.4g} rad wide at the tips) leave no "
                              f"tooth between them ({2 * math.pi / self.teeth:.4g} rad apart)")

    @property
    def radius(self) -> float:
        """The outline drawn in pictures: the tip circle ``R_t`` [m]."""
        return self.tip_radius

    @property
    def arc_centre(self) -> float:
        """``R_c = R_s + R_a − r_p`` [m]: radius of the gap arcs' centres."""
        return self.pitch_radius + self.arc_radius - self.pin_radius

    @property
    def reach(self) -> float:
        """Largest pin-centre distance from the wheel centre that touches (the tips) [m]."""
        return self.tip_radius + self.pin_radius

    @property
    def chord(self) -> float:
        """Distance between pins seated in neighbouring gaps [m]: the chain pitch that fits."""
        return 2.0 * self.pitch_radius * math.sin(math.pi / self.teeth)

    @property
    def flank_travel(self) -> float:
        """How far a pin centre can move along the gap (tangentially, from the root) before its
        contact point reaches the tip [m]: the play that absorbs a pitch mismatch."""
        Rc, Ra, Rt = self.arc_centre, self.arc_radius, self.tip_radius
        cos_b = (Rc * Rc + Ra * Ra - Rt * Rt) / (2.0 * Rc * Ra)
        return (Ra - self.pin_radius) * math.sqrt(max(0.0, 1.0 - cos_b * cos_b))

    def check_pitch(self, pitch: float, who: str) -> None:
        """Refuse a chain of ``pitch`` [m] whose pins drift off the teeth: over half a turn
        (``N // 2`` pins) the drift ``|pitch − chord|`` adds up past the flank travel."""
        drift = (self.teeth // 2) * abs(pitch - self.chord)
        if not drift <= self.flank_travel:
            raise SolverError(
                f"{who}: chain pitch {pitch:.6g} m does not fit {self.teeth} teeth on pitch "
                f"radius {self.pitch_radius:.6g} m (tooth chord {self.chord:.6g} m): "
                f"{self.teeth // 2} pins drift {drift:.3g} m, more than the "
                f"{self.flank_travel:.3g} m a pin can ride on a flank"
            )


def seat_phase(teeth: int, angles: np.ndarray) -> float:
    """The gap phase ``φ₀`` [rad] that centres the gaps on pins at body-frame ``angles`` [rad]
    (the circular mean of ``N φ``): a sprocket assembled into its chain."""
    a = np.asarray(angles, dtype=float).ravel()
    if not a.size:
        return 0.0
    return float(np.angle(np.exp(1j * teeth * a).sum()) / teeth)


def _fields(out: np.ndarray, active: np.ndarray) -> dict:
    """The pair kernels' output as named views (:data:`~solver.contact._pins_jit.FIELDS`: per
    pair ``delta, vn, fn, slip``, the friction's ``sigma, h, g``, the scaled law ``k, c, ct``
    and the 2-vectors ``vt, f, n, v, d, W, b``) and the ``active`` mask."""
    out.setflags(write=False)  # the views inherit it: see PinContact._evaluate
    active.setflags(write=False)
    k = {key: out[..., i] if j == i + 1 else out[..., i:j] for key, (i, j) in FIELDS.items()}
    k["active"] = active
    return k


def _weights(weights, n: int, who: str) -> np.ndarray:
    """The pins' law scales ``(n,)``: ones, or ``weights`` checked finite and positive."""
    if weights is None:
        return np.ones(n)
    w = np.asarray(weights, dtype=float)
    if w.shape != (n,) or not np.isfinite(w).all() or (w <= 0).any():
        raise SolverError(f"{who}: weights must be {n} finite positive numbers, one per pin")
    return w


@dataclass(frozen=True)
class PinResult:
    """Contact state of the pins on the wheels.

    Attributes
    ----------
    points : ndarray (n_pins, 2)
        Pin centres [m].
    force : ndarray (n_pins, 2)
        Force of the wheels on each pin [N].
    penetration, normal_force, slip : ndarray (n_pins, n_wheels)
        ``δ`` [m] (negative: clear), ``f_n`` [N] (0 where inactive), ``|v_t|`` [m/s].
    torque : ndarray (n_wheels,)
        Torque of the pins on each wheel about its centre [N·m].
    wheel_force : ndarray (n_wheels, 2)
        Force of the pins on each wheel [N].
    total : ndarray (2,)
        Resultant force of the wheels on the pins [N].
    """

    points: np.ndarray
    force: np.ndarray
    penetration: np.ndarray
    normal_force: np.ndarray
    slip: np.ndarray
    torque: np.ndarray
    wheel_force: np.ndarray
    total: np.ndarray


class PinContact(Contact):
    """Point contacts of chain pins with sprockets and rollers carried by planar (or spatial)
    bodies.

    Parameters
    ----------
    points : sequence of marker
        The pins: :class:`~solver.markers.MeshPoint` (planar mesh) or
        :class:`~solver.markers.BodyPoint`; each pin once (two link ends joined by a pin are
        one point).
    wheels : sequence of Sprocket or Roller
        Profiles of planar bodies (``x, y, θ``) or, all of them, of spatial bodies.
    law : ContactLaw
        Point units: ``stiffness`` [N/m], ``damping`` [N·s/m], ``slope`` [N·s/m], ``mu``.
    pitch : float or None
        The chain's pitch [m] (pin to pin); checked against every sprocket's teeth
        (:meth:`Sprocket.check_pitch`). None: not checked.
    name : str
    weights : (n_pins,) array_like or None
        Positive scale of the law at each pin (``k, c_d, c_t`` times it: a quadrature weight
        when the points sample a distributed law); None: 1.
    """

    def __init__(self, points, wheels, law: ContactLaw | None = None,
                 pitch: float | None = None, name: str = "pins", weights=None) -> None:
        who = self._set_pins(points, law, name, weights)
        self.wheels = tuple(wheels)
        if not self.wheels or not all(isinstance(w, (Sprocket, Roller)) for w in self.wheels):
            raise SolverError(f"{who}: wheels must be a non-empty sequence of Sprocket or Roller")
        if pitch is not None:
            if not (math.isfinite(pitch) and pitch > 0):
                raise SolverError(f"{who}: pitch must be positive [m], got {pitch!r}")
            for w in self.wheels:
                if isinstance(w, Sprocket):
                    w.check_pitch(float(pitch), f"{who}: wheel {w.body!r}")
        ws = self.wheels
        self._teeth = np.array([w.teeth for w in ws], dtype=float)
        self._reach = np.array([w.reach for w in ws])
        self._rc = np.array([getattr(w, "arc_centre", 0.0) for w in ws])
        self._free = np.array([w.arc_radius - w.pin_radius if w.teeth else 0.0 for w in ws])
        self._phase = np.array([getattr(w, "phase", 0.0) for w in ws])

    def _set_pins(self, points, law: ContactLaw | None, name: str, weights) -> str:
        """Name, law, pins (checked) and their weights of a pin contact; returns the name for
        the messages."""
        self.name, self.law = name, ContactLaw() if law is None else law
        self.points = tuple(points)
        who = f"contact {name!r}"
        if not self.points:
            raise SolverError(f"{who}: no pins")
        self.weights = _weights(weights, len(self.points), who)
        bad = [p for p in self.points if not isinstance(p, (MeshPoint, BodyPoint))]
        if bad:
            raise SolverError(f"{who}: a pin is a MeshPoint or a BodyPoint, got {bad[0]!r}")
        return who

    # -- binding: the pins' and wheels' coordinates ---------------------------------------------
    def bind(self, view: SystemView) -> None:
        """Resolve the wheels' bodies and the pins' coordinates: per pin the system coordinates
        it depends on (``cols (n_pins, w)``) and, for mesh pins, the constant lift ``S B`` onto
        them (``p = S e``, ``e = B q + b``); body pins follow their bodies' ``x, y, θ``."""
        who = f"contact {self.name!r}"
        self._last = None  # (inputs' state_key, last _evaluate): a new binding starts afresh
        self._bodies = WheelBodies(view, [w.body for w in self.wheels],
                                   np.zeros((len(self.wheels), 3)),
                                   np.tile([0.0, 0.0, 1.0], (len(self.wheels), 1)), who)
        self._spatial = bool(self._bodies.spatial)
        if self._spatial and self._bodies.planar:
            raise SolverError(f"{who}: the wheels of one pin table are all planar or all "
                              "spatial bodies")
        self._wheel_idx = np.array([] if self._spatial else self._bodies.index,
                                   dtype=np.intp).reshape(-1, 3)  # (0, 3) on the ground
        mesh = [k for k, p in enumerate(self.points) if isinstance(p, MeshPoint)]
        body = [k for k, p in enumerate(self.points) if isinstance(p, BodyPoint)]
        if self._spatial and (body or view.part(self.points[mesh[0]].part).model.mesh.element.dim
                              != 3):
            raise SolverError(f"{who}: pins on spatial wheels are points of a 3-D mesh")
        self._mesh_pins, self._body_pins = np.array(mesh, int), np.array(body, int)
        nr = 3 if self._spatial else 2  # the pins' components: in space, or in the x-y plane
        cm, Lm = self._mesh_lifts(view, mesh, who, nr) if mesh else (np.zeros((0, 1), int), None)
        width = max(cm.shape[1], 3 if body else 1)
        cols = np.zeros((len(self.points), width), dtype=np.intp)
        self._L0 = np.zeros((len(self.points), nr, width))
        if mesh:  # pad with the pin's first column: zero coefficients add nothing
            cols[mesh] = np.concatenate([cm, np.repeat(cm[:, :1], width - cm.shape[1], 1)], 1)
            self._L0[mesh, :, : cm.shape[1]] = Lm
        if body:
            idx = np.array([self._planar(view, self.points[k].body, who) for k in body])
            cols[body] = np.concatenate([idx, np.repeat(idx[:, :1], width - 3, 1)], 1)
            self._body_idx = idx
            self._body_s = np.array([self.points[k].s for k in body], dtype=float)
            self._L0[body, 0, 0] = self._L0[body, 1, 1] = 1.0
        self._cols, self._width = cols, width
        self._slot = np.full(len(self.points), -1, dtype=np.intp)  # pin -> its _body_idx row
        self._slot[body] = np.arange(len(body))
        if not body:
            self._body_idx = np.zeros((0, 3), dtype=np.intp)

    @staticmethod
    def _planar(view: SystemView, body: str, who: str) -> np.ndarray:
        b = view.body(body, who)
        if getattr(b, "angle_index", None) != 2 or b.n_coordinates != 3:
            raise SolverError(f"{who}: body {body!r} is not a planar body")
        return np.asarray(view.body_index[body], dtype=np.intp)

    def _mesh_lifts(self, view: SystemView, pins: list, who: str, nr: int = 2):
        """``S (nr m, n_e)`` with ``p = S e`` (``nr = 2``: the pins' x–y components, a 3-D
        mesh's pins acting in the planar wheels' plane, the teeth being wide; 3 on spatial
        wheels), and per pin its nonzero columns of ``S B`` (on the system coordinates) and their
        dense ``(nr, w)`` values. All pins are on one part."""
        part = {self.points[k].part for k in pins}
        if len(part) > 1:
            raise SolverError(f"{who}: mesh pins on several parts {sorted(part)}: one table "
                              "per part")
        if view.model is None:
            raise SolverError(f"{who}: mesh pins need a mesh in the system")
        view = self._view = view.part(part.pop())
        model = view.model
        d = model.mesh.element.dim
        rows, cols, vals = [], [], []
        for i, k in enumerate(pins):
            pt = self.points[k]
            if not 0 <= pt.element < model.mesh.n_elements:
                raise SolverError(f"{who}: pin {k} names element {pt.element} of "
                                  f"{model.mesh.n_elements}")
            # rows x, y of the position: interleaved components (x, y[, z]) per shape function
            S = kron_rows(view.fixed_shape(pt.element, pt.x, 0), d)[:nr]
            r = view.element_rows(pt.element)
            rows.append(np.repeat(nr * i + np.arange(nr), r.size))
            cols.append(np.tile(r, nr))
            vals.append(S.ravel())
        n_e = model.B.shape[0]
        self._S = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows),
                                np.concatenate(cols))), shape=(nr * len(pins), n_e))
        SB = sp.csr_matrix(self._S @ model.B)
        SB.eliminate_zeros()
        per = [np.unique(SB[nr * i : nr * i + nr].indices) for i in range(len(pins))]
        w = max(1, max(c.size for c in per))
        C = np.zeros((len(pins), w), dtype=np.intp)
        L = np.zeros((len(pins), nr, w))
        for i, c in enumerate(per):  # once, at assembly
            c = c if c.size else np.zeros(1, dtype=np.intp)
            C[i, : c.size], C[i, c.size :] = c, c[0]
            L[i, :, : c.size] = SB[nr * i : nr * i + nr][:, c].toarray()
        return C + view.mesh_slice.start, L

    # -- kinematics ------------------------------------------------------------------------------
    def _pins(self, view: SystemView, t: float, x: np.ndarray, xd: np.ndarray):
        """Pin centres and velocities ``(n_pins, 2)`` and the lifts ``∂p/∂x[cols]``
        ``(n_pins, 2, w)`` at full coordinates ``x``, velocities ``xd``."""
        nr = self._L0.shape[1]
        P, Pd, L = np.zeros((len(self.points), nr)), np.zeros((len(self.points), nr)), self._L0
        if self._mesh_pins.size:
            e, ed = self._view.mesh_state(t, x, xd)
            P[self._mesh_pins] = (self._S @ e).reshape(-1, nr)
            Pd[self._mesh_pins] = (self._S @ ed).reshape(-1, nr)
        if self._body_pins.size:
            L = L.copy()
            body_pin_kinematics(x, xd, self._body_idx, self._body_s, self._body_pins, P, Pd, L)
        return P, Pd, L

    def _pairs(self, P, Pd, x, xd) -> dict:
        """Per (pin, wheel): the active feature (tip/rim or gap), penetration, normal, relative
        velocity, forces (:func:`~solver.contact._pins_jit.pin_wheel_pairs`); arrays
        ``(n_pins, n_wheels, ...)`` and the wheels' rates ``om``."""
        if self._spatial:
            return self._spatial_pairs(P, Pd, x, xd)
        iw, law = self._wheel_idx, self.law
        om = xd[iw[:, 2]]
        om.setflags(write=False)
        out, active = pin_wheel_pairs(
            P, Pd, x[iw[:, :2]], xd[iw[:, :2]], x[iw[:, 2]], om, self._reach, self._teeth,
            self._rc, self._free, self._phase, self.weights, law.stiffness, law.damping,
            law.slope, law.mu)
        return dict(_fields(out, active), om=om)

    def _spatial_pairs(self, P, Pd, x, xd) -> dict:
        """The planar law of each spatial wheel in its body's frame
        (:meth:`~solver.contact.wheels.WheelBodies.pin_frame`): per wheel the kernels' fields
        (``local``), the body state (``bodies``), and over all wheels the force on the pins
        ``f = A E f_l`` ``(n_pins, n_wheels, 3)``, ``delta, fn, slip, k, active`` ``(n_pins,
        n_wheels)``; ``Pd`` the pins' velocities."""
        law, z2, z1 = self.law, np.zeros((1, 2)), np.zeros(1)
        local, bodies = [], []
        f = np.zeros((P.shape[0], len(self.wheels), 3))
        for k in range(len(self.wheels)):
            b = self._bodies.body_state(k, x, xd)
            s, sig = self._bodies.pin_frame(k, b, P, Pd)
            one = slice(k, k + 1)
            out, active = pin_wheel_pairs(
                np.ascontiguousarray(s[:, :2]), np.ascontiguousarray(sig[:, :2]), z2, z2, z1,
                z1, self._reach[one], self._teeth[one], self._rc[one], self._free[one],
                self._phase[one], self.weights, law.stiffness, law.damping, law.slope, law.mu)
            local.append(_fields(out, active))
            bodies.append(b)
            f[:, k] = local[-1]["f"][:, 0] @ b[1][:, :2].T
        f.setflags(write=False)
        out = {key: np.concatenate([fl[key] for fl in local], axis=1)
               for key in ("delta", "fn", "slip", "k", "active")}
        return dict(out, local=local, bodies=bodies, f=f, Pd=Pd)

    def _spatial_result(self, P, k) -> PinResult:
        """:class:`PinResult` of pins on spatial wheels (3-D forces; torques about the
        wheels' axes ``w``)."""
        f = k["f"]
        tau = np.array([b[1][:, 2] @ np.cross(P - b[0], -f[:, j]).sum(axis=0)
                        for j, b in enumerate(k["bodies"])])
        return PinResult(points=P, force=f.sum(axis=1), penetration=k["delta"],
                         normal_force=k["fn"], slip=k["slip"], torque=tau,
                         wheel_force=-f.sum(axis=0), total=f.sum(axis=(0, 1)))

    def _spatial_tangent(self, P, L, k):
        """COO ``(rows, cols, K, C)`` of pins on spatial wheels: the planar law's ``∂f_l`` of
        each active pair (:func:`~solver.contact._pins_jit.pin_wheel_tangent` in the body's
        frame, unit lifts) through :meth:`~solver.contact.wheels.WheelBodies.pin_blocks`."""
        n, w = P.shape[0], L.shape[2]
        unit = np.broadcast_to(np.eye(2), (n, 2, 2)).copy()
        none, no_body = np.full(n, -1, dtype=np.intp), np.zeros((0, 3), dtype=np.intp)
        out = []
        for j, (fl, b) in enumerate(zip(k["local"], k["bodies"], strict=True)):
            ip = np.flatnonzero(fl["active"][:, 0])
            if not ip.size:
                continue
            Kl, Cl = pin_wheel_tangent(
                ip, np.zeros(ip.size, dtype=np.intp),
                *(fl[key] for key in ("d", "W", "r", "s", "b", "n", "v", "vn", "fn", "f", "k",
                                      "c", "ct", "h", "g", "sigma", "vt")),
                np.zeros(1), self.law.mu, unit, none, no_body, np.zeros(1))
            Kz, Cz = self._bodies.pin_blocks(j, b, P[ip], k["Pd"][ip], fl["f"][ip, 0],
                                             -Kl[:, :2, :2], -Cl[:, :2, :2])
            Lz = np.zeros((ip.size, 15, w + 12))
            Lz[:, :3, :w], Lz[:, 3:, w:] = L[ip], np.eye(12)
            LzT = np.swapaxes(Lz, 1, 2)
            cols = np.concatenate([self._cols[ip], np.tile(self._bodies.index[j],
                                                           (ip.size, 1))], axis=1)
            out.append(self._coo(cols, -LzT @ Kz @ Lz, -LzT @ Cz @ Lz))
        if not out:
            return (np.zeros(0, np.intp),) * 2 + (np.zeros(0),) * 2
        return tuple(np.concatenate(x) for x in zip(*out, strict=True))

    def _evaluate(self, view, t, x, xd):
        """``(P, L, pairs)`` at ``(t, x, xd)``: the last call's when its inputs are the same to
        the last bit (the tangent is built at the state whose forces were just evaluated). The
        kept arrays are read-only: a caller cannot change what the next call returns."""
        law = self.law
        key = state_key(t, x, xd, params=(law.stiffness, law.damping, law.mu, law.slope))
        if self._last is None or self._last[0] != key:
            P, Pd, L = self._pins(view, t, x, xd)
            P.setflags(write=False)
            L.setflags(write=False)
            self._last = (key, (P, L, self._pairs(P, Pd, x, xd)))  # _fields: read-only too
        return self._last[1]

    # -- the force-item protocol -----------------------------------------------------------------
    def state(self, view: SystemView, t: float, q: np.ndarray, v: np.ndarray,
              jacobian: bool = False) -> PinResult:
        """The :class:`PinResult` at full coordinates ``(t, q, v)``."""
        P, _, k = self._evaluate(view, t, q, v)
        if self._spatial:
            return self._spatial_result(P, k)
        f, d = k["f"], k["d"]
        tau = (d[..., 1] * f[..., 0] - d[..., 0] * f[..., 1]).sum(axis=0)
        return PinResult(points=P, force=f.sum(axis=1), penetration=k["delta"],
                         normal_force=k["fn"], slip=k["slip"], torque=tau,
                         wheel_force=-f.sum(axis=0), total=f.sum(axis=(0, 1)))

    def energy(self, view: SystemView, t: float, q: np.ndarray) -> tuple[float, float]:
        """``(½ Σ k w δ₊², 0)`` [J] over the pin–wheel (or pin–ground) pairs, ``w`` the pins'
        weights: the penalty springs' stored energy (elastic), whose negative gradient is the
        normal force with the damper off (``n = −∂δ/∂p`` on either feature); damper and
        friction store nothing."""
        z = np.zeros_like(q)
        k = self._evaluate(view, t, q, z)[2]
        # k["k"]: the law's stiffness times each pin's weight
        return 0.5 * float((k["k"] * np.maximum(k["delta"], 0.0) ** 2).sum()), 0.0

    def add_forces(self, view, t, q, v, Q) -> None:
        """``Lᵀ f`` on the pins' coordinates, ``−Σ f`` and the torques on the wheels'
        (:func:`~solver.contact._pins_jit.pin_add_forces`)."""
        P, L, k = self._evaluate(view, t, q, v)
        if self._spatial:  # Lᵀ f on the pins, G(s)ᵀ (−f) on the wheels' bodies
            np.add.at(Q, self._cols, np.einsum("pij,pi->pj", L, k["f"].sum(axis=1)))
            for j, b in enumerate(k["bodies"]):
                Q[self._bodies.index[j]] += reaction((P - b[0]) @ b[1], k["f"][:, j])
            return
        pin_add_forces(Q, self._cols, L, k["f"], k["d"], self._wheel_idx)

    def tangent_entries(self, view, t, q, v):
        """``K = −∂Q/∂q``, ``C = −∂Q/∂v`` of the active pairs as COO entries: each pair's
        ``(5, 5)`` derivatives in ``(p, c, θ)`` and ``(ṗ, ċ, ω)`` lifted onto the pin's and the
        wheel's coordinates, with the rotation terms of body pins (``∂ṗ/∂θ``, ``∂Lᵀ/∂θ f``):
        :func:`~solver.contact._pins_jit.pin_wheel_tangent` (spatial wheels:
        :meth:`_spatial_tangent`)."""
        P, L, k = self._evaluate(view, t, q, v)
        if self._spatial:
            return self._spatial_tangent(P, L, k)
        ip, iw = np.nonzero(k["active"])
        if not ip.size:
            return (np.zeros(0, np.intp),) * 2 + (np.zeros(0),) * 2
        Kl, Cl = pin_wheel_tangent(
            ip, iw, *(k[key] for key in ("d", "W", "r", "s", "b", "n", "v", "vn", "fn", "f", "k",
                                         "c", "ct", "h", "g", "sigma", "vt", "om")),
            self.law.mu, L, self._slot, self._body_idx, v)
        cols = np.concatenate([self._cols[ip], self._wheel_idx[iw]], axis=1)
        return self._coo(cols, Kl, Cl)

    @staticmethod
    def _coo(cols: np.ndarray, Kl: np.ndarray, Cl: np.ndarray) -> tuple:
        """COO ``(rows, cols, K, C)`` of per-pair blocks ``(m, n, n)`` on columns ``(m, n)``."""
        n = cols.shape[1]
        return (np.repeat(cols, n, axis=1).ravel(), np.tile(cols, (1, n)).ravel(),
                Kl.ravel(), Cl.ravel())


class PinGround(PinContact):
    """Chain pins (mesh or rigid-body points) on a fixed ground half-plane, with the pin law.

    Parameters
    ----------
    points : sequence of marker
        As :class:`PinContact`.
    law : ContactLaw
        Point units, as :class:`PinContact`.
    normal : (2,) array_like
        Outward normal of the ground (normalised here); default ``(0, 1)``.
    point : (2,) array_like
        A point of the ground surface [m]; default the origin.
    name : str
    weights : (n_pins,) array_like or None
        As :class:`PinContact`.
    """

    def __init__(self, points, law: ContactLaw | None = None, normal=(0.0, 1.0),
                 point=(0.0, 0.0), name: str = "pin_ground", weights=None) -> None:
        who = self._set_pins(points, law, name, weights)
        self.wheels = ()
        n, p0 = np.asarray(normal, dtype=float), np.asarray(point, dtype=float)
        if n.shape != (2,) or p0.shape != (2,) or not np.isfinite([*n, *p0]).all() \
                or np.linalg.norm(n) == 0:
            raise SolverError(f"{who}: normal and point must be finite 2-vectors, normal nonzero")
        self.normal, self.point = n / np.linalg.norm(n), p0

    def _pairs(self, P, Pd, x, xd) -> dict:
        """Per pin (one column, the plane): penetration, normal force, slip, force
        (:func:`~solver.contact._pins_jit.pin_ground_pairs`)."""
        law = self.law
        return _fields(*pin_ground_pairs(P, Pd, self.point, self.normal, self.weights,
                                         law.stiffness, law.damping, law.slope, law.mu))

    def state(self, view: SystemView, t: float, q: np.ndarray, v: np.ndarray,
              jacobian: bool = False) -> PinResult:
        """The :class:`PinResult` (one "wheel": the ground, which takes no torque)."""
        P, _, k = self._evaluate(view, t, q, v)
        f = k["f"]
        return PinResult(points=P, force=f.sum(axis=1), penetration=k["delta"],
                         normal_force=k["fn"], slip=k["slip"], torque=np.zeros(1),
                         wheel_force=-f.sum(axis=0), total=f.sum(axis=(0, 1)))

    def add_forces(self, view, t, q, v, Q) -> None:
        """``Lᵀ f`` on the pins' coordinates (the ground takes the reaction)."""
        _, L, k = self._evaluate(view, t, q, v)
        pin_add_forces(Q, self._cols, L, k["f"], k["d"], self._wheel_idx)

    def tangent_entries(self, view, t, q, v):
        """``K = −Lᵀ ∂f/∂p L``, ``C = −Lᵀ ∂f/∂ṗ L`` of the active pins, with the body pins'
        rotation terms: :func:`~solver.contact._pins_jit.pin_ground_tangent`."""
        _, L, k = self._evaluate(view, t, q, v)
        ip = np.flatnonzero(k["active"][:, 0])
        if not ip.size:
            return (np.zeros(0, np.intp),) * 2 + (np.zeros(0),) * 2
        Kl, Cl = pin_ground_tangent(
            ip, self.normal, *(k[key] for key in ("k", "c", "ct", "h", "g", "sigma", "fn", "vn",
                                                  "vt", "f")),
            self.law.mu, L, self._slot, self._body_idx, v)
        return self._coo(self._cols[ip], Kl, Cl)
