"""The kernel child's packed curves (icada/io/_batch.py): the batched checks refuse exactly
what the one-curve path (check_poles + make_curve) refuses, with its message, and a pickled
batch builds the same curves as the lists it was made from."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from icada.errors import CadReadError
from icada.io._batch import CurveBatch, check_poles
from icada.io._build import make_curve

K = [0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 2.0, 2.0, 2.0]
P = [(0.0, 0.0, 0.0), (1.0, 0.5, 0.0), (2.0, -0.5, 1.0), (3.0, 0.0, 0.0), (4.0, 1.0, 2.0)]
W = [1.0, 0.5, 2.0, 1.0, 1.0]


def _one_by_one(curves):
    """The reference: each curve through the single-curve path, in order."""
    out = []
    for eid, p, k, cp, w, per in curves:
        a = np.asarray(cp, float).reshape(-1, 3)
        check_poles("f", eid, a)
        out.append(make_curve("f", eid, p, k, a, w, per))
    return out


def _batch(curves, pickled):
    b = CurveBatch()
    for eid, p, k, cp, w, per in curves:
        b.add(eid, p, k, cp, w, per, {"type": "line"} if eid == "a" else {})
    return pickle.loads(pickle.dumps(b)) if pickled else b


GOOD = [("a", 3, K, P, None, False), ("b", 3, [x + 5.0 for x in K], P[::-1], W, False),
        ("c", 1, [0.0, 0.0, 1.0, 1.0], P[:2], None, False)]  # knots drop from b to c: allowed


@pytest.mark.parametrize("pickled", [False, True])
def test_good_curves_are_the_same_as_one_by_one(pickled):
    ents = _batch(GOOD, pickled).entities("f")
    assert [e.id for e in ents] == ["a", "b", "c"] and dict(ents[0].declared) == {"type": "line"}
    for e, ref in zip(ents, _one_by_one(GOOD), strict=True):
        g = e.geometry
        assert g.degree == ref.degree and g.periodic == ref.periodic
        np.testing.assert_array_equal(g.knots, ref.knots)
        np.testing.assert_array_equal(g.control_points, ref.control_points)
        assert (g.weights is None) == (ref.weights is None)
        if g.weights is not None:
            np.testing.assert_array_equal(g.weights, ref.weights)


BAD = {
    "decreasing knots": ("d", 3, [0.0, 0.0, 0.0, 0.0, 1.5, 1.0, 2.0, 2.0, 2.0], P, None, False),
    "knot count": ("d", 3, K[:-1], P, None, False),
    "all-zero poles": ("d", 3, K, [(0.0, 0.0, 0.0)] * 5, None, False),
    "NaN pole": ("d", 3, K, [*P[:4], (np.nan, 0.0, 0.0)], None, False),
    "NaN knot": ("d", 3, [*K[:4], np.nan, *K[5:]], P, None, False),
    "negative weight": ("d", 3, K, P, [1.0, -1.0, 1.0, 1.0, 1.0], False),
    "degree 0": ("d", 0, K[3:-3], P, None, False),
    "multiplicity > degree": ("d", 2, [0.0] * 3 + [1.0] * 3 + [2.0] * 3, [*P, (5.0, 0.0, 0.0)],
                              None, False),
}


@pytest.mark.parametrize("name", list(BAD))
@pytest.mark.parametrize("pickled", [False, True])
def test_a_bad_curve_is_refused_as_one_by_one(name, pickled):
    curves = [GOOD[0], BAD[name], GOOD[1]]
    with pytest.raises(CadReadError) as want:
        _one_by_one(curves)
    with pytest.raises(CadReadError) as got:
        _batch(curves, pickled).entities("f")
    assert str(got.value) == str(want.value) and str(got.value).startswith("f: d: ")
