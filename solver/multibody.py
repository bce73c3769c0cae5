"""A composite mechanical system: ANCF mesh + rigid bodies + belt contact + nonlinear joints.

Coordinates ``q = [q_mesh | q_body_1 | … | q_body_k | extra_joint_1 | …]``: the reduced mesh
coordinates of an :class:`~solver.model.AncfModel` (linear joints eliminated), each body's own
coordinates (:mod:`solver.bodies`: 0 for a driven rotor, 1 for a free rotor, 3 for a planar body)
and the non-generalized coordinates of nonlinear joints (:mod:`solver.joints`, e.g. ``u, m`` of
the sliding joint, massless). The mass matrix is block diagonal and constant; the generalized
forces add the contact forces ``Bᵀ Q_c`` on the mesh and the reaction torques on the rotors, and
the tangents add their exact derivatives (contact couples the mesh velocities with the rotor
angular velocities). Nonlinear joints become ``Φ(t, q) = 0`` for the index-3 HHT / generalized-α
integrators.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp

from solver.bodies import PlanarBody, Rotor, SpatialBody
from solver.contact import BeltContact, ContactResult
from solver.errors import DivergenceError, SolverError
from solver.joints import JointContext, RigidBodyConstraint
from solver.system import MechanicalSystem

__all__ = ["MultibodySystem"]


class MultibodySystem(MechanicalSystem):
    """ANCF model, rigid bodies, contact and nonlinear joints as one :class:`MechanicalSystem`.

    Parameters
    ----------
    model : AncfModel or None
        The flexible mesh (None: rigid bodies only).
    bodies : sequence of Rotor / PlanarBody
        Names must be unique.
    contact : BeltContact or None
        Its rotors must be among ``bodies``.
    joints : sequence of PinJoint / SlidingJoint
    """

    def __init__(
        self,
        model=None,
        bodies: Sequence = (),
        contact: BeltContact | None = None,
        joints: Sequence = (),
    ) -> None:
        self.model, self.bodies, self.contact = model, tuple(bodies), contact
        # natural-coordinate bodies carry their own orthonormality conditions
        self.joints = tuple(joints) + tuple(
            RigidBodyConstraint(b.name) for b in self.bodies if isinstance(b, SpatialBody)
        )
        names = [b.name for b in self.bodies]
        if len(set(names)) != len(names):
            raise SolverError(f"MultibodySystem: body names must be unique, got {names}")
        for b in self.bodies:
            if not isinstance(b, (Rotor, PlanarBody, SpatialBody)):
                raise SolverError(
                    f"MultibodySystem: {b!r} is not a Rotor, PlanarBody or SpatialBody"
                )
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
        self._rows = np.cumsum([0] + [j.n_equations(self.dim) for j in self.joints])
        super().__init__(M, n_constraints=int(self._rows[-1]))
        self._contexts = [
            JointContext(self.n, self.mesh_slice, self.body_slices, s, model)
            for s in self.extra_slices
        ]
        self._contact_index = self._check_contact()
        # fixed CSR pattern of the sparse tangents (grown when an entry first appears) and the
        # cached pattern positions of the blocks whose structure repeats
        self._pattern, self._positions = _Pattern(self.n), {}
        # Bᵀ y of the contact forces: the model's index gather (a bincount for selection B)
        # instead of a sparse matvec per residual
        gather = getattr(model, "_Bq", None)
        self._Bt_apply = gather.transpose if gather is not None else (
            (lambda y: model.Bt @ y) if model is not None else None
        )

    def _check_contact(self) -> list[int | None]:
        if self.contact is None:
            return []
        if self.model is None or self.contact.mesh is not self.model.mesh:
            raise SolverError("MultibodySystem: the contact must use the model's mesh")
        index = []
        for r in self.contact.rotors:
            if r not in self.bodies:
                raise SolverError(f"MultibodySystem: contact rotor {r.name!r} is not a body")
            sl = self.body_slices[r.name]
            index.append(sl.start if r.n_coordinates else None)
        return index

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
        b = self._body(name)
        sl = self.body_slices[name]
        return b.angular_state(t, q[sl], v[sl])

    def _body(self, name: str):
        for b in self.bodies:
            if b.name == name:
                return b
        raise SolverError(f"MultibodySystem: no body named {name!r}")

    def _omegas(self, t, q, v) -> np.ndarray:
        return np.array([self.rotor_state(r.name, t, q, v)[1] for r in self.contact.rotors])

    def contact_state(
        self, t: float, q: np.ndarray, v: np.ndarray, jacobian: bool = False
    ) -> ContactResult:
        """The :class:`~solver.contact.ContactResult` at ``(t, q, v)``."""
        qm, vm = q[self.mesh_slice], v[self.mesh_slice]
        e, ed = self.model.coordinates(t, qm, vm)
        return self.contact.evaluate(t, e, ed, self._omegas(t, q, v), jacobian)

    def driver_torque(self, name: str, t: float, q: np.ndarray, v: np.ndarray) -> float:
        """Torque [N·m] the drive must apply to a driven rotor: ``J α − τ_contact``."""
        b = self._body(name)
        _, _, alpha = self.rotor_state(name, t, q, v)
        tau = 0.0
        if self.contact is not None and b in self.contact.rotors:
            tau = float(self.contact_state(t, q, v).torque[self.contact.rotors.index(b)])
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
        if self.contact is not None:
            r = self.contact_state(t, q, v)
            Q[ms] += self._Bt_apply(r.Q)
            for k, i in enumerate(self._contact_index):
                if i is not None:
                    Q[i] += r.torque[k]
        return Q

    def _tangent(self, t, q, v):
        """Sparse ``(K, C)`` on one fixed CSR pattern: the entries of every block are mapped to
        their positions once (bodies, mesh, rotor rows) or by a sorted-key lookup (the contact
        block, whose active pairs change) and summed by one ``bincount`` per matrix — no
        COO/CSR intermediates or sparse sums (issue 7)."""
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
        if self.contact is not None:
            self._contact_parts(t, q, v, parts_K, parts_C)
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

    def _contact_parts(self, t, q, v, parts_K: list, parts_C: list) -> None:
        """Entries of ``−∂/∂(q, v)`` of the contact forces and torques, as pattern parts."""
        ms, B = self.mesh_slice, self.model.B
        r = self.contact_state(t, q, v, jacobian=True)
        eye = self._mesh_B_is_identity()
        for A, parts in ((r.dQ_de, parts_K), (r.dQ_dedot, parts_C)):
            A = sp.csr_matrix(A if eye else self.model.Bt @ A @ B)
            if A.nnz:
                rows = np.repeat(np.arange(A.shape[0]), np.diff(A.indptr)) + ms.start
                parts.append((self._lookup(rows, A.indices + ms.start), -A.data))
        free = [(k, i) for k, i in enumerate(self._contact_index) if i is not None]
        if not free:
            return
        for k, i in free:  # a free rotor couples to every mesh coordinate: dense row, column
            one = slice(i, i + 1)
            tau_e, tau_ed, q_w = r.dtau_de[k], r.dtau_dedot[k], r.dQ_domega[:, k]
            if not eye:
                tau_e, tau_ed, q_w = B.T @ tau_e, B.T @ tau_ed, B.T @ q_w
            row = self._block_positions(("rotor row", i), one, ms)
            parts_K.append((row, -tau_e))
            parts_C.append((row, -tau_ed))
            parts_C.append((self._block_positions(("rotor column", i), ms, one), -q_w))
        ks, idx = [k for k, _ in free], np.array([i for _, i in free])
        pos = self._lookup(np.repeat(idx, idx.size), np.tile(idx, idx.size))
        parts_C.append((pos, -r.dtau_domega[np.ix_(ks, ks)].ravel()))

    def _mesh_B_is_identity(self) -> bool:
        """Whether the mesh's linear-joint matrix ``B`` is the identity (no eliminations)."""
        if not hasattr(self, "_B_eye"):
            B = self.model.B
            self._B_eye = B.shape[0] == B.shape[1] and (B != sp.identity(B.shape[0])).nnz == 0
        return self._B_eye

    def dense_tangent(self, t: float, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tangents ``(K, C)`` as dense ``(n, n)`` arrays, the same numbers as :meth:`tangent`.

        For the small systems that the implicit integrators solve densely (``n + m`` up to
        ``DENSE_NEWTON_LIMIT``) every block is written in place into two preallocated arrays:
        the mesh tangents from their CSR arrays, the contact's mesh block through ``B`` (skipped
        when ``B`` is the identity, as for a closed belt), the rotor rows and columns by fancy
        indexing. The sparse route (:meth:`tangent`) builds ~20 COO/CSR intermediates and sparse
        sums per call, which cost more than the arithmetic for ``n ≈ 65`` (issue 7).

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
            _add_block(K[ms, ms], Km)
            _add_block(C[ms, ms], Cm)
        if self.contact is not None:
            self._contact_dense(t, q, v, K, C)
        return K, C

    def _mesh_B(self) -> np.ndarray | None:
        """Dense ``B (n_coordinates, n_mesh)`` of the mesh's linear joints, None if the identity."""
        if not hasattr(self, "_B_dense"):
            self._B_dense = None if self._mesh_B_is_identity() else self.model.B.toarray()
        return self._B_dense

    def _contact_dense(self, t, q, v, K: np.ndarray, C: np.ndarray) -> None:
        """Add ``−∂/∂(q, v)`` of the contact forces and torques to dense ``K, C`` in place."""
        ms = self.mesh_slice
        r = self.contact_state(t, q, v, jacobian=True)
        Bd = self._mesh_B()
        Kmm, Cmm = K[ms, ms], C[ms, ms]  # views
        if Bd is None:
            _add_block(Kmm, r.dQ_de, -1.0)
            _add_block(Cmm, r.dQ_dedot, -1.0)
        else:
            Kmm -= Bd.T @ (r.dQ_de @ Bd)
            Cmm -= Bd.T @ (r.dQ_dedot @ Bd)
        free = [(k, i) for k, i in enumerate(self._contact_index) if i is not None]
        if not free:
            return
        ks, idx = [k for k, _ in free], np.array([i for _, i in free])
        tau_e, tau_ed, q_w = r.dtau_de[ks], r.dtau_dedot[ks], r.dQ_domega[:, ks]
        if Bd is not None:
            tau_e, tau_ed, q_w = tau_e @ Bd, tau_ed @ Bd, Bd.T @ q_w
        # rotor coordinates are distinct, so plain fancy-index updates do not collide
        K[idx, ms] -= tau_e
        C[idx, ms] -= tau_ed
        C[ms, idx] -= q_w
        C[np.ix_(idx, idx)] -= r.dtau_domega[np.ix_(ks, ks)]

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


def _add_block(out: np.ndarray, A, scale: float = 1.0) -> None:
    """``out += scale · A`` for a dense view ``out`` and a sparse or dense ``A`` of its shape.

    Sparse ``A`` is added entry by entry (no dense copy of ``A``): a canonical CSR (unique,
    sorted entries) by one fancy-index update, anything else by :func:`numpy.add.at`, which
    sums duplicates.
    """
    if not sp.issparse(A):
        out += scale * np.asarray(A, dtype=float)
        return
    if A.format == "csr":
        rows = np.repeat(np.arange(A.shape[0]), np.diff(A.indptr))
        cols, data = A.indices, A.data
    else:
        A = sp.coo_matrix(A)
        rows, cols, data = A.row, A.col, A.data
    if not data.size:
        return
    vals = data if scale == 1.0 else scale * data
    if A.format == "csr" and A.has_canonical_format:
        out[rows, cols] += vals  # unique (row, col): the buffered update is exact and faster
    else:
        np.add.at(out, (rows, cols), vals)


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
