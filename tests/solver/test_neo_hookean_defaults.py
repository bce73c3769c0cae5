"""Default Neo-Hookean constants: the law has the St Venant–Kirchhoff small-strain response.

``W = μ/2 (J^{-2/d} tr C − d) + k/2 (J − 1)²`` linearises to Hooke's law with λ = k − 2μ/d, so
with μ = G it equals St VK when k is the d-dimensional bulk modulus of the St VK law: 3-D
k = E/(3(1−2ν)); planar (plane stress, λ* = Eν/(1−ν²)) k = λ* + G = E/(2(1−ν)). The former planar
default (the 3-D k) gave a straight beam2d at ν = 0 the axial stiffness λ + 2μ = 5/6 E. The
references are analytic: a homogeneous uniaxial stress σ_xx = E ε (lateral strain −ν ε in both
laws: plane stress in 2-D, free faces in 3-D) carries the end force E A ε.
"""

from __future__ import annotations

import numpy as np
import pytest

from solver.elements import Beam2D, Beam3D, Section
from solver.forces import Continuum, Material, NeoHookean

H, W, L = 0.02, 0.01, 0.7  # section height (y), width (z, the planar thickness), length (m)
E_MOD = 2.0e9  # Pa
EPS = 1e-7  # strain of the small-strain states: nonlinear terms are O(EPS) relative


def homogeneous(el, A: np.ndarray) -> np.ndarray:
    """Nodal coordinates ``(1, n_coords)`` of the linear map r = A X on the straight element
    along x (positions A X, gradients r_x, r_y, r_z the columns of A); A = I is the reference."""
    d = el.dim
    nodes = []
    for x in (0.0, L):
        X = np.zeros(d)
        X[0] = x
        nodes.append(np.concatenate([A @ X, *(A[:, j] for j in range(d))]))
    return np.concatenate(nodes)[None]


def models(El, nu: float):
    el = El(section=Section.rectangle(H, W))
    e0 = homogeneous(el, np.eye(el.dim))
    mat = Material(E=E_MOD, nu=nu)  # no mu_nh / k_nh: the defaults under test
    size = np.array([L])
    return el, e0, NeoHookean(el, size, e0, mat), Continuum(el, size, e0, mat)


@pytest.mark.parametrize("nu", [0.0, 0.3])
@pytest.mark.parametrize("El", [Beam2D, Beam3D])
def test_default_neo_hookean_tangent_equals_st_venant_kirchhoff(El, nu):
    # The reference is stress free, so equal tangents there mean equal linear responses to every
    # deformation (stretch, shear, bending, lateral contraction).
    el, e0, nh, svk = models(El, nu)
    K_nh, K_sv = nh.tangent(e0), svk.tangent(e0)
    np.testing.assert_allclose(K_nh, K_sv, rtol=0, atol=1e-10 * np.abs(K_sv).max())


@pytest.mark.parametrize("nu", [0.0, 0.3])
@pytest.mark.parametrize("El", [Beam2D, Beam3D])
def test_default_neo_hookean_uniaxial_stretch_carries_EA(El, nu):
    el, e0, nh, svk = models(El, nu)
    d, n = el.dim, el.n_coords // 2
    A = np.eye(d) * (1.0 - nu * EPS)
    A[0, 0] = 1.0 + EPS
    e = homogeneous(el, A)
    Q_nh, Q_sv = nh.forces(e)[0], svk.forces(e)[0]
    EA_eps = E_MOD * H * W * EPS
    # Q = −∫ P ∇S dV: the end position takes −P_xx A, the start +P_xx A.
    assert Q_nh[n] == pytest.approx(-EA_eps, rel=1e-6)
    assert Q_nh[0] == pytest.approx(EA_eps, rel=1e-6)
    np.testing.assert_allclose(Q_nh, Q_sv, rtol=0, atol=1e-6 * EA_eps)
    # No lateral stress: the forces on the section gradients (∫ P_iY N_a dV ~ σ_YY A L) vanish.
    for a in (0, n):
        assert np.abs(Q_nh[a + 2 * d:a + n]).max() < 1e-6 * EA_eps * L


@pytest.mark.parametrize("nu", [0.0, 0.3])
@pytest.mark.parametrize("El", [Beam2D, Beam3D])
def test_default_neo_hookean_small_shear_equals_st_venant_kirchhoff(El, nu):
    # Simple shear r = X + γ Y e_x: both laws give the shear stress G γ on the section.
    el, e0, nh, svk = models(El, nu)
    A = np.eye(el.dim)
    A[0, 1] = EPS
    e = homogeneous(el, A)
    Q_nh, Q_sv = nh.forces(e)[0], svk.forces(e)[0]
    scale = E_MOD / (2 * (1 + nu)) * EPS * H * W * L  # G γ V, the work-conjugate magnitude
    assert np.abs(Q_sv).max() > 0.1 * scale
    np.testing.assert_allclose(Q_nh, Q_sv, rtol=0, atol=1e-6 * np.abs(Q_sv).max())
