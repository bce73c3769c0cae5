"""Flags: one-sentence findings about a model that matter for its conversion to ANCF elements.

=========================  ========  =====================================================
code                       severity  when
=========================  ========  =====================================================
structural-discontinuity   warning   a kink at a C0 knot, a creased knot line, a kinked seam
t-junction                 warning   a T junction (the flag names the branch)
corner                     info      an L or V corner between separate entities
rational                   info      a rational entity (polynomial ANCF approximates it)
degree                     warning   degree > 3 (approximated); info for degree < 3 (elevated)
unit                       info      the file's length unit is not metres, or undeclared
=========================  ========  =====================================================
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from icada.analysis.junctions import Group
    from icada.analysis.report import EntityReport
    from icada.geometry.model import CadModel

__all__ = ["Flag", "all_flags"]

_UNDECLARED = ("", "none", "undeclared", "unknown", "unitless")


@dataclass(frozen=True)
class Flag:
    """A finding for the user: ``code``, ``severity`` (info/warning/error), entity, u, message."""

    code: str
    severity: str
    entity: str
    u: float | None
    message: str

    def __post_init__(self) -> None:
        if self.severity not in ("info", "warning", "error"):
            raise ValueError(f"flag {self.code}: severity must be info/warning/error")
        if "\n" in self.message:
            raise ValueError(f"flag {self.code}: message must be one line")

    def to_json(self) -> dict[str, Any]:
        """The flag object of the ``--json`` schema."""
        return {
            "code": self.code,
            "severity": self.severity,
            "entity": self.entity,
            "u": self.u,
            "message": self.message,
        }


_PIN = (
    "to a B-spline this is a pin with a free relative rotation; a rigid corner needs an ANCF "
    "gradient transformation (thesis Eq. 3.7)"
)


def _unit_flags(model) -> Iterator[Flag]:
    unit, mpu = str(model.length_unit).strip(), model.metres_per_unit
    if unit.lower() in _UNDECLARED:
        msg = f"The file declares no length unit; lengths assume {mpu:g} m per unit."
        yield Flag("unit", "info", "", None, msg)
    elif unit.lower() not in ("m", "metre", "metres", "meter", "meters"):
        msg = f"The file's length unit is {unit} ({mpu:g} m); reports are in metres."
        yield Flag("unit", "info", "", None, msg)


def _knot_flags(rep, name: str) -> Iterator[Flag]:
    what = "kinks" if rep.kind == "curve" else "creases"
    for direction, records in zip("uv", rep.knots, strict=False):
        line = "knot u" if rep.kind == "curve" else f"knot line {direction}"
        for k in records:
            if k.continuity <= 0 and not k.tangent_continuous:
                angle = f"{k.kink_angle_deg:.6g}"
                msg = f"{name} {what} by {angle} deg at the C0 {line} = {k.u:g}; {_PIN}."
                yield Flag("structural-discontinuity", "warning", rep.id, k.u, msg)
    if rep.seam_kink_deg:
        msg = f"Closed {name.lower()} kinks by {rep.seam_kink_deg:.6g} deg at its seam; {_PIN}."
        yield Flag("structural-discontinuity", "warning", rep.id, None, msg)


def _entity_flags(rep) -> Iterator[Flag]:
    name = f"{rep.kind.capitalize()} {rep.id}"
    if rep.rational:
        msg = f"{name} is rational; polynomial ANCF elements will approximate it."
        yield Flag("rational", "info", rep.id, None, msg)
    high = max(rep.degree)
    if high > 3:
        msg = f"{name} has degree {high} > 3; cubic ANCF elements will approximate it."
        yield Flag("degree", "warning", rep.id, None, msg)
    elif min(rep.degree) < 3:
        msg = f"{name} has degree {min(rep.degree)} < 3; it will be elevated to cubic exactly."
        yield Flag("degree", "info", rep.id, None, msg)
    yield from _knot_flags(rep, name)


def _junction_flags(junction, mpu: float) -> Iterator[Flag]:
    at = ", ".join(f"{x * mpu:.6g}" for x in junction.point)
    names = [m.entity for m in junction.members]
    if junction.kind == "T":
        through = " and ".join(m.entity for m in junction.members if m not in junction.branches)
        for b in junction.branches:
            msg = (
                f"The {b.at} of {b.entity} meets {through} at ({at}) m in a T-junction; "
                "the mesh needs a joint there."
            )
            yield Flag("t-junction", "warning", b.entity, b.u, msg)
    elif junction.kind in ("L", "V") and len(set(names)) > 1:
        msg = f"{' and '.join(names)} meet in a {junction.kind} corner at ({at}) m."
        yield Flag("corner", "info", names[0], junction.members[0].u, msg)


def _edge_flags(join) -> Iterator[Flag]:
    faces = " and ".join(join.faces)
    along = f"along the shared edge {join.curves[0]}"
    if join.continuity == "C0":
        msg = (f"Faces {faces} meet at a crease of {join.angle_deg:.6g} deg {along}; a rigid "
               "corner needs an ANCF gradient transformation (thesis Eq. 3.7), a pin lets it "
               "rotate freely.")
        yield Flag("structural-discontinuity", "warning", join.faces[0], None, msg)
    elif join.continuity == "-":
        msg = (f"Faces {faces} share an edge ({join.curves[0]}) that is not a whole boundary "
               "line of both patches; their continuity is not computed and they convert apart.")
        yield Flag("face-join", "warning", join.faces[0], None, msg)
    else:
        msg = f"Faces {faces} are joined {along} ({join.continuity})."
        yield Flag("face-join", "info", join.faces[0], None, msg)


def all_flags(
    model: CadModel, entities: Sequence[EntityReport], junctions: Sequence[Group],
    edges: Sequence[Any] = (),
) -> list[Flag]:
    """Every flag of a model: model-level first, then per entity, per junction, per shared edge.

    Parameters
    ----------
    model : CadModel
    entities : sequence of EntityReport
    junctions : sequence of Group
    edges : sequence of FaceJoin

    Returns
    -------
    list of Flag
    """
    out = list(_unit_flags(model))
    for rep in entities:
        out.extend(_entity_flags(rep))
    for j in junctions:
        out.extend(_junction_flags(j, model.metres_per_unit))
    for join in edges:
        out.extend(_edge_flags(join))
    return out
