"""Joint models for breaks and junctions: which solver joint a discontinuity becomes.

User choices (``kinks`` / ``junctions``): ``"structural"`` (gradient transformation with a constant
matrix, thesis Eq. 3.7), ``"pin"`` (shared position only: planar pin Eq. 2.11 / spherical joint
Eq. 4.1), ``"error"`` (refuse). The API also accepts ``"spatial_pin"`` (Eq. 3.10/4.3 about ``axis``,
any direction via Eq. 3.11), ``"eb_pin"`` (Eq. 4.2, ``axis = (α,)``) and ``"belt"`` (§3.4, only r_y
continuous besides the position).
"""

from __future__ import annotations

import numpy as np

from icada.errors import ConversionError

__all__ = ["JOINT_MODELS", "USER_CHOICES", "joint_kind", "needs_rigid"]

#: Choices of the command line.
USER_CHOICES = ("structural", "pin", "error")
#: Choices of the Python API.
JOINT_MODELS = USER_CHOICES + ("spatial_pin", "eb_pin", "belt")


def needs_rigid(kind: str, option: str) -> bool:
    """True when a break/junction of ``kind`` with user ``option`` needs a full rigid joint.

    ``kind`` is ``"g1"``/``"smooth"`` (tangent directions continuous) or a discontinuity
    (``"kink"``, ``"L"``, ``"V"``, ``"T"``).
    """
    return kind not in ("g1", "smooth") and option == "structural"


def joint_kind(
    kind: str, option: str, element: str, dim: int, where: str, angle: float, axis: tuple = ()
) -> tuple[str, tuple]:
    """Solver joint kind and axis for one break/junction.

    Parameters
    ----------
    kind : str
        ``"g1"``/``"smooth"`` or a discontinuity kind (``"kink"``, ``"L"``, ``"V"``, ``"T"``).
    option : str
        The user's choice for this kind of discontinuity (see :data:`JOINT_MODELS`).
    element : str
        Element name.
    dim : int
    where : str
        Entity and location for messages.
    angle : float
        Tangent jump in degrees.
    axis : tuple
        Pin axis (``spatial_pin``) or ``(α,)`` (``eb_pin``).

    Returns
    -------
    (str, tuple)
        Joint kind of :mod:`solver.constraints` and its axis argument.

    Raises
    ------
    ConversionError
        ``option="error"``, or a structural joint the element cannot express (3-D cables).
    """
    if kind in ("g1", "smooth"):
        # tangent directions are continuous: keep them so (structural) whatever the user chose
        if element == "cable3d":
            return "spatial_pin", ("tangent",)  # r_x/|R_x| continuous: invariant for cables
        return "rigid", ()
    if option == "error":
        raise ConversionError(
            f"{where}: {kind} discontinuity (tangent jump {angle:.3g}°) and "
            f"the joint model is 'error'; choose structural or pin"
        )
    if option == "structural":
        if element == "cable3d":
            raise ConversionError(
                f"{where}: a structural {kind} (tangent jump {angle:.3g}°) cannot be expressed "
                "linearly and invariantly by the gradient-deficient cable3d; use --element beam3d "
                "(or pin joints)"
            )
        return "rigid", ()
    if option == "pin":
        return ("pin" if dim == 2 else "spherical"), ()
    if option == "spatial_pin":
        if len(axis) != 3 or not np.all(np.isfinite(axis)) or np.linalg.norm(axis) == 0:
            raise ConversionError(f"{where}: spatial_pin needs a non-zero 3-D axis, got {axis!r}")
        return "spatial_pin", tuple(float(a) for a in axis)
    if option == "eb_pin":
        if len(axis) != 1 or axis[0] not in range(dim):
            raise ConversionError(
                f"{where}: eb_pin needs axis=(α,) with α in 0..{dim - 1}, got {axis!r}"
            )
        return "eb_pin", (int(axis[0]),)
    if option == "belt":
        if element not in ("beam2d", "beam3d"):
            raise ConversionError(
                f"{where}: the belt joint (r_y continuous) needs beam2d or beam3d, not {element}"
            )
        return "belt", ()
    raise ConversionError(
        f"{where}: unknown joint model {option!r} (expected one of {', '.join(JOINT_MODELS)})"
    )
