"""STEP (AP214) through OpenCascade's XCAF translator: entity names are STEP product names.

Each entity is written as its own named shape (a PRODUCT whose name is the entity id); reading
gives a product's name to its entity when the product holds exactly one curve or surface, so
ids survive a write/read cycle, and other files get ``"edge<k>"`` / ``"face<k>"`` in file order.
The file's length unit is read with ``FileUnits`` and the kernel's working unit set to it, so
coordinates are not rescaled; the raw B-spline entities are validated first, because
OpenCascade drops invalid ones without an error.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from icada.geometry.model import CadModel
from icada.io._atomic import atomic_write_with
from icada.io._batch import RawModel
from icada.io._build import fail
from icada.io._kernel import run_isolated
from icada.io._precheck import check_counts, check_step
from icada.io.occ import (
    _OCC_CODES,
    _UNIT_NAMES,
    _check_step_entities,
    _code,
    _exists,
    _plain,
    _set_unit,
    _shape_entities,
    entity_shapes,
)

__all__ = ["read_step", "write_step"]


def _file_unit(file: str, reader: Any) -> str:
    from OCP.collections import Sequence_TCollection_AsciiString as Seq

    lengths, angles, solids = Seq(), Seq(), Seq()
    reader.FileUnits(lengths, angles, solids)
    name = lengths.Value(1).ToCString().strip().lower() if lengths.Length() else "millimetre"
    unit = _UNIT_NAMES.get(name)
    if unit is None:
        raise fail(file, None, f"unknown length unit {name!r}")
    return unit


def _named_shapes(doc: Any) -> tuple[Any, Any]:
    """The document's free shapes as one compound, and a sub-shape -> product name lookup."""
    from OCP.BRep import BRep_Builder
    from OCP.collections import IndexedMap_TopoDS_Shape_TopTools_ShapeMapHasher as ShapeMap
    from OCP.collections import Sequence_TDF_Label
    from OCP.TCollection import TCollection_AsciiString
    from OCP.TDataStd import TDataStd_Name
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE
    from OCP.TopExp import TopExp
    from OCP.TopoDS import TopoDS_Compound
    from OCP.XCAFDoc import XCAFDoc_DocumentTool

    tool = XCAFDoc_DocumentTool.ShapeTool_s(doc.Main())
    labels = Sequence_TDF_Label()
    tool.GetFreeShapes(labels)
    builder, compound = BRep_Builder(), TopoDS_Compound()
    builder.MakeCompound(compound)
    named, names = ShapeMap(), []
    for i in range(1, labels.Length() + 1):
        label = labels.Value(i)
        shape = tool.GetShape_s(label)
        builder.Add(compound, shape)
        attr = TDataStd_Name()
        if not label.FindAttribute(TDataStd_Name.GetID_s(), attr):
            continue
        subs = ShapeMap()
        TopExp.MapShapes_s(shape, TopAbs_FACE, subs)
        if subs.Extent() == 0:
            TopExp.MapShapes_s(shape, TopAbs_EDGE, subs)
        if subs.Extent() == 1:  # a product of one entity names it
            named.Add(subs.FindKey(1))
            names.append(TCollection_AsciiString(attr.Get()).ToCString())

    def lookup(sub: Any) -> str | None:
        k = named.FindIndex(sub)
        return names[k - 1] if k > 0 else None

    return compound, lookup


def read_step(path: str | Path) -> CadModel:
    """Read a STEP file (AP203/AP214/AP242) into a :class:`CadModel` in the file's unit.

    The data section is checked first (:func:`~icada.io._precheck.check_step`: duplicate ids,
    undefined references, reference loops), the kernel runs in a child process
    (:mod:`icada.io._kernel`), and the result must hold every face and curve-set member.

    Raises
    ------
    CadReadError
        Missing, truncated or malformed file; invalid B-spline entities (knot count, decreasing
        knots, non-positive weights); unknown unit; no curves or surfaces; a kernel crash or
        hang; an entity the kernel dropped.
    """
    file = _plain(Path(path))
    counts = check_step(file)
    model = run_isolated(file, "STEP", _read_step_kernel).model()
    check_counts(file, counts, model)
    return model


def _read_step_kernel(file: str) -> RawModel:
    """The kernel part of :func:`read_step` (runs in the child; the parent builds the model)."""
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.STEPCAFControl import STEPCAFControl_Reader
    from OCP.TCollection import TCollection_ExtendedString
    from OCP.TDocStd import TDocStd_Document

    _exists(Path(file))
    reader = STEPCAFControl_Reader()
    reader.SetNameMode(True)
    if reader.ReadFile(file) != IFSelect_RetDone:
        raise fail(file, None, "not a readable STEP file (syntax error or truncated)")
    _check_step_entities(file, reader.Reader().StepModel())
    unit = _file_unit(file, reader.Reader())
    _set_unit(_OCC_CODES[unit])  # keep coordinates in the file's unit
    doc = TDocStd_Document(TCollection_ExtendedString("icada"))
    if not reader.Transfer(doc):
        raise fail(file, None, "OpenCascade could not translate the STEP file")
    compound, names = _named_shapes(doc)
    return _shape_entities(file, "step", unit, compound, names)


def write_step(model: CadModel, path: str | Path) -> Path:
    """Write `model` as a STEP AP214 file in the model's length unit (atomic).

    Every entity becomes a product named by its id. STEP products do not share vertices, so a
    read-back model has no shared vertices between entities (analysis joins coincident ends).
    """
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.Interface import Interface_Static
    from OCP.STEPCAFControl import STEPCAFControl_Writer
    from OCP.STEPControl import STEPControl_AsIs
    from OCP.TCollection import TCollection_ExtendedString
    from OCP.TDataStd import TDataStd_Name
    from OCP.TDocStd import TDocStd_Document
    from OCP.XCAFDoc import XCAFDoc_DocumentTool

    code = _code(model)
    doc = TDocStd_Document(TCollection_ExtendedString("icada"))
    tool = XCAFDoc_DocumentTool.ShapeTool_s(doc.Main())
    for entity, shape in zip(model.entities, entity_shapes(model), strict=True):
        TDataStd_Name.Set_s(tool.AddShape(shape, False), TCollection_ExtendedString(entity.id))

    def _write(tmp: Path) -> None:
        writer = STEPCAFControl_Writer()  # the first writer resets the static parameters: set after
        Interface_Static.SetCVal_s("write.step.unit", code)
        _set_unit(code)
        writer.SetNameMode(True)
        if not writer.Transfer(doc, STEPControl_AsIs) or writer.Write(str(tmp)) != IFSelect_RetDone:
            raise fail(str(path), None, "OpenCascade could not write the STEP file")

    return atomic_write_with(Path(path), _write)
