"""Read/write timings of icada.io for every sample file format.

``python benchmarks/io/bench_io.py [--repeats N] [--quick] [--json PATH]`` prints a table (least CPU
milliseconds per call over N batches, :func:`benchmarks.harness.cpu_per_call`; the first,
import-paying call is excluded) and optionally writes it as JSON.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from benchmarks.harness import ROOT, cpu_per_call, parser, print_table  # noqa: E402
from benchmarks.harness import write_json as write_bench_json  # noqa: E402
from icada.io import (  # noqa: E402
    read,
    write_3dm,
    write_brep,
    write_dxf,
    write_iges,
    write_json,
    write_step,
)

SAMPLES = ROOT / "samples"
WRITERS = {"step": write_step, "iges": write_iges, "brep": write_brep, "3dm": write_3dm,
           "dxf": write_dxf, "json": write_json}


def _ms(fn, repeat: int) -> float:
    """Least CPU milliseconds per call."""
    return 1e3 * cpu_per_call(fn, repeats=repeat)


def run(repeat: int) -> list[dict]:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for path in sorted(SAMPLES.glob("*.*")):
            fmt = path.suffix[1:]
            if fmt not in WRITERS:
                continue
            model = read(path)
            out = Path(tmp) / path.name
            rows.append({"file": path.name, "entities": len(model.entities),
                         "bytes": path.stat().st_size,
                         "read_ms": _ms(lambda p=path: read(p), repeat),
                         "write_ms": _ms(lambda m=model, o=out, f=fmt: WRITERS[f](m, o),
                                                repeat)})
    return rows


def main(argv=None) -> int:
    args = parser(__doc__, repeats=5).parse_args(argv)
    rows = run(1 if args.quick else args.repeats)
    print_table(rows, [("file", "file", ""), ("entities", "entities", "d"), ("bytes", "bytes", "d"),
                       ("read_ms", "read ms", ".2f"), ("write_ms", "write ms", ".2f")])
    write_bench_json(args.json, {"repeats": args.repeats, "rows": rows}, "io")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
