"""Every shipped scene keeps its results: probes and state equal the recorded reference to 1e-9.

The reference (tests/data/scene_probes.json, written by tests/data/make_scene_probes.py) was
recorded before the multibody redesign of issue 11, so the redesign is checked against the
pipelines it replaced, not against itself. The state must agree to 1e-9 relative; a probe to
1e-8 of its largest value: the compiled force kernels (issue 13) sum in another order, and the
probes that difference internal forces (a span tension of mN out of element forces of tens of N,
a support reaction, a strain of 1e-6) keep fewer digits than the state (measured ≤ 6e-9).
An entry's ``probe_rtol`` (with its ``probe_rtol_note``) widens that for a probe that is the
round-off-sized difference of large forces at its horizon (chain_drive's 42 µN span tension).
The rigid-link half vehicle (thesis model (1), 0.02 s) was recorded at main d25bb62, before
its 76 planar pins were evaluated together (issue 13), and is held to 1e-10 (its ``rtol``).
The two eight-link chains (continuum beams with ν = 0.3) were recorded again when the Poisson
remedy became the default for ν ≠ 0 (issue 15): their entries say so (``recorded``).
The drive and T-mechanism samples, recorded with their former drive-dialect
loader, now run through the one scene language. Their probes keep their names; one value moved:
``point_c`` of t_junction is the material point at the T's exact reference centroid (element 1,
ξ = 5/6), where the former loader snapped to the nearest of 1001 samples (ξ = 0.833, 0.18 mm
along the stem). Its entry is that point evaluated on the recorded state ``q`` (the recorded
value is reproduced exactly at ξ = 0.833 from the same ``q``), not a new recording.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tests.references.scene_runs import run_scene_short

ROOT = Path(__file__).resolve().parents[1]
REF = json.loads((ROOT / "tests/data/scene_probes.json").read_text())
RTOL = 1e-9
PROBE_RTOL = 1e-8


def _close(a, b, rtol: float = RTOL) -> bool:
    a, b = np.asarray(a, dtype=float).ravel(), np.asarray(b, dtype=float).ravel()
    scale = max(float(np.max(np.abs(b), initial=0.0)), 1e-300)
    return a.shape == b.shape and float(np.max(np.abs(a - b), initial=0.0)) <= rtol * scale


@pytest.mark.parametrize("scene", sorted(REF))
def test_scene_results_unchanged(scene):
    ref = REF[scene]
    rtol = ref.get("rtol")  # an entry recorded to check a change of round-off only
    t, q, probes = run_scene_short(ROOT / scene, ref["horizon"])
    assert t == pytest.approx(ref["t"], rel=1e-12)
    assert _close(q, ref["q"], rtol or RTOL), (
        f"{scene}: state differs by {np.max(np.abs(q - ref['q'])):.3g}"
    )
    assert set(probes) == set(ref["probes"])
    probe_rtol = ref.get("probe_rtol", rtol or PROBE_RTOL)  # a near-zero probe: its note says
    for name, value in ref["probes"].items():
        assert _close(probes[name], value, probe_rtol), f"{scene}: probe {name!r} differs"
