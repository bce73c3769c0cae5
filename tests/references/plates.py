"""Reference values of Kirchhoff plate theory for the rectangular plate tests and benchmarks.

* Navier's double series for the simply supported a × b plate under a uniform load q: the
  deflection ``w(x, y) = 16 q / (π⁶ D) Σ_{m,n odd} sin(mπx/a) sin(nπy/b) / (m n (m²/a² + n²/b²)²)``
  (Timoshenko & Woinowsky-Krieger, *Theory of Plates and Shells*, 2nd ed. 1959, ch. 5: Navier's
  solution; their table gives 0.00406 q a⁴/D at the centre of the square plate).
* The clamped square plate under a uniform load: centre deflection 0.00126532 q a⁴/D
  (Taylor & Govindjee 2004, "Solution of clamped rectangular plate problems", Commun. Numer.
  Meth. Engng 20:757; Timoshenko & Woinowsky-Krieger's table gives 0.00126).
* Natural frequencies of the simply supported plate:
  ``ω_mn = π² (m²/a² + n²/b²) √(D / (ρ h))`` (Leissa, *Vibration of Plates*, NASA SP-160, 1969,
  ch. 4).

* The inextensible cantilever under a uniform *follower* load q (N/m) along the current normal
  ``n = (−sin θ, cos θ)``: ``r' = t``, ``θ' = m/EI``, ``N' = −q n``, ``m' = −t × N`` with
  ``N(L) = 0``, ``m(L) = 0``, ``θ(0) = 0``, integrated from the tip (DOP853, rtol 1e-12) with the
  tip angle found by bracketed shooting; a plate strip of width b under a follower pressure p
  is this beam with ``q = p b``, ``EI = E b h³/12`` (ν = 0).

``D = E h³ / (12 (1 − ν²))`` throughout.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

__all__ = ["CLAMPED_SQUARE_CENTRE", "flexural_rigidity", "follower_cantilever", "navier_centre",
           "ss_frequency"]

#: Clamped square plate, uniform load: centre w / (q a⁴ / D).
CLAMPED_SQUARE_CENTRE = 0.00126532


def flexural_rigidity(E: float, h: float, nu: float) -> float:
    """``D = E h³ / (12 (1 − ν²))`` in N·m."""
    return E * h**3 / (12.0 * (1.0 - nu * nu))


def navier_centre(aspect: float = 1.0, terms: int = 199) -> float:
    """Centre deflection ``w / (q a⁴ / D)`` of a simply supported a × b plate (``b = aspect·a``)
    under a uniform load, Navier's series summed over odd ``m, n ≤ terms`` (error < 1e-9 relative
    at the default)."""
    k = np.arange(1, terms + 1, 2, dtype=float)
    m, n = np.meshgrid(k, k, indexing="ij")
    s = np.sin(m * np.pi / 2) * np.sin(n * np.pi / 2)
    return float(16 / np.pi**6 * np.sum(s / (m * n * (m * m + n * n / aspect**2) ** 2)))


def ss_frequency(m: int, n: int, a: float, b: float, D: float, rho_h: float) -> float:
    """Natural circular frequency ``ω_mn`` (rad/s) of the simply supported a × b plate with
    flexural rigidity ``D`` (N·m) and mass per area ``ρh`` (kg/m²)."""
    return float(np.pi**2 * (m * m / a**2 + n * n / b**2) * np.sqrt(D / rho_h))


def _from_tip(L: float, EI: float, q: float, theta_tip: float) -> np.ndarray:
    """State (x, y, θ, N_x, N_y, m) at the root, integrating from the tip (x = y = 0 there)."""

    def rhs(s, z):
        c, sn = np.cos(z[2]), np.sin(z[2])
        return [c, sn, z[5] / EI, q * sn, -q * c, -(c * z[4] - sn * z[3])]

    sol = solve_ivp(rhs, (L, 0.0), [0.0, 0.0, theta_tip, 0.0, 0.0, 0.0], method="DOP853",
                    rtol=1e-12, atol=1e-14)
    return sol.y[:, -1]


def follower_cantilever(L: float, EI: float, q: float) -> np.ndarray:
    """Tip displacement ``(u_x, u_y)`` (m) of a cantilever clamped along +x at the origin under a
    uniform follower load ``q`` (N/m, along the current normal; q > 0 bends it towards +y)."""
    root = lambda th: _from_tip(L, EI, q, th)[2]  # noqa: E731  θ(0) for a tip angle th
    hi = 0.1
    while root(hi) < 0.0:  # θ(0) < 0 until the tip angle is large enough
        hi *= 1.5
    th = brentq(root, 0.0, hi, xtol=1e-14)
    x0, y0 = _from_tip(L, EI, q, th)[:2]
    return np.array([-x0 - L, -y0])
