"""Shared pieces of the elastic force models: material data, the force-model base class and the
quadrature-point contractions that turn point-wise gradients/Hessians into element vectors/matrices.

Sign convention: every model returns the *generalized elastic force* ``Q = −∂U/∂e`` and the tangent
stiffness ``K = −∂Q/∂e = ∂²U/∂e²``, both per element, vectorised over elements ``(n_el, ...)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from solver.errors import SolverError

__all__ = ["ElasticForce", "Material", "PointContraction", "contract_force", "contract_tangent",
           "ein"]

_PATHS: dict = {}
#: Largest-operand size from which a precomputed pairwise contraction path beats c_einsum.
_PATH_MIN_SIZE = 4096


def ein(subscripts: str, *operands: np.ndarray, pairwise: bool = False) -> np.ndarray:
    """``np.einsum`` with the contraction strategy fixed once per (subscripts, shapes).

    Force kernels are called thousands of times with the same shapes. For small operands numpy's
    path search (``optimize=True``) costs more than the arithmetic and plain ``c_einsum`` wins
    (10 cable elements: 9 µs vs 67 µs); for large ones a cached pairwise (BLAS) path wins
    (1000 elements: 1.0 ms vs 2.2 ms). Two-operand products use ``c_einsum`` unless the call site
    says ``pairwise=True`` (a large summed index, e.g. Σ over quadrature points in a tangent).
    The rule is deterministic, so results are reproducible.
    """
    key = (subscripts, pairwise) + tuple(o.shape for o in operands)
    choice = _PATHS.get(key)
    if choice is None:
        choice = False
        big = max(o.size for o in operands) >= _PATH_MIN_SIZE
        if big and (len(operands) > 2 or (pairwise and len(operands) == 2)):
            choice = np.einsum_path(subscripts, *operands, optimize="greedy")[0]
        _PATHS[key] = choice
    return np.einsum(subscripts, *operands, optimize=choice)


@dataclass(frozen=True)
class Material:
    """Isotropic elastic material.

    Parameters
    ----------
    E : float
        Young's modulus (Pa).
    nu : float
        Poisson ratio, ``-1 < nu < 0.5``.
    rho : float
        Density (kg/m³).
    mu_nh, k_nh : float or None
        Neo-Hookean shear modulus μ and volumetric penalty k (Pa, thesis §3.4); default G and
        the St VK bulk modulus of the element's dimension (:meth:`neo_hookean`).
    """

    E: float
    nu: float = 0.0
    rho: float = 1.0
    mu_nh: float | None = None
    k_nh: float | None = None

    def __post_init__(self) -> None:
        for key in ("E", "rho"):
            v = getattr(self, key)
            if not (math.isfinite(v) and v > 0):
                raise SolverError(f"Material: {key} must be positive and finite, got {v!r}")
        if not (-1.0 < self.nu < 0.5):
            raise SolverError(f"Material: nu must lie in (-1, 0.5), got {self.nu!r}")
        for key in ("mu_nh", "k_nh"):
            v = getattr(self, key)
            if v is not None and not (math.isfinite(v) and v > 0):
                raise SolverError(f"Material: {key} must be positive and finite, got {v!r}")

    @property
    def G(self) -> float:
        """Shear modulus μ = E / (2(1+ν)) (Pa)."""
        return self.E / (2.0 * (1.0 + self.nu))

    @property
    def lam(self) -> float:
        """Lamé λ = Eν / ((1+ν)(1−2ν)) (Pa)."""
        return self.E * self.nu / ((1.0 + self.nu) * (1.0 - 2.0 * self.nu))

    @property
    def lam_plane_stress(self) -> float:
        """Plane-stress λ* = Eν / (1−ν²) (Pa), used by planar continuum elements."""
        return self.E * self.nu / (1.0 - self.nu**2)

    def lame(self, d: int) -> float:
        """Lamé λ of the d-dimensional continuum laws (Pa): λ in 3-D, plane-stress λ* in 2-D.

        Planar (d = 2) elements are a thin plate of thickness ``section.width`` loaded in its
        plane, so σ_zz = 0 (plane stress) and the in-plane law is σ = λ* tr ε I + 2μ ε.
        """
        if d not in (2, 3):
            raise SolverError(f"Material: continuum dimension must be 2 or 3, got {d!r}")
        return self.lam if d == 3 else self.lam_plane_stress

    def neo_hookean(self, d: int) -> tuple[float, float]:
        """(μ, k) of the penalised incompressible Neo-Hookean law in d dimensions (Pa).

        ``W = μ/2 (J^{-2/d} tr C − d) + k/2 (J − 1)²`` linearises (C = I + 2ε) to
        ``μ ε_dev:ε_dev + k/2 (tr ε)²``, ``ε_dev = ε − tr ε I/d``, i.e. to Hooke's law
        ``σ = (k − 2μ/d) tr ε I + 2μ ε``. The defaults make it the St Venant–Kirchhoff law of
        :meth:`lame` at small strain: μ = G and k = λ_d + 2G/d, the d-dimensional bulk modulus,

        * d = 3: k = λ + 2G/3 = E / (3(1−2ν));
        * d = 2 (plane stress): k = λ* + G = Eν/(1−ν²) + E/(2(1+ν)) = E / (2(1−ν)).

        Explicit ``mu_nh`` / ``k_nh`` are returned unchanged (thesis belt: 2 MPa, 100 MPa); an
        explicit μ alone keeps the default k (the bulk response of E, ν).
        """
        self.lame(d)  # checks d
        mu = self.G if self.mu_nh is None else self.mu_nh
        if self.k_nh is not None:
            return mu, self.k_nh
        return mu, (self.E / (3.0 * (1.0 - 2.0 * self.nu)) if d == 3
                    else self.E / (2.0 * (1.0 - self.nu)))


def contract_force(G: np.ndarray, g: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Element force ``Q[k, i] = −Σ_q w_q Σ_α G[q, α, k] g[q, α, i]``, ``(n_el, n_coords)``.

    Parameters
    ----------
    G : ndarray, shape (n_el, n_qp, n_alpha, n_shape)
        Shape-function derivative rows that map the nodal vectors to the point vectors.
    g : ndarray, shape (n_el, n_qp, n_alpha, d)
        ∂W/∂(point vectors) of the energy density.
    w : ndarray, shape (n_el, n_qp)
        Integration weights (m, m², m³ as the density requires).
    """
    q = -ein("eq,eqak,eqai->eki", w, G, g)
    return q.reshape(q.shape[0], -1)


def contract_tangent(G: np.ndarray, H: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Element stiffness ``K = Σ_q w Gᵀ H G`` with ``H (n_el, n_qp, n_alpha, d, n_alpha, d)``.

    Returns ``(n_el, n_coords, n_coords)`` in the element coordinate order
    (shape-major, component-minor).
    """
    ne, nq, na, ns = G.shape
    d = H.shape[3]
    GH = ein("eq,eqak,eqaibj->ekijqb", w, G, H).reshape(ne, ns * d * d, nq * na)
    # The big contraction over (q, b) as one batched matmul (BLAS), not a c_einsum loop.
    K = np.matmul(GH, G.reshape(ne, nq * na, ns)).reshape(ne, ns, d, d, ns)
    return K.transpose(0, 1, 2, 4, 3).reshape(ne, ns * d, ns * d)


class PointContraction:
    """:func:`contract_force` / :func:`contract_tangent` with the constant operands laid out once.

    Parameters
    ----------
    G : ndarray, shape (n_el, n_qp, n_alpha, n_shape)
        Shape-function derivative rows mapping nodal vectors to the point vectors.
    w : ndarray, shape (n_el, n_qp)
        Integration weights.
    d : int
        Components per nodal vector.

    Notes
    -----
    Everything is a batched ``matmul`` on contiguous, pre-weighted operands: the point vectors
    ``G E``, the force ``−(wG)ᵀ g`` and the tangent ``(w G⊗I)ᵀ [H (G⊗I)]`` with the Kronecker rows
    ``G⊗I (n_el, n_qp, n_alpha·d, n_shape·d)`` precomputed. Measured against the einsum
    contractions: 4–5× faster for 16–512 elements (e.g. 512 planar cables, tangent 1.02 → 0.24 ms,
    force 158 → 24 µs).
    """

    def __init__(self, G: np.ndarray, w: np.ndarray, d: int) -> None:
        ne, nq, na, ns = G.shape
        self.dims = (ne, nq, na, ns, d)
        self.Gm = np.ascontiguousarray(G.reshape(ne, nq * na, ns))
        Gw = G * w[:, :, None, None]
        self.GwT = np.ascontiguousarray(Gw.reshape(ne, nq * na, ns).transpose(0, 2, 1))
        I = np.eye(d)
        self.Gd = np.ascontiguousarray(
            np.einsum("eqak,ij->eqaikj", G, I).reshape(ne, nq, na * d, ns * d))
        Gdw = np.einsum("eqak,ij->eqaikj", Gw, I).reshape(ne, nq * na * d, ns * d)
        self.GdwT = np.ascontiguousarray(Gdw.transpose(0, 2, 1))

    def points(self, E: np.ndarray) -> np.ndarray:
        """Point vectors ``(n_el, n_qp, n_alpha, d)`` of nodal vectors ``E (n_el, n_shape, d)``."""
        ne, nq, na, _, d = self.dims
        return np.matmul(self.Gm, E).reshape(ne, nq, na, d)

    def force(self, g: np.ndarray) -> np.ndarray:
        """``Q[k, i] = −Σ_q w Σ_α G[q, α, k] g[q, α, i]`` as ``(n_el, n_shape·d)``."""
        ne, nq, na, _, d = self.dims
        return -np.matmul(self.GwT, g.reshape(ne, nq * na, d)).reshape(ne, -1)

    def tangent(self, H: np.ndarray) -> np.ndarray:
        """``K = Σ_q w Gᵀ H G`` for ``H (n_el, n_qp, n_alpha, d, n_alpha, d)``,
        ``(n_el, n_coords, n_coords)``."""
        ne, nq, na, ns, d = self.dims
        X = np.matmul(H.reshape(ne, nq, na * d, na * d), self.Gd)
        return np.matmul(self.GdwT, X.reshape(ne, nq * na * d, ns * d))


class ElasticForce:
    """Base class: one force model bound to one element type, the element sizes and the reference.

    Subclasses precompute everything constant in ``__init__`` and implement :meth:`energy`,
    :meth:`forces` and :meth:`tangent`; ``e`` is always ``(n_el, n_coords)``.
    """

    #: Element names (``Element.name``) the model accepts; empty means any.
    accepts: tuple[str, ...] = ()

    def __init__(self, element, size: np.ndarray, e0: np.ndarray) -> None:
        name = type(self).__name__
        if self.accepts and element.name not in self.accepts:
            raise SolverError(
                f"{name}: element type {element.name!r} not supported (use one of {self.accepts})"
            )
        self.element = element
        self.size = element.check_size(size)
        e0 = np.asarray(e0, dtype=float)
        if e0.shape != (self.size.shape[0], element.n_coords):
            raise SolverError(
                f"{name}: reference coordinates have shape {e0.shape}, expected "
                f"({self.size.shape[0]}, {element.n_coords})"
            )
        self.e0 = e0
        self.n_el = e0.shape[0]
        self.d = element.dim

    def _nodal(self, e: np.ndarray) -> np.ndarray:
        """``(n_el, n_coords)`` → nodal vectors ``(n_el, n_shape, d)``, C-contiguous float64 (the
        one array type the compiled kernels are specialised for)."""
        return np.ascontiguousarray(e, dtype=float).reshape(self.n_el, -1, self.d)

    def energy(self, e: np.ndarray) -> np.ndarray:
        """Strain energy per element ``(n_el,)`` in J."""
        raise NotImplementedError

    def forces(self, e: np.ndarray) -> np.ndarray:
        """Generalized elastic forces ``Q = −∂U/∂e``, ``(n_el, n_coords)`` in N."""
        raise NotImplementedError

    def tangent(self, e: np.ndarray) -> np.ndarray:
        """Tangent stiffness ``K = −∂Q/∂e``, ``(n_el, n_coords, n_coords)`` in N/m."""
        raise NotImplementedError
