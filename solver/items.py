"""The item protocol of a multibody system: what an item sees of the system, and force items.

A :class:`~solver.multibody.MultibodySystem` is a container of items, each with its own
coordinates (an ANCF mesh's reduced coordinates, a body's), mass, generalized forces with their
tangent, and constraints. Items refer to each other only through markers (:mod:`solver.markers`)
and see the system through a :class:`SystemView`: the coordinate layout, the mesh map
``e = B q + b(t)`` and the fixed sparsity pattern of the tangents.

Force items (:class:`ForceItem`: force elements in :mod:`solver.force_elements`, contacts in
:mod:`solver.contact`) add generalized forces and their tangents ``K = −∂Q/∂q``,
``C = −∂Q/∂v``. A new kind writes :meth:`ForceItem.add_forces` and
:meth:`ForceItem.tangent_entries` (COO triplets on system coordinates); the sparse and dense
assembly come from this base class, and a kind whose blocks repeat may override them for speed
(the belt contact does).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.sparse as sp

from solver.errors import SolverError
from solver.fastsparse import add_csr

__all__ = ["ForceItem", "SystemView", "add_block", "shape_at", "tangent_hooks"]


@dataclass
class SystemView:
    """What an item needs of the system: the layout, the mesh map and the tangent pattern.

    Attributes
    ----------
    n : int
        Number of full system coordinates ``x`` (items see all of them: the coordinates that
        drivers prescribe are eliminated by the system, ``x = T y + g(t)``).
    mesh_slice : slice
        Reduced mesh coordinates in ``x``.
    body_index : dict name -> ndarray of int
        Each body's coordinates in the full coordinates ``x`` (driven ones included).
    extra : slice
        A joint's own (non-generalized) coordinates; empty for other items.
    model : AncfModel or None
        The flexible mesh this view shows (one of the system's parts).
    bodies : dict name -> body
    system : MultibodySystem or None
        The owner (tangent-pattern lookups); None for a stand-alone view in tests.
    parts : tuple of (AncfModel, slice)
        Every flexible part of the system and its reduced coordinates in ``x`` (empty: the one
        part ``(model, mesh_slice)``); :meth:`part` gives the view of one of them.
    """

    n: int
    mesh_slice: slice
    body_index: dict
    extra: slice = field(default_factory=lambda: slice(0, 0))
    model: object = None
    bodies: dict = field(default_factory=dict)
    system: object = None
    parts: tuple = ()
    _cache: dict = field(default_factory=dict, repr=False)

    # -- layout ------------------------------------------------------------------------------------
    def body(self, name: str, who: str):
        """The body ``name`` (a one-line error naming ``who`` refers to it if there is none)."""
        if name not in self.body_index:
            known = ", ".join(sorted(self.body_index)) or "none"
            raise SolverError(f"{who}: unknown body {name!r} (bodies: {known})")
        return self.bodies.get(name)

    def angle(self, body: str | None, who: str) -> int | None:
        """Full-coordinate index of the angle of planar body ``body`` (None for the ground,
        ``body`` None); one line naming ``who`` if the body has no angle coordinate."""
        if body is None:
            return None
        b = self.body(body, who)
        k = getattr(b, "angle_index", None)
        if k is None:
            raise SolverError(f"{who}: body {body!r} has no angle coordinate")
        return int(self.body_index[body][k])

    def is_free(self, i: int) -> bool:
        """Whether full coordinate ``i`` is a coordinate of the system (not driven)."""
        return self.system is None or self.system.root[i] >= 0

    # -- the mesh ----------------------------------------------------------------------------------
    def part(self, key=0) -> SystemView:
        """The view of one flexible part: ``key`` its index or its mesh (items that hold a mesh
        find their part by it). The view shares the layout and the pattern and has its own
        cache (element rows, shapes and ``B`` are per mesh)."""
        parts = self.parts or ((self.model, self.mesh_slice),)
        if not isinstance(key, (int, np.integer)):
            hits = [k for k, (m, _) in enumerate(parts) if m is not None and m.mesh is key]
            if not hits:
                raise SolverError("the mesh is not a part of the system")
            key = hits[0]
        if not 0 <= key < len(parts) or parts[key][0] is None:
            raise SolverError(f"no flexible part {key} (the system has {len(self.parts)})")
        model, sl = parts[key]
        if model is self.model and sl == self.mesh_slice:
            return self
        view = self._cache.get(("part", int(key)))
        if view is None:
            view = replace(self, model=model, mesh_slice=sl, _cache={})
            self._cache[("part", int(key))] = view
        return view

    def element_rows(self, element: int) -> np.ndarray:
        """Global mesh coordinates of ``element`` ``(n_coords,)``."""
        if "dof" not in self._cache:
            self._cache["dof"] = self.model.mesh.dof_map
        return self._cache["dof"][element]

    def moving_shape(self, element: int, u: float) -> tuple[np.ndarray, ...]:
        """Shape functions and their first/second derivatives at ``(u, 0, 0)``; the last point is
        kept because constraints, Jacobian and force Jacobian of one Newton iterate share it."""
        key = ("U", element)
        hit = self._cache.get(key)
        if hit is None or hit[0] != u:
            x = (u, 0.0, 0.0)
            hit = (u,) + tuple(shape_at(self.model, element, x, k) for k in (0, 1, 2))
            self._cache[key] = hit
        return hit[1:]

    def fixed_shape(self, element: int, x, order: int) -> np.ndarray:
        """:func:`shape_at` a fixed material point, memoised (marker points do not move)."""
        key = ("S", element, tuple(x), order)
        if key not in self._cache:
            self._cache[key] = shape_at(self.model, element, x, order)
        return self._cache[key]

    def mesh_coordinates(self, t: float, q: np.ndarray) -> np.ndarray:
        """``e = B q_mesh + b(t)``."""
        return self.model.coordinates(t, q[self.mesh_slice])[0]

    def mesh_state(self, t: float, q: np.ndarray, v: np.ndarray):
        """``(e, ė)`` of the mesh: ``B q + b(t)`` and ``B v + ḃ(t)``."""
        sl = self.mesh_slice
        return self.model.coordinates(t, q[sl], v[sl])

    def lift(self, element: int, rows: np.ndarray) -> np.ndarray:
        """Map ``rows (k, n_coords)`` on element coordinates to system coordinates ``(k, n)``."""
        key = ("B", element)
        if key not in self._cache:  # dense rows of B for the element (n_coords, n_mesh_dof)
            self._cache[key] = self.model.B[self.element_rows(element)].toarray()
        out = np.zeros((rows.shape[0], self.n))
        out[:, self.mesh_slice] = rows @ self._cache[key]
        return out

    def mesh_Bt(self, y: np.ndarray) -> np.ndarray:
        """``Bᵀ y`` for a force ``y`` on the mesh coordinates: the model's index gather (a
        bincount for a selection ``B``) instead of a sparse matvec; for ``B = I`` the scatter's
        ``0 + y`` itself (the same numbers, −0 → +0, without the bincount)."""
        if self.mesh_B_is_identity():
            return y + 0.0
        gather = getattr(self.model, "_Bq", None)
        return gather.transpose(y) if gather is not None else self.model.Bt @ y

    def mesh_B_is_identity(self) -> bool:
        """Whether the mesh's linear-joint matrix ``B`` is the identity (no eliminations)."""
        if "B eye" not in self._cache:
            B = self.model.B
            self._cache["B eye"] = (
                B.shape[0] == B.shape[1] and (B != sp.identity(B.shape[0])).nnz == 0
            )
        return self._cache["B eye"]

    def mesh_B_dense(self) -> np.ndarray | None:
        """Dense ``B (n_coordinates, n_mesh)``, None if it is the identity."""
        if "B dense" not in self._cache:
            self._cache["B dense"] = None if self.mesh_B_is_identity() else self.model.B.toarray()
        return self._cache["B dense"]

    # -- the tangent pattern -----------------------------------------------------------------------
    def lookup(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Positions of the entries ``(rows, cols)`` in the system's fixed tangent pattern (the
        pattern grows to hold new entries)."""
        return self.system._lookup(rows, cols)

    def block_positions(self, key, rows: slice, cols: slice) -> np.ndarray:
        """Pattern positions of the dense block ``rows × cols`` (slices or index arrays of full
        coordinates, row-major), cached by ``key``."""
        return self.system._block_positions(key, rows, cols)


def shape_at(model, element: int, x, order: int) -> np.ndarray:
    """Shape functions of one mesh element at local point ``x (3,)`` [m]: order 0 ``(n_shape,)``,
    1 ``(3, n_shape)``, 2 ``(3, 3, n_shape)``."""
    el, size = model.mesh.element, model.mesh.sizes[element : element + 1]
    pts = np.asarray(x, dtype=float).reshape(1, 3)
    if order == 0:
        return el.shape(pts, size)[0, 0]
    if order == 1:
        return el.shape_derivatives(pts, size)[0, 0]
    return el.shape_second(pts, size)[0, 0]


class ForceItem(ABC):
    """Base of the items that add generalized forces (force elements, contacts).

    Subclasses set ``name`` and implement :meth:`add_forces` and :meth:`tangent_entries`;
    :meth:`bind` checks their references once when the system is assembled.
    """

    name: str = "force"

    def bind(self, view: SystemView) -> None:  # noqa: B027  (optional hook: no references)
        """Check the item's references (bodies, the mesh) against the system; called once."""

    @abstractmethod
    def add_forces(self, view: SystemView, t: float, q: np.ndarray, v: np.ndarray,
                   Q: np.ndarray) -> None:
        """Add the generalized forces [N, N·m] of the item to ``Q (n,)`` in place."""

    def energy(self, view: SystemView, t: float, q: np.ndarray) -> tuple[float, float]:
        """``(elastic, potential)`` energy [J] stored by the item at full coordinates ``q``:
        springs are elastic, loads of fixed direction potential (``−F·r``); 0 for items whose
        forces are not conservative (dampers, friction)."""
        return 0.0, 0.0

    def tangent_entries(self, view: SystemView, t: float, q: np.ndarray, v: np.ndarray):
        """``(rows, cols, k, c)``: COO entries of ``K = −∂Q/∂q`` and ``C = −∂Q/∂v`` on system
        coordinates (``k``, ``c`` values on the same ``(rows, cols)``; duplicates are summed).

        A kind defines this, or (for speed) both :meth:`add_tangent_parts` and
        :meth:`add_dense_tangent` itself, as the belt contact does; :func:`tangent_hooks` checks
        it when the system is assembled."""
        raise TypeError(f"{type(self).__name__} defines no tangent (see tangent_hooks)")

    def add_tangent_parts(self, view: SystemView, t: float, q: np.ndarray, v: np.ndarray,
                          parts_K: list, parts_C: list) -> None:
        """Append ``(pattern positions, values)`` of ``K`` and ``C`` to the sparse assembly."""
        rows, cols, k, c = self.tangent_entries(view, t, q, v)
        if len(rows):
            pos = view.lookup(np.asarray(rows), np.asarray(cols))
            parts_K.append((pos, np.asarray(k, dtype=float)))
            parts_C.append((pos, np.asarray(c, dtype=float)))

    def add_dense_tangent(self, view: SystemView, t: float, q: np.ndarray, v: np.ndarray,
                          K: np.ndarray, C: np.ndarray) -> None:
        """Add ``K`` and ``C`` to dense ``(n, n)`` arrays in place."""
        rows, cols, k, c = self.tangent_entries(view, t, q, v)
        if len(rows):
            np.add.at(K, (rows, cols), k)
            np.add.at(C, (rows, cols), c)


def add_block(out: np.ndarray, A, scale: float = 1.0) -> None:
    """``out += scale · A`` for a dense view ``out`` and a sparse or dense ``A`` of its shape.

    Sparse ``A`` is added entry by entry (no dense copy of ``A``), duplicates summed: a CSR by
    the compiled :func:`solver.fastsparse.add_csr`, anything else by :func:`numpy.add.at`.
    """
    if not sp.issparse(A):
        out += scale * np.asarray(A, dtype=float)
        return
    if A.format == "csr":
        add_csr(out, A, scale)  # one compiled loop (duplicates summed in storage order)
        return
    A = sp.coo_matrix(A)
    if A.nnz:
        np.add.at(out, (A.row, A.col), A.data if scale == 1.0 else scale * A.data)


def tangent_hooks(item: ForceItem) -> bool:
    """Whether a force item provides its tangent: its own :meth:`ForceItem.tangent_entries`, or
    both assembly hooks of its own (the system refuses an item with neither)."""
    cls = type(item)
    own = [getattr(cls, h) is not getattr(ForceItem, h)
           for h in ("tangent_entries", "add_tangent_parts", "add_dense_tangent")]
    return own[0] or (own[1] and own[2])
