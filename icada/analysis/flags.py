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

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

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
        return {"code": self.code, "severity": self.severity, "entity": self.entity, "u": self.u,
                "message": self.message}


_PIN = ("to a B-spline this is a pin with a free relative rotation; a rigid corner needs an ANCF "
        "gradient transformation (thesis Eq. 3.7)")


def _unit_flags(model) -> Iterator[Flag]:
    unit = str(model.length_unit).strip()
    if unit.lower() in _UNDECLARED:
        yield Flag("unit", "info", "", None,
                   f"The file declares no length unit; lengths assume {model.metres_per_unit:g} m per unit.")
    elif unit.lower() not in ("m", "metre", "metres", "meter", "meters"):
        yield Flag("unit", "info", "", None,
                   f"The file's length unit is {unit} ({model.metres_per_unit:g} m); reports are in metres.")


def _entity_flags(rep) -> Iterator[Flag]:
    if rep.rational:
        yield Flag("rational", "info", rep.id, None,
                   f"{rep.kind.capitalize()} {rep.id} is rational; polynomial ANCF elements will approximate it.")
    high = [p for p in rep.degree if p > 3]
    if high:
        yield Flag("degree", "warning", rep.id, None,
                   f"{rep.kind.capitalize()} {rep.id} has degree {max(high)} > 3; cubic ANCF elements will approximate it.")
    elif any(p < 3 for p in rep.degree):
        yield Flag("degree", "info", rep.id, None,
                   f"{rep.kind.capitalize()} {rep.id} has degree {min(rep.degree)} < 3; it will be elevated to cubic exactly.")
    for direction, records in zip("uv", rep.knots):
        for k in records:
            if k.continuity <= 0 and not k.tangent_continuous:
                where = f"knot u = {k.u:g}" if rep.kind == "curve" else f"knot line {direction} = {k.u:g}"
                what = "kinks" if rep.kind == "curve" else "creases"
                yield Flag("structural-discontinuity", "warning", rep.id, k.u,
                           f"{rep.kind.capitalize()} {rep.id} {what} by {k.kink_angle_deg:.6g} deg at the C0 "
                           f"{where}; {_PIN}.")
    if rep.seam_kink_deg is not None and rep.seam_kink_deg > 0.0:
        yield Flag("structural-discontinuity", "warning", rep.id, None,
                   f"Closed curve {rep.id} kinks by {rep.seam_kink_deg:.6g} deg at its seam; {_PIN}.")


def _junction_flags(junction, mpu: float) -> Iterator[Flag]:
    at = ", ".join(f"{x * mpu:.6g}" for x in junction.point)
    names = [m.entity for m in junction.members]
    if junction.kind == "T":
        through = [m.entity for m in junction.members if m not in junction.branches]
        for b in junction.branches:
            yield Flag("t-junction", "warning", b.entity, b.u,
                       f"The {b.at} of {b.entity} meets {' and '.join(through)} at ({at}) m in a T-junction; "
                       "the mesh needs a joint there.")
    elif junction.kind in ("L", "V") and len(set(names)) > 1:
        yield Flag("corner", "info", names[0], junction.members[0].u,
                   f"{' and '.join(names)} meet in a {junction.kind} corner at ({at}) m.")


def all_flags(model, entities, junctions) -> list[Flag]:
    """Every flag of a model, model-level first, then per entity, then per junction."""
    out = list(_unit_flags(model))
    for rep in entities:
        out.extend(_entity_flags(rep))
    for j in junctions:
        out.extend(_junction_flags(j, model.metres_per_unit))
    return out
