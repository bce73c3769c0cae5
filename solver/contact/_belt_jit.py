"""Compiled per-pair kernels of the belt–pulley contact (:mod:`solver.contact.belt`).

Every (element, point, wheel) pair is evaluated in one compiled loop: the geometry ``d, s, ρ, n``,
the relative velocity ``v``, the compliant pressure ``p_n``, the regularised friction (``h, g`` of
:func:`solver.contact.base.friction_shape`, here per scalar) and the force ``f``. The derivatives
``∂f/∂p``, ``∂f/∂ṗ`` of the active pairs are a second loop over those pairs only (in the C order
of ``np.nonzero`` of the active mask, which :meth:`BeltContact._assemble_jacobian` relies on).
The formulas are those of the belt module's docstring; the numpy implementation they replaced is
the test oracle ``tests/solver/contact_oracle.py``.
"""

from __future__ import annotations

import math

import numpy as np

from solver._jit import njit
from solver.contact.base import friction_scalar as _friction_shape

__all__ = ["belt_forces", "belt_jacobian", "belt_pair_axis_jacobian", "belt_pair_jacobian",
           "belt_pairs", "belt_points"]


@njit
def belt_points(e, ed, S, dofs):
    """Contact points and their velocities ``(2, E, P, 3)`` [m, m/s] (planar meshes padded with
    z = 0) from mesh coordinates and velocities ``e, ed (nc,)``, shape functions ``S (E, P,
    ns)`` and element coordinates ``dofs (E, ns·d)`` (coordinate ``s·d + i``: shape ``s``,
    component ``i``): ``p = Σ_s S_s e_s``, summed in the order of ``s`` (the order of the
    ``einsum`` this replaced: the same numbers to the last bit)."""
    E, P, ns = S.shape
    d = dofs.shape[1] // ns
    out = np.zeros((2, E, P, 3))
    for k in range(2):
        x = e if k == 0 else ed
        for ie in range(E):
            for ip in range(P):
                for i in range(d):
                    acc = 0.0
                    for s in range(ns):
                        acc += S[ie, ip, s] * x[dofs[ie, s * d + i]]
                    out[k, ie, ip, i] = acc
    return out


@njit(inline="always")
def _pair(p, pd, c, cd, a, R, W, k_n, c_n, n, wv, v):
    """Geometry and kinematics of one pair; fills ``n``, ``wv = a × d``, ``v = ṗ − ċ − W d``
    (3,) in place and returns ``(s, ρ, n·v, p_n)`` (``p_n`` before the activity test). ``W``
    (3, 3) is the wheel's velocity gradient: ``ω [a]ₓ`` of a planar wheel, ``Ȧ Aᵀ`` of a spatial
    one (the same numbers to the last bit for ``W = ω [e_z]ₓ``: the zero entries add nothing)."""
    d0, d1, d2 = p[0] - c[0], p[1] - c[1], p[2] - c[2]
    s = d0 * a[0] + d1 * a[1] + d2 * a[2]
    r0, r1, r2 = d0 - s * a[0], d1 - s * a[1], d2 - s * a[2]
    rho = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
    inv = 1.0 / max(rho, 1e-300)
    n[0], n[1], n[2] = r0 * inv, r1 * inv, r2 * inv
    wv[0] = a[1] * d2 - a[2] * d1
    wv[1] = a[2] * d0 - a[0] * d2
    wv[2] = a[0] * d1 - a[1] * d0
    for i in range(3):
        v[i] = pd[i] - cd[i] - (W[i, 0] * d0 + W[i, 1] * d1 + W[i, 2] * d2)
    nv = n[0] * v[0] + n[1] * v[1] + n[2] * v[2]
    return s, rho, nv, k_n * (R - rho) - c_n * nv


@njit
def belt_pairs(p, pd, c, cd, a, R, w, W, area, k_n, c_n, mu, c_t):
    """Forces and state of every pair.

    Parameters
    ----------
    p, pd : ndarray (E, P, 3)
        Contact point positions and velocities [m, m/s] (planar meshes padded with z = 0).
    c, cd, a : ndarray (K, 3)
        Wheel centres, their velocities and unit axes.
    R, w : ndarray (K,)
        Radii [m], widths [m].
    W : ndarray (K, 3, 3)
        Velocity gradients of the wheels [1/s]: a wheel's material point at ``p`` moves with
        ``ċ + W (p − c)``.
    area : ndarray (E, P)
        Reference area of each point [m²].
    k_n, c_n, mu, c_t : float
        The :class:`~solver.contact.base.ContactLaw` (stiffness, damping, mu, slope).

    Returns
    -------
    f : ndarray (E, P, K, 3)
        Force on the belt [N] (zero on inactive pairs).
    pn, slip, rho : ndarray (E, P, K)
        Pressure [Pa] (zero where inactive), ``|v_t|`` [m/s], distance from the axis [m].
    wv, n : ndarray (E, P, K, 3)
        ``a × d`` and the unit normal.
    active : ndarray (E, P, K) of bool
    """
    E, P, K = p.shape[0], p.shape[1], c.shape[0]
    f = np.zeros((E, P, K, 3))
    wv = np.empty((E, P, K, 3))
    n = np.empty((E, P, K, 3))
    pn = np.zeros((E, P, K))
    slip = np.empty((E, P, K))
    rho = np.empty((E, P, K))
    active = np.zeros((E, P, K), dtype=np.bool_)
    v = np.empty(3)
    for ie in range(E):
        for ip in range(P):
            for ik in range(K):
                nn, ww = n[ie, ip, ik], wv[ie, ip, ik]
                s, r, nv, pnk = _pair(p[ie, ip], pd[ie, ip], c[ik], cd[ik], a[ik], R[ik],
                                      W[ik], k_n, c_n, nn, ww, v)
                rho[ie, ip, ik] = r
                vt0, vt1, vt2 = v[0] - nv * nn[0], v[1] - nv * nn[1], v[2] - nv * nn[2]
                tm = math.sqrt(vt0 * vt0 + vt1 * vt1 + vt2 * vt2)
                slip[ie, ip, ik] = tm
                if not (R[ik] - r > 0 and abs(s) <= 0.5 * w[ik] and pnk > 0):
                    continue
                active[ie, ip, ik] = True
                pn[ie, ip, ik] = pnk
                # frictionless (mu = 0): no traction; σ = c_t tm / 0 would give 0/0 at rest
                h = _friction_shape(c_t * tm / (mu * pnk))[0] if mu > 0 else 0.0
                A = area[ie, ip]
                ch = c_t * h
                f[ie, ip, ik, 0] = A * (pnk * nn[0] - ch * vt0)
                f[ie, ip, ik, 1] = A * (pnk * nn[1] - ch * vt1)
                f[ie, ip, ik, 2] = A * (pnk * nn[2] - ch * vt2)
    return f, pn, slip, wv, n, rho, active


@njit
def belt_pair_jacobian(p, pd, c, cd, a, R, W, area, active, k_n, c_n, mu, c_t):
    """``∂f/∂p``, ``∂f/∂ṗ`` and ``[a]ₓ`` ``(m, 3, 3)`` on the ``m`` active pairs, with their
    indices ``(ie, ip, ik)`` in C order (arguments as :func:`belt_pairs`, ``active`` its mask).

    ``∂f/∂ω = −F_ṗ (a × d)`` of a planar wheel follows in the caller (``ω`` enters like a
    velocity).
    """
    E, P, K = active.shape
    m = 0
    for ie in range(E):
        for ip in range(P):
            for ik in range(K):
                m += active[ie, ip, ik]
    idx = np.empty((3, m), dtype=np.intp)
    Fp, Fpd, ax = np.empty((m, 3, 3)), np.empty((m, 3, 3)), np.zeros((m, 3, 3))
    n, wv, v, vt = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    M, dp = np.empty((4, 3, 3)), np.empty((2, 3))  # the pairs' scratch, allocated once
    j = 0
    for ie in range(E):
        for ip in range(P):
            for ik in range(K):
                if not active[ie, ip, ik]:
                    continue
                idx[0, j], idx[1, j], idx[2, j] = ie, ip, ik
                _, rho, nv, pn = _pair(p[ie, ip], pd[ie, ip], c[ik], cd[ik], a[ik], R[ik],
                                       W[ik], k_n, c_n, n, wv, v)
                _pair_derivatives(a[ik], W[ik], area[ie, ip], n, v, rho, nv, pn,
                                  k_n, c_n, mu, c_t, vt, Fp[j], Fpd[j], ax[j], M, dp)
                j += 1
    return idx, Fp, Fpd, ax


@njit(inline="always")
def _pair_derivatives(a, W, A, n, v, rho, nv, pn, k_n, c_n, mu, c_t, vt, Fp, Fpd, ax, M, dp):
    """Fill ``Fp = ∂f/∂p``, ``Fpd = ∂f/∂ṗ`` and ``ax = [a]ₓ`` (3, 3) of one active pair
    (``M (4, 3, 3)``, ``dp (2, 3)``: scratch, every entry written before it is read).

    With ``N = ∂n/∂p = (I − a aᵀ − n nᵀ)/ρ``, ``∂v/∂p = −W``, ``∂v/∂ṗ = I``,
    ``P_t = I − n nᵀ``, ``M_t = h I + g κ² v_t v_tᵀ`` (``κ = c_t/(μ p_n)``):
    ``∂p_n = −c_d ∂(n·v) − k ∂ρ``, ``∂v_t = P_t ∂v − (n vᵀ + (n·v) I) ∂n``,
    ``∂f = A [n ∂p_nᵀ + p_n ∂n − c_t (M_t ∂v_t − (g σ²/p_n) v_t ∂p_nᵀ)]``.
    """
    for i in range(3):
        vt[i] = v[i] - nv * n[i]
    tm = math.sqrt(vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2])
    if mu > 0:
        sigma = c_t * tm / (mu * pn)
        h, g = _friction_shape(sigma)
        kap = c_t / (mu * pn)
    else:  # frictionless: the friction terms vanish
        sigma, h, g, kap = 0.0, 0.0, 0.0, 0.0
    gk2, hp_pn = g * kap**2, g * sigma**2 / pn
    ax[0, 1], ax[0, 2], ax[1, 0] = -a[2], a[1], a[2]
    ax[1, 2], ax[2, 0], ax[2, 1] = -a[0], -a[1], a[0]
    N, dvp, dvt, tmp = M[0], M[1], M[2], M[3]
    for i in range(3):
        for k in range(3):
            eye = 1.0 if i == k else 0.0
            N[i, k] = (eye - a[i] * a[k] - n[i] * n[k]) / rho
            dvp[i, k] = -W[i, k]
    dpn_p, dpn_pd = dp[0], dp[1]
    for k in range(3):
        dnv = 0.0
        for i in range(3):
            dnv += n[i] * dvp[i, k]
        for i in range(3):
            dnv += v[i] * N[i, k]
        dpn_p[k] = -c_n * dnv - k_n * n[k]
        dpn_pd[k] = -c_n * n[k]
    # ∂v_t/∂p = P_t ∂v/∂p − (n vᵀ + (n·v) I) N
    for i in range(3):
        for k in range(3):
            acc = 0.0
            for l in range(3):
                acc += ((1.0 if i == l else 0.0) - n[i] * n[l]) * dvp[l, k]
                acc -= (n[i] * v[l] + (nv if i == l else 0.0)) * N[l, k]
            dvt[i, k] = acc
    for key in range(2):  # 0: p, 1: ṗ (∂v_t/∂ṗ = P_t, n independent of ṗ)
        dpn = dpn_p if key == 0 else dpn_pd
        for i in range(3):
            for k in range(3):
                tmp[i, k] = dvt[i, k] if key == 0 else (1.0 if i == k else 0.0) - n[i] * n[k]
        out = Fp if key == 0 else Fpd
        for i in range(3):
            for k in range(3):
                mt = h * tmp[i, k]
                for l in range(3):
                    mt += gk2 * vt[i] * vt[l] * tmp[l, k]
                dfn = n[i] * dpn[k] + (pn * N[i, k] if key == 0 else 0.0)
                out[i, k] = A * (dfn - c_t * (mt - hp_pn * vt[i] * dpn[k]))


@njit
def belt_forces(f3, wv, rho, a, n, S, dofs, nc, d):
    """Sums of the pair forces: per point, on the mesh coordinates and per wheel.

    Parameters
    ----------
    f3, wv, n : ndarray (E, P, K, 3)
        Pair forces [N], ``a × d`` [m] and unit normals (:func:`belt_pairs`).
    rho : ndarray (E, P, K)
        Distances from the wheel axes [m].
    a : ndarray (K, 3)
        Unit wheel axes.
    S : ndarray (E, P, ns)
        Shape functions at the points.
    dofs : ndarray (E, ns·d) of int
        Mesh coordinates of each element (coordinate ``s·d + i``: shape ``s``, component ``i``).
    nc, d : int
        Mesh coordinates, dimension.

    Returns
    -------
    force : ndarray (E, P, d)
        Force on the belt at each point (sum over wheels) [N].
    Q : ndarray (nc,)
        ``Σ Sᵀ f`` on the mesh coordinates [N].
    torque, tangential : ndarray (K,)
        ``−Σ (a × d)·f`` and ``−Σ ρ (a × n)·f`` per wheel [N·m].
    wheel_force : ndarray (K, 3)
        ``−Σ f`` per wheel [N].
    """
    E, P, K = f3.shape[0], f3.shape[1], f3.shape[2]
    ns = S.shape[2]
    force = np.zeros((E, P, d))
    Q = np.zeros(nc)
    torque, tang, wf = np.zeros(K), np.zeros(K), np.zeros((K, 3))
    for ie in range(E):
        for ip in range(P):
            for ik in range(K):
                f, w, nn = f3[ie, ip, ik], wv[ie, ip, ik], n[ie, ip, ik]
                for i in range(d):
                    force[ie, ip, i] += f[i]
                # a × n (the lever direction of the tangential force)
                x0 = a[ik, 1] * nn[2] - a[ik, 2] * nn[1]
                x1 = a[ik, 2] * nn[0] - a[ik, 0] * nn[2]
                x2 = a[ik, 0] * nn[1] - a[ik, 1] * nn[0]
                torque[ik] -= w[0] * f[0] + w[1] * f[1] + w[2] * f[2]
                tang[ik] -= rho[ie, ip, ik] * (x0 * f[0] + x1 * f[1] + x2 * f[2])
                for i in range(3):
                    wf[ik, i] -= f[i]
        # Σ_p Sᵀ f per element first, then onto the coordinates in element order (the order of
        # the numpy sums this replaced: the same round-off)
        for s in range(ns):
            for i in range(d):
                acc = 0.0
                for ip in range(P):
                    acc += S[ie, ip, s] * force[ie, ip, i]
                Q[dofs[ie, s * d + i]] += acc
    return force, Q, torque, tang, wf


@njit
def belt_jacobian(ie, ip, ik, Fp, Fpd, ax, wv, f3, S, dofs, pos, nnz, nk, nc, d, centre):
    """Scatter the active pairs' derivatives onto the mesh coordinates (one compiled call).

    Parameters
    ----------
    ie, ip, ik : ndarray (m,) of int
        Indices of the active pairs, in C order (``ie`` sorted; :func:`belt_pair_jacobian`).
    Fp, Fpd, ax : ndarray (m, 3, 3)
        ``∂f/∂p``, ``∂f/∂ṗ`` and ``[a]ₓ`` of each pair.
    wv, f3 : ndarray (E, P, K, 3)
        ``a × d`` and the pair forces (:func:`belt_pairs`).
    S, dofs :
        As :func:`belt_forces`.
    pos : ndarray (n_act, (ns·d)²) of int
        Data position, in the CSR pattern of the active elements' blocks, of every entry of the
        block of the ``j``-th active element (row-major; the elements in the order of ``ie``).
    nnz, nk, nc, d : int
        Entries of that pattern, wheels, mesh coordinates, dimension.
    centre : bool
        Also the derivatives with respect to the wheel centres.

    Returns
    -------
    dK, dC : ndarray (nnz,)
        Data of ``Σ Sᵀ F_p S`` and ``Σ Sᵀ F_ṗ S`` on that pattern.
    R : ndarray (nk, 3 or 15, nc)
        Per wheel, rows ``Σ Sᵀ G`` of the pair vectors ``G``: ``∂f/∂ω = −F_ṗ (a×d)``,
        ``∂τ/∂p = −(a×d)ᵀF_p − fᵀ[a]ₓ``, ``∂τ/∂ṗ = −(a×d)ᵀF_ṗ``; with ``centre`` also the
        columns ``−F_p[:, j]``, ``−F_ṗ[:, j]`` and rows ``−F_p[i, :]``, ``−F_ṗ[i, :]``
        (``i, j = 0, 1, 2``).
    dtau_w : ndarray (nk,)
        ``∂τ_k/∂ω_k = −Σ (a×d)·∂f/∂ω``.
    W : ndarray (nk, 3, 9)
        Per wheel sums over its pairs (zero unless ``centre``), row ``i``: ``F_p[i, :]``
        (columns 0–2), ``F_ṗ[i, :]`` (3–5), ``−∂f_i/∂ω`` (6), ``−∂τ/∂p_i`` (7), ``−∂τ/∂ṗ_i`` (8).
    """
    m, ns = ie.size, S.shape[2]
    dK, dC = np.zeros(nnz), np.zeros(nnz)
    ng = 15 if centre else 3
    R = np.zeros((nk, ng, nc))
    dtau_w = np.zeros(nk)
    W = np.zeros((nk, 3, 9))
    G = np.zeros((ng, 3))
    for j in range(m):
        e, p, k = ie[j], ip[j], ik[j]
        w, f, A, B = wv[e, p, k], f3[e, p, k], Fp[j], Fpd[j]
        for i in range(3):
            G[0, i] = -(B[i, 0] * w[0] + B[i, 1] * w[1] + B[i, 2] * w[2])
            G[1, i] = -(w[0] * A[0, i] + w[1] * A[1, i] + w[2] * A[2, i]) \
                - (f[0] * ax[j, 0, i] + f[1] * ax[j, 1, i] + f[2] * ax[j, 2, i])
            G[2, i] = -(w[0] * B[0, i] + w[1] * B[1, i] + w[2] * B[2, i])
        dtau_w[k] -= w[0] * G[0, 0] + w[1] * G[0, 1] + w[2] * G[0, 2]
        if centre:
            for r in range(3):
                for i in range(3):
                    G[3 + r, i], G[6 + r, i] = -A[i, r], -B[i, r]
                    G[9 + r, i], G[12 + r, i] = -A[r, i], -B[r, i]
                    W[k, r, i] += A[r, i]
                    W[k, r, 3 + i] += B[r, i]
                W[k, r, 6] -= G[0, r]
                W[k, r, 7] -= G[1, r]
                W[k, r, 8] -= G[2, r]
        Sp = S[e, p]
        for s in range(ns):
            for i in range(d):
                col = dofs[e, s * d + i]
                for g in range(ng):
                    R[k, g, col] += Sp[s] * G[g, i]
    _element_blocks(ie, ip, Fp, Fpd, S, pos, d, dK, dC)
    return dK, dC, R, dtau_w, W


@njit(inline="always")
def _element_blocks(ie, ip, Fp, Fpd, S, pos, d, dK, dC):
    """Add ``Σ_p S_pᵀ (Σ_wheels F) S_p`` of each active element into ``dK``, ``dC`` at ``pos``:
    per element, the pair derivatives summed over the wheels at each point, then over the points,
    then added in element order (the order of the numpy scatter this replaced)."""
    m, ns = ie.size, S.shape[2]
    nb = ns * d
    Fs, Cs = np.zeros((3, 3)), np.zeros((3, 3))
    KE, CE = np.zeros((nb, nb)), np.zeros((nb, nb))
    slot = 0
    for j in range(m):
        e, p = ie[j], ip[j]
        if j == 0 or e != ie[j - 1] or p != ip[j - 1]:  # a new point: its wheels' sum
            Fs[:], Cs[:] = Fp[j], Fpd[j]
        else:
            Fs += Fp[j]
            Cs += Fpd[j]
        if j + 1 < m and ie[j + 1] == e and ip[j + 1] == p:
            continue  # more wheels at this point
        Sp = S[e, p]
        for a in range(ns):
            for i in range(d):
                for b in range(ns):
                    for jj in range(d):
                        KE[a * d + i, b * d + jj] += Sp[a] * (Fs[i, jj] * Sp[b])
                        CE[a * d + i, b * d + jj] += Sp[a] * (Cs[i, jj] * Sp[b])
        if j + 1 < m and ie[j + 1] == e:
            continue  # more points of this element
        for r in range(nb):
            for c in range(nb):
                q = pos[slot, r * nb + c]
                dK[q] += KE[r, c]
                dC[q] += CE[r, c]
        KE[:], CE[:] = 0.0, 0.0
        slot += 1


@njit
def belt_pair_axis_jacobian(p, pd, c, cd, a, R, W, area, ie, ip, ik, k_n, c_n, mu, c_t):
    """``∂f/∂a`` ``(m, 3, 3)`` of the (active) pairs ``(ie, ip, ik)`` at fixed ``p, ṗ, c, ċ, W``
    (arguments as :func:`belt_pairs`): a spatial wheel's axis turns with its body.

    With ``r = d − (a·d) a``, ``X = ∂r/∂a = −a dᵀ − (a·d) I``: ``∂ρ = nᵀ X``,
    ``∂n = (I − n nᵀ) X / ρ``, ``∂v = 0``; then ``∂f`` as in :func:`_pair_derivatives`.
    """
    m = ie.size
    Fa = np.empty((m, 3, 3))
    n, wv, v, vt = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    X, dn = np.empty((3, 3)), np.empty((3, 3))
    dpn = np.empty(3)
    for j in range(m):
        e, q, k = ie[j], ip[j], ik[j]
        s, rho, nv, pn = _pair(p[e, q], pd[e, q], c[k], cd[k], a[k], R[k], W[k], k_n, c_n,
                               n, wv, v)
        d = p[e, q] - c[k]
        for i in range(3):
            vt[i] = v[i] - nv * n[i]
            for l in range(3):
                X[i, l] = -a[k, i] * d[l] - (s if i == l else 0.0)
        for i in range(3):
            for l in range(3):
                acc = X[i, l]
                for t in range(3):
                    acc -= n[i] * n[t] * X[t, l]
                dn[i, l] = acc / rho
        tm = math.sqrt(vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2])
        if mu > 0:
            sigma = c_t * tm / (mu * pn)
            h, g = _friction_shape(sigma)
            kap = c_t / (mu * pn)
        else:
            sigma, h, g, kap = 0.0, 0.0, 0.0, 0.0
        gk2, hp_pn = g * kap**2, g * sigma**2 / pn
        for l in range(3):
            drho = n[0] * X[0, l] + n[1] * X[1, l] + n[2] * X[2, l]
            dnv = v[0] * dn[0, l] + v[1] * dn[1, l] + v[2] * dn[2, l]
            dpn[l] = -c_n * dnv - k_n * drho
        A = area[e, q]
        for i in range(3):
            for l in range(3):
                # ∂v_t = −(n vᵀ + (n·v) I) ∂n; M_t ∂v_t with M_t = h I + g κ² v_t v_tᵀ
                mt = 0.0
                for t in range(3):
                    dvt_t = -(n[t] * (v[0] * dn[0, l] + v[1] * dn[1, l] + v[2] * dn[2, l])
                              + nv * dn[t, l])
                    mt += ((h if i == t else 0.0) + gk2 * vt[i] * vt[t]) * dvt_t
                Fa[j, i, l] = A * (n[i] * dpn[l] + pn * dn[i, l]
                                   - c_t * (mt - hp_pn * vt[i] * dpn[l]))
    return Fa
