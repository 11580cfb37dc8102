"""STEP and IGES exchange through OCCT.

Reading: every shell of a STEP or IGES file becomes one :class:`ClosedSurface`, its faces
converted to NURBS (``BRepBuilderAPI_NurbsConvert``) and used as the patches of that surface.
Faces that are not part of any shell (IGES files written in surface mode) and the faces of open
shells are sewn into shells first. A shell still open after sewing (free edges) and a file OCCT
cannot read are rejected with :class:`InvalidInputError`.

Trimmed faces
-------------
A face that covers the full rectangle of its (converted) B-spline surface in parameter space,
possibly after cutting the surface down to the face's UV bounds, becomes a plain patch: boxes,
spheres, tori, surfaces of revolution, untrimmed NURBS. A shell with any other face (a planar
disc capping a cylinder, a face with a hole, the faces of a filleted part) is read as a
trimmed B-rep, exactly, nothing approximated: the solid is validated (``ShapeFix_Solid``,
``BRepCheck_Analyzer``) and converted to NURBS as a whole, so that faces, edges and the edges'
parameter-space curves all refer to one geometry. Each trimmed face keeps its patch plus a
:class:`~concavehull_nurbs.geometry.trim.TrimRegion` built from its pcurves; every non-degenerate edge
becomes an :class:`~concavehull_nurbs.geometry.trim.EdgeCurve` (3D B-spline plus its curves on the
adjacent faces), which the solvers treat as a boundary of the trimmed faces. Volume and area
come from OCCT on the original solid (``eps = 1e-12``), the genus from the B-rep's Euler
characteristic (faces with ``w`` wires count ``2 - w``, degenerate edges count as points), and
the original solid is kept for the Boolean stage and the exports.

Units: OCCT's readers scale every file to millimetres; the file's own length unit is kept
on each surface as ``surface.source_unit`` (``"inch"``, ``"m"``, ...) and ``surface.unit_scale``
(millimetres per file unit), see :mod:`.units`.

Sewing: loose faces, and the faces of shells that are not closed, are sewn together at a
tolerance relative to the model's size (:mod:`.sewing`); a :class:`UserWarning` names the
tolerance used and the surfaces keep it as ``surface.sewing_tolerance``.

Writing: :func:`write_step` and :func:`write_iges` write any OCCT shape (IGES in B-rep mode,
``write.iges.brep.mode = 1``), to a temporary file renamed into place, so a failed write
leaves no partial file.

OCCT's translators print statistics and diagnostics on the process's stdout; reading and
writing capture them (file descriptors 1 and 2 are redirected for the duration of the call,
which also hides other threads' output printed meanwhile).
"""
from __future__ import annotations

import math
import os
import re
from pathlib import Path
from typing import Any, Sequence


from OCP.BRepClass3d import BRepClass3d
from OCP.IFSelect import IFSelect_ReturnStatus
from OCP.IGESControl import IGESControl_Controller, IGESControl_Reader, IGESControl_Writer
from OCP.Interface import Interface_Static
from OCP.STEPControl import STEPControl_AsIs, STEPControl_Reader, STEPControl_Writer
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_REVERSED, TopAbs_SHELL, TopAbs_SOLID
from OCP.TopoDS import TopoDS_Shape

from .._console import captured_output as _quiet_occt
from .._files import atomic_path
from ..errors import GeometryKernelError, InvalidInputError
from ..geometry.surface import ClosedSurface
from .brep import brep_surface
from .faces import count, explore, face_bspline, face_to_arrays, oriented_arrays
from .failures import OCCT_FAILURES
from .._typing import TolLike

__all__ = [
    "read_step",
    "read_iges",
    "read_cad_file",
    "shape_to_surfaces",
    "face_to_arrays",
    "write_step",
    "write_iges",
    "write_named_step",
]

CAD_SUFFIXES = (".step", ".stp", ".iges", ".igs")


def _parser_message(captured: list[str]) -> str:
    """The first syntax diagnostic of OCCT's STEP parser, without its colour codes."""
    text = re.sub(r"\x1b\[[0-9;]*m", "", "".join(captured))
    m = re.search(r"(Line \d+:[^*\n]*)", text)
    return m.group(1).strip().rstrip(".") if m else ""


IGES_RECORD = 80


def iges_records(data: bytes) -> list[str]:
    """The records of an IGES file: its lines, or its 80-column slices when the file has no
    line breaks at all (a length that is a multiple of 80, as some writers produce).

    Parameters
    ----------
    data : bytes
        The whole file.

    Returns
    -------
    list of str
        The non-blank records, in file order.
    """
    text = data.decode("latin-1")
    body = text.rstrip("\r\n\x1a")
    if "\n" not in body and "\r" not in body and len(body) >= IGES_RECORD and len(body) % IGES_RECORD == 0:
        lines = [body[i : i + IGES_RECORD] for i in range(0, len(body), IGES_RECORD)]
    else:
        lines = text.splitlines()
    return [ln for ln in lines if ln.strip()]


def _check_iges_sections(path: Path) -> None:
    """IGES is a fixed-format file: 80-column records tagged S, G, D, P, T in column 73."""
    name = path.name
    try:
        with open(path, "rb") as fh:
            lines = iges_records(fh.read())
    except OSError as err:  # pragma: no cover - read just before
        raise InvalidInputError(f"cannot read the file ({err.strerror or err})", source=name) from err
    tags = {ln[72] for ln in lines if len(ln) >= 73}
    if not {"S", "G", "D"} & tags or (lines and (len(lines[0]) < 73 or lines[0][72] not in "SG")):
        raise InvalidInputError(
            "not an IGES file: IGES records are 80 columns with a section letter (S, G, D, P, T) in column 73",
            source=name,
        )
    last = lines[-1] if lines else ""
    if len(last) < 73 or last[72] != "T" or not {"D", "P"} <= tags:
        raise InvalidInputError(
            "the IGES file is truncated: it does not end with a terminate (T) record", source=name
        )


def _read_with(reader: Any, path: Path, label: str) -> TopoDS_Shape:
    """Run an OCCT reader; raise InvalidInputError when the file cannot be read."""
    name = path.name
    try:
        with open(path, "rb") as fh:
            head = fh.read(4096)
    except OSError as err:
        raise InvalidInputError(f"cannot read the file ({err.strerror or err})", source=name) from err
    if not head.strip():
        raise InvalidInputError("the file is empty", source=name)
    if label == "IGES":
        _check_iges_sections(path)
    elif not head.lstrip().lstrip(b"\xef\xbb\xbf").lstrip().upper().startswith(b"ISO-10303-21"):
        raise InvalidInputError("not a STEP file: it does not start with ISO-10303-21", source=name)
    try:
        with _quiet_occt() as captured:
            status = reader.ReadFile(str(path))
    except OCCT_FAILURES as err:
        raise InvalidInputError(f"not a readable {label} file ({err})", source=name) from err
    if status != IFSelect_ReturnStatus.IFSelect_RetDone:
        detail = _parser_message(captured)
        if detail:
            detail = f"syntax error at {detail[0].lower()}{detail[1:]}"
        else:
            detail = f"the {label} reader reports {status.name.replace('IFSelect_Ret', '').lower()}"
        raise InvalidInputError(f"the {label} file is damaged or truncated ({detail})", source=name)
    try:
        with _quiet_occt():
            roots = reader.TransferRoots()
            shape = reader.OneShape()
    except OCCT_FAILURES as err:
        raise InvalidInputError(f"the {label} file is damaged: OCCT could not translate it ({err})", source=name) from err
    if not roots or shape.IsNull() or count(shape, TopAbs_FACE) == 0:
        raise InvalidInputError(
            f"the {label} file contains no surfaces (it is empty, truncated, or holds only curves or points)",
            source=name,
        )
    return shape


def read_step(path: str | os.PathLike, *, tol: TolLike = None, solids_only: bool = False) -> list[ClosedSurface]:
    """Every shell of a STEP file as a :class:`ClosedSurface`, named after its STEP product.

    With ``solids_only`` only the outer shells of the file's solids are read; open faces and
    loose edges (a hull's DRSPs and bridges) are skipped with a :class:`UserWarning` saying
    how many.

    Raises
    ------
    InvalidInputError
        For an unreadable, truncated or empty file, an open shell or an unsupported face.
    """
    p = Path(path)
    reader = STEPControl_Reader()
    shape = _read_with(reader, p, "STEP")
    from .names import step_part_names
    from .units import step_file_unit

    surfaces = shape_to_surfaces(shape, source=p.name, tol=tol, names=step_part_names(p), solids_only=solids_only)
    return _with_unit(surfaces, step_file_unit(reader))


def read_iges(path: str | os.PathLike, *, tol: TolLike = None) -> list[ClosedSurface]:
    """Every shell of an IGES file as a :class:`ClosedSurface` (loose faces are sewn first).

    Raises
    ------
    InvalidInputError
        For an unreadable, truncated or empty file, an open shell or an unsupported face.
    """
    p = Path(path)
    IGESControl_Controller.Init_s()
    reader = IGESControl_Reader()
    shape = _read_with(reader, p, "IGES")
    from .units import iges_file_unit

    return _with_unit(shape_to_surfaces(shape, source=p.name, tol=tol), iges_file_unit(reader))


def _with_unit(surfaces: list[ClosedSurface], unit: tuple[str, float | None] | None) -> list[ClosedSurface]:
    """Record the file's length unit on its surfaces (``source_unit``, ``unit_scale``)."""
    for s in surfaces:
        s.source_unit = None if unit is None else unit[0]
        s.unit_scale = 1.0 if unit is None else unit[1]
    return surfaces


def read_cad_file(path: str | os.PathLike, *, tol: TolLike = None, solids_only: bool = False) -> list[ClosedSurface]:
    """Dispatch on the suffix: ``.step``/``.stp`` or ``.iges``/``.igs`` (``solids_only``: STEP only)."""
    suffix = Path(path).suffix.lower()
    if suffix in (".step", ".stp"):
        return read_step(path, tol=tol, solids_only=solids_only)
    if suffix in (".iges", ".igs"):
        return read_iges(path, tol=tol)
    raise InvalidInputError(f"unsupported CAD file type {suffix!r}", source=Path(path).name)


# ---------------------------------------------------------------------------- conversion
#: free edges closer than this fraction of the model size are named as a gap ``--tol`` can sew
GAP_HINT = 1e-3


def _free_edge_count(shell: Any, tol: float) -> int:
    from .sewing import free_edges

    return len(free_edges(shell, tol))


def _shell_to_surface(shell: Any, index: int, source: str | None, tol: TolLike, *, sewn: Any = None) -> ClosedSurface:
    """One closed shell as a surface; ``sewn`` (a :class:`~.sewing.Sewn`) is recorded on it
    as ``surface.sewing_tolerance`` when the shell is one of the sewn ones."""
    faces = explore(shell, TopAbs_FACE)
    if not faces:
        raise InvalidInputError(f"shell {index} has no faces", surface=index, source=source)
    was_sewn = sewn is not None and any(shell.IsSame(s) for s in sewn.shells)
    free = _free_edge_count(shell, 1e-7)
    if free:
        after = hint = ""
        if was_sewn:
            from .sewing import free_edge_gap

            after = f" after sewing at tolerance {sewn.tolerance:.3g} ({sewn.tolerance / sewn.size:.2g} of the model size)"
            gap = free_edge_gap(shell, sewn.shells)
            if gap is not None and sewn.tolerance < gap <= GAP_HINT * sewn.size:
                step = 10.0 ** (math.floor(math.log10(1.05 * gap)) - 1)
                wider = float(f"{math.ceil(1.05 * gap / step) * step:.2g}")  # 2 digits, rounded up
                hint = f" (its free edges are up to {gap:.2g} apart: a tolerance of {wider:g}, --tol {wider:g}, would sew them)"
        raise InvalidInputError(
            f"shell {index} is open: {free} edge{'s' if free != 1 else ''} bound{'s' if free == 1 else ''} "
            f"only one face (free edges){after}; a closed shell is needed{hint}",
            surface=index,
            source=source,
        )
    surface = _closed_shell_to_surface(shell, faces, index, source, tol, sewn=was_sewn)
    if was_sewn:
        surface.sewing_tolerance = sewn.tolerance
    return surface


def _closed_shell_to_surface(shell: Any, faces: list, index: int, source: str | None, tol: TolLike,
                             *, sewn: bool = False) -> ClosedSurface:
    """Untrimmed faces as plain patches, else the B-rep. A sewn shell whose patches do not
    meet within the closure tolerance (sewing closed wider gaps) is read as a B-rep, whose
    faces are watertight along their shared edges."""
    patches = []
    for k, f in enumerate(faces):
        try:
            surf, trimmed = face_bspline(f, f"face {k} of shell {index}")
        except InvalidInputError as err:
            raise err.located(surface=index, source=source) from err
        if trimmed:
            return brep_surface(shell, index, source, tol)
        patches.append(oriented_arrays(surf, f.Orientation() == TopAbs_REVERSED))
    try:
        return ClosedSurface.from_arrays(patches, homogeneous=True, tol=tol, kind="nurbs", name=None)
    except InvalidInputError as err:
        if sewn:
            return brep_surface(shell, index, source, tol)
        raise InvalidInputError(f"shell {index}: {err.defect}", surface=index, source=source) from err


def shape_to_surfaces(
    shape: TopoDS_Shape,
    *,
    source: str | None = None,
    tol: TolLike = None,
    outer_only: bool = False,
    names: Sequence[tuple[TopoDS_Shape, str]] = (),
    solids_only: bool = False,
) -> list[ClosedSurface]:
    """The closed shells of an OCCT shape as :class:`ClosedSurface` objects.

    Parameters
    ----------
    shape : TopoDS_Shape
    source : str, optional
        File name used in error messages.
    tol : float or Tolerance, optional
    outer_only : bool
        Take only the outer shell of each solid (inner void shells dropped), plus shells that
        belong to no solid.
    names : sequence of (TopoDS_Shape, str)
        Named parts (STEP products, assembly parts): a shell of a part's shape gets its name.
    solids_only : bool
        Only the outer shells of solids; loose shells, faces and edges are skipped (with a
        :class:`UserWarning` counting them).

    Raises
    ------
    InvalidInputError
        When there is no shell, a shell is open, or a face cannot be converted exactly.
    """
    if shape is None or shape.IsNull():
        raise InvalidInputError("the shape is empty", source=source)
    shells: list = []
    if solids_only:
        shells = [_outer(solid) for solid in explore(shape, TopAbs_SOLID)]
        skipped = [f"{n} {what}" for n, what in (
            (len(explore(shape, TopAbs_FACE, TopAbs_SOLID)), "open faces"),
            (_count_outside(shape, TopAbs_EDGE, TopAbs_FACE), "loose edges")) if n]
        if skipped:
            import warnings

            warnings.warn(f"{source or 'the shape'}: skipped {' and '.join(skipped)} (solids only)", UserWarning,
                          stacklevel=4)
        if not shells:
            raise InvalidInputError("the file contains no solid", source=source)
        return _named([_shell_to_surface(sh, k, source, tol) for k, sh in enumerate(shells)], shells, names)
    if outer_only:
        for solid in explore(shape, TopAbs_SOLID):
            try:
                shells.append(BRepClass3d.OuterShell_s(solid))
            except OCCT_FAILURES:  # pragma: no cover - OCCT fails only on damaged solids
                shells.extend(explore(solid, TopAbs_SHELL))
        shells.extend(explore(shape, TopAbs_SHELL, TopAbs_SOLID))
    else:
        shells = explore(shape, TopAbs_SHELL)
    shells, sewn = _sew_open(shape, shells, source, tol)
    if not shells:
        raise InvalidInputError("the file contains no closed shell or solid", source=source)
    surfaces = [_shell_to_surface(sh, k, source, tol, sewn=sewn) for k, sh in enumerate(shells)]
    return _named(surfaces, shells, names)


def _count_outside(shape: Any, kind: Any, avoid: Any) -> int:
    from OCP.TopExp import TopExp_Explorer

    exp, n = TopExp_Explorer(shape, kind, avoid), 0
    while exp.More():
        n += 1
        exp.Next()
    return n


def _outer(solid: Any) -> Any:
    try:
        return BRepClass3d.OuterShell_s(solid)
    except OCCT_FAILURES:  # pragma: no cover - OCCT fails only on damaged solids
        return explore(solid, TopAbs_SHELL)[0]


def _named(surfaces: list[ClosedSurface], shells: list, names: Sequence[tuple[TopoDS_Shape, str]]) -> list[ClosedSurface]:
    """Give each surface the name of the part its shell belongs to (unnamed ones stay None)."""
    if names:
        from .names import name_shells

        for s, name in zip(surfaces, name_shells(shells, names)):
            if name is not None and s.name is None:
                s.name = name
    return surfaces


def _sew_open(shape: Any, shells: list, source: str | None, tol: TolLike) -> tuple[list, Any]:
    """Closed shells as they are; loose faces and the faces of open shells sewn together.

    Returns the shells (closed ones first, in file order, then the sewn ones) and the
    :class:`~.sewing.Sewn` outcome (None when nothing needed sewing). Sewing that closes
    every shell says which tolerance it used in a :class:`~.sewing.SewingWarning` (a
    ``UserWarning``); a shell left open is refused later, the tolerance named in the error.
    """
    closed, faces = [], explore(shape, TopAbs_FACE, TopAbs_SHELL)
    for sh in shells:
        if _free_edge_count(sh, 1e-7):
            faces.extend(explore(sh, TopAbs_FACE))
        else:
            closed.append(sh)
    if not faces:
        return closed, None
    from .sewing import model_size, sew_faces

    sewn = sew_faces(faces, size=model_size([shape]), tol=tol, source=source)
    if sewn.free_edges == 0:
        import warnings

        from .sewing import SewingWarning

        warnings.warn(sewn.message(source), SewingWarning, stacklevel=5)
    return closed + sewn.shells, sewn


# ---------------------------------------------------------------------------- writing
def write_step(shape: TopoDS_Shape, path: str | os.PathLike) -> Path:
    """Write an OCCT shape to a STEP file (AP214, as is), atomically.

    Parameters
    ----------
    shape : TopoDS_Shape
    path : path-like

    Returns
    -------
    Path
        The written file.

    Raises
    ------
    GeometryKernelError
        When OCCT cannot translate or write the shape.
    """
    p = Path(path)
    try:
        with atomic_path(p) as tmp, _quiet_occt():
            writer = STEPControl_Writer()
            status = writer.Transfer(shape, STEPControl_AsIs)
            if status != IFSelect_ReturnStatus.IFSelect_RetDone:
                raise GeometryKernelError(f"OCCT could not translate the shape to STEP ({status.name})")
            if writer.Write(str(tmp)) != IFSelect_ReturnStatus.IFSelect_RetDone:
                raise GeometryKernelError(f"OCCT could not write the STEP file {p}")
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT failed writing STEP: {err}") from err
    return p


def write_iges(shape: TopoDS_Shape, path: str | os.PathLike) -> Path:
    """Write an OCCT shape to an IGES file in B-rep mode (``write.iges.brep.mode = 1``), atomically.

    Parameters
    ----------
    shape : TopoDS_Shape
    path : path-like

    Returns
    -------
    Path
        The written file.

    Raises
    ------
    GeometryKernelError
        When OCCT cannot translate or write the shape.
    """
    p = Path(path)
    try:
        IGESControl_Controller.Init_s()
        Interface_Static.SetIVal_s("write.iges.brep.mode", 1)
        with atomic_path(p) as tmp, _quiet_occt():
            writer = IGESControl_Writer("MM", 1)
            if not writer.AddShape(shape):
                raise GeometryKernelError("OCCT could not translate the shape to IGES")
            writer.ComputeModel()
            if not writer.Write(str(tmp)):
                raise GeometryKernelError(f"OCCT could not write the IGES file {p}")
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT failed writing IGES: {err}") from err
    return p


def write_named_step(parts: Sequence[tuple[TopoDS_Shape, str, tuple[float, float, float] | None]],
                     path: str | os.PathLike, *, assembly: str = "concave_hull") -> Path:
    """Write shapes to STEP (AP214) as the products ``name``, coloured ``rgb``, components of one
    top-level assembly ``assembly``.

    One top-level product keeps the file a single part for readers that take the first root
    (``cadquery.importers.importStep(path).val()`` is then the compound of every part, and
    ``cadquery.Assembly.importStep`` reads it as an assembly).

    Parameters
    ----------
    parts : sequence of (TopoDS_Shape, str, (r, g, b) or None)
        Names need not be unique. Colours are RGB in [0, 1].
    path : path-like
        Written atomically (temporary name in the same folder, then renamed).
    assembly : str
        Name of the top-level product.

    Raises
    ------
    GeometryKernelError
        When OCCT cannot translate or write the document.
    """
    from OCP.Quantity import Quantity_Color, Quantity_TOC_RGB
    from OCP.STEPCAFControl import STEPCAFControl_Writer
    from OCP.TCollection import TCollection_ExtendedString
    from OCP.TDataStd import TDataStd_Name
    from OCP.TopLoc import TopLoc_Location
    from OCP.XCAFDoc import XCAFDoc_ColorType, XCAFDoc_DocumentTool

    from .names import new_document

    p = Path(path)
    doc = new_document()
    tool = XCAFDoc_DocumentTool.ShapeTool_s(doc.Main())
    colours = XCAFDoc_DocumentTool.ColorTool_s(doc.Main())
    try:
        top = tool.NewShape()
        TDataStd_Name.Set_s(top, TCollection_ExtendedString(str(assembly)))
        for shape, name, rgb in parts:
            label = tool.AddShape(shape, False)
            TDataStd_Name.Set_s(label, TCollection_ExtendedString(str(name)))
            instance = tool.AddComponent(top, label, TopLoc_Location())
            TDataStd_Name.Set_s(instance, TCollection_ExtendedString(str(name)))
            if rgb is not None:
                colours.SetColor(label, Quantity_Color(*map(float, rgb), Quantity_TOC_RGB), XCAFDoc_ColorType.XCAFDoc_ColorGen)
        with atomic_path(p) as tmp, _quiet_occt():
            writer = STEPCAFControl_Writer()
            writer.SetNameMode(True)
            writer.SetColorMode(True)
            tool.UpdateAssemblies()
            if not writer.Transfer(doc, STEPControl_AsIs):
                raise GeometryKernelError("OCCT could not translate the hull to STEP")
            if writer.Write(str(tmp)) != IFSelect_ReturnStatus.IFSelect_RetDone:
                raise GeometryKernelError(f"OCCT could not write the STEP file {p}")
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT failed writing STEP: {err}") from err
    return p


def cadquery_to_surfaces(obj: Any, *, tol: TolLike = None) -> list[ClosedSurface]:
    """The closed solids of a cadquery object (Workplane, Shape, Assembly or TopoDS_Shape);
    see :func:`concavehull_nurbs.scene.from_cadquery`."""
    from .occ import compound

    shapes_: list[Any] = []
    named: list[tuple[TopoDS_Shape, str]] = []
    if isinstance(obj, TopoDS_Shape):
        shapes_ = [obj]
    else:
        import cadquery as cq

        if isinstance(obj, cq.Workplane):
            shapes_ = [v.wrapped for v in obj.vals() if isinstance(v, cq.Shape)]
            if not shapes_:
                raise InvalidInputError("the cadquery workplane holds no solid")
        elif isinstance(obj, cq.Assembly):
            from .names import assembly_part_names

            shapes_ = [obj.toCompound().wrapped]
            named = assembly_part_names(obj)
        elif isinstance(obj, cq.Shape):
            shapes_ = [obj.wrapped]
        else:
            raise InvalidInputError(
                f"from_cadquery expects a cadquery Workplane, Shape or Assembly, got {type(obj).__name__}"
            )
    shape = shapes_[0] if len(shapes_) == 1 else compound(shapes_)
    return shape_to_surfaces(shape, tol=tol, outer_only=True, names=named)
