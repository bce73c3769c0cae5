"""Read/write timings of icada.io for every sample file format.

``python benchmarks/bench_io.py [--repeat N] [--json PATH]`` prints a table (median of N runs, in
milliseconds; the first, import-paying call is excluded) and optionally writes it as JSON.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

from icada.io import read, write_3dm, write_brep, write_dxf, write_iges, write_json, write_step

SAMPLES = Path(__file__).resolve().parents[1] / "samples"
WRITERS = {"step": write_step, "iges": write_iges, "brep": write_brep, "3dm": write_3dm,
           "dxf": write_dxf, "json": write_json}


def _median_ms(fn, repeat: int) -> float:
    fn()  # warm-up: lazy imports, OpenCascade initialisation
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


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
                         "read_ms": _median_ms(lambda p=path: read(p), repeat),
                         "write_ms": _median_ms(lambda m=model, o=out, f=fmt: WRITERS[f](m, o),
                                                repeat)})
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    rows = run(args.repeat)
    print(f"{'file':<16}{'entities':>9}{'bytes':>9}{'read ms':>10}{'write ms':>10}")
    for r in rows:
        print(f"{r['file']:<16}{r['entities']:>9}{r['bytes']:>9}{r['read_ms']:>10.2f}"
              f"{r['write_ms']:>10.2f}")
    if args.json:
        args.json.write_text(json.dumps({"repeat": args.repeat, "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
