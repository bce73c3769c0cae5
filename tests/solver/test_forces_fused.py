"""Fused ``tangents(e, ė)`` of the damped force models equals the three separate calls
(``tangent``, ``damping_matrix``, ``damping_stiffness``) to round-off, and AncfModel's tangent is
the same with the fused path on or off."""

from __future__ import annotations

import numpy as np
import pytest

from solver.elements import Beam2D, Beam3D, Cable2D, Cable3D, Section
from solver.forces import CableEB, Continuum, Material, NeoHookean
from solver.mesh import Mesh
from solver.model import AncfModel

SEC = Section.rectangle(0.02, 0.01)
MAT = Material(E=2.0e9, nu=0.3, rho=1000.0)


def _curved(el, n, R=0.8, stretch=1.3):
    """Quarter circle of radius R, gradients of length ``stretch``: (lengths, e0)."""
    d, nk = el.dim, len(el.node_kinds)
    phi = np.linspace(0, np.pi / 2, n + 1)
    E0 = np.zeros((n, 2, nk, d))
    for a in range(2):
        p = phi[a : a + n]
        E0[:, a, 0, :2] = R * np.stack([np.cos(p), np.sin(p)], -1)
        E0[:, a, 1, :2] = stretch * np.stack([-np.sin(p), np.cos(p)], -1)
        if nk > 2:  # r_y = inward normal, r_z = binormal (right-handed, det J0 > 0)
            E0[:, a, 2, :2] = -np.stack([np.cos(p), np.sin(p)], -1)
        if nk > 3:
            E0[:, a, 3, 2] = 1.0
    return np.full(n, R * np.pi / 2 / n), E0.reshape(n, -1)


CASES = [
    ("continuum-beam2d", Continuum, {"damping": (2e3, 1e3)}, Beam2D),
    ("continuum-beam3d", Continuum, {"damping": (2e3, 1e3)}, Beam3D),
    ("continuum-beam3d-poisson-fix", Continuum, {"damping": (2e3, 1e3), "poisson_fix": True},
     Beam3D),
    ("continuum-beam3d-522", Continuum, {"damping": (2e3, 1e3), "rule": "522"}, Beam3D),
    ("neo-hookean-beam3d", NeoHookean, {"damping": (3e3, 5e2)}, Beam3D),
    ("cable-eb-2d", CableEB, {"damping": (1e3, 2e3)}, Cable2D),
    ("cable-eb-3d", CableEB, {"damping": (1e3, 2e3)}, Cable3D),
    ("cable-eb-3d-viscoelastic", CableEB, {"damping": (1e3, 2e3), "damping_model": "viscoelastic"},
     Cable3D),
]


def _rel(a, b):
    """Largest entry-wise difference relative to the largest entry of the reference."""
    return np.abs(a - b).max() / np.abs(b).max()


@pytest.mark.parametrize("name,model,kw,El", CASES, ids=[c[0] for c in CASES])
def test_fused_equals_separate_calls(name, model, kw, El):
    el = El(section=SEC)
    l, e0 = _curved(el, 3)
    m = model(el, l, e0, MAT, SEC, **kw)
    rng = np.random.default_rng(11)
    e, ed = e0 + 0.02 * rng.normal(size=e0.shape), rng.normal(size=e0.shape)
    K, C, Kd = m.tangents(e, ed)
    refs = (m.tangent(e), m.damping_matrix(e), m.damping_stiffness(e, ed))
    for got, ref in zip((K, C, Kd), refs, strict=True):
        assert got.shape == ref.shape == (3, el.n_coords, el.n_coords)
        # none of the three is trivially zero at this state, so the comparison has teeth
        assert np.abs(ref).max() > 0
        assert _rel(got, ref) <= 1e-14
    # the three are different matrices: a fused method returning one of them thrice fails here
    assert _rel(C, K) > 1e-3 and _rel(Kd, K) > 1e-3
    # the fused call leaves no state behind: a second call at another state agrees as well
    e2 = e0 + 0.01 * rng.normal(size=e0.shape)
    assert _rel(m.tangents(e2, ed)[0], m.tangent(e2)) <= 1e-14


@pytest.mark.parametrize("force,El,damping", [
    ("continuum", Beam3D, (2e3, 1e3)),
    ("neo-hookean", Beam3D, (3e3, 5e2)),
    ("cable-eb", Cable2D, (1e3, 2e3)),
])
def test_model_tangent_fused_matches_fallback(force, El, damping):
    mesh = Mesh.straight(El(section=SEC), 0.6, 4)
    model = AncfModel(mesh, force, MAT, damping=damping)
    rng = np.random.default_rng(12)
    q = mesh.q0 + 1e-3 * rng.normal(size=mesh.q0.shape)
    v = rng.normal(size=mesh.q0.shape)
    K, C = model._tangent(0.0, q, v)
    model.elastic.tangents = None  # an instance attribute hides the method: separate calls
    K_ref, C_ref = model._tangent(0.0, q, v)
    assert K.shape == K_ref.shape and C.shape == C_ref.shape
    assert abs(K - K_ref).max() <= 1e-14 * abs(K_ref).max()
    assert abs(C - C_ref).max() <= 1e-14 * abs(C_ref).max()
    assert abs(C_ref).max() > 0


@pytest.mark.parametrize("d", [2, 3])
def test_closed_form_det_inv_matches_lapack(d):
    from solver.forces.continuum import _det, _det_inv

    rng = np.random.default_rng(13)
    A = rng.normal(size=(30, d, d)) + 2.0 * np.eye(d)  # general (non-symmetric) matrices
    inv = np.empty_like(A)
    det = np.array([_det_inv(a, x) for a, x in zip(A, inv, strict=True)])
    ref_det, ref_inv = np.linalg.det(A), np.linalg.inv(A)
    assert np.abs(det - ref_det).max() <= 1e-13 * np.abs(ref_det).max()
    assert np.abs(np.array([_det(a) for a in A]) - ref_det).max() <= 1e-13 * np.abs(ref_det).max()
    # the inverse really inverts: A A⁻¹ = I to round-off, and it equals LAPACK's
    np.testing.assert_allclose(A @ inv, np.broadcast_to(np.eye(d), A.shape), atol=1e-12)
    assert np.abs(inv - ref_inv).max() <= 1e-12 * np.abs(ref_inv).max()


def test_neo_hookean_refuses_inverted_point():
    from solver.errors import DivergenceError

    el = Beam3D(section=SEC)
    l, e0 = _curved(el, 2)
    m = NeoHookean(el, l, e0, MAT, SEC, damping=(3e3, 5e2))
    e = e0.reshape(2, 2, 4, 3).copy()
    e[:, :, 3] *= -1.0  # flip r_z at every node: det F < 0 everywhere
    with pytest.raises(DivergenceError, match="inverted element"):
        m.tangents(e.reshape(e0.shape), np.zeros_like(e0))
