"""Cantilever under a dead tip force: extensible and inextensible elastica by shooting.

The extensible problem uses the *same energy* as the ANCF cable force model (thesis Eq. 4.8–4.10)
with a straight, arc-length parameterised reference: per unit reference length

.. math:: W(λ, θ') = ½ EA ε² + ½ EI κ², \\quad ε = ½(λ² − 1), \\quad κ = θ'/λ,

where ``λ = |r'|`` is the stretch, ``θ`` the tangent angle and ``κ`` the curvature of the current
curve (per current length). Stationarity of ``∫W dx − F·r(L)`` gives, with the section moment
``m = ∂W/∂θ' = EI θ'/λ²`` and the (constant, dead) section force ``F``:

* ``∂W/∂λ = F·t``:  ``EA ε λ − m² λ / EI = F·t(θ)``  (a cubic for λ, solved by Newton),
* ``θ' = m λ² / EI``,  ``m' = −λ F·n(θ)``,  ``r' = λ t(θ)``,

with ``t = (cos θ, sin θ)``, ``n = dt/dθ``, ``θ(0) = 0`` (clamp) and ``m(L) = 0`` (free end).
The missing ``m(0)`` is found by bracketed (Brent) shooting on ``m(L) = 0`` with DOP853 at
rtol 1e-12.

``law="engineering"`` switches to Exudyn's ANCFCable2D law (``N = EA(λ − 1)``, ``m = EI θ'``), whose
published converged tip for L = 2, k = 3 checks the shooting machinery itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

__all__ = ["ElasticaSolution", "extensible_elastica", "inextensible_elastica"]


@dataclass(frozen=True)
class ElasticaSolution:
    """Tip of the deformed cantilever (clamped at the origin along +x, tip force along −y).

    Attributes
    ----------
    tip : ndarray, shape (2,)
        Tip position (m).
    theta_tip : float
        Tip tangent angle (rad, negative = rotated towards −y).
    m0 : float
        Root bending moment (N·m).
    length : float
        Reference length L (m).
    """

    tip: np.ndarray
    theta_tip: float
    m0: float
    length: float

    @property
    def displacement(self) -> np.ndarray:
        """Tip displacement from the straight reference (L, 0), shape (2,) in m."""
        return self.tip - np.array([self.length, 0.0])


def _stretch(m: float, ft: float, EA: float, EI: float) -> float:
    """Solve ``EA/2 (λ³ − λ) − m² λ / EI = ft`` for the root near 1 (Newton)."""
    lam = 1.0
    for _ in range(50):
        f = 0.5 * EA * (lam**3 - lam) - m * m * lam / EI - ft
        df = 0.5 * EA * (3 * lam * lam - 1) - m * m / EI
        step = f / df
        lam -= step
        if abs(step) < 1e-15:
            break
    return lam


def _rhs(P: float, EA: float | None, EI: float, law: str):
    """ODE right side in y = (x, y, θ, m) for a tip force (0, −P); EA None means inextensible."""
    green = law == "green"

    def f(s, y):
        th, m = y[2], y[3]
        c, sn = np.cos(th), np.sin(th)
        ft = -P * sn  # F·t with F = (0, −P)
        if EA is None:
            lam = 1.0
        else:
            lam = _stretch(m, ft, EA, EI) if green else 1.0 + ft / EA
        fn = -P * c  # F·n with n = (−sin θ, cos θ)
        dth = m * lam * lam / EI if green else m / EI
        return [lam * c, lam * sn, dth, -lam * fn]

    return f


def _shoot(L: float, P: float, EA: float | None, EI: float, m0: float, law: str):
    sol = solve_ivp(
        _rhs(P, EA, EI, law), (0.0, L), [0.0, 0.0, 0.0, m0], method="DOP853", rtol=1e-12, atol=1e-14
    )
    return sol.y[:, -1]


def _solve(L: float, P: float, EA: float | None, EI: float, law: str) -> ElasticaSolution:
    # The root moment lies between 0 and the linear value −P L (the arm only shortens).
    def end_moment(m0):
        return _shoot(L, P, EA, EI, m0, law)[3]

    m0 = brentq(end_moment, -1.05 * P * L, 0.0, xtol=1e-14 * P * L, rtol=1e-15)
    y = _shoot(L, P, EA, EI, m0, law)
    return ElasticaSolution(np.array(y[:2]), float(y[2]), float(m0), L)


def extensible_elastica(
    L: float, EA: float, EI: float, P: float, law: str = "green"
) -> ElasticaSolution:
    """Extensible elastica with the ANCF cable energy (Green axial strain, current curvature).

    Parameters
    ----------
    L : float
        Length (m).
    EA, EI : float
        Axial (N) and bending (N·m²) stiffness.
    P : float
        Tip force magnitude (N), applied along −y.
    law : {"green", "engineering"}
        ``"green"``: the ANCF cable energy above; ``"engineering"``: Exudyn's law.
    """
    if law not in ("green", "engineering"):
        raise ValueError(f"extensible_elastica: law must be 'green' or 'engineering', got {law!r}")
    return _solve(L, P, EA, EI, law)


def inextensible_elastica(L: float, EI: float, P: float) -> ElasticaSolution:
    """Classical inextensible elastica (``θ'' = −(P/EI) cos θ``), same conventions."""
    return _solve(L, P, None, EI, "green")
