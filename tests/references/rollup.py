"""Roll-up of a straight cantilever by an end moment, closed form for the ANCF cable energy.

With the energy of :mod:`tests.references.elastica` and no force, the section force vanishes and the
moment ``m = EI κ / λ = M`` is constant. The axial equation ``EA ε λ = m² λ / EI`` gives the uniform
stretch ``λ² = 1 + 2 M² / (EI·EA)``, so the current curve is a circle of curvature ``κ = M λ / EI``
traversed over the current length ``λ L``, i.e. through the angle ``φ = M λ² L / EI``. For the
inextensible limit (``EA → ∞``) ``λ = 1`` and ``M = 2π EI / L`` closes the circle exactly.
"""

from __future__ import annotations

import numpy as np

__all__ = ["rollup_circle"]


def rollup_circle(L: float, EA: float, EI: float, M: float, s: np.ndarray) -> np.ndarray:
    """Positions of the material points ``s`` (reference arc length, m) after roll-up.

    The cantilever is clamped at the origin along +x; ``M > 0`` turns it counter-clockwise (+z).

    Parameters
    ----------
    L : float
        Length (m) (enters only through ``s``; kept for the signature's clarity).
    EA, EI : float
        Axial (N) and bending (N·m²) stiffness; ``EA = inf`` gives the inextensible circle.
    M : float
        End moment (N·m).
    s : array_like, shape (k,)
        Reference arc lengths in [0, L].

    Returns
    -------
    ndarray, shape (k, 2)
    """
    s = np.asarray(s, dtype=float)
    lam = 1.0 if np.isinf(EA) else float(np.sqrt(1.0 + 2.0 * M * M / (EI * EA)))
    kappa = M * lam / EI
    phi = kappa * lam * s  # tangent angle at s
    return np.stack([np.sin(phi) / kappa, (1.0 - np.cos(phi)) / kappa], axis=-1)
