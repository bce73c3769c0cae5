"""Per-call cost of the pin contact (sprocket teeth) in the half vehicle, against the rest.

The half vehicle (samples/vehicle/half_vehicle.toml, whose sprocket drives through its teeth:
``[contacts.sprocket_teeth]``, docs/vehicle.md §4.3) is built; at its initial state
the CPU time per call of the teeth contact's forces and tangent entries
(:class:`solver.contact.PinContact`, numpy, vectorised over pins × wheels) is printed beside one
road wheel's belt contact and the whole system's residual and tangent: whether a compiled kernel
would pay (it would if the pins were a large share).

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/kernels/bench_pin_contact.py [--repeats 5]
        [--quick] [--json PATH]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks.harness import (  # noqa: E402
    case_rows,
    load_average,
    parser,
    print_case_rows,
    single_blas_thread,
    write_json,
)

SCENE = ROOT / "samples" / "vehicle" / "half_vehicle.toml"


def main(argv=None) -> int:
    """Print the table (and write JSON with ``--json``)."""
    args = parser(__doc__).parse_args(argv)
    from icada.scenes import load_scene
    from icada.scenes.builder import build

    system = build(load_scene(SCENE)).model
    q, v = system.initial_state()
    x, xd = system.expand(0.0, q, v)
    teeth, belt = system.item("sprocket_teeth"), system.item("wheel1_belt")
    Q = np.zeros(system.n_full)
    cases = [
        ("system forces", 1, lambda: system.forces(0.0, q, v)),
        ("system tangent", 1, lambda: system.tangent(0.0, q, v)),
        ("teeth forces", 1, lambda: teeth.add_forces(system.view, 0.0, x, xd, Q)),
        ("teeth tangent entries", 1, lambda: teeth.tangent_entries(system.view, 0.0, x, xd)),
        ("wheel1 belt forces", 1, lambda: belt.add_forces(system.view, 0.0, x, xd, Q)),
    ]
    repeats = 1 if args.quick else args.repeats
    with single_blas_thread():
        rows = case_rows(cases, repeats=repeats)
    print(f"half vehicle, {len(teeth.points)} pins on a {teeth.wheels[0].teeth}-tooth sprocket "
          f"(load {load_average():.1f})")
    print_case_rows(rows)
    write_json(args.json, {"rows": rows}, "bench_pin_contact")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
