"""Compiled pair kernels of the chain-pin contacts (:mod:`solver.contact.pins`).

A pin table has tens of pins on a few wheels and a handful of active pairs, so its numpy form was
all call overhead. :func:`body_pin_kinematics` places the rigid-body pins,
:func:`pin_wheel_pairs` and :func:`pin_ground_pairs` evaluate every pin–wheel
(pin–plane) pair in one loop: the feature (tip/rim or tooth gap), ``δ``, ``n``, the relative
velocity and the point law (:func:`_law`, with the regularised friction of
:func:`solver.contact.base.friction_scalar`), into one float array of named fields
(:data:`FIELDS`). One compiled loop over the active pairs then builds, per pair, the
derivatives of the pair force on the pair's local coordinates (``z = (p, c, θ)`` of a pin on a
wheel, ``p`` of a pin on the ground), lifts them onto the pin's and wheel's system coordinates
(``−Lzᵀ A Lz``) and adds the rotation terms of rigid-body pins. The formulas are those of the
pins module's docstring and of :meth:`PinContact.tangent_entries`; the exact derivatives are
checked against central differences, the forces against the analytic cases, in
``tests/solver/test_pin_contact.py``; :func:`pin_add_forces` assembles the forces.
"""

from __future__ import annotations

import math

import numpy as np

from solver._jit import njit
from solver.contact.base import friction_scalar

__all__ = ["FIELDS", "body_pin_kinematics", "pin_add_forces", "pin_ground_pairs",
           "pin_ground_tangent", "pin_wheel_pairs", "pin_wheel_tangent"]

#: the pair kernels' output fields: name -> (first, stop) of the last axis
FIELDS = {"delta": (0, 1), "vn": (1, 2), "fn": (2, 3), "slip": (3, 4), "sigma": (4, 5),
          "h": (5, 6), "g": (6, 7), "k": (7, 8), "c": (8, 9), "ct": (9, 10), "vt": (10, 12),
          "f": (12, 14), "n": (14, 16), "v": (16, 18), "d": (18, 20), "W": (20, 22),
          "r": (22, 23), "s": (23, 24), "b": (24, 26)}
_N_FIELDS = 26


@njit(cache=True)
def body_pin_kinematics(x, xd, idx, s, rows, P, Pd, L) -> None:
    """Rigid-body pins ``p = x_b + R(θ_b) s`` into rows ``rows`` of ``P, Pd (n_pins, 2)`` and
    the θ_b column (local 2) of their lifts ``L (n_pins, 2, w)``: ``J R s``, so ``ṗ = ẋ_b +
    θ̇_b J R s``; ``idx (n, 3)`` the bodies' ``x, y, θ`` coordinates, ``s (n, 2)`` [m]."""
    for j in range(rows.size):
        p, th, om = rows[j], x[idx[j, 2]], xd[idx[j, 2]]
        c, sn = math.cos(th), math.sin(th)
        rs0, rs1 = c * s[j, 0] - sn * s[j, 1], sn * s[j, 0] + c * s[j, 1]
        P[p, 0], P[p, 1] = x[idx[j, 0]] + rs0, x[idx[j, 1]] + rs1
        Pd[p, 0], Pd[p, 1] = xd[idx[j, 0]] + om * -rs1, xd[idx[j, 1]] + om * rs0
        L[p, 0, 2], L[p, 1, 2] = -rs1, rs0


@njit(inline="always")
def _law(o, delta, n0, n1, v0, v1, k, c, ct, mu) -> bool:
    """The point law of one pair into its fields ``o`` (:data:`FIELDS`): ``f_n = k δ − c_d n·v``
    where ``δ > 0`` and ``f_n > 0``, friction ``−c_t h(σ) v_t`` on the slip ``v_t`` (σ, h, g also
    of the inactive pairs, 0 without friction); returns whether the pair is active."""
    vn = n0 * v0 + n1 * v1
    fn = k * delta - c * vn
    active = delta > 0 and fn > 0
    if not active:
        fn = 0.0
    vt0, vt1 = v0 - n0 * vn, v1 - n1 * vn
    slip = math.sqrt(vt0 * vt0 + vt1 * vt1)
    f0, f1 = fn * n0, fn * n1
    sig = h = g = 0.0
    if mu > 0:
        sig = ct * slip / (mu * (fn if active else 1.0))
        h, g = friction_scalar(sig)
        if active:
            f0, f1 = f0 - ct * h * vt0, f1 - ct * h * vt1
    if not active:
        f0 = f1 = 0.0
    o[0], o[1], o[2], o[3], o[4], o[5], o[6] = delta, vn, fn, slip, sig, h, g
    o[7], o[8], o[9], o[10], o[11], o[12], o[13] = k, c, ct, vt0, vt1, f0, f1
    o[14], o[15], o[16], o[17] = n0, n1, v0, v1
    return active


@njit(cache=True)
def pin_wheel_pairs(P, Pd, c, cd, th, om, reach, teeth, rc, free, phase, w, stiffness,
                    damping, slope, mu):
    """Fields ``(n_pins, n_wheels, len)`` (:data:`FIELDS`) and the active mask of every pin on
    every wheel: ``P, Pd (n_pins, 2)`` pin centres and velocities, ``c, cd (n_wheels, 2)``,
    ``th, om`` the wheels' centres, angles and their rates; per wheel its ``reach``, ``teeth``
    (0: a roller), gap-centre radius ``rc``, free gap radius ``free`` and ``phase``; ``w`` the
    pins' law scales (see the pins module docstring for the features)."""
    n_p, n_w = P.shape[0], c.shape[0]
    out, active = np.zeros((n_p, n_w, _N_FIELDS)), np.zeros((n_p, n_w), dtype=np.bool_)
    for k in range(n_w):
        pitch = 2.0 * np.pi / (teeth[k] if teeth[k] > 0 else 1.0)
        for p in range(n_p):
            d0, d1 = P[p, 0] - c[k, 0], P[p, 1] - c[k, 1]
            delta = reach[k] - math.sqrt(d0 * d0 + d1 * d1)
            W0, W1, s, b0, b1 = d0, d1, 1.0, 0.0, 0.0
            if teeth[k] > 0:  # the nearest gap: its arc's centre b_k
                psi = math.atan2(d1, d0) - th[k] - phase[k]
                ang = th[k] + phase[k] + pitch * np.rint(psi / pitch)
                bk0, bk1 = rc[k] * math.cos(ang), rc[k] * math.sin(ang)
                Wk0, Wk1 = d0 - bk0, d1 - bk1
                gap = math.sqrt(Wk0 * Wk0 + Wk1 * Wk1) - free[k]
                if gap < delta:
                    delta, W0, W1, s, b0, b1 = gap, Wk0, Wk1, -1.0, bk0, bk1
            r = math.sqrt(W0 * W0 + W1 * W1)
            rr = max(r, 1e-300)
            n0, n1 = s * W0 / rr, s * W1 / rr
            v0 = Pd[p, 0] - cd[k, 0] - om[k] * -d1
            v1 = Pd[p, 1] - cd[k, 1] - om[k] * d0
            o = out[p, k]
            active[p, k] = _law(o, delta, n0, n1, v0, v1, stiffness * w[p], damping * w[p],
                                slope * w[p], mu)
            o[18], o[19], o[20], o[21], o[22], o[23], o[24], o[25] = d0, d1, W0, W1, r, s, b0, b1
    return out, active


@njit(cache=True)
def pin_ground_pairs(P, Pd, point, nrm, w, stiffness, damping, slope, mu):
    """Fields ``(n_pins, 1, len)`` and the active mask ``(n_pins, 1)`` of the pins ``P, Pd
    (n_pins, 2)`` on the ground plane through ``point`` with outward normal ``nrm``: ``δ =
    (p₀ − p)·n``, ``v = ṗ`` (the geometry fields past ``v`` unused)."""
    n_p = P.shape[0]
    out, active = np.zeros((n_p, 1, _N_FIELDS)), np.zeros((n_p, 1), dtype=np.bool_)
    for p in range(n_p):
        delta = (point[0] - P[p, 0]) * nrm[0] + (point[1] - P[p, 1]) * nrm[1]
        active[p, 0] = _law(out[p, 0], delta, nrm[0], nrm[1], Pd[p, 0], Pd[p, 1],
                            stiffness * w[p], damping * w[p], slope * w[p], mu)
    return out, active


@njit(cache=True)
def pin_add_forces(Q, cols, L, f, d, wheel_idx) -> None:
    """Add the pair forces ``f (n_pins, n_wheels, 2)`` to ``Q``: ``Lᵀ Σ_wheels f`` on each pin's
    columns ``cols (n_pins, w)`` (lift ``L (n_pins, 2, w)``), then ``−Σ_pins f`` and the
    torques ``Σ_pins (p − c) × f`` (``d = p − c``) on the wheels' ``wheel_idx (n, 3)`` (none:
    the ground takes the reaction). Sums in the order of the numpy form it replaced."""
    n_p, n_w, w = f.shape[0], f.shape[1], L.shape[2]
    for p in range(n_p):
        f0, f1 = f[p, 0, 0], f[p, 0, 1]
        for k in range(1, n_w):
            f0, f1 = f0 + f[p, k, 0], f1 + f[p, k, 1]
        for j in range(w):
            Q[cols[p, j]] += L[p, 0, j] * f0 + L[p, 1, j] * f1
    for k in range(wheel_idx.shape[0]):
        s0, s1, tau = f[0, k, 0], f[0, k, 1], d[0, k, 1] * f[0, k, 0] - d[0, k, 0] * f[0, k, 1]
        for p in range(1, n_p):
            s0, s1 = s0 + f[p, k, 0], s1 + f[p, k, 1]
            tau += d[p, k, 1] * f[p, k, 0] - d[p, k, 0] * f[p, k, 1]
        Q[wheel_idx[k, 0]] += -s0
        Q[wheel_idx[k, 1]] += -s1
        Q[wheel_idx[k, 2]] += tau


@njit(inline="always")
def _friction(ct, mu, h, g, sig, fn, vt0, vt1, dvt, dfn, df) -> None:
    """Add the derivative of the friction force ``−c_t h(σ) v_t`` to ``df (2, nz)`` from
    ``∂v_t (2, nz)`` and ``∂f_n (nz,)`` (``σ = c_t |v_t| / (μ f_n)``)."""
    kap = ct / (mu * fn)
    gk = g * kap * kap
    hp = g * sig * sig / fn
    for j in range(dfn.size):
        a0 = h * dvt[0, j] + gk * vt0 * (vt0 * dvt[0, j] + vt1 * dvt[1, j])
        a1 = h * dvt[1, j] + gk * vt1 * (vt0 * dvt[0, j] + vt1 * dvt[1, j])
        df[0, j] -= ct * (a0 - hp * vt0 * dfn[j])
        df[1, j] -= ct * (a1 - hp * vt1 * dfn[j])


@njit(inline="always")
def _force_rows(n0, n1, v0, v1, vn, fn, k, c, ct, h, g, sig, vt0, vt1, mu, dn, dv, dl, dvn,
                dfn, dvt, df) -> None:
    """``df (2, nz)``, the derivative of a pair's force ``f = f_n n − c_t h(σ) v_t`` from those
    of its normal ``dn``, relative velocity ``dv (2, nz)`` and penetration ``dl (nz,)``
    (``f_n = k δ − c_d n·v``, ``v_t = v − n (n·v)``); ``dvn, dfn, dvt`` are work arrays."""
    for j in range(dl.size):
        dvn[j] = v0 * dn[0, j] + v1 * dn[1, j] + n0 * dv[0, j] + n1 * dv[1, j]
        dfn[j] = k * dl[j] - c * dvn[j]
        df[0, j] = n0 * dfn[j] + fn * dn[0, j]
        df[1, j] = n1 * dfn[j] + fn * dn[1, j]
        dvt[0, j] = dv[0, j] - n0 * dvn[j] - dn[0, j] * vn
        dvt[1, j] = dv[1, j] - n1 * dvn[j] - dn[1, j] * vn
    if mu > 0:
        _friction(ct, mu, h, g, sig, fn, vt0, vt1, dvt, dfn, df)


@njit(inline="always")
def _lift(A, Lz, out) -> None:
    """``out = −Lzᵀ A Lz`` for one pair: ``A (nz, nz)``, ``Lz (nz, nc)``, ``out (nc, nc)``."""
    nz, nc = Lz.shape
    T = np.zeros((nz, nc))
    for a in range(nz):
        for b in range(nz):
            if A[a, b] != 0.0:
                for j in range(nc):
                    T[a, j] += A[a, b] * Lz[b, j]
    for i in range(nc):
        for j in range(nc):
            acc = 0.0
            for a in range(nz):
                acc += Lz[a, i] * T[a, j]
            out[i, j] = -acc


@njit(inline="always")
def _rotation(Lz, Av, f0, f1, wdot, K) -> None:
    """The terms of a body pin ``p = x_b + R s`` in the ``θ_b`` column (local 2): ``∂ṗ/∂θ_b =
    −R s θ̇_b`` (``K ∋ Lzᵀ Av[:, :2] R s θ̇_b``) and ``−∂Lᵀ/∂θ_b f = (R s)·f`` on
    ``(θ_b, θ_b)``; ``R s = −J (J R s)`` from the lift's column 2."""
    rs0, rs1 = Lz[1, 2], -Lz[0, 2]
    for i in range(Lz.shape[1]):
        acc = 0.0
        for a in range(Lz.shape[0]):
            acc += Lz[a, i] * (Av[a, 0] * rs0 + Av[a, 1] * rs1)
        K[i, 2] += acc * wdot
    K[2, 2] += rs0 * f0 + rs1 * f1


@njit(cache=True)
def pin_wheel_tangent(ip, iw, d, W, r, s, b, n, v, vn, fn, f, kk, cc, ct, h, g, sig, vt, om,
                      mu, L, slot, body_idx, xd):
    """``K, C (m, w + 3, w + 3)`` of the active pin–wheel pairs ``(ip, iw)``: per pair the
    derivatives of ``Q_z = (f, −f, τ)`` on ``z = (p, c, θ)``, ``ż`` (``f`` depends on ``W = p −
    c − b(θ)`` through the feature, on ``v = ṗ − ċ − ω J (p − c)``; ``τ = dᵀ J f``) lifted by
    ``Lz = diag(L_pin, I₃)``, with the body pins' rotation terms. Arrays ``(n_pins, n_wheels,
    ...)`` as :meth:`PinContact._pairs`; ``h, g, sig`` unused when ``mu = 0``; ``L (n_pins, 2,
    w)``; ``slot (n_pins,)`` the body-pin row in ``body_idx (n_body, 3)`` or −1; ``xd`` the
    full velocities."""
    m, w = ip.size, L.shape[2]
    nc = w + 3
    K, C = np.zeros((m, nc, nc)), np.zeros((m, nc, nc))
    Lz, A, Av = np.zeros((5, nc)), np.zeros((5, 5)), np.zeros((5, 5))
    dn, dv, df, dl, dvn, dfn = (np.zeros((2, 5)), np.zeros((2, 5)), np.zeros((2, 5)),
                                np.zeros(5), np.zeros(5), np.zeros(5))
    dvt, dW = np.zeros((2, 5)), np.zeros((2, 5))
    dW[0, 0], dW[1, 1], dW[0, 2], dW[1, 3] = 1.0, 1.0, -1.0, -1.0  # [I, −I, −J b]
    for q in range(m):
        p, k = ip[q], iw[q]
        d0, d1, n0, n1, v0, v1 = d[p, k, 0], d[p, k, 1], n[p, k, 0], n[p, k, 1], v[p, k, 0], \
            v[p, k, 1]
        rr, ss, o = r[p, k], s[p, k], om[k]
        wh0, wh1 = W[p, k, 0] / rr, W[p, k, 1] / rr
        # Nn = s (I − Ŵ Ŵᵀ) / r; dW = [I, −I, −J b]: dnz = Nn dW, ∂δ = −nᵀ dW
        N00, N01, N11 = ss * (1.0 - wh0 * wh0) / rr, -ss * wh0 * wh1 / rr, \
            ss * (1.0 - wh1 * wh1) / rr
        jb0, jb1 = b[p, k, 1], -b[p, k, 0]  # −J b
        for z in range(2):  # z = 0: ∂/∂z, z = 1: ∂/∂ż
            for j in range(5):
                dn[0, j] = dn[1, j] = dv[0, j] = dv[1, j] = dl[j] = 0.0
            if z == 0:
                dW[0, 4], dW[1, 4] = jb0, jb1
                for i in range(5):
                    a0, a1 = dW[0, i], dW[1, i]
                    dn[0, i], dn[1, i] = N00 * a0 + N01 * a1, N01 * a0 + N11 * a1
                    dl[i] = -(n0 * a0 + n1 * a1)
                # ∂v/∂(p, c) = ∓ω J
                dv[1, 0], dv[0, 1], dv[1, 2], dv[0, 3] = -o, o, o, -o
            else:
                dv[0, 0], dv[1, 1], dv[0, 2], dv[1, 3] = 1.0, 1.0, -1.0, -1.0
                dv[0, 4], dv[1, 4] = d1, -d0  # −J d
            _force_rows(n0, n1, v0, v1, vn[p, k], fn[p, k], kk[p, k], cc[p, k], ct[p, k],
                        h[p, k], g[p, k], sig[p, k], vt[p, k, 0], vt[p, k, 1], mu, dn, dv, dl,
                        dvn, dfn, dvt, df)
            B = A if z == 0 else Av
            for j in range(5):
                B[0, j], B[1, j], B[2, j], B[3, j] = df[0, j], df[1, j], -df[0, j], -df[1, j]
                B[4, j] = d1 * df[0, j] - d0 * df[1, j]  # dᵀ J ∂f
            if z == 0:  # (J f)ᵀ ∂d, ∂d = [I, −I, 0]
                f0, f1 = f[p, k, 0], f[p, k, 1]
                B[4, 0] += -f1
                B[4, 1] += f0
                B[4, 2] += f1
                B[4, 3] += -f0
        Lz[:, :] = 0.0
        Lz[:2, :w] = L[p]
        Lz[2, w] = Lz[3, w + 1] = Lz[4, w + 2] = 1.0
        _lift(A, Lz, K[q])
        _lift(Av, Lz, C[q])
        if slot[p] >= 0:
            _rotation(Lz, Av, f[p, k, 0], f[p, k, 1], xd[body_idx[slot[p], 2]], K[q])
    return K, C


@njit(cache=True)
def pin_ground_tangent(ip, nrm, kk, cc, ct, h, g, sig, fn, vn, vt, f, mu, L, slot, body_idx, xd):
    """``K, C (m, w, w)`` of the active pins ``ip`` on the plane of normal ``nrm``: ``∂f/∂p``,
    ``∂f/∂ṗ`` (``∂δ/∂p = −n``, ``∂v/∂ṗ = I``, the plane's normal fixed) lifted by the pins'
    ``L``, with the body pins' rotation terms; arrays as :func:`pin_wheel_tangent` with one
    wheel column."""
    m, w = ip.size, L.shape[2]
    K, C = np.zeros((m, w, w)), np.zeros((m, w, w))
    A, Av, dn, dv, dl = (np.zeros((2, 2)), np.zeros((2, 2)), np.zeros((2, 2)), np.zeros((2, 2)),
                         np.zeros(2))
    dvn, dfn, dvt = np.zeros(2), np.zeros(2), np.zeros((2, 2))
    for q in range(m):
        p = ip[q]
        for z in range(2):  # z = 0: ∂/∂p, z = 1: ∂/∂ṗ
            for j in range(2):
                dl[j] = -nrm[j] if z == 0 else 0.0
                dv[j, 0], dv[j, 1] = (0.0, 0.0) if z == 0 else (1.0 - j, float(j))
            B = A if z == 0 else Av
            _force_rows(nrm[0], nrm[1], 0.0, 0.0, vn[p, 0], fn[p, 0], kk[p, 0], cc[p, 0],
                        ct[p, 0], h[p, 0], g[p, 0], sig[p, 0], vt[p, 0, 0], vt[p, 0, 1], mu, dn,
                        dv, dl, dvn, dfn, dvt, B)
        Lz = L[p]
        _lift(A, Lz, K[q])
        _lift(Av, Lz, C[q])
        if slot[p] >= 0:
            _rotation(Lz, Av, f[p, 0, 0], f[p, 0, 1], xd[body_idx[slot[p], 2]], K[q])
    return K, C
