"""Contacts between pairs of items: a base (:mod:`solver.contact.base`) and one module per kind.

* :class:`BeltContact` — a belt or chain (line-element mesh) on pulleys, sprockets and idlers
  (thesis §3.4), :mod:`solver.contact.belt`;
* :class:`GroundContact` — points of a line-element mesh on a ground plane,
  :mod:`solver.contact.ground`.

A new kind subclasses :class:`Contact` in a file of its own (see docs/architecture.md).
"""

from __future__ import annotations

from solver.contact.base import Contact, ContactLaw, cross, friction_shape
from solver.contact.belt import BeltContact, ContactResult, Wheel
from solver.contact.ground import GroundContact, GroundResult

__all__ = [
    "BeltContact",
    "Contact",
    "ContactLaw",
    "ContactResult",
    "GroundContact",
    "GroundResult",
    "Wheel",
    "cross",
    "friction_shape",
]
