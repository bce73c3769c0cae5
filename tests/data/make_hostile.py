"""Make the hostile CAD files of tests/data/hostile/ by editing the good samples' text.

``python tests/data/make_hostile.py``. Each file reproduces one defect of issue 15 on which
OpenCascade crashed (segmentation fault), hung or silently misread before icada checked the
records itself; the file name says which. ``KERNEL_FATE`` records what the bare kernel does with
each (checked by tests/test_io_hostile.py through the isolated kernel).
"""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SAMPLES = ROOT / "samples"
OUT = Path(__file__).resolve().parent / "hostile"

#: What OpenCascade alone does with the file: "crash" (SIGSEGV), "hang", "misread" (exit 0 with
#: wrong or missing geometry) or "refuse" (it reports an error itself, but not which defect).
KERNEL_FATE = {
    "pole_count_negative.brep": "crash", "pole_count_huge.brep": "crash",
    "no_vertex_tolerance.brep": "hang", "upper_index_huge.iges": "crash",
    "record_cut_short.iges": "misread", "unknown_entity_type.iges": "refuse",
    "knot_count_off_by_one.iges": "refuse", "missing_points.iges": "misread",
    "nan_coordinate.iges": "misread", "duplicate_entity_id.step": "refuse",
    "self_referencing_trim.step": "crash", "reference_loop.step": "refuse",
    "dropped_entity.step": "misread", "duplicated_subshape_line.brep": "misread",
    "infinite_edge_range.brep": "hang",
}


def _replace(text: str, old: str, new: str) -> str:
    if text.count(old) < 1:
        raise RuntimeError(f"{old!r} not found")
    return text.replace(old, new, 1)


def _brep() -> None:
    text = (SAMPLES / "chain.brep").read_text()
    head = "7 0 0  3 10 4"
    (OUT / "pole_count_negative.brep").write_text(_replace(text, head, "7 0 0  3 -1 4"))
    (OUT / "pole_count_huge.brep").write_text(_replace(text, head, "7 0 0  3 1000000000 4"))
    (OUT / "no_vertex_tolerance.brep").write_text(_replace(text, "Ve\n1e-07\n", "Ve\n"))
    frame = (SAMPLES / "tframe.brep").read_text()  # found by tests/test_fuzz.py
    (OUT / "duplicated_subshape_line.brep").write_text(
        _replace(frame, "+6 0 +4 0 +2 0 *\n", "+6 0 +4 0 +2 0 *\n+6 0 +4 0 +2 0 *\n"))
    (OUT / "infinite_edge_range.brep").write_text(
        _replace(frame, "1  2 0 0 1", "1  2 -Infinity 0 1"))


def _iges_with(fields: list[str], etype: str = "126") -> str:
    """chain.iges with its one parameter record replaced by `fields` (re-wrapped into 64-column
    lines, the directory line count and the Terminate counts updated)."""
    lines = (SAMPLES / "chain.iges").read_text().splitlines()
    start = [x for x in lines if x[72] in "SGD"]
    body, cur = [], ""
    for f in fields:
        piece = f + ("," if f is not fields[-1] else ";")
        if len(cur) + len(piece) > 64:
            body.append(cur)
            cur = ""
        cur += piece
    body.append(cur)
    plines = [f"{b:<64}{1:>8}P{k + 1:>7}" for k, b in enumerate(body)]
    d2 = start[-1]
    start[-1] = d2[:24] + f"{len(plines):>8}" + d2[32:]
    start[-2] = f"{etype:>8}" + start[-2][8:]
    start[-1] = f"{etype:>8}" + start[-1][8:]
    n = {c: sum(x[72] == c for x in start) for c in "SGD"}
    term = f"S{n['S']:>7}G{n['G']:>7}D{n['D']:>7}P{len(plines):>7}"
    return "\n".join(start + plines + [f"{term:<72}T{1:>7}"]) + "\n"


def _iges_fields() -> list[str]:
    lines = (SAMPLES / "chain.iges").read_text().splitlines()
    text = "".join(x[:64] for x in lines if x[72] == "P")
    return text.split(";")[0].split(",")


def _iges() -> None:
    f = _iges_fields()  # 126, K=9, M=3, 4 props, 14 knots, 10 weights, 30 coordinates, ...
    k0, p0 = 7, 31
    (OUT / "upper_index_huge.iges").write_text(_iges_with([f[0], "1000000"] + f[2:]))
    (OUT / "record_cut_short.iges").write_text(_iges_with(f[:p0 + 20]))
    (OUT / "unknown_entity_type.iges").write_text(_iges_with(["999"] + f[1:], etype="999"))
    (OUT / "knot_count_off_by_one.iges").write_text(_iges_with(f[:k0] + f[k0 + 1:]))
    (OUT / "missing_points.iges").write_text(_iges_with(f[:p0 + 24] + [""] * 6 + f[p0 + 30:]))
    (OUT / "nan_coordinate.iges").write_text(_iges_with(f[:p0 + 4] + ["NaN"] + f[p0 + 5:]))


def _step() -> None:
    chain = (SAMPLES / "chain.step").read_text()
    (OUT / "duplicate_entity_id.step").write_text(
        _replace(chain, "#19 = CARTESIAN_POINT", "#18 = CARTESIAN_POINT"))
    (OUT / "self_referencing_trim.step").write_text(
        _replace(chain, "TRIMMED_CURVE('',#17", "TRIMMED_CURVE('',#16"))
    (OUT / "reference_loop.step").write_text(
        _replace(chain, "#17 = B_SPLINE_CURVE_WITH_KNOTS('',3,(#18,",
                 "#17 = B_SPLINE_CURVE_WITH_KNOTS('',3,(#16,"))
    frame = (SAMPLES / "tframe.step").read_text()  # the 2nd curve's basis becomes a point
    (OUT / "dropped_entity.step").write_text(
        _replace(frame, "#39 = TRIMMED_CURVE('',#40", "#39 = TRIMMED_CURVE('',#41"))


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    _brep()
    _iges()
    _step()


if __name__ == "__main__":
    main()
