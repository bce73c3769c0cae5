"""Frozen numpy implementation of the belt contact's per-pair kernel, kept as an independent oracle.

These are the vectorised numpy ``BeltContact._pairs`` / ``_pair_jacobian`` that the compiled
kernels of ``solver/contact/_belt_jit.py`` replaced, unchanged but for being functions of the
contact (``law``, ``area``) instead of methods. ``tests/solver/test_contact_compiled.py`` compares
the production kernels against them; nothing in ``solver`` imports this module.
"""

from __future__ import annotations

import numpy as np

from solver.contact.base import cross


def friction_shape(sigma):
    """The numpy formula the compiled ``friction_scalar`` replaced (an independent oracle)."""
    small = sigma < 1e-3
    s = np.where(small, 1.0, sigma)
    th = np.tanh(s)
    h = np.where(small, 1.0 - sigma**2 / 3.0, th / s)
    g = np.where(small, -2.0 / 3.0 + 8.0 * sigma**2 / 15.0, (s * (1.0 - th**2) - th) / s**3)
    return h, g

__all__ = ["pair_jacobian", "pairs"]


def pairs(contact, p, pd, c, cd, a, R, w, om, jacobian):
    """Per (element, point, pulley) forces (and derivatives) in 3-D."""
    law = contact.law
    d = p[:, :, None, :] - c  # (E, P, K, 3)
    s = (d * a).sum(axis=-1)
    dr = d - s[..., None] * a
    rho = np.linalg.norm(dr, axis=-1)
    n = dr / np.maximum(rho, 1e-300)[..., None]
    wv = cross(a, d)  # a × d
    v = pd[:, :, None, :] - cd - om[:, None] * wv
    nv = (n * v).sum(axis=-1)
    delta = R - rho
    pn = law.stiffness * delta - law.damping * nv
    active = (delta > 0) & (np.abs(s) <= 0.5 * w) & (pn > 0)
    pn = np.where(active, pn, 0.0)
    vt = v - nv[..., None] * n
    tm = np.linalg.norm(vt, axis=-1)
    mpn = law.mu * np.where(active, pn, 1.0)
    sigma = law.slope * tm / mpn
    h, g = friction_shape(sigma)
    A = np.where(active, contact.area[:, :, None], 0.0)
    f = A[..., None] * (pn[..., None] * n - law.slope * h[..., None] * vt)
    out = {"f": f, "pn": pn, "slip": tm, "wv": wv, "n": n, "rho": rho, "a": a, "active": active}
    if jacobian:
        # derivatives on the active pairs only (flattened, index m): the rest is zero
        idx = np.nonzero(active)
        z = dict(
            n=n[idx],
            v=v[idx],
            rho=rho[idx],
            a=a[idx[2]],
            om=om[idx[2]],
            pn=pn[idx],
            vt=vt[idx],
            nv=nv[idx],
            h=h[idx],
            g=g[idx],
            A=A[idx],
            sigma=sigma[idx],
        )
        out.update(pair_jacobian(contact.law, z), idx=idx)
    return out


def pair_jacobian(law, z: dict) -> dict:
    """∂f/∂p, ∂f/∂ṗ ``(m, 3, 3)`` on the ``m`` active pairs (∂f/∂ω = −F_ṗ (a × d) follows
    in ``_assemble_jacobian``) and the axis cross-product matrices ``[a]ₓ``."""
    n, v, rho, a, om = z["n"], z["v"], z["rho"], z["a"], z["om"]
    pn, vt, nv, h, g, A, sigma = z["pn"], z["vt"], z["nv"], z["h"], z["g"], z["A"], z["sigma"]
    eye = np.eye(3)
    outer = lambda x, y: x[:, :, None] * y[:, None, :]  # noqa: E731
    nn = outer(n, n)
    N = (eye - outer(a, a) - nn) / rho[:, None, None]  # ∂n/∂p
    ax = cross(a[:, None, :], -eye[None])  # [a]ₓ: ax[m] @ x = a × x
    dv = {"p": -om[:, None, None] * ax, "pd": np.broadcast_to(eye, N.shape)}
    Pt = eye - nn
    nvT = outer(n, v) + nv[:, None, None] * eye
    kap = law.slope / (law.mu * pn)
    Mt = h[:, None, None] * eye + (g * kap**2)[:, None, None] * outer(vt, vt)
    hp_pn = g * sigma**2 / pn
    out = {}
    for key in ("p", "pd"):
        dvx = dv[key]
        dnx = N if key == "p" else None  # n does not depend on ṗ
        dnv = (n[:, :, None] * dvx).sum(axis=1)  # nᵀ ∂v
        if key == "p":
            dnv = dnv + (v[:, :, None] * dnx).sum(axis=1)  # vᵀ ∂n
        dpn = -law.damping * dnv - (law.stiffness * n if key == "p" else 0.0)
        dvt = Pt @ dvx
        dfn = outer(n, dpn)
        if dnx is not None:
            dvt = dvt - nvT @ dnx
            dfn = dfn + pn[:, None, None] * dnx
        dft = -law.slope * (Mt @ dvt - hp_pn[:, None, None] * outer(vt, dpn))
        out["F" + key] = A[:, None, None] * (dfn + dft)
    # ∂v/∂ω = −(a × d) = −w: enters like a velocity, ∂f/∂ω = −F_ṗ w
    out["ax"] = ax
    return out
