"""A multibody system: a container of items — ANCF mesh, bodies, joints, force elements, contacts.

Full coordinates ``x = [q_mesh | free body coordinates | joint extras | driven coordinates]``:
the reduced mesh coordinates of an :class:`~solver.model.AncfModel` (its linear joints eliminated
once, ``e = B q + b(t)``), the bodies' own coordinates (:mod:`solver.bodies`), the
non-generalized coordinates of nonlinear joints (:mod:`solver.joints`, massless) and, last, the
body coordinates that drivers prescribe (:mod:`solver.drivers`). The drivers are linear
constraints and are eliminated once as well: ``x = T y + g(t)`` with ``T`` a selection (a driven
coordinate follows its master's coordinate, or nothing), so the system's coordinates are
``y = x[:n]`` and its constant mass matrix ``Tᵀ M_x T``. Items refer to each other only through
markers (:mod:`solver.markers`) and see the full coordinates through a
:class:`~solver.items.SystemView`:

* bodies give ``n_coordinates``, ``mass_matrix()``, ``initial()``, ``forces``, ``tangent`` in
  their own coordinates and the joints they carry themselves (``own_joints()``, e.g. the
  orthonormality of a spatial body's natural coordinates);
* joints give ``Φ(t, q) = 0`` rows with their Jacobian and ``∂(Φ_qᵀλ)/∂q`` for the index-3
  HHT / generalized-α integrators, one by one or, for a kind that groups them (the planar
  pins), all of a kind at once;
* force items — force elements (:mod:`solver.force_elements`) and contacts
  (:mod:`solver.contact`), any number of each — add generalized forces and their exact
  tangents, summed on one fixed sparsity pattern (or in place into dense arrays for the small
  systems the integrators solve densely).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp

from solver.errors import DivergenceError, SolverError
from solver.items import ForceItem, SystemView, add_block, tangent_hooks
from solver.system import MechanicalSystem, motion_step

__all__ = ["MultibodySystem"]

#: What a body must provide (duck-typed: any class with these plugs in).
_BODY_API = ("name", "n_coordinates", "mass_matrix", "initial", "forces", "tangent")
#: What a force item (force element or contact) must provide.
_FORCE_API = ("name", "bind", "add_forces", "add_tangent_parts", "add_dense_tangent")
#: What a joint must provide.
_JOINT_API = ("n_extra", "n_equations", "initial_extra", "constraints", "jacobian",
              "force_jacobian")


def _check_api(item, api: tuple[str, ...], what: str) -> None:
    missing = [a for a in api if not hasattr(item, a)]
    if missing:
        raise SolverError(f"MultibodySystem: {item!r} is not a {what} (no {', '.join(missing)})")


class MultibodySystem(MechanicalSystem):
    """ANCF model, bodies, joints, force elements, contacts and drivers as one system.

    Parameters
    ----------
    model : AncfModel, sequence of AncfModel or None
        The flexible parts, each an ANCF mesh with its own element, material and linear joints
        (None: rigid bodies only). Their reduced coordinates come first, part after part; items
        that hold a mesh act on that part, markers name theirs (``MeshPoint.part``).
    bodies : sequence of bodies
        :class:`~solver.bodies.PlanarBody`, :class:`~solver.bodies.SpatialBody` or any class
        with the body protocol; unique names.
    contacts : sequence of contacts
        :mod:`solver.contact` kinds (any number, each with a unique name).
    joints : sequence of joints
        :mod:`solver.joints` (pins, prismatic, fixed, sliding joints, ...).
    forces : sequence of force elements
        :mod:`solver.force_elements` (spring-dampers, bushings, loads, torques).
    drivers : sequence of Driver
        Prescribed body coordinates (:mod:`solver.drivers`), eliminated.
    """

    def __init__(
        self,
        model=None,
        bodies: Sequence = (),
        contacts: Sequence = (),
        joints: Sequence = (),
        forces: Sequence = (),
        drivers: Sequence = (),
    ) -> None:
        models = () if model is None else (model,) if hasattr(model, "mesh") else tuple(model)
        self.models, self.bodies = models, tuple(bodies)
        # the first part: what single-mesh callers (probes, results) mean by "the mesh"
        self.model = models[0] if models else None
        self.contacts, self.force_elements = tuple(contacts), tuple(forces)
        self.drivers = tuple(drivers)
        for b in self.bodies:
            _check_api(b, _BODY_API, "body")
        names = [b.name for b in self.bodies]
        if len(set(names)) != len(names):
            raise SolverError(f"MultibodySystem: body names must be unique, got {names}")
        self.items = self.force_elements + self.contacts
        for f in self.items:
            _check_api(f, _FORCE_API, "force element or contact")
            if isinstance(f, ForceItem) and not tangent_hooks(f):
                raise SolverError(f"MultibodySystem: {type(f).__name__} {f.name!r} defines no "
                                  "tangent (tangent_entries, or both assembly hooks)")
        inames = [f.name for f in self.items]
        if len(set(inames)) != len(inames):
            raise SolverError(
                f"MultibodySystem: force element and contact names must be unique, got {inames}"
            )
        own = tuple(j for b in self.bodies for j in getattr(b, "own_joints", tuple)())
        self.joints = tuple(joints) + own
        for j in self.joints:
            _check_api(j, _JOINT_API, "joint")
        self._layout()
        parts = tuple(zip(self.models, self.mesh_slices, strict=True))
        self.view = SystemView(self.n_full, self.mesh_slice, self.body_index, model=self.model,
                               bodies={b.name: b for b in self.bodies}, system=self, parts=parts)
        self._contexts = [
            SystemView(self.n_full, self.mesh_slice, self.body_index, s, self.model,
                       self.view.bodies, self, parts)
            for s in self.extra_slices
        ]
        # an item that holds a mesh sees that part; the others see the first part and reach
        # other parts through their markers
        self._views = [self._item_view(f) for f in self.items]
        self._rows = np.cumsum(
            [0] + [j.n_equations(c) for j, c in zip(self.joints, self._contexts, strict=True)]
        )
        super().__init__(self._reduced_mass(), n_constraints=int(self._rows[-1]))
        self._joint_groups, self._single_joints = self._group_joints()
        # fixed CSR pattern of the sparse tangents on the system coordinates (grown when an
        # entry first appears); position 0 of its data is a trash slot for entries that fall on
        # driven coordinates, so positions are offset by one
        self._pattern, self._positions = _Pattern(self.n), {}
        for f, view in zip(self.items, self._views, strict=True):
            f.bind(view)

    def _group_joints(self) -> tuple[list, list]:
        """Joints evaluated together and the others.

        A joint kind may offer ``grouped(joints, views, starts)`` (a classmethod): it returns
        evaluators of several of its joints at once and the positions of the joints they take.
        An evaluator has ``rows`` (its rows of ``Φ``), ``constraints(t, x)`` (on those rows),
        ``jacobian_entries(t, x)`` and ``force_jacobian(t, x, λ)`` (COO arrays on the full
        coordinates, ``λ`` all multipliers). Every other joint is evaluated on its own as
        ``(joint, view, first row, end row)``.
        """
        groups, taken = [], set()
        for kind in dict.fromkeys(type(j) for j in self.joints):
            hook = getattr(kind, "grouped", None)
            if hook is not None:
                found, positions = hook(self.joints, self._contexts, self._rows[:-1])
                groups += found
                taken |= positions
        single = [
            (j, c, int(a), int(b))
            for k, (j, c, a, b) in enumerate(
                zip(self.joints, self._contexts, self._rows[:-1], self._rows[1:], strict=True)
            )
            if k not in taken
        ]
        return groups, single

    def _item_view(self, item) -> SystemView:
        mesh = getattr(item, "mesh", None)
        if mesh is None:
            return self.view
        if not any(m.mesh is mesh for m in self.models):
            raise SolverError(
                f"{type(item).__name__} {item.name!r}: its mesh is none of the system's parts"
            )
        return self.view.part(mesh)

    # -- layout and elimination --------------------------------------------------------------------
    def _layout(self) -> None:
        """Full coordinates and the selection ``x = T y + g(t)`` of the drivers."""
        ends = np.cumsum([0] + [m.n for m in self.models])
        self.mesh_slices = [slice(int(a), int(b)) for a, b in zip(ends[:-1], ends[1:], strict=True)]
        self.mesh_slice = self.mesh_slices[0] if self.models else slice(0, 0)
        n_mesh = int(ends[-1])
        bodies = {b.name: b for b in self.bodies}
        driven, order = {}, []
        for d in self.drivers:
            if d.body not in bodies or (d.relative_to is not None and d.relative_to not in bodies):
                known = ", ".join(bodies) or "none"
                missing = d.body if d.body not in bodies else d.relative_to
                raise SolverError(f"{d.label}: unknown body {missing!r} (bodies: {known})")
            key = (d.body, d.index(bodies[d.body]))
            if key in driven:
                raise SolverError(f"{d.label}: coordinate {key[1]} of {d.body!r} is driven twice")
            driven[key] = d
            order.append(key)
        k, index = n_mesh, {b.name: np.zeros(b.n_coordinates, dtype=np.intp) for b in self.bodies}
        for b in self.bodies:
            for c in range(b.n_coordinates):
                if (b.name, c) not in driven:
                    index[b.name][c] = k
                    k += 1
        self.extra_slices = []
        for j in self.joints:
            self.extra_slices.append(slice(k, k + j.n_extra))
            k += j.n_extra
        n_free = k
        for key in order:
            index[key[0]][key[1]] = k
            k += 1
        self.body_index, self.n_full, self.n_free = index, k, n_free
        self._body_ix = {name: np.ix_(i, i) for name, i in index.items()}  # dense_tangent
        self.root = np.arange(k)  # the system coordinate each full coordinate follows, or −1
        self._driven = []  # (slave, master or −1, driver) with masters before their slaves
        pending = list(order)
        while pending:
            progressed = False
            for key in list(pending):
                d = driven[key]
                s = int(index[key[0]][key[1]])
                m = -1
                if d.relative_to is not None:
                    mk = (d.relative_to, key[1])
                    if mk in pending:
                        continue
                    m = int(index[mk[0]][mk[1]])
                self.root[s] = -1 if m < 0 else self.root[m]
                self._driven.append((s, m, d))
                pending.remove(key)
                progressed = True
            if not progressed:
                label = driven[pending[0]].label
                raise SolverError(f"{label}: drivers refer to each other in a loop")
        x0 = self._full_initial()[0]
        # x_s(t) = x_m(t) + (x_s(0) − x_m(0)) + f(t) − f(0)   (x_m ≡ 0 for an absolute driver)
        self._offset = np.array(
            [x0[s] - (x0[m] if m >= 0 else 0.0) - d.state(0.0)[0] for s, m, d in self._driven]
        )
        self._x0_driven = x0[n_free:]
        self._driver_index()

    def _driver_index(self) -> None:
        """Index arrays of the driven coordinates, built once: the chains (a driven master of
        a driven coordinate, masters first) and the driven coordinates that follow a system
        coordinate (``x_s = g + y_root``), in the order of :attr:`_driven`."""
        pos = {s: k for k, (s, _, _) in enumerate(self._driven)}
        self._chains = [(k, pos[m]) for k, (_, m, _) in enumerate(self._driven) if m in pos]
        roots = self.root[self.n_free :]
        self._rel = np.flatnonzero(roots >= 0)  # positions among the driven coordinates
        self._rel_roots = roots[self._rel]
        self._rel_full = self._rel + self.n_free  # the same as full coordinates
        self._drive = None  # the last time's (t, g, ġ, g̈, g + 0, ġ + 0, M_x g̈ or None)

    def reference_coordinates(self) -> np.ndarray:
        """Full coordinates ``(n_full,)`` of the reference configuration: every mesh's
        reference and the bodies' initial poses (what joints measure their local axes in)."""
        return self._full_initial()[0]

    def _full_initial(self) -> tuple[np.ndarray, np.ndarray]:
        x, v = np.zeros(self.n_full), np.zeros(self.n_full)
        for m, sl in zip(self.models, self.mesh_slices, strict=True):
            x[sl] = m.mesh.q0
        for b in self.bodies:
            x[self.body_index[b.name]], v[self.body_index[b.name]] = b.initial()
        return x, v

    def _reduced_mass(self) -> sp.csr_matrix:
        """``Tᵀ M_x T`` of the block-diagonal full mass matrix (constant)."""
        rows, cols, vals = [], [], []
        for m, sl in zip(self.models, self.mesh_slices, strict=True):
            Mm = sp.coo_matrix(m.M)
            rows.append(Mm.row + sl.start), cols.append(Mm.col + sl.start), vals.append(Mm.data)
        for b in self.bodies:
            if b.n_coordinates:
                idx = self.body_index[b.name]
                Mb = np.asarray(b.mass_matrix(), dtype=float)
                rows.append(np.repeat(idx, idx.size)), cols.append(np.tile(idx, idx.size))
                vals.append(Mb.ravel())
        self.M_full = sp.csr_matrix(
            (np.concatenate(vals) if vals else np.zeros(0),
             (np.concatenate(rows) if rows else np.zeros(0, int),
              np.concatenate(cols) if cols else np.zeros(0, int))),
            shape=(self.n_full, self.n_full),
        )
        keep = self.root >= 0
        T = sp.csr_matrix(
            (np.ones(int(keep.sum())), (np.flatnonzero(keep), self.root[keep])),
            shape=(self.n_full, self.n_free),
        )
        self._T = T
        return sp.csr_matrix(T.T @ self.M_full @ T)

    def driver_states(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(g, ġ, g̈)`` of the driven coordinates at ``t``: their values, rates and
        accelerations with every master held still (``x = T y + g``), each ``(n_driven,)``
        (read-only: shared by the calls at the same ``t``)."""
        return self._driven_at(t)[1:4]

    def _driven_at(self, t: float) -> tuple:
        """The drivers at ``t``, evaluated once per time (the residuals and tangents of a
        Newton step ask for the same ``t``): ``(t, g, ġ, g̈, g + 0, ġ + 0, inertia)``, the
        last three what :meth:`expand` and :meth:`_forces` add (``inertia = M_x g̈`` on the
        full coordinates, None when ``g̈ = 0``)."""
        hit = self._drive
        if hit is not None and hit[0] == t:
            return hit
        f = np.array([d.state(t) for _, _, d in self._driven], dtype=float).reshape(-1, 3)
        g, gd, gdd = self._offset + f[:, 0], f[:, 1].copy(), f[:, 2].copy()
        for k, m in self._chains:  # masters first: a master's entries include its own chain
            g[k] += g[m]
            gd[k] += gd[m]
            gdd[k] += gdd[m]
        inertia = None
        if gdd.any():  # the inertia of the prescribed accelerations (−Tᵀ M_x g̈ in _forces)
            acc = np.zeros(self.n_full)
            acc[self.n_free :] = gdd
            inertia = self.M_full @ acc
        # + 0.0: the sum expand formed for a coordinate that follows no system coordinate
        hit = (t, g, gd, gdd, g + 0.0, gd + 0.0, inertia)
        for a in hit[1:6]:
            a.setflags(write=False)
        self._drive = hit
        return hit

    def expand(self, t: float, q: np.ndarray, v: np.ndarray | None = None):
        """Full coordinates ``x (n_full,)`` (and velocities, if ``v`` is given) of ``q``."""
        if not self._driven:
            return q, v
        _, g, gd, _, g0, gd0, _ = self._driven_at(t)
        nf, rel, roots = self.n_free, self._rel, self._rel_roots
        x = np.empty(self.n_full)
        x[:nf] = q
        x[nf:] = g0
        if rel.size:
            x[self._rel_full] = g[rel] + q[roots]
        if v is None:
            return x, None
        xd = np.empty(self.n_full)
        xd[:nf] = v
        xd[nf:] = gd0
        if rel.size:
            xd[self._rel_full] = gd[rel] + v[roots]
        return x, xd

    def _fold(self, Qx: np.ndarray) -> np.ndarray:
        """``Tᵀ Q_x``: forces on driven coordinates go to their masters (or are dropped)."""
        if not self._driven:
            return Qx
        Q = Qx[: self.n_free].copy()
        if self._rel.size:
            np.add.at(Q, self._rel_roots, Qx[self._rel_full])
        return Q

    # -- state -------------------------------------------------------------------------------------
    def initial_state(
        self, q_mesh: np.ndarray | None = None, v_mesh: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Initial ``(q, v)``: the mesh's reference (or given) state, bodies' and joints' own
        (a driven coordinate's initial value sets its driver's offset)."""
        x, v = self._full_initial()
        if q_mesh is not None:
            x[self.mesh_slice] = q_mesh
        if v_mesh is not None:
            v[self.mesh_slice] = v_mesh
        for j, ctx, sl in zip(self.joints, self._contexts, self.extra_slices, strict=True):
            x[sl] = j.initial_extra(ctx, x)
        return x[: self.n_free].copy(), v[: self.n_free].copy()

    def body_coordinates(self, name: str, t: float, q: np.ndarray, v: np.ndarray):
        """``(x_body, v_body)``: the coordinates and velocities of body ``name``, driven ones
        included."""
        x, xd = self.expand(t, q, v)
        idx = self.body_index[self.body(name).name]
        return x[idx], xd[idx]

    def rotor_state(
        self, name: str, t: float, q: np.ndarray, v: np.ndarray
    ) -> tuple[float, float, float]:
        """``(θ, ω, α_prescribed)`` of the planar body ``name`` (α is 0 unless θ is driven)."""
        b = self.body(name)
        k = getattr(b, "angle_index", None)
        if k is None:
            raise SolverError(f"MultibodySystem: body {name!r} has no angle coordinate")
        xb, vb = self.body_coordinates(name, t, q, v)
        i = int(self.body_index[name][k])
        alpha = 0.0
        if i >= self.n_free:
            alpha = float(self.driver_states(t)[2][i - self.n_free])
        return float(xb[k]), float(vb[k]), alpha

    def body(self, name: str):
        """The body named ``name``."""
        for b in self.bodies:
            if b.name == name:
                return b
        raise SolverError(f"MultibodySystem: no body named {name!r}")

    def item(self, name: str):
        """The force element or contact named ``name``."""
        for f in self.items:
            if f.name == name:
                return f
        known = ", ".join(f.name for f in self.items) or "none"
        raise SolverError(f"MultibodySystem: no force element or contact {name!r} ({known})")

    def contact_state(
        self, t: float, q: np.ndarray, v: np.ndarray, jacobian: bool = False,
        name: str | None = None,
    ):
        """The state of contact ``name`` (default: the only one) at ``(t, q, v)``."""
        if name is None:
            if len(self.contacts) != 1:
                raise SolverError(
                    f"MultibodySystem: {len(self.contacts)} contacts; name the one to evaluate"
                )
            c = self.contacts[0]
        else:
            c = self.item(name)
        x, xd = self.expand(t, q, v)
        return c.state(self._views[self.items.index(c)], t, x, xd, jacobian)

    def energies(self, t: float, q: np.ndarray, v: np.ndarray) -> tuple[float, float, float]:
        """``(kinetic, elastic, potential)`` [J]: ``½ ẋᵀ M_x ẋ`` of the full velocities (driven
        motion included); the mesh's strain energy and the force elements' springs; gravity (mesh
        and bodies) and the loads of fixed direction; the contacts' penalty springs elastic.
        Dampers and friction store nothing."""
        x, xd = self.expand(t, q, v)
        kinetic = 0.5 * float(xd @ (self.M_full @ xd))
        elastic = potential = 0.0
        for m, ms in zip(self.models, self.mesh_slices, strict=True):
            elastic += m.strain_energy(x[ms], t)
            potential += m.gravity_potential(x[ms], t)
        for b in self.bodies:
            pot = getattr(b, "potential", None)
            if pot is not None:
                potential += float(pot(x[self.body_index[b.name]]))
        for f, view in zip(self.items, self._views, strict=True):
            el, pot = f.energy(view, t, x)
            elastic += el
            potential += pot
        return kinetic, elastic, potential

    def momentum(self, t: float, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Linear and angular momentum ``(p (d,), L)`` [kg·m/s, kg·m²/s] of every part and body
        about the world origin (driven motion included; :mod:`solver.momentum`). ``L`` is
        ``(3,)`` in space, ``(1,)`` (its z component) in the plane."""
        from solver.momentum import body_momentum, mesh_momentum

        x, xd = self.expand(t, q, v)
        terms = [mesh_momentum(m, t, x[ms], xd[ms])
                 for m, ms in zip(self.models, self.mesh_slices, strict=True)]
        terms += [body_momentum(b, x[self.body_index[b.name]], xd[self.body_index[b.name]])
                  for b in self.bodies if b.n_coordinates]
        if not terms:
            raise SolverError("MultibodySystem: no parts or bodies have momentum")
        if len({t_[0].size for t_ in terms}) != 1:
            raise SolverError("MultibodySystem: planar and spatial items mixed; momentum of one "
                              "kind only")
        return sum(t_[0] for t_ in terms), sum(t_[1] for t_ in terms)

    def joint_multipliers(self, name: str) -> np.ndarray:
        """The multipliers ``λ`` of joint ``name`` at the current output (``multipliers``, set
        by :func:`solver.simulate.simulate`). ``−Φ_qᵀ λ`` is the joint's force on the
        coordinates: a pin ``Φ = r₁ − r₂`` pushes its first marker with ``−λ`` [N] and its
        second with ``+λ``."""
        if self.multipliers is None:
            raise SolverError(f"joint {name!r}: no multipliers (the method has none, or no "
                              "output has been computed yet)")
        for j, a, b in zip(self.joints, self._rows[:-1], self._rows[1:], strict=True):
            if getattr(j, "name", None) == name:
                return self.multipliers[a:b].copy()
        known = ", ".join(str(getattr(j, "name", "?")) for j in self.joints) or "none"
        raise SolverError(f"MultibodySystem: no joint named {name!r} ({known})")

    def driver_reaction(self, body: str, coordinate, t: float, q: np.ndarray,
                        v: np.ndarray) -> float:
        """Generalized force [N or N·m] the driver of ``body``'s ``coordinate`` applies:
        ``(M_x ẍ − Q_x)`` in that coordinate, with ``ẍ`` the driven accelerations (masters'
        accelerations not included: exact for absolute drivers)."""
        k = self._coordinate(body, coordinate)
        hits = [s for s, _, d in self._driven if d.body == body and d.index(self.body(body)) == k]
        if not hits:
            raise SolverError(f"MultibodySystem: {body!r} {coordinate!r} is not driven")
        s = hits[0]
        x, xd = self.expand(t, q, v)
        Qx = self._full_forces(t, x, xd)
        acc = np.zeros(self.n_full)
        acc[self.n_free :] = self.driver_states(t)[2]
        return float((self.M_full @ acc)[s] - Qx[s])

    def _coordinate(self, body: str, coordinate) -> int:
        from solver.drivers import Driver

        return Driver(body, coordinate).index(self.body(body))

    def driver_torque(self, name: str, t: float, q: np.ndarray, v: np.ndarray) -> float:
        """Torque [N·m] the drive applies to the driven angle of body ``name``."""
        k = getattr(self.body(name), "angle_index", None)
        return self.driver_reaction(name, k, t, q, v)

    # -- MechanicalSystem hooks --------------------------------------------------------------------
    def _full_forces(self, t, x, xd) -> np.ndarray:
        Q = np.zeros(self.n_full)
        for m, ms in zip(self.models, self.mesh_slices, strict=True):
            try:
                Q[ms] = m.forces(t, x[ms], xd[ms])
            except DivergenceError:
                raise
            except SolverError as exc:  # e.g. an inverted element in a Newton trial: halve the step
                raise DivergenceError(f"divergence at t = {t:.9g}: {exc}") from None
        for b in self.bodies:
            idx = self.body_index[b.name]
            Q[idx] += b.forces(t, x[idx], xd[idx])
        for f, view in zip(self.items, self._views, strict=True):
            f.add_forces(view, t, x, xd, Q)
        return Q

    def _forces(self, t, q, v):
        x, xd = self.expand(t, q, v)
        Q = self._full_forces(t, x, xd)
        if self._driven:
            inertia = self._driven_at(t)[6]
            if inertia is not None:  # the inertia of the prescribed accelerations: −Tᵀ M_x g̈
                Q = Q - inertia
        return self._fold(Q)

    def _tangent(self, t, q, v):
        """Sparse ``(K, C)`` on one fixed CSR pattern of the system coordinates: the entries of
        every block are mapped to their positions once (bodies, mesh, rotor rows) or by a
        sorted-key lookup (blocks whose structure changes, as a contact's active pairs) — the
        lookup also folds driven coordinates onto their masters (``Tᵀ K T``) — and summed by
        one ``bincount`` per matrix (issue 7)."""
        x, xd = self.expand(t, q, v)
        pattern = self._pattern
        parts_K, parts_C = [], []  # (pattern positions, values)
        for b in self.bodies:
            idx = self.body_index[b.name]
            if b.n_coordinates:
                kb, cb = b.tangent(t, x[idx], xd[idx])
                pos = self._block_positions(("body", b.name), idx, idx)
                parts_K.append((pos, np.asarray(kb, dtype=float).ravel()))
                parts_C.append((pos, np.asarray(cb, dtype=float).ravel()))
        for k, (m, ms) in enumerate(zip(self.models, self.mesh_slices, strict=True)):
            Km, Cm = m.tangent(t, x[ms], xd[ms])
            for A, parts, key in ((Km, parts_K, ("mesh K", k)), (Cm, parts_C, ("mesh C", k))):
                A = sp.csr_matrix(A)
                if A.nnz:
                    parts.append((self._csr_positions(key, A, ms.start), A.data))
        for f, view in zip(self.items, self._views, strict=True):
            f.add_tangent_parts(view, t, x, xd, parts_K, parts_C)
        if self._pattern is not pattern:
            # an entry outside the pattern grew it, and positions found before index the old
            # one: assemble again (once per new entry in a run; all are present now)
            return self._tangent(t, q, v)
        return pattern.assemble(parts_K), pattern.assemble(parts_C)

    def _block_positions(self, key, rows, cols) -> np.ndarray:
        """Pattern positions of the dense block ``rows × cols`` (slices or index arrays of full
        coordinates, row-major order), cached."""
        hit = self._positions.get(key)
        if hit is None:
            r = np.arange(rows.start, rows.stop) if isinstance(rows, slice) else np.asarray(rows)
            c = np.arange(cols.start, cols.stop) if isinstance(cols, slice) else np.asarray(cols)
            hit = self._lookup(np.repeat(r, c.size), np.tile(c, r.size))
            self._positions[key] = hit
        return hit

    def _csr_positions(self, key, A: sp.csr_matrix, r0: int) -> np.ndarray:
        """Pattern positions of the entries of a CSR block placed at ``(r0, r0)``; cached
        while its structure (``indptr``, ``indices``) repeats, as the mesh tangents' does."""
        hit = self._positions.get(key)
        if (
            hit is not None
            and np.array_equal(hit[0], A.indptr)
            and np.array_equal(hit[1], A.indices)
        ):
            return hit[2]
        rows = np.repeat(np.arange(A.shape[0]), np.diff(A.indptr)) + r0
        pos = self._lookup(rows, A.indices + r0)
        self._positions[key] = (A.indptr.copy(), A.indices.copy(), pos)
        return pos

    def _lookup(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Positions (offset by the trash slot) of the full-coordinate entries ``(rows, cols)``
        in the pattern of the system coordinates: driven coordinates fold onto their masters,
        or into the trash slot 0. An entry outside the pattern grows it (and clears the cached
        positions, which index the old one)."""
        rows, cols = np.asarray(rows), np.asarray(cols)
        nf = self.n_free
        if rows.size and max(rows.max(), cols.max()) < nf:  # no driven coordinate: no folding
            pos = self._pattern.find(rows, cols)
            if pos is None:
                self._pattern = self._pattern.union(rows, cols)
                self._positions = {}
                pos = self._pattern.find(rows, cols)
            return pos + 1
        r, c = self.root[rows], self.root[cols]
        keep = (r >= 0) & (c >= 0)
        out = np.zeros(r.size, dtype=np.intp)
        pos = self._pattern.find(r[keep], c[keep])
        if pos is None:
            self._pattern = self._pattern.union(r[keep], c[keep])
            self._positions = {}
            pos = self._pattern.find(r[keep], c[keep])
        out[keep] = pos + 1
        return out

    def dense_tangent(
        self, t: float, q: np.ndarray, v: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Tangents ``(K, C)`` as dense ``(n, n)`` arrays, the same numbers as :meth:`tangent`.

        For the small systems that the implicit integrators solve densely (``n + m`` up to
        ``DENSE_NEWTON_LIMIT``) every block is written in place into two preallocated arrays of
        the full coordinates (bodies, the mesh tangents from their CSR arrays, then each force
        item's :meth:`~solver.items.ForceItem.add_dense_tangent`), and the driven coordinates
        (last) fold onto their masters: the sparse route builds COO/CSR intermediates that cost
        more than the arithmetic for ``n ≈ 65`` (issue 7).

        Parameters
        ----------
        t : float
            Time [s].
        q, v : ndarray (n,)
            Coordinates and velocities.

        Returns
        -------
        K, C : ndarray (n, n)
            ``−∂Q/∂q`` [N/m] and ``−∂Q/∂v`` [N·s/m] (arrays the caller may modify).
        """
        self.njev += 1
        x, xd = self.expand(t, q, v)
        n = self.n_full
        K, C = np.zeros((n, n)), np.zeros((n, n))
        for b in self.bodies:
            idx = self.body_index[b.name]
            if b.n_coordinates:
                kb, cb = (np.asarray(a, dtype=float) for a in b.tangent(t, x[idx], xd[idx]))
                ix = self._body_ix[b.name]  # np.ix_ costs ≈5 µs a call
                # the bodies' blocks are disjoint and come first, onto +0: a zero block (rigid
                # bodies under gravity) adds nothing, not even a sign of zero
                if kb.any():
                    K[ix] += kb
                if cb.any():
                    C[ix] += cb
        for m, ms in zip(self.models, self.mesh_slices, strict=True):
            Km, Cm = m.tangent(t, x[ms], xd[ms])
            add_block(K[ms, ms], Km)
            add_block(C[ms, ms], Cm)
        for f, view in zip(self.items, self._views, strict=True):
            f.add_dense_tangent(view, t, x, xd, K, C)
        return self._fold_matrix(K), self._fold_matrix(C)

    def _fold_matrix(self, A: np.ndarray) -> np.ndarray:
        """``Tᵀ A T`` of a dense full-coordinate matrix."""
        nf = self.n_free
        out = A[:nf, :nf]
        rel = list(zip(self._rel_full.tolist(), self._rel_roots.tolist(), strict=True))
        for s, r in rel:
            out[r, :] += A[s, :nf]
            out[:, r] += A[:nf, s]
            for s2, r2 in rel:
                out[r, r2] += A[s, s2]
        return out

    # -- nonlinear joints --------------------------------------------------------------------------
    def constraints(self, t, q):
        if not self.joints:
            return np.zeros(0)
        x = self.expand(t, q)[0]
        phi = np.empty(self.n_constraints)
        for g in self._joint_groups:
            phi[g.rows] = g.constraints(t, x)
        for j, c, a, b in self._single_joints:
            phi[a:b] = j.constraints(c, t, x)
        return phi

    def _jacobian_entries(self, t, x) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``Φ_x`` on the full coordinates as COO ``(rows, cols, values)``, its nonzeros only
        (the structure a dense ``Φ_x`` would have as CSR)."""
        parts = [g.jacobian_entries(t, x) for g in self._joint_groups]
        for j, c, a, _ in self._single_joints:
            Jk = j.jacobian(c, t, x)
            r, k = np.nonzero(Jk)
            parts.append((r + a, k, Jk[r, k]))
        rows, cols, vals = (np.concatenate([p[i] for p in parts]) for i in range(3))
        keep = vals != 0.0
        return rows[keep].astype(np.intp), cols[keep].astype(np.intp), vals[keep]

    def constraint_jacobian(self, t, q):
        if not self.joints:
            return sp.csr_matrix((0, self.n))
        rows, cols, vals = self._jacobian_entries(t, self.expand(t, q)[0])
        c = self.root[cols]  # Φ_x T: a driven column goes to its master, or is dropped
        keep = c >= 0
        return sp.coo_matrix((vals[keep], (rows[keep], c[keep])),
                             shape=(self.n_constraints, self.n)).tocsr()

    def constraint_velocity_rhs(self, t, q):
        """``ν = −Φ_t``: the drivers move the driven coordinates, ``Φ_t = Φ_x ġ``."""
        if not self.joints or not self._driven:
            return np.zeros(self.n_constraints)
        rows, cols, vals = self._jacobian_entries(t, self.expand(t, q)[0])
        gd = np.zeros(self.n_full)
        gd[self.n_free :] = self.driver_states(t)[1]
        return -np.bincount(rows, weights=vals * gd[cols], minlength=self.n_constraints)

    def constraint_acceleration_rhs(self, t, q, v):
        """``γ``: the base's central difference of ``Φ̇ = Φ_x ẋ`` (``ẋ = T v + ġ``, the drivers
        included) along the motion, from the Jacobian entries (no sparse matrix per side)."""
        if not self.joints:
            return np.zeros(0)
        s = motion_step(q, v)

        def c(sign: float) -> np.ndarray:
            ts = t + sign * s
            x, xd = self.expand(ts, q + sign * s * v, v)
            rows, cols, vals = self._jacobian_entries(ts, x)
            return np.bincount(rows, weights=vals * xd[cols], minlength=self.n_constraints)

        return -(c(1.0) - c(-1.0)) / (2.0 * s)

    def constraint_force_jacobian(self, t, q, lam):
        x = self.expand(t, q)[0]
        parts = [g.force_jacobian(t, x, lam) for g in self._joint_groups]
        parts += [j.force_jacobian(c, t, x, lam[a:b]) for j, c, a, b in self._single_joints]
        none = np.zeros(0, dtype=np.intp)
        rows = np.concatenate([np.asarray(p[0], dtype=np.intp) for p in parts] + [none])
        cols = np.concatenate([np.asarray(p[1], dtype=np.intp) for p in parts] + [none])
        vals = np.concatenate([np.asarray(p[2], dtype=float) for p in parts] + [np.zeros(0)])
        r, c = self.root[rows], self.root[cols]
        keep = (r >= 0) & (c >= 0)
        return sp.coo_matrix(
            (vals[keep], (r[keep], c[keep])), shape=(self.n, self.n)
        ).tocsr()


class _Pattern:
    """A fixed CSR sparsity pattern of an ``(n, n)`` matrix, with a position lookup.

    Entries are keyed ``row · n + col`` (int64) and kept sorted, which is CSR order: the
    pattern's ``indices`` are ``key mod n``, its ``indptr`` follows from the rows of the keys,
    and an entry's position in ``data`` is a :func:`numpy.searchsorted` of its key.
    """

    def __init__(self, n: int, keys: np.ndarray | None = None) -> None:
        self.n = n
        self.keys = np.zeros(0, dtype=np.int64) if keys is None else keys
        self.indices = (self.keys % max(n, 1)).astype(np.int32)
        self.indptr = np.searchsorted(self.keys // max(n, 1), np.arange(n + 1)).astype(np.int32)

    def _keys(self, rows, cols) -> np.ndarray:
        return np.asarray(rows, dtype=np.int64) * self.n + np.asarray(cols, dtype=np.int64)

    def find(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray | None:
        """Positions ``(k,)`` of the entries ``(rows, cols)``, or None if one is missing."""
        k = self._keys(rows, cols)
        if not self.keys.size:
            return None if k.size else np.zeros(0, dtype=np.intp)
        pos = np.minimum(np.searchsorted(self.keys, k), self.keys.size - 1)
        return pos if np.array_equal(self.keys[pos], k) else None

    def union(self, rows: np.ndarray, cols: np.ndarray) -> _Pattern:
        """This pattern with the entries ``(rows, cols)`` added."""
        return _Pattern(self.n, np.union1d(self.keys, self._keys(rows, cols)))

    def assemble(self, parts: list) -> sp.csr_matrix:
        """CSR matrix of the summed ``(positions, values)`` parts on this pattern (positions
        offset by one: 0 is the trash slot of entries on driven coordinates)."""
        if parts:
            pos = np.concatenate([p for p, _ in parts])
            vals = np.concatenate([v for _, v in parts])
            data = np.bincount(pos, weights=vals, minlength=self.keys.size + 1)[1:]
        else:
            data = np.zeros(self.keys.size)
        # own index arrays: callers may sort or prune the matrix in place
        return sp.csr_matrix(
            (data, self.indices.copy(), self.indptr.copy()), shape=(self.n, self.n)
        )
