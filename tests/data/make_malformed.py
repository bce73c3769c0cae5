"""Make the malformed CAD files of tests/data/malformed/ by editing the good samples' text.

``python tests/data/make_malformed.py`` (after ``samples/make_samples.py``). Each file has one
defect, named by the file: truncated, wrong knot count, decreasing knots, zero or negative weight.
The binary .3dm files are made with rhino3dm (raw Point4d weights are written as given).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SAMPLES = ROOT / "samples"
OUT = Path(__file__).resolve().parent / "malformed"


def _sub(text: str, pattern: str, repl: str) -> str:
    new, n = re.subn(pattern, repl, text, count=1, flags=re.S)
    if n != 1:
        raise RuntimeError(f"pattern {pattern!r} not found")
    return new


def _json_variant(name: str, edit) -> None:  # type: ignore[no-untyped-def]
    doc = json.loads((SAMPLES / "circle.json").read_text())
    edit(doc["entities"][0])
    (OUT / name).write_text(json.dumps(doc, indent=1) + "\n")


def _json() -> None:
    _json_variant("wrong_knot_count.json", lambda e: e["knots"].pop())
    _json_variant("decreasing_knots.json", lambda e: e["knots"].__setitem__(4, 0.1))
    _json_variant("zero_weight.json", lambda e: e["weights"].__setitem__(1, 0.0))
    _json_variant("negative_weight.json", lambda e: e["weights"].__setitem__(1, -0.5))
    text = (SAMPLES / "circle.json").read_text()
    (OUT / "truncated.json").write_text(text[: len(text) // 2])


def _dxf() -> None:
    text = (SAMPLES / "circle.dxf").read_text()
    # the spline's knots are " 40\n<value>" pairs after " 72\n12" (the knot count)
    (OUT / "wrong_knot_count.dxf").write_text(
        _sub(text, r" 72\n12\n(.*?) 40\n0\.0\n", r" 72\n11\n\1"))
    (OUT / "decreasing_knots.dxf").write_text(
        _sub(text, r"( 40\n0\.25\n 40\n)0\.25\n", r"\g<1>0.1\n"))
    (OUT / "zero_weight.dxf").write_text(
        _sub(text, r" 41\n0\.7071067811865476\n", " 41\n0.0\n"))
    (OUT / "negative_weight.dxf").write_text(
        _sub(text, r" 41\n0\.7071067811865476\n", " 41\n-0.7071067811865476\n"))
    cut = text.index("AcDbSpline") + 200
    (OUT / "truncated.dxf").write_text(text[:cut])


def _step() -> None:
    text = (SAMPLES / "chain.step").read_text()
    (OUT / "wrong_knot_count.step").write_text(_sub(text, r"\(4,3,3,4\)", "(4,3,2,4)"))
    (OUT / "decreasing_knots.step").write_text(_sub(text, r"\(0\.,1\.,2\.,3\.\)", "(0.,2.,1.,3.)"))
    cut = text.index("B_SPLINE_CURVE_WITH_KNOTS") + 60
    (OUT / "truncated.step").write_text(text[:cut])
    circle = (SAMPLES / "circle.step").read_text()
    (OUT / "zero_weight.step").write_text(
        _sub(circle, r"RATIONAL_B_SPLINE_CURVE\(\(1\.,", "RATIONAL_B_SPLINE_CURVE((0.,"))


def _iges_brep() -> None:
    text = (SAMPLES / "chain.iges").read_text()
    lines = text.splitlines(keepends=True)
    first_p = next(i for i, line in enumerate(lines) if line[72] == "P")
    (OUT / "truncated.iges").write_text("".join(lines[: first_p + 1]))
    brep = (SAMPLES / "chain.brep").read_text()
    (OUT / "truncated.brep").write_text(brep[: len(brep) // 2])


def _3dm() -> None:
    import rhino3dm

    data = (SAMPLES / "circle.3dm").read_bytes()
    (OUT / "truncated.3dm").write_bytes(data[: len(data) // 2])
    for name, w in (("zero_weight.3dm", 0.0), ("negative_weight.3dm", -0.5)):
        doc = rhino3dm.File3dm.Read(str(SAMPLES / "circle.3dm"))
        curve = doc.Objects[0].Geometry
        curve.Points[1] = rhino3dm.Point4d(0.058 * w, 0.058 * w, 0.0, w)
        out = rhino3dm.File3dm()
        out.Settings.ModelUnitSystem = doc.Settings.ModelUnitSystem
        attrs = rhino3dm.ObjectAttributes()
        attrs.Name = "circle"
        out.Objects.AddCurve(curve, attrs)
        out.Write(str(OUT / name), 7)


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    _json()
    _dxf()
    _step()
    _iges_brep()
    _3dm()
    (OUT / "unknown_suffix.xyz").write_text("not a CAD file\n")


if __name__ == "__main__":
    main()
