"""Names of CAD parts: STEP product names (read through OCCT's XCAF document) and cadquery
assembly part names (:func:`concavehull_nurbs.kernel.exchange.write_named_step` writes them).

Readers keep the geometry path of :mod:`concavehull_nurbs.kernel.exchange` unchanged and only
look names up: a shell is named after the part whose solid shares its OCCT ``TShape``
(``IsPartner``: the same shape, wherever an assembly placed it).
"""
from __future__ import annotations

import os
from typing import Any, Sequence

import numpy as np

from OCP.IFSelect import IFSelect_ReturnStatus
from OCP.STEPCAFControl import STEPCAFControl_Reader
from OCP.TCollection import TCollection_ExtendedString
from OCP.TDataStd import TDataStd_Name
from OCP.TDF import TDF_Label, TDF_LabelSequence
from OCP.TDocStd import TDocStd_Document
from OCP.TopLoc import TopLoc_Location
from OCP.TopAbs import TopAbs_FACE, TopAbs_SHELL
from OCP.TopoDS import TopoDS_Shape
from OCP.XCAFDoc import XCAFDoc_DocumentTool

from .faces import explore
from .failures import OCCT_FAILURES

__all__ = ["NamedShape", "step_part_names", "assembly_part_names", "name_shells"]

#: boxes of two translations of one shell agree within this fraction of the scene's size
SAME_BOX = 1e-7

#: the product name OCCT's STEP writer gives parts that have none
_UNNAMED = "Open CASCADE STEP translator"

#: (shape, name) of one named part
NamedShape = tuple[TopoDS_Shape, str]


def new_document() -> TDocStd_Document:
    return TDocStd_Document(TCollection_ExtendedString("XmlOcaf"))


def _label_name(label: TDF_Label) -> str | None:
    # ask IsAttribute first: FindAttribute on a label without the attribute leaves the Python
    # wrapper of the out-parameter dangling (as cadquery's STEP importer does it)
    if label.IsNull() or not label.IsAttribute(TDataStd_Name.GetID_s()):
        return None
    attr = TDataStd_Name()
    label.FindAttribute(TDataStd_Name.GetID_s(), attr)
    text = attr.Get().ToExtString()
    return text or None


def step_part_names(path: str | os.PathLike) -> list[NamedShape]:
    """``(shape, product name)`` of every named part of a STEP file (empty when the file has
    no names or OCCT's XCAF reader cannot read it: names are never a reason to reject a file).
    """
    doc = new_document()
    reader = STEPCAFControl_Reader()
    reader.SetNameMode(True)
    try:
        if reader.ReadFile(str(path)) != IFSelect_ReturnStatus.IFSelect_RetDone or not reader.Transfer(doc):
            return []
    except OCCT_FAILURES:
        return []
    tool = XCAFDoc_DocumentTool.ShapeTool_s(doc.Main())
    out: list[NamedShape] = []

    def visit(label: TDF_Label, loc: TopLoc_Location, inherited: str | None) -> None:
        if tool.IsReference_s(label):  # an instance: the product name is on its prototype
            ref = TDF_Label()
            if not tool.GetReferredShape_s(label, ref) or ref.IsNull():
                return
            visit(ref, loc.Multiplied(tool.GetLocation_s(label)), _label_name(ref) or _label_name(label) or inherited)
            return
        if tool.IsAssembly_s(label):
            comps = TDF_LabelSequence()
            tool.GetComponents_s(label, comps, False)
            for i in range(1, comps.Length() + 1):
                visit(comps.Value(i), loc, None)
            return
        name = _label_name(label) or inherited
        if name and not name.startswith(_UNNAMED):
            out.append((tool.GetShape_s(label).Moved(loc), name))

    free = TDF_LabelSequence()
    tool.GetFreeShapes(free)
    for i in range(1, free.Length() + 1):
        visit(free.Value(i), TopLoc_Location(), None)
    return out


def assembly_part_names(assy: Any) -> list[NamedShape]:
    """``(shape, part name)`` of every part of a ``cadquery.Assembly`` that holds a shape."""
    import cadquery as cq

    out: list[NamedShape] = []
    for name, sub in assy.traverse():
        obj = sub.obj
        if obj is None:
            continue
        vals = obj.vals() if isinstance(obj, cq.Workplane) else [obj]
        for v in vals:
            if isinstance(v, cq.Shape):
                out.append((v.wrapped, str(name)))
    return out


def _signature(shell: TopoDS_Shape) -> tuple[int, np.ndarray]:
    """(face count, (2, 3) box) of a shell: what two translations of one shell share."""
    from OCP.Bnd import Bnd_Box
    from OCP.BRepBndLib import BRepBndLib

    box = Bnd_Box()
    BRepBndLib.Add_s(shell, box, False)
    return len(explore(shell, TopAbs_FACE)), np.array(box.Get()).reshape(2, 3)


def name_shells(shells: Sequence[TopoDS_Shape], named: Sequence[NamedShape]) -> list[str | None]:
    """The name of each shell: that of the first part holding the same shell.

    The same shell is its partner (one ``TShape``: cadquery assemblies), or, for a file read
    twice (geometry and names come from two translations), the shell with the same number of
    faces and the same box within ``SAME_BOX`` of the scene's size.
    """
    parts = [(explore(shape, TopAbs_SHELL), name) for shape, name in named]
    out: list[str | None] = [None] * len(shells)
    for k, shell in enumerate(shells):
        for part_shells, name in parts:
            if any(shell.IsPartner(s) for s in part_shells):
                out[k] = name
                break
    if all(n is not None for n in out) or not parts:
        return out
    mine = [_signature(s) for s in shells]
    theirs = [(_signature(s), name) for part_shells, name in parts for s in part_shells]
    lo = np.min([b[0] for _, b in mine], axis=0)
    hi = np.max([b[1] for _, b in mine], axis=0)
    eps = SAME_BOX * max(float(np.linalg.norm(hi - lo)), 1e-300)
    for k, (faces, box) in enumerate(mine):
        if out[k] is not None:
            continue
        hits = {name for (f, b), name in theirs if f == faces and np.max(np.abs(b - box)) <= eps}
        if len(hits) == 1:
            out[k] = hits.pop()
    return out
