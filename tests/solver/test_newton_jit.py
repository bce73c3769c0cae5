"""The compiled Newton arithmetic equals the numpy expressions it replaced, to the last bit."""

from __future__ import annotations

import numpy as np

from solver.integrators._newton_jit import (
    balance,
    newton_matrix,
    predict,
    predictors,
    subtract_update,
)


def _vectors(n=13, k=6, seed=4):
    rng = np.random.default_rng(seed)
    return [rng.normal(size=n) * 10.0 ** rng.integers(-8, 8, size=n) for _ in range(k)]


def test_predict_is_the_newmark_update():
    q_hat, v_hat, a = _vectors(k=3)
    cq, cv = 0.3 * 1e-3**2, 0.6e-3
    q, v = np.empty(13), np.empty(13)
    qmax = predict(q_hat, v_hat, a, cq, cv, q, v)
    np.testing.assert_array_equal(q, q_hat + cq * a)
    np.testing.assert_array_equal(v, v_hat + cv * a)
    assert qmax == np.abs(q_hat + cq * a).max()


def test_predictors_are_the_old_value_parts():
    q, v, a, G, Ma_m = _vectors(k=5)
    h, cqa, cva, af = 1e-3, 0.25e-6, 0.4e-3, 0.45
    q_hat, v_hat, base = np.empty(13), np.empty(13), np.empty(13)
    gmax = predictors(q, v, a, G, Ma_m, h, cqa, cva, af, q_hat, v_hat, base)
    np.testing.assert_array_equal(q_hat, q + h * v + cqa * a)
    np.testing.assert_array_equal(v_hat, v + cva * a)
    np.testing.assert_array_equal(base, Ma_m + af * G)
    assert gmax == np.abs(G).max()


def test_balance_is_the_residual_and_its_norms():
    Ma, base, Q, G = _vectors(k=4)
    wm, wf = 0.6, 1.2
    for negate in (False, True):
        Gin = G.copy()
        r1 = np.empty(13)
        ma, qa, norm, finite = balance(Ma, base, Q, Gin, wm, wf, negate, r1)
        G_ref = -Q if negate else G
        np.testing.assert_array_equal(Gin, G_ref)
        ref = wm * Ma + base + wf * G_ref
        np.testing.assert_array_equal(r1, ref)
        scales = (np.abs(Ma).max(), np.abs(Q).max(), np.abs(ref).max(), True)
        assert (ma, qa, norm, finite) == scales
    Q[3] = np.nan
    assert not balance(Ma, base, Q, G.copy(), wm, wf, False, np.empty(13))[3]


def test_subtract_update_and_its_finite_check():
    a, dx = _vectors(n=9, k=1)[0], _vectors(n=12, k=1, seed=5)[0]
    out = np.empty(9)
    dmax, finite = subtract_update(a, dx, out)
    np.testing.assert_array_equal(out, a - dx[:9])
    assert dmax == np.abs(dx[:9]).max() and finite
    dx[11] = np.inf  # a multiplier entry: still reported
    assert not subtract_update(a, dx, out)[1]


def test_newton_matrix_in_place():
    rng = np.random.default_rng(7)
    K, M, C = (rng.normal(size=(8, 8)) for _ in range(3))
    wk, wm, wc = 0.27e-6, 0.9, 1.1e-3
    for damped in (False, True):
        S = K.copy()
        newton_matrix(S, wk, M, wm, C, wc, damped)
        ref = K.copy()
        ref *= wk
        ref += wm * M
        if damped:
            ref += wc * C
        np.testing.assert_array_equal(S, ref)
