"""What every contact kind shares: the item base, the compliant law and regularised friction.

A contact is a :class:`~solver.items.ForceItem` between a pair of items (a belt and its pulleys,
a chain and the ground, ...). All kinds use the thesis's linear dissipative normal law and
regularised Coulomb friction (:class:`ContactLaw`):

.. math::

    p_n = k δ + c_d \\dot δ \\;(\\text{active if } δ > 0 \\text{ and } p_n > 0), \\qquad
    f_t = -μ p_n \\tanh(σ)\\, v_t/|v_t|, \\quad σ = c_t |v_t| / (μ p_n),

so ``f_t ≈ −c_t v_t`` near sticking and ``|f_t| → μ p_n`` when sliding. A kind implements
:meth:`Contact.state` (a result object for probes and pictures) besides the force-item hooks.
"""

from __future__ import annotations

import math
from abc import abstractmethod
from dataclasses import dataclass

import numpy as np

from solver._jit import njit
from solver.errors import SolverError
from solver.items import ForceItem, SystemView

__all__ = ["Contact", "ContactLaw", "cross", "friction_scalar", "friction_shape", "state_key"]

_SERIES_SIGMA = 1e-3  # below it h'(σ)/σ uses its Taylor series (the closed form cancels)


@dataclass(frozen=True)
class ContactLaw:
    """Compliant normal pressure and regularised friction parameters.

    Parameters
    ----------
    stiffness : float
        Pressure per unit penetration ``k`` [N/m³] for a surface law (thesis belt: 9e7), or
        [N/m²] per unit length for a line law.
    damping : float
        Pressure per unit penetration rate ``c_d`` [N·s/m³] (2e3).
    mu : float
        Coefficient of dry friction (1.2).
    slope : float
        Friction traction per unit slip velocity in the transition ``c_t`` [N·s/m³] (1e6).
    """

    stiffness: float = 9.0e7
    damping: float = 2.0e3
    mu: float = 1.2
    slope: float = 1.0e6

    def __post_init__(self) -> None:
        for key in ("stiffness", "damping", "mu", "slope"):
            v = float(getattr(self, key))
            if not math.isfinite(v) or v < 0 or (key in ("stiffness", "slope") and v == 0):
                raise SolverError(
                    f"ContactLaw: {key} must be finite and "
                    f"{'positive' if key in ('stiffness', 'slope') else '>= 0'}, got {v!r}"
                )
            object.__setattr__(self, key, v)


def state_key(*arrays, params: tuple = ()) -> tuple:
    """A key of a call's inputs, equal for two calls exactly when they are equal to the last bit:
    the hashable ``params`` and each of ``arrays`` (array_like, taken as float) by shape and
    bytes. The contacts keep their last evaluation under it: the Newton matrix is built at the
    state whose residual was just evaluated, and a copy of the state, or the same array changed
    in place, compares by value (so a changed array is never mistaken for the last one)."""
    xs = [np.ascontiguousarray(x, dtype=float) for x in arrays]
    # lists, not generators: join and tuple build one from a generator first
    return params, tuple([x.shape for x in xs]), b"".join([x.tobytes() for x in xs])


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a × b`` over the last axis (broadcast): ``np.cross`` spends most of its time in axis
    bookkeeping on these small arrays (≈3× slower here)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


@njit(inline="always")
def friction_scalar(sigma: float) -> tuple[float, float]:
    """``h = tanh(σ)/σ`` and ``g = h'(σ)/σ`` of one ``σ ≥ 0`` (both smooth and even in σ; the
    Taylor series below ``_SERIES_SIGMA``, where the closed form cancels), so that the friction
    traction is ``−c_t h(σ) v_t`` and its derivative follows from ``g``. Compiled: the belt
    kernels inline it."""
    if sigma < _SERIES_SIGMA:
        return 1.0 - sigma**2 / 3.0, -2.0 / 3.0 + 8.0 * sigma**2 / 15.0
    th = math.tanh(sigma)
    return th / sigma, (sigma * (1.0 - th * th) - th) / sigma**3


@njit
def _friction_array(sigma, h, g) -> None:
    for i in range(sigma.size):
        h[i], g[i] = friction_scalar(sigma[i])


def friction_shape(sigma: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`friction_scalar` over an array ``σ`` of any shape: ``(h, g)`` of its shape."""
    s = np.ascontiguousarray(sigma, dtype=float)
    h, g = np.empty_like(s), np.empty_like(s)
    _friction_array(s.reshape(-1), h.reshape(-1), g.reshape(-1))
    return h, g


class Contact(ForceItem):
    """Base of the contact kinds: a force item with a :meth:`state` for probes."""

    name: str = "contact"

    @abstractmethod
    def state(self, view: SystemView, t: float, q: np.ndarray, v: np.ndarray,
              jacobian: bool = False):
        """The kind's result object at ``(t, q, v)`` (forces, pressures, ...)."""
