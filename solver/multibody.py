"""A multibody system: a container of items — ANCF mesh, bodies, joints, force elements, contacts.

Coordinates ``q = [q_mesh | q_body_1 | … | q_body_k | extra_joint_1 | …]``: the reduced mesh
coordinates of an :class:`~solver.model.AncfModel` (linear joints eliminated once, ``e = B q +
b(t)``), each body's own coordinates (:mod:`solver.bodies`) and the non-generalized coordinates of
nonlinear joints (:mod:`solver.joints`, massless). The mass matrix is block diagonal and
constant. Items refer to each other only through markers (:mod:`solver.markers`) and see the
system through a :class:`~solver.items.SystemView`:

* bodies give ``n_coordinates``, ``mass_matrix()``, ``initial()``, ``forces``, ``tangent`` in
  their own coordinates and the joints they carry themselves (``own_joints()``, e.g. the
  orthonormality of a spatial body's natural coordinates);
* joints give ``Φ(t, q) = 0`` rows with their Jacobian and ``∂(Φ_qᵀλ)/∂q`` for the index-3
  HHT / generalized-α integrators;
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
from solver.items import SystemView, add_block
from solver.system import MechanicalSystem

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
    """ANCF model, bodies, joints, force elements and contacts as one :class:`MechanicalSystem`.

    Parameters
    ----------
    model : AncfModel or None
        The flexible mesh (None: rigid bodies only).
    bodies : sequence of bodies
        :class:`~solver.bodies.Rotor`, :class:`~solver.bodies.PlanarBody`,
        :class:`~solver.bodies.SpatialBody` or any class with the body protocol; unique names.
    contacts : sequence of contacts
        :mod:`solver.contact` kinds (any number, each with a unique name).
    joints : sequence of joints
        :mod:`solver.joints` (pins, sliding joints, ...).
    forces : sequence of force elements
        :mod:`solver.force_elements` (spring-dampers, bushings, loads).
    """

    def __init__(
        self,
        model=None,
        bodies: Sequence = (),
        contacts: Sequence = (),
        joints: Sequence = (),
        forces: Sequence = (),
    ) -> None:
        self.model, self.bodies = model, tuple(bodies)
        self.contacts, self.force_elements = tuple(contacts), tuple(forces)
        for b in self.bodies:
            _check_api(b, _BODY_API, "body")
        names = [b.name for b in self.bodies]
        if len(set(names)) != len(names):
            raise SolverError(f"MultibodySystem: body names must be unique, got {names}")
        self.items = self.force_elements + self.contacts
        for f in self.items:
            _check_api(f, _FORCE_API, "force element or contact")
        inames = [f.name for f in self.items]
        if len(set(inames)) != len(inames):
            raise SolverError(
                f"MultibodySystem: force element and contact names must be unique, got {inames}"
            )
        own = tuple(j for b in self.bodies for j in getattr(b, "own_joints", tuple)())
        self.joints = tuple(joints) + own
        for j in self.joints:
            _check_api(j, _JOINT_API, "joint")
        n_mesh = 0 if model is None else model.n
        self.mesh_slice = slice(0, n_mesh)
        self.body_slices, k = {}, n_mesh
        for b in self.bodies:
            self.body_slices[b.name] = slice(k, k + b.n_coordinates)
            k += b.n_coordinates
        self.extra_slices = []
        for j in self.joints:
            self.extra_slices.append(slice(k, k + j.n_extra))
            k += j.n_extra
        self.dim = model.mesh.element.dim if model is not None else 2
        blocks = (
            ([model.M] if model is not None else [])
            + [sp.csr_matrix(b.mass_matrix()) for b in self.bodies if b.n_coordinates]
            + [sp.csr_matrix((j.n_extra, j.n_extra)) for j in self.joints if j.n_extra]
        )
        M = sp.block_diag(blocks, format="csr") if blocks else sp.csr_matrix((0, 0))
        self.view = SystemView(k, self.mesh_slice, self.body_slices, model=model,
                               bodies={b.name: b for b in self.bodies}, system=self)
        self._contexts = [
            SystemView(k, self.mesh_slice, self.body_slices, s, model, self.view.bodies, self)
            for s in self.extra_slices
        ]
        self._rows = np.cumsum(
            [0] + [j.n_equations(c) for j, c in zip(self.joints, self._contexts, strict=True)]
        )
        super().__init__(M, n_constraints=int(self._rows[-1]))
        # fixed CSR pattern of the sparse tangents (grown when an entry first appears) and the
        # cached pattern positions of the blocks whose structure repeats
        self._pattern, self._positions = _Pattern(self.n), {}
        for f in self.items:
            f.bind(self.view)

    # -- state -------------------------------------------------------------------------------------
    def initial_state(
        self, q_mesh: np.ndarray | None = None, v_mesh: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Initial ``(q, v)``: the mesh's reference (or given) state, bodies' and joints' own."""
        q, v = np.zeros(self.n), np.zeros(self.n)
        if self.model is not None:
            q[self.mesh_slice] = self.model.mesh.q0 if q_mesh is None else q_mesh
            if v_mesh is not None:
                v[self.mesh_slice] = v_mesh
        for b in self.bodies:
            q[self.body_slices[b.name]], v[self.body_slices[b.name]] = b.initial()
        for j, ctx, sl in zip(self.joints, self._contexts, self.extra_slices, strict=True):
            q[sl] = j.initial_extra(ctx, q)
        return q, v

    def rotor_state(
        self, name: str, t: float, q: np.ndarray, v: np.ndarray
    ) -> tuple[float, float, float]:
        """``(θ, ω, α_prescribed)`` of rotor ``name``."""
        b = self.body(name)
        sl = self.body_slices[name]
        return b.angular_state(t, q[sl], v[sl])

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
        return c.state(self.view, t, q, v, jacobian)

    def driver_torque(self, name: str, t: float, q: np.ndarray, v: np.ndarray) -> float:
        """Torque [N·m] the drive must apply to a driven rotor: ``J α − Σ τ_contact``."""
        b = self.body(name)
        _, _, alpha = self.rotor_state(name, t, q, v)
        tau = 0.0
        for c in self.contacts:
            rotors = getattr(c, "rotors", ())
            if b in rotors:
                tau += float(c.state(self.view, t, q, v).torque[rotors.index(b)])
        return b.inertia * alpha - tau

    # -- MechanicalSystem hooks --------------------------------------------------------------------
    def _forces(self, t, q, v):
        Q = np.zeros(self.n)
        ms = self.mesh_slice
        if self.model is not None:
            try:
                Q[ms] = self.model.forces(t, q[ms], v[ms])
            except DivergenceError:
                raise
            except SolverError as exc:  # e.g. an inverted element in a Newton trial: halve the step
                raise DivergenceError(f"divergence at t = {t:.9g}: {exc}") from None
        for b in self.bodies:
            sl = self.body_slices[b.name]
            Q[sl] += b.forces(t, q[sl], v[sl])
        for f in self.items:
            f.add_forces(self.view, t, q, v, Q)
        return Q

    def _tangent(self, t, q, v):
        """Sparse ``(K, C)`` on one fixed CSR pattern: the entries of every block are mapped to
        their positions once (bodies, mesh, rotor rows) or by a sorted-key lookup (blocks whose
        structure changes, as a contact's active pairs) and summed by one ``bincount`` per
        matrix — no COO/CSR intermediates or sparse sums (issue 7)."""
        ms, pattern = self.mesh_slice, self._pattern
        parts_K, parts_C = [], []  # (pattern positions, values)
        for b in self.bodies:
            sl = self.body_slices[b.name]
            if b.n_coordinates:
                kb, cb = b.tangent(t, q[sl], v[sl])
                pos = self._block_positions(("body", b.name), sl, sl)
                parts_K.append((pos, np.asarray(kb, dtype=float).ravel()))
                parts_C.append((pos, np.asarray(cb, dtype=float).ravel()))
        if self.model is not None:
            Km, Cm = self.model.tangent(t, q[ms], v[ms])
            for A, parts, key in ((Km, parts_K, "mesh K"), (Cm, parts_C, "mesh C")):
                A = sp.csr_matrix(A)
                if A.nnz:
                    parts.append((self._csr_positions(key, A, ms.start), A.data))
        for f in self.items:
            f.add_tangent_parts(self.view, t, q, v, parts_K, parts_C)
        if self._pattern is not pattern:
            # an entry outside the pattern grew it, and positions found before index the old
            # one: assemble again (once per new entry in a run; all are present now)
            return self._tangent(t, q, v)
        return pattern.assemble(parts_K), pattern.assemble(parts_C)

    def _block_positions(self, key, rows: slice, cols: slice) -> np.ndarray:
        """Pattern positions of the dense block ``rows × cols`` (row-major order), cached."""
        hit = self._positions.get(key)
        if hit is None:
            r, c = np.arange(rows.start, rows.stop), np.arange(cols.start, cols.stop)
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
        """Positions of ``(rows, cols)`` in the pattern; an entry outside it grows the pattern
        (and clears the cached positions, which index the old one)."""
        pos = self._pattern.find(rows, cols)
        if pos is None:
            self._pattern = self._pattern.union(rows, cols)
            self._positions = {}
            pos = self._pattern.find(rows, cols)
        return pos

    def dense_tangent(
        self, t: float, q: np.ndarray, v: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Tangents ``(K, C)`` as dense ``(n, n)`` arrays, the same numbers as :meth:`tangent`.

        For the small systems that the implicit integrators solve densely (``n + m`` up to
        ``DENSE_NEWTON_LIMIT``) every block is written in place into two preallocated arrays
        (bodies, the mesh tangents from their CSR arrays, then each force item's
        :meth:`~solver.items.ForceItem.add_dense_tangent`): the sparse route builds COO/CSR
        intermediates that cost more than the arithmetic for ``n ≈ 65`` (issue 7).

        Parameters
        ----------
        t : float
            Time [s].
        q, v : ndarray (n,)
            Coordinates and velocities.

        Returns
        -------
        K, C : ndarray (n, n)
            ``−∂Q/∂q`` [N/m] and ``−∂Q/∂v`` [N·s/m] (new arrays the caller may modify).
        """
        self.njev += 1
        n, ms = self.n, self.mesh_slice
        K, C = np.zeros((n, n)), np.zeros((n, n))
        for b in self.bodies:
            sl = self.body_slices[b.name]
            if b.n_coordinates:
                kb, cb = b.tangent(t, q[sl], v[sl])
                K[sl, sl] += kb
                C[sl, sl] += cb
        if self.model is not None:
            Km, Cm = self.model.tangent(t, q[ms], v[ms])
            add_block(K[ms, ms], Km)
            add_block(C[ms, ms], Cm)
        for f in self.items:
            f.add_dense_tangent(self.view, t, q, v, K, C)
        return K, C

    # -- nonlinear joints --------------------------------------------------------------------------
    def constraints(self, t, q):
        if not self.joints:
            return np.zeros(0)
        return np.concatenate(
            [j.constraints(c, t, q) for j, c in zip(self.joints, self._contexts, strict=True)]
        )

    def constraint_jacobian(self, t, q):
        if not self.joints:
            return sp.csr_matrix((0, self.n))
        return sp.csr_matrix(
            np.vstack(
                [j.jacobian(c, t, q) for j, c in zip(self.joints, self._contexts, strict=True)]
            )
        )

    def constraint_force_jacobian(self, t, q, lam):
        rows, cols, vals = [], [], []
        for j, c, a, b in zip(
            self.joints, self._contexts, self._rows[:-1], self._rows[1:], strict=True
        ):
            r_, c_, v_ = j.force_jacobian(c, t, q, lam[a:b])
            rows.extend(r_)
            cols.extend(c_)
            vals.extend(v_)
        return sp.coo_matrix((vals, (rows, cols)), shape=(self.n, self.n)).tocsr()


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
        """CSR matrix of the summed ``(positions, values)`` parts on this pattern."""
        if parts:
            pos = np.concatenate([p for p, _ in parts])
            vals = np.concatenate([v for _, v in parts])
            data = np.bincount(pos, weights=vals, minlength=self.keys.size)
        else:
            data = np.zeros(self.keys.size)
        # own index arrays: callers may sort or prune the matrix in place
        return sp.csr_matrix(
            (data, self.indices.copy(), self.indptr.copy()), shape=(self.n, self.n)
        )
