"""Rigid-body model of the §2.6.2 mechanism in minimal coordinates (independent of the solver).

Six bodies including the ground, five pins, a rigid T of three bars, every bar 0.55 m long with a
0.1 × 0.1 m section and ρ = 7200 kg/m³, released from rest under gravity (−y). Reference
configuration (the CAD file ``samples/drives/t_mechanism.*`` holds the same centre lines):

* L1: ground pin O = (0, 0) down to (0, −0.55);
* T: stem (0, −0.55) → (0.55, −0.55), crossbar x = 0.55 from y = −1.1 to 0 (stem meets its middle);
* L2: crossbar top (0.55, 0) → (1.1, 0);  L3: crossbar bottom (0.55, −1.1) → (1.1, −1.1);
* L4: L3's end (1.1, −1.1) → (1.1, −1.65).

The tree has one pin per body, so the five absolute body rotations ``φ_i`` are minimal
coordinates. With ``r_ci = Σ_{k ∈ path(i)} R(θ_k) s_k + R(θ_i) c_i`` (θ = reference angle + φ),
Lagrange's equations are ``M(φ) φ̈ = Σ_i J_iᵀ m_i (g + Σ_k R(θ_k) s_k φ̇_k²) ``, ``M = Σ m_i J_iᵀJ_i +
diag(I_i)``, solved with DOP853 at tight tolerances. Point C is the T's centroid, point B the free
end of L4.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

__all__ = ["BARS", "point_trajectories"]

L, H, RHO, G = 0.55, 0.1, 7200.0, 9.81
#: Bars (start, end) of each body in the reference configuration [m].
BARS = {
    "L1": [((0.0, 0.0), (0.0, -L))],
    "T": [((0.0, -L), (L, -L)), ((L, -2 * L), (L, -L)), ((L, -L), (L, 0.0))],
    "L2": [((L, 0.0), (2 * L, 0.0))],
    "L3": [((L, -2 * L), (2 * L, -2 * L))],
    "L4": [((2 * L, -2 * L), (2 * L, -3 * L))],
}
#: (parent, pin point in the reference configuration); bodies in tree order.
TREE = [
    ("L1", None, (0.0, 0.0)),
    ("T", "L1", (0.0, -L)),
    ("L2", "T", (L, 0.0)),
    ("L3", "T", (L, -2 * L)),
    ("L4", "L3", (2 * L, -2 * L)),
]


def _rot(phi: np.ndarray) -> np.ndarray:
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, -s], [s, c]])


def _bodies():
    """Mass, centroid and centroidal inertia of each body (sum of its bars, slender rectangles)."""
    props = {}
    for name, bars in BARS.items():
        m_bar = RHO * H * H * L
        mids = np.array([0.5 * (np.array(a) + np.array(b)) for a, b in bars])
        m = m_bar * len(bars)
        c = mids.mean(axis=0)
        inertia = sum(m_bar * ((L**2 + H**2) / 12.0 + np.sum((mid - c) ** 2)) for mid in mids)
        props[name] = (m, c, inertia)
    return props


def _kinematics(phi, dphi, props):
    """CoM Jacobians J_i (2, 5) and the velocity-product accelerations (2,) of every body."""
    names = [t[0] for t in TREE]
    pins = {t[0]: np.array(t[2]) for t in TREE}
    out = {}
    for i, (name, parent, _) in enumerate(TREE):
        # chain of (body index, reference vector from its pin to the next pin or to the CoM)
        chain, child, b = [], name, parent
        vec = props[name][1] - pins[name]
        chain.append((i, vec))
        while b is not None:
            k = names.index(b)
            chain.append((k, pins[child] - pins[b]))
            child, b = b, TREE[k][1]
        J, acc = np.zeros((2, 5)), np.zeros(2)
        for k, v in chain:
            R = _rot(phi[k])
            Rv = R @ v
            J[:, k] += np.array([-Rv[1], Rv[0]])  # d(R v)/dφ = R' v
            acc += -Rv * dphi[k] ** 2  # R'' v φ̇² = −R v φ̇²
        out[name] = (J, acc)
    return out


def _rhs(t, y, props):
    phi, dphi = y[:5], y[5:]
    kin = _kinematics(phi, dphi, props)
    M, Q = np.diag([props[n][2] for n, _, _ in TREE]), np.zeros(5)
    for name, (J, acc) in kin.items():
        m = props[name][0]
        M += m * J.T @ J
        Q += J.T @ (m * (np.array([0.0, -G]) - acc))
    return np.concatenate([dphi, np.linalg.solve(M, Q)])


def point_trajectories(times: np.ndarray) -> dict[str, np.ndarray]:
    """Positions ``(k, 2)`` of ``point_c`` (T centroid) and ``point_b`` (free end of L4)."""
    props = _bodies()
    times = np.asarray(times, dtype=float)
    sol = solve_ivp(
        _rhs,
        (0.0, float(times[-1])),
        np.zeros(10),
        method="DOP853",
        t_eval=times,
        rtol=1e-11,
        atol=1e-12,
        args=(props,),
    )
    phi = sol.y[:5].T
    pins = {t[0]: np.array(t[2]) for t in TREE}

    def place(name, point, ph):  # world position of a reference point of body ``name``
        i = [t[0] for t in TREE].index(name)
        parent = TREE[i][1]
        base = np.zeros(2) if parent is None else place(parent, pins[name], ph)
        return base + _rot(ph[i]) @ (np.asarray(point) - pins[name])

    c = np.array([place("T", props["T"][1], ph) for ph in phi])
    b = np.array([place("L4", (2 * L, -3 * L), ph) for ph in phi])
    return {"point_c": c, "point_b": b}
