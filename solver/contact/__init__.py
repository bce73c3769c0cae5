"""Contacts between pairs of items: a base (:mod:`solver.contact.base`) and one module per kind.

* :class:`BeltContact` — a belt or chain (line-element mesh) on pulleys, sprockets and idlers
  (thesis §3.4), :mod:`solver.contact.belt`;
* :class:`GroundContact` — points of a line-element mesh on a ground plane,
  :mod:`solver.contact.ground`;
* :class:`PinContact` — chain pins (mesh or rigid-body points) on a sprocket's teeth
  (:class:`Sprocket`) and on rollers/road wheels (:class:`Roller`), :mod:`solver.contact.pins`.

A new kind subclasses :class:`Contact` in a file of its own (see docs/architecture.md).
"""

from __future__ import annotations

from solver.contact.base import Contact, ContactLaw, cross, friction_shape
from solver.contact.belt import BeltContact, ContactResult, Wheel
from solver.contact.ground import GroundContact, GroundResult
from solver.contact.pins import PinContact, PinGround, PinResult, Roller, Sprocket, seat_phase

__all__ = [
    "BeltContact",
    "Contact",
    "ContactLaw",
    "ContactResult",
    "GroundContact",
    "GroundResult",
    "PinContact",
    "PinGround",
    "PinResult",
    "Roller",
    "Sprocket",
    "Wheel",
    "cross",
    "friction_shape",
    "seat_phase",
]
