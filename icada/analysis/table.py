"""The human-readable table printed by ``icada inspect`` (without --json)."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from icada.analysis.report import Report

__all__ = ["format_table"]


def _fmt(x) -> str:
    if isinstance(x, (list, tuple)):
        return "×".join(_fmt(v) for v in x)
    if isinstance(x, bool):
        return "yes" if x else "no"
    return str(x)


def _rows(headers: list[str], rows: list[list[str]]) -> list[str]:
    widths = [
        max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(headers)
    ]
    line = lambda cells: "  ".join(c.ljust(w) for c, w in zip(cells, widths, strict=True)).rstrip()  # noqa: E731
    return [line(headers), line(["-" * w for w in widths])] + [line(r) for r in rows]


def _entity_rows(data: dict) -> list[list[str]]:
    rows = []
    for e in data["entities"]:
        length = f"{e['length']:.6g}" if e.get("length") is not None else "-"
        rows.append(
            [
                e["id"],
                e["kind"],
                _fmt(e["degree"]),
                _fmt(e["rational"]),
                _fmt(e["periodic"]),
                _fmt(e["closed"]),
                _fmt(e["n_bezier_segments"]),
                length,
            ]
        )
    return rows


def _knot_rows(data: dict) -> list[list[str]]:
    rows = []
    for e in data["entities"]:
        lists = (
            [("", e.get("breakpoints"))]
            if e["kind"] == "curve"
            else [("u", e["breakpoints_u"]), ("v", e["breakpoints_v"])]
        )
        for direction, records in lists:
            for k in records or ():
                smooth = k.get("tangent_continuous", k.get("tangent_plane_continuous"))
                rows.append(
                    [
                        e["id"],
                        f"{direction}{'=' if direction else ''}{k['u']:.6g}",
                        str(k["multiplicity"]),
                        f"C{k['continuity']}",
                        _fmt(smooth),
                        f"{k['kink_angle_deg']:.4f}",
                    ]
                )
    return rows


def format_table(report: Report) -> str:
    """Readable multi-section table of a :class:`~icada.analysis.Report`.

    Sections: header (file, format, unit), entities, breakpoints, junctions (metres), shared
    edges, flags.
    """
    data = report.to_json()
    out = [
        f"{data['file']}  ({data['format']}, unit {data['length_unit'] or 'undeclared'}"
        f" = {data['metres_per_unit']:g} m)",
        "",
    ]
    out += _rows(
        ["entity", "kind", "degree", "rational", "periodic", "closed", "segments", "length [m]"],
        _entity_rows(data),
    )
    knots = _knot_rows(data)
    if knots:
        out += ["", "breakpoints"]
        out += _rows(["entity", "knot", "mult", "cont", "G1", "kink [deg]"], knots)
    if data["junctions"]:
        out += ["", "junctions"]
        out += _rows(
            ["kind", "point [m]", "members"],
            [
                [
                    j["kind"],
                    "(" + ", ".join(f"{x:.6g}" for x in j["point"]) + ")",
                    ", ".join(f"{m['entity']}@{m['at']}(u={m['u']:.6g})" for m in j["members"]),
                ]
                for j in data["junctions"]
            ],
        )
    if data["edges"]:
        out += ["", "shared edges"]
        out += _rows(
            ["faces", "curves", "cont", "crease [deg]"],
            [[" + ".join(e["faces"]), " = ".join(e["curves"]), e["continuity"],
              f"{e['angle_deg']:.4f}"] for e in data["edges"]],
        )
    out += ["", "flags" if data["flags"] else "flags: none"]
    out += [f"  [{f['severity']}] {f['code']}: {f['message']}" for f in data["flags"]]
    return "\n".join(out)
