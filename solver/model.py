"""The ANCF model: mesh, elastic forces and loads as a :class:`~solver.system.MechanicalSystem`.

Mesh coordinates obey the eliminated linear joints ``e = B q + b(t)``; ``b(t)`` carries prescribed
coordinates that follow time functions. With the constant mass ``M`` of the mesh,

    M̄ = BᵀMB (constant, factorised once),   Q̄(t, q, v) = Bᵀ (Q(e, ė, t) − M b̈(t)),
    K̄ = Bᵀ K B,   C̄ = Bᵀ C B,

where ``Q`` sums the elastic (and damping) element forces and the constant gravity / dead loads.
Everything constant is laid out at construction: ``q → e_el`` is an index take (a sparse product
only where joints couple coordinates), ``Bᵀ Σ Q_e`` a ``bincount``, and ``Bᵀ (Σ K_e) B`` fills the
data array of a fixed CSR pattern in one pass over the element entries.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from solver._jit import njit
from solver.errors import SolverError
from solver.fastsparse import square_constructor
from solver.forces import FORCE_MODELS, ElasticForce, Material
from solver.forces.loads import distributed_load, gravity_forces, point_load
from solver.system import MechanicalSystem

__all__ = ["AncfModel", "DistributedLoad", "LoadedModel", "PointLoad", "PrescribedMotion"]

_FD_STEP = 1e-4  # s; central-difference step for prescribed velocities/accelerations not given


class _Gather:
    """``y = A x`` and ``z = Aᵀ y`` for a constant sparse ``A (m, n)``.

    ANCF joint matrices are selections (pins, prescribed and shared coordinates give at most one
    entry per row of ``B``); then the products are an index take and the compiled
    :func:`scatter_add` (≈2 µs for 1000 rows) instead of scipy's sparse matvec (≈8 µs of call
    overhead each). Rows with couplings (rigid, gradient-transformed or C² joints) keep the CSR
    product.
    """

    def __init__(self, A: sp.spmatrix) -> None:
        A = sp.csr_matrix(A, dtype=float)
        A.sum_duplicates()
        A.eliminate_zeros()
        self.shape = A.shape
        counts = np.diff(A.indptr)
        self.select = A.shape[0] > 0 and counts.max() <= 1
        if self.select:
            rows = np.repeat(np.arange(A.shape[0]), counts)
            self.idx = np.zeros(A.shape[0], dtype=np.intp)
            self.val = np.zeros(A.shape[0])
            self.idx[rows], self.val[rows] = A.indices, A.data
            # pure selection: no multiply needed
            self.unit = bool(counts.min() == 1 and np.all(A.data == 1.0))
        self.A, self.At = A, A.T.tocsr()

    def __call__(self, x: np.ndarray, add: np.ndarray | None = None) -> np.ndarray:
        """``A x`` (``(m,)``), plus ``add (m,)`` when given (one compiled pass for a selection)."""
        if not self.select:
            return self.A @ x if add is None else self.A @ x + add
        if add is None:
            return x[self.idx] if self.unit else x[self.idx] * self.val
        out = np.empty(self.shape[0])
        gather_add(out, x, self.idx, self.val, self.unit, add)
        return out

    def transpose(self, y: np.ndarray, add: np.ndarray | None = None) -> np.ndarray:
        """``Aᵀ y`` for ``y (m,)``, plus ``add (n,)`` when given (added after the sums)."""
        if not self.select:
            out = self.At @ y
            if add is not None:
                out += add
            return out
        out = np.zeros(self.shape[1])
        scatter_add(out, self.idx, y, self.val, self.unit, _NOTHING if add is None else add)
        return out


class _Projector:
    """``K̄ = Σ_e B_eᵀ K_e B_e`` into a fixed CSR pattern, ``B_e`` the element rows of ``B``.

    ``K̄.data`` is linear in the element matrices, ``K̄.data = T · vec(K_e)`` with a constant
    ``T (nnz, n_el·n_c²)`` built once; for selection ``B`` each column of ``T`` has at most one
    entry and the product is one ``bincount``. Replaces COO → CSR assembly plus two sparse products
    (≈1–2 ms for a 16-element cable) by one pass over the element entries.
    """

    def __init__(self, Bg: _Gather, n_el: int, nc: int) -> None:
        A = Bg.A.tocoo()
        order = np.lexsort((A.col, A.row))
        r, w = A.row[order].astype(np.int64), A.data[order]
        a = A.col[order].astype(np.int64)  # a·n + b below overflows int32 beyond n ≈ 46 000
        el, loc = r // nc, r % nc
        counts = np.bincount(el, minlength=n_el)
        starts = np.cumsum(counts) - counts
        # every ordered pair (k1, k2) of B entries whose rows lie in the same element
        rep = counts[el]
        k1 = np.repeat(np.arange(r.size), rep)
        pos = np.arange(k1.size) - np.repeat(np.cumsum(rep) - rep, rep)
        k2 = starts[el[k1]] + pos
        src = el[k1] * nc * nc + loc[k1] * nc + loc[k2]
        n = Bg.shape[1]
        key, inv = np.unique(a[k1] * n + a[k2], return_inverse=True)
        self.n, self.nnz = n, key.size
        self.key = key  # row-major index r·n + c of each pattern entry in a dense (n, n) array
        self.indices = (key % n).astype(np.int32)
        self.indptr = np.searchsorted(key // n, np.arange(n + 1)).astype(np.int32)
        vals = w[k1] * w[k2]
        size = n_el * nc * nc
        self.select = Bg.select and np.unique(src).size == src.size
        if self.select:
            self.pos = np.full(size, 0, dtype=np.intp)
            self.wt = np.zeros(size)
            self.pos[src], self.wt[src] = inv, vals
            self.unit = bool(src.size == size and np.all(vals == 1.0))
            self.dense_pos = key[self.pos]  # the same scatter into a dense (n, n) array
        else:
            self.T = sp.csr_matrix((vals, (inv, src)), shape=(self.nnz, size))

    def __call__(self, ke: np.ndarray) -> sp.csr_matrix:
        x = ke.reshape(-1)
        if not self.select:
            data = self.T @ x
        else:
            data = np.zeros(self.nnz)
            scatter_add(data, self.pos, x, self.wt, self.unit, _NOTHING)
        # own index arrays: callers may sort / prune the returned matrix in place
        return _csr(data, self.indices.copy(), self.indptr.copy(), self.n)

    def dense(self, ke: np.ndarray) -> np.ndarray:
        """``K̄`` as a dense ``(n, n)`` array (the same sums, in the same order, as
        :meth:`__call__`): for the dense Newton path, without a CSR matrix and its ``toarray``."""
        x = ke.reshape(-1)
        out = np.zeros(self.n * self.n)
        if not self.select:
            out[self.key] = self.T @ x
        else:
            scatter_add(out, self.dense_pos, x, self.wt, self.unit, _NOTHING)
        return out.reshape(self.n, self.n)


@njit
def scatter_add(out: np.ndarray, pos: np.ndarray, x: np.ndarray, wt: np.ndarray,
                unit: bool, add: np.ndarray) -> None:
    """``out[pos[i]] += x[i]`` (``unit``) or ``x[i] · wt[i]``, in the order of ``i``: what
    ``np.bincount(pos, weights)`` sums, to the last bit, without its index checks and into an
    array of the caller's (a CSR data array or a flattened dense matrix); then
    ``out[:add.size] += add`` (the reduced external forces after the elastic ones, as
    ``Q += Q_ext`` did; ``add`` empty for none)."""
    if unit:
        for i in range(x.size):
            out[pos[i]] += x[i]
    else:
        for i in range(x.size):
            out[pos[i]] += x[i] * wt[i]
    for i in range(add.size):
        out[i] += add[i]


_NOTHING = np.zeros(0)  # scatter_add's ``add`` when there is nothing to add (read only)


@njit
def gather_add(out: np.ndarray, x: np.ndarray, idx: np.ndarray, val: np.ndarray, unit: bool,
               add: np.ndarray) -> None:
    """``out[i] = x[idx[i]] + add[i]`` (``unit``) or ``x[idx[i]] · val[i] + add[i]``: what
    ``x[idx] * val + add`` computes, to the last bit, in one pass instead of three numpy calls
    (the element coordinates ``B_el q + b_el`` of every force and tangent evaluation)."""
    if unit:
        for i in range(out.size):
            out[i] = x[idx[i]] + add[i]
    else:
        for i in range(out.size):
            out[i] = x[idx[i]] * val[i] + add[i]


_csr = square_constructor("csr")


def _scale(fn: Callable[[float], float] | None, t: float) -> float:
    return 1.0 if fn is None else float(fn(t))


@dataclass(frozen=True)
class PointLoad:
    """Point force ``F·scale(t)`` (N) at local point ``x`` (m) of element ``element``."""

    element: int
    x: tuple[float, float, float]
    force: tuple[float, ...]
    scale: Callable[[float], float] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "x", tuple(float(v) for v in self.x) + (0.0,) * (3 - len(self.x)))
        object.__setattr__(self, "force", tuple(float(v) for v in self.force))


@dataclass(frozen=True)
class DistributedLoad:
    """Line load ``q·scale(t)`` (N/m) along the centre line of ``elements`` (all when empty)."""

    q: tuple[float, ...]
    elements: tuple[int, ...] = ()
    scale: Callable[[float], float] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "q", tuple(float(v) for v in self.q))
        object.__setattr__(self, "elements", tuple(int(v) for v in self.elements))


@dataclass(frozen=True)
class PrescribedMotion:
    """Mesh coordinates that follow time functions (eliminated by ``prescribed`` joints).

    Parameters
    ----------
    coordinates : sequence of int
        Global mesh coordinate indices.
    position : callable ``t -> (k,)``
        Values (m or dimensionless gradients).
    velocity, acceleration : callable or None
        Their time derivatives; central differences of ``position`` when None.
    """

    coordinates: tuple[int, ...]
    position: Callable[[float], np.ndarray]
    velocity: Callable[[float], np.ndarray] | None = None
    acceleration: Callable[[float], np.ndarray] | None = None
    name: str = field(default="")

    def __post_init__(self) -> None:
        object.__setattr__(self, "coordinates", tuple(int(c) for c in self.coordinates))

    def values(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration ``(k,)`` each at time ``t``."""
        p = np.asarray(self.position(t), dtype=float).reshape(-1)
        h = _FD_STEP
        near = None  # position(t ± h), evaluated once for both differences

        def neighbours():
            return near or (np.asarray(self.position(t + h)), np.asarray(self.position(t - h)))

        if self.velocity is not None:
            v = np.asarray(self.velocity(t), dtype=float).reshape(-1)
        else:
            near = neighbours()
            v = (near[0] - near[1]) / (2 * h)
        if self.acceleration is not None:
            a = np.asarray(self.acceleration(t), dtype=float).reshape(-1)
        else:
            near = neighbours()
            a = (near[0] - 2 * p + near[1]) / h**2
        return p, np.reshape(v, p.shape), np.reshape(a, p.shape)


class AncfModel(MechanicalSystem):
    """ANCF mesh + elastic force model + loads in reduced coordinates ``q`` (``e = B q + b(t)``).

    Parameters
    ----------
    mesh : solver.mesh.Mesh
    force_model : str or ElasticForce subclass
        ``"cable-eb"``, ``"simplified-eb"``, ``"continuum"``, ``"elastic-line"``, ``"plate-kl"``,
        ``"simplified-plate"`` (:data:`solver.forces.FORCE_MODELS`) or a class.
    material : Material
    section : Section or None
        Stiffness section, default the element's; mass and gravity always integrate over the
        element's own section.
    gravity : array_like (dim,) or None
        Gravitational acceleration (m/s²); constant exact forces.
    loads : sequence of PointLoad / DistributedLoad, or constant loads with
        ``element_forces(mesh) -> (n_el, n_coords)`` and ``scale`` (``solver.forces.plate_loads``)
    damping : float, tuple or None
        The force model's ``damping`` keyword, None for none: (ν₁, ν₂) Pa·s for ``cable-eb``
        (``options={"damping_model": "viscoelastic"}`` for thesis Eq. 4.16–4.21), retardation time
        η (s) for ``elastic-line``, (η_vol, η_dev) Pa·s for ``continuum`` / ``neo-hookean``.
        ``simplified-eb`` has no damping.
    prescribed : sequence of PrescribedMotion
    options : dict
        Further keywords of the force model (``rule``, ``poisson_fix``, ``law``, ``n_gauss``).
    """

    def __init__(self, mesh, force_model: str | type[ElasticForce], material: Material,
                 section=None, gravity=None, loads: Sequence = (), damping=None,
                 prescribed: Sequence[PrescribedMotion] = (), options: dict | None = None) -> None:
        cls = FORCE_MODELS.get(force_model) if isinstance(force_model, str) else force_model
        if cls is None:
            raise SolverError(f"AncfModel: unknown force model {force_model!r}, expected one of "
                              f"{sorted(FORCE_MODELS)}")
        el = mesh.element
        self.mesh, self.material = mesh, material
        section = getattr(el, "section", None) if section is None else section
        kw = dict(options or {})
        if damping is not None:
            kw["damping"] = damping
        accepted = inspect.signature(cls).parameters
        unknown = sorted(set(kw) - set(accepted))
        if unknown:
            raise SolverError(f"AncfModel: force model {cls.__name__} does not take {unknown}")
        self.elastic = cls(el, mesh.sizes, mesh.element_coordinates(), material, section, **kw)
        self.damped = damping is not None and hasattr(self.elastic, "damping_forces")
        self.dof_map = mesh.dof_map
        self.B = sp.csr_matrix(mesh.constraints.B)
        self.Bt = self.B.T.tocsr()
        self.b = np.asarray(mesh.constraints.b, dtype=float)
        self.M_full = mesh.mass_matrix(material.rho)
        super().__init__(self.Bt @ self.M_full @ self.B)
        self.Q_gravity = np.zeros(mesh.n_coordinates)
        if gravity is not None:
            Qg = gravity_forces(el, mesh.sizes, material.rho, gravity)
            self.Q_gravity = mesh.assemble_vector(Qg)
        self._loads = [self._load_vector(ld) for ld in loads]
        self.prescribed = tuple(prescribed)
        self._check_prescribed()
        self._moving, self._G = self._prescribed_map()
        where = {int(c): i for i, c in enumerate(self._moving)}
        # each motion's columns in the moving coordinates (prescribed_state runs once per time)
        self._moving_cols = [[where[int(c)] for c in pm.coordinates] for pm in self.prescribed]
        self._setup_fast_paths()

    # -- set-up ------------------------------------------------------------------------------------
    def _setup_fast_paths(self) -> None:
        """Everything constant in the force/tangent calls: gather, scatter and Bᵀ·B maps, the
        reduced external loads, an empty damping matrix."""
        dof = self.dof_map
        n_el, nc = dof.shape
        self._dof_flat = dof.ravel()
        self._gather = _Gather(self.B[self._dof_flat])  # q -> element coordinates
        self._Bq = _Gather(self.B)  # q -> mesh coordinates (subclass hooks, coordinates())
        self._project = _Projector(self._gather, n_el, nc)
        self._b_el = self.b[self._dof_flat]
        self._Qg_red = self.Bt @ self.Q_gravity
        self._loads_red = [(self.Bt @ vec, fn) for vec, fn in self._loads]
        self._BtM = (self.Bt @ self.M_full).tocsr() if self.prescribed else None
        self._C0 = sp.csr_matrix((self.n, self.n))
        self._zeros_b = np.zeros_like(self.b)
        # a subclass that changes the mesh or external forces keeps the generic path
        cls = type(self)
        self._fast_mesh_forces = cls.mesh_forces is AncfModel.mesh_forces
        self._fast_external = cls.external_forces is AncfModel.external_forces
        self._fast_tangent = cls._tangent is AncfModel._tangent

    def _load_vector(self, load):
        mesh, el = self.mesh, self.mesh.element
        n_el = mesh.n_elements
        Qe = np.zeros((n_el, el.n_coords))
        if isinstance(load, PointLoad):
            if not 0 <= load.element < n_el:
                raise SolverError(f"PointLoad: element {load.element} not in 0..{n_el - 1}")
            i = load.element
            Qe[i] = point_load(el, mesh.sizes[i : i + 1], load.x, load.force)[0]
        elif isinstance(load, DistributedLoad):
            idx = np.array(load.elements or range(n_el))
            if idx.min() < 0 or idx.max() >= n_el:
                raise SolverError(f"DistributedLoad: elements {load.elements} not in 0..{n_el - 1}")
            Qe[idx] = distributed_load(el, mesh.sizes[idx], load.q)
        elif callable(getattr(load, "element_forces", None)):
            # constant loads that integrate themselves (plate surface, pressure and edge loads)
            Qe = np.asarray(load.element_forces(mesh), dtype=float)
        else:
            raise SolverError(f"AncfModel: unknown load {load!r} (PointLoad, DistributedLoad or "
                              "a load with element_forces(mesh))")
        return mesh.assemble_vector(Qe), load.scale

    def _check_prescribed(self) -> None:
        for p in self.prescribed:
            idx = np.array(p.coordinates)
            if idx.size == 0 or idx.min() < 0 or idx.max() >= self.mesh.n_coordinates:
                raise SolverError(
                    f"prescribed motion {p.name or idx.tolist()}: coordinates out of range")
            if self.B[idx].nnz:
                raise SolverError(f"prescribed motion {p.name or idx.tolist()}: coordinates "
                                  "not eliminated by a 'prescribed' joint")

    def _prescribed_map(self) -> tuple[np.ndarray, np.ndarray | None]:
        """Moving coordinates ``(k,)`` and ``G (n_coordinates, k)``: ``b(t) = b + G (p(t) − p0)``.

        A moving coordinate was eliminated as a constant, and so were the coordinates joined to
        it (a pin partner copies it). G is a particular solution of the joints for a unit change
        of each moving coordinate: the joints are rebuilt with the moving components left free
        (the other components of those prescribed joints stay fixed), and ``G = B' Z`` with
        ``B'[moving] Z = I``. Any particular solution serves, since ``B q`` spans the rest.
        """
        from solver.constraints import Joint

        if not self.prescribed:
            return np.zeros(0, dtype=int), None
        mesh = self.mesh
        moving = np.unique(np.concatenate([np.array(p.coordinates) for p in self.prescribed]))
        kinds, d = mesh.element.node_kinds, mesh.element.dim
        per_node = len(kinds) * d
        nodes = set((moving // per_node).tolist())
        joints = []
        for j in mesh.joints:
            if j.kind != "prescribed" or j.nodes[0] not in nodes:
                joints.append(j)
                continue
            node = j.nodes[0]
            for kind in j.kinds or kinds:
                k = kinds.index(kind)
                comps = range(d) if j.components is None else j.components
                keep = tuple(c for c in comps if node * per_node + k * d + c not in moving)
                if keep:
                    joints.append(Joint("prescribed", (node,), kinds=(kind,), components=keep,
                                        name=j.name))
        free = type(mesh)(mesh.element, mesh.nodes, mesh.connectivity, mesh.sizes, tuple(joints))
        Bf = free.constraints.B.tocsr()
        Z = np.linalg.pinv(Bf[moving].toarray())
        return moving, np.asarray(Bf @ Z)

    # -- configuration -----------------------------------------------------------------------------
    def prescribed_state(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``b(t), ḃ(t), b̈(t)`` each ``(n_coordinates,)``, joined copies included."""
        k = self._moving.size
        p0 = self.b[self._moving]
        p, pd, pdd = p0.copy(), np.zeros(k), np.zeros(k)
        for pm, cols in zip(self.prescribed, self._moving_cols, strict=True):
            p[cols], pd[cols], pdd[cols] = pm.values(t)
        if self._G is None:
            return self.b.copy(), np.zeros_like(self.b), np.zeros_like(self.b)
        return self.b + self._G @ (p - p0), self._G @ pd, self._G @ pdd

    def coordinates(self, t: float, q: np.ndarray, v: np.ndarray | None = None):
        """Mesh coordinates ``e = B q + b(t)`` and velocities ``ė = B v + ḃ(t)``."""
        b, bd, _ = self._prescribed_fast(t)
        return self._Bq(q, b), (None if v is None else self._Bq(v, bd))

    def external_forces(self, t: float) -> np.ndarray:
        """Gravity + loads at time (load factor) ``t``, ``(n_coordinates,)`` (N)."""
        Q = self.Q_gravity.copy()
        for vec, fn in self._loads:
            Q += _scale(fn, t) * vec
        return Q

    def element_forces(self, ee: np.ndarray, eed: np.ndarray | None = None) -> np.ndarray:
        """Internal generalized forces ``(n_el, n_coords)`` (N) of every element: elastic, plus
        viscous when the model is damped and element velocities ``eed`` are given; ``ee``,
        ``eed (n_el, n_coords)``."""
        Qe = self.elastic.forces(ee)
        if self.damped and eed is not None:
            Qe = Qe + self.elastic.damping_forces(ee, eed)
        return Qe

    def mesh_forces(self, t: float, e: np.ndarray, edot: np.ndarray | None) -> np.ndarray:
        """Total generalized force on the mesh coordinates ``Q (n_coordinates,)`` (N)."""
        Qe = self.element_forces(e[self.dof_map], None if edot is None else edot[self.dof_map])
        Q = np.bincount(self._dof_flat, weights=Qe.ravel(), minlength=self.mesh.n_coordinates)
        return Q + self.external_forces(t)

    # -- MechanicalSystem hooks --------------------------------------------------------------------
    def _prescribed_fast(self, t):
        """``b(t), ḃ(t), b̈(t)`` for internal use (shared read-only arrays when nothing moves)."""
        if not self.prescribed:
            return self.b, self._zeros_b, self._zeros_b
        # forces and tangent of one Newton iteration ask for the same t: evaluate the time
        # functions (central differences when no derivatives are given) once per time
        cached = getattr(self, "_prescribed_cache", None)
        if cached is None or cached[0] != t:
            cached = (t, self.prescribed_state(t))
            self._prescribed_cache = cached
        return cached[1]

    def _element_state(self, t, q, v, b, bd):
        """Element coordinates ``(n_el, n_c)`` and velocities (None when undamped)."""
        shape = self.dof_map.shape
        if not self.prescribed:
            ee = self._gather(q, self._b_el).reshape(shape)
            return ee, (self._gather(v).reshape(shape) if self.damped else None)
        ee = self._gather(q, b[self._dof_flat]).reshape(shape)
        if not self.damped:
            return ee, None
        return ee, self._gather(v, bd[self._dof_flat]).reshape(shape)

    def _forces(self, t, q, v):
        b, bd, bdd = self._prescribed_fast(t)
        if not self._fast_mesh_forces:  # subclass hook: full mesh vectors
            e, ed = self._Bq(q, b), self._Bq(v, bd)
            Q = self.mesh_forces(t, e, ed)
            if self.prescribed:
                Q = Q - self.M_full @ bdd
            return self._Bq.transpose(Q)
        ee, ed = self._element_state(t, q, v, b, bd)
        Qe = self.element_forces(ee, ed)
        if self._fast_external:
            Q = self._gather.transpose(Qe.reshape(-1), self._Qg_red)
            for vec, fn in self._loads_red:
                Q += _scale(fn, t) * vec
        else:
            Q = self._gather.transpose(Qe.reshape(-1), self.Bt @ self.external_forces(t))
        if self.prescribed:
            Q -= self._motion_inertia(t, bdd)
        return Q

    def _motion_inertia(self, t, bdd):
        """``Bᵀ M b̈(t)`` (reduced), once per time: every Newton residual of a step asks for the
        same t, and the sparse product costs as much as the gather and scatter together."""
        cached = getattr(self, "_inertia_cache", None)
        if cached is None or cached[0] != t or cached[1] is not bdd:
            cached = (t, bdd, self._BtM @ bdd)
            self._inertia_cache = cached
        return cached[2]

    def _element_tangents(self, t, q, v):
        """Element stiffness and damping matrices ``(n_el, n_c, n_c)`` (damping None when
        undamped)."""
        b, bd, _ = self._prescribed_fast(t)
        ee, ed = self._element_state(t, q, v, b, bd)
        fused = getattr(self.elastic, "tangents", None) if self.damped else None
        if fused is not None:
            # one pass over the shared point kinematics (Continuum, CableEB): same numbers as
            # the three separate calls below
            Ke, Ce, Kd = fused(ee, ed)
            return Ke + Kd, Ce
        Ke = self.elastic.tangent(ee)
        if not self.damped:
            return Ke, None
        if hasattr(self.elastic, "damping_stiffness"):
            Ke = Ke + self.elastic.damping_stiffness(ee, ed)
        return Ke, self.elastic.damping_matrix(ee)

    def _tangent(self, t, q, v):
        Ke, Ce = self._element_tangents(t, q, v)
        return self._project(Ke), (self._C0 if Ce is None else self._project(Ce))

    def dense_tangent(self, t: float, q: np.ndarray, v: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray | sp.csr_matrix]:
        """Tangents ``(K, C)`` for the dense Newton path of the implicit integrators.

        The same numbers as :meth:`~solver.system.MechanicalSystem.tangent`, scattered from the
        element matrices straight into dense arrays (no CSR matrix, no ``toarray``).

        Parameters
        ----------
        t : float
            Time [s].
        q, v : ndarray (n,)
            Reduced coordinates and velocities.

        Returns
        -------
        K : ndarray (n, n)
            ``−∂Q/∂q`` [N/m], a new array the caller may modify.
        C : ndarray (n, n) or sparse (n, n)
            ``−∂Q/∂v`` [N·s/m]; the empty sparse matrix when the model is undamped.
        """
        self.njev += 1
        if not self._fast_tangent:  # a subclass adds tangent terms of its own
            K, C = self._tangent(t, q, v)
            return K.toarray(), C
        Ke, Ce = self._element_tangents(t, q, v)
        return self._project.dense(Ke), (self._C0 if Ce is None else self._project.dense(Ce))

    # -- energies and reactions --------------------------------------------------------------------
    def strain_energy(self, q: np.ndarray, t: float = 0.0) -> float:
        """Elastic strain energy (J)."""
        return self._strain_energy(self.coordinates(t, q)[0])

    def _strain_energy(self, e: np.ndarray) -> float:
        return float(self.elastic.energy(e[self.dof_map]).sum())

    def gravity_potential(self, q: np.ndarray, t: float = 0.0) -> float:
        """Gravity potential ``−Q_gᵀ e`` (J), zero at e = 0."""
        return self._gravity_potential(self.coordinates(t, q)[0])

    def _gravity_potential(self, e: np.ndarray) -> float:
        return float(-self.Q_gravity @ e)

    def potential(self, q: np.ndarray) -> float:
        """Strain energy + gravity potential (J); dead loads with a scale are not included."""
        return self.strain_energy(q) + self.gravity_potential(q)

    def reactions(self, t: float, q: np.ndarray, v: np.ndarray | None = None,
                  a: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Loads the structure transmits to the eliminated coordinates, ``Q − M ë`` there.

        Returns ``(indices (k,), values (k,))`` for the coordinates eliminated by ``prescribed``
        joints and prescribed motions (statics: ``v = a = None`` means at rest). The support
        reaction on the structure is the negative.
        """
        v = np.zeros(self.n) if v is None else v
        b, bd, bdd = self._prescribed_fast(t)  # (read only)
        r = self.mesh_forces(t, self._Bq(q, b), self._Bq(v, bd))
        idx = self._reaction_index()
        if a is None and not self.prescribed:  # at rest: M ë is exactly zero (statics' probe)
            return idx, r[idx]
        a = np.zeros(self.n) if a is None else a
        return idx, (r - self.M_full @ self._Bq(a, bdd))[idx]

    def _reaction_index(self) -> np.ndarray:
        """The coordinates eliminated by ``prescribed`` joints (constant; a probe asks for them at
        every output)."""
        idx = getattr(self, "_reaction_idx", None)
        if idx is None:
            joints = self.mesh.constraints.joints
            owner = self.mesh.constraints.slave_joint
            kinds = np.array([j.kind == "prescribed" for j in joints] + [False])
            idx = self._reaction_idx = np.flatnonzero(kinds[owner])
        return idx

    def cholesky(self) -> np.ndarray:
        """Dense lower Cholesky factor ``L`` of ``M̄ = LLᵀ`` (Cholesky coordinates ``p = Lᵀq``)."""
        return scipy.linalg.cholesky(self.M.toarray(), lower=True)

    # -- diagnostics (static load stepping asks for this after each load step) -------------------
    def transverse_strain_share(self, q: np.ndarray, t: float = 0.0) -> dict | None:
        """Share of the strain energy in the centre-line transverse strains of section gradients.

        For fully parameterised line elements (nodes carrying ``r_y`` and, in 3-D, ``r_z``), the
        centre-line transverse normal strains ``ε_gg = (|r_g|² − 1)/2`` and shear angles
        ``γ_g = r_x·r_g / (|r_x| |r_g|)`` (g = y, z) give the energies ``½EA∫ε_gg²`` and
        ``½GA∫γ_g²`` (``G = E/2(1+ν)``, 5 Gauss points per element). A slender beam in bending
        has almost none of either; an element whose linearly interpolated ``r_g`` cannot follow
        the rotation of the section (curvature–thickness locking) or whose ``r_x`` cannot stay
        normal to it (shear locking) stores a share of the same order as its stiffening error
        (measured on the thin cantilevers of tests/hard: share 0.34 / 0.09 / 0.009 at tip errors
        0.50 / 0.15 / 0.016).

        Parameters
        ----------
        q : ndarray (n,)
            Reduced coordinates.
        t : float
            Time or load factor (prescribed coordinates).

        Returns
        -------
        dict or None
            ``{"normal": share, "shear": share, "slenderness": ℓ/h}`` (shares of the strain
            energy, ℓ/h of the longest element with ``h = √(12 I/A)``), or None for elements
            without section gradients or a vanishing strain energy.
        """
        from solver.quadrature import gauss_legendre

        el = self.mesh.element
        kinds = [k for k in ("r_y", "r_z")[: el.dim - 1] if k in el.node_kinds]
        section = getattr(el, "section", None)
        if not kinds or section is None or not getattr(el, "fully_parameterised", False):
            return None
        energy = self.strain_energy(q, t)
        if not energy > 0.0:
            return None
        size = np.asarray(self.mesh.sizes, dtype=float)
        xi, w = gauss_legendre(5)
        x = np.zeros((size.size, xi.size, 3))
        x[..., 0] = size[:, None] * xi[None, :]
        e, _ = self.coordinates(t, q)
        E = e[self.dof_map].reshape(size.size, el.n_shape, el.dim)
        grads = np.einsum("epdk,ekc->epdc", el.shape_derivatives(x, size, 1), E)
        rx = grads[:, :, 0]
        nx = np.linalg.norm(rx, axis=-1)
        wl = size[:, None] * w[None, :]  # (n_el, n_pts) m
        normal = shear = 0.0
        for kind in kinds:
            rg = grads[:, :, 1 + ("r_y", "r_z").index(kind)]
            ng = np.linalg.norm(rg, axis=-1)
            normal += float(np.sum(wl * (0.5 * (ng**2 - 1.0)) ** 2))
            shear += float(np.sum(wl * (np.einsum("epc,epc->ep", rx, rg) / (nx * ng)) ** 2))
        E_mod, A = self.material.E, section.area
        G_mod = E_mod / (2.0 * (1.0 + self.material.nu))
        return {
            "normal": 0.5 * E_mod * A * normal / energy,
            "shear": 0.5 * G_mod * A * shear / energy,
            "slenderness": float(size.max() / np.sqrt(12.0 * section.iz / A)),
        }


class LoadedModel(AncfModel):
    """:class:`AncfModel` with configuration-dependent point moments and a gravity scale.

    Parameters
    ----------
    *args, **kwargs
        As :class:`AncfModel`.
    moments : sequence of solver.forces.loads.PointMoment
        Point moments (bound to the mesh here).
    followers : sequence of solver.forces.plate_loads.FollowerPressure
        Configuration-dependent plate pressures (bound to the mesh here).
    gravity_scale : callable ``t -> float`` or None
        Multiplies the gravity forces (None: 1); statics ramps gravity with the load factor.
    """

    def __init__(self, *args, moments: Sequence = (), gravity_scale=None,
                 followers: Sequence = (), **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.moments = tuple(moments)
        self.followers = tuple(followers)
        for mo in self.moments + self.followers:
            mo.bind(self.mesh)
        self.gravity_scale = gravity_scale
        # Overriding mesh_forces / external_forces turns AncfModel's fast force path off; when
        # this model adds nothing to one of them the fast path is exact, so keep it (scenes
        # without moments: 12-15 % per force evaluation, pendulum and eight-link chain).
        self._fast_mesh_forces = self._fast_mesh_forces or not (self.moments or self.followers)
        self._fast_external = self._fast_external or gravity_scale is None
        self._fast_tangent = (not (self.moments or self.followers)
                              and type(self)._tangent is LoadedModel._tangent)

    def external_forces(self, t: float) -> np.ndarray:
        """Gravity (scaled) + dead loads at time (load factor) ``t``, ``(n_coordinates,)`` in N."""
        Q = super().external_forces(t)
        if self.gravity_scale is not None:
            Q += (float(self.gravity_scale(t)) - 1.0) * self.Q_gravity
        return Q

    def mesh_forces(self, t: float, e: np.ndarray, edot: np.ndarray | None) -> np.ndarray:
        """Elastic + damping + external + moment forces on the mesh coordinates (N)."""
        from solver.forces.loads import moment_forces

        Q = super().mesh_forces(t, e, edot)
        if self.moments:
            idx, Qm = moment_forces(self.moments, t, e)
            np.add.at(Q, idx, Qm)
        for fo in self.followers:
            idx, Qf = fo.forces(t, e)
            np.add.at(Q, idx, Qf)
        return Q

    def _tangent(self, t, q, v):
        from solver.forces.loads import moment_tangents

        K, C = super()._tangent(t, q, v)
        if not (self.moments or self.followers):
            return K, C
        e, _ = self.coordinates(t, q)
        parts = [moment_tangents(self.moments, t, e)] if self.moments else []
        parts += [fo.tangent(t, e) for fo in self.followers]
        n = self.mesh.n_coordinates
        rows, cols, vals = [], [], []
        for idx, Km in parts:
            m = idx.shape[1]
            rows.append(np.repeat(idx, m, axis=1).ravel())
            cols.append(np.tile(idx, (1, m)).ravel())
            vals.append(Km.ravel())
        Kfull = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                              shape=(n, n)).tocsr()
        return (K + self.Bt @ Kfull @ self.B).tocsr(), C

    def load_potential(self, t: float, q: np.ndarray) -> float:
        """``−Q_loads(t)ᵀ e`` of the dead loads at their current magnitude (J); moments excluded."""
        return self._load_potential(t, self.coordinates(t, q)[0])

    def gravity_energy(self, t: float, q: np.ndarray) -> float:
        """Gravity potential at the current gravity scale (J), zero at e = 0."""
        return self._gravity_energy(t, self.coordinates(t, q)[0])

    def energies(self, t: float, q: np.ndarray, v: np.ndarray) -> tuple[float, float, float]:
        """Kinetic, strain and potential energy (J) at ``(t, q, v)``, ``q, v (n,)``: ``½ ėᵀMė``,
        the elastic energy and :meth:`gravity_energy` + :meth:`load_potential`, from one
        evaluation of the mesh coordinates (an energy probe's value at every output)."""
        e, ed = self.coordinates(t, q, v)
        kinetic = 0.5 * float(ed @ (self.M_full @ ed))
        potential = self._gravity_energy(t, e) + self._load_potential(t, e)
        return kinetic, self._strain_energy(e), potential

    def _load_potential(self, t: float, e: np.ndarray) -> float:
        if not self._loads:  # (the difference below is exactly zero)
            return 0.0
        return float(-(AncfModel.external_forces(self, t) - self.Q_gravity) @ e)

    def _gravity_energy(self, t: float, e: np.ndarray) -> float:
        s = 1.0 if self.gravity_scale is None else float(self.gravity_scale(t))
        return s * self._gravity_potential(e)
