"""Thin-beam statics through scenes (PL²/EI = 1, L/h = 1e3 / 1e4): Newton converges (energy-norm
test, round-off floor), the answers that are right reach the extensible elastica, and the
continuum / elastic-line beams that lock stop with a diagnosis naming the locking."""

from __future__ import annotations

import numpy as np
import pytest

from tests.hard.cases import run_doc, thin_cantilever


@pytest.mark.parametrize("slenderness", [1e3, 1e4])
@pytest.mark.parametrize("model", ["continuum", "continuum rule=422", "elastic-line"])
def test_locked_beams_are_diagnosed_as_locking(slenderness, model):
    # 8 elements: a third (L/h = 1e3) to three quarters (1e4) of the strain energy is spurious
    # transverse normal strain; before, Newton "did not converge" on the round-off floor.
    doc, ref = thin_cantilever(slenderness, model)
    out = run_doc(doc, "tip", ref, tol=1e-2)
    assert out.status == "diagnosed", out
    assert out.message.startswith("curvature-thickness locking at load factor 0.2"), out


def test_refined_continuum_beam_reaches_the_elastica():
    # 64 elements at L/h = 1e3: ℓ/h = 15.6, transverse share 6e-4, tip within 2e-3.
    doc, ref = thin_cantilever(1e3, "continuum", n=64)
    out = run_doc(doc, "tip", ref, tol=2e-3)
    assert out.status == "correct", out


def test_locking_error_falls_with_refinement_when_the_check_is_off(monkeypatch):
    # With the check off the locked answers finish; each halving of the elements divides the
    # error by >= 3 (0.50 / 0.15 / 0.016 at 8 / 16 / 32 elements for the elastic line).
    import icada.scenes.static as static

    monkeypatch.setattr(static, "SCENE_LOCKING_TOL", None)
    errors = []
    for n in (8, 16, 32):
        doc, ref = thin_cantilever(1e3, "elastic-line", n=n)
        out = run_doc(doc, "tip", ref, tol=np.inf)
        assert out.status == "correct", out
        errors.append(out.error)
    assert errors[0] > 0.4 and errors[1] < errors[0] / 3 and errors[2] < errors[1] / 3, errors
    assert errors[2] < 3e-2


def test_slender_cable_converges_to_the_elastica_under_refinement():
    # cable-eb at L/h = 1e4: membrane locking, no transverse gradients to check; 32 elements
    # reach 1.4e-4 (8 elements: 3.4e-3).
    doc, ref = thin_cantilever(1e4, "cable-eb", n=32)
    out = run_doc(doc, "tip", ref, tol=3e-4)
    assert out.status == "correct", out
