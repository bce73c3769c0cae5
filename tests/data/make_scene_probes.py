"""Record every shipped scene's probes and state at a short horizon (the regression reference).

Run from the repository root: ``python tests/data/make_scene_probes.py``. Written once from the
pipelines as they were at commit 3ca68fc (before the multibody redesign of issue 11), so
``tests/test_scene_regression.py`` can check that the redesign keeps every scene's results to
1e-9 relative. Re-running it after a deliberate change of results replaces the reference: say so
in the commit message. (The eight-link chains were recorded again, alone, when the Poisson remedy
became the scene default for ν ≠ 0; their entries carry a ``recorded`` note, as does the
rigid-link half vehicle, added at main d25bb62 with an ``rtol`` of 1e-10 for issue 13.)
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
OUT = Path(__file__).with_name("scene_probes.json")

#: scene -> horizon [s]: a few dozen steps, enough for contact, joints and drivers to act.
HORIZONS = {
    "samples/chain_swing.toml": 0.05,
    "docs/tutorial/chain_swing.toml": 0.05,
    "docs/tutorial/chain_swing_rigid.toml": 0.05,
    "samples/sweeps/pendulum.toml": 0.05,
    "samples/verification/cantilever_elastica.toml": None,
    "samples/verification/cantilever_small.toml": None,
    "samples/verification/eight_link_chain.toml": 0.02,
    "samples/verification/eight_link_chain_stiff.toml": 0.02,
    "samples/verification/flexible_pendulum.toml": 0.02,
    "samples/verification/rollup.toml": None,
    "samples/drives/belt_drive_c0c1.toml": 0.01,
    "samples/drives/belt_drive_c1.toml": 0.01,
    "samples/drives/belt_drive_cable.toml": 0.02,
    "samples/drives/belt_drive_planar.toml": 0.01,
    "samples/drives/chain_drive.toml": 0.01,
    "samples/drives/t_junction.toml": 0.005,
    "samples/vehicle/half_vehicle_rigid.toml": 0.02,
}


def run_scene(rel: str, horizon: float | None):
    """``(t, q, probes)`` at the last output time of scene ``rel`` run to ``horizon``."""
    sys.path.insert(0, str(ROOT))
    from tests.references.scene_runs import run_scene_short

    return run_scene_short(ROOT / rel, horizon)


def main() -> None:
    ref = {}
    for rel, horizon in HORIZONS.items():
        t, q, probes = run_scene(rel, horizon)
        ref[rel] = {
            "horizon": horizon,
            "t": float(t),
            "q": np.asarray(q, dtype=float).tolist(),
            "probes": {k: np.asarray(v, dtype=float).ravel().tolist() for k, v in probes.items()},
        }
        print(f"{rel}: t = {t:.6g}, |q| = {np.linalg.norm(q):.6g}, {len(probes)} probes")
    OUT.write_text(json.dumps(ref, indent=0) + "\n")


if __name__ == "__main__":
    main()
