"""STEP and IGES exchange through OCCT.

Reading: every shell of a STEP or IGES file becomes one :class:`ClosedSurface`, its faces
converted to NURBS (``BRepBuilderAPI_NurbsConvert``) and used as the patches of that surface.
Faces that are not part of any shell (IGES files written in surface mode) are sewn into shells
first. An open shell (free edges) and a file OCCT cannot read are rejected with
:class:`InvalidInputError`.

Trimmed faces
-------------
A face that covers the full rectangle of its (converted) B-spline surface in parameter space,
possibly after cutting the surface down to the face's UV bounds, becomes a plain patch: boxes,
spheres, tori, surfaces of revolution, untrimmed NURBS. A shell with any other face (a planar
disc capping a cylinder, a face with a hole, the faces of a filleted part) is read as a
trimmed B-rep, exactly, nothing approximated: the solid is validated (``ShapeFix_Solid``,
``BRepCheck_Analyzer``) and converted to NURBS as a whole, so that faces, edges and the edges'
parameter-space curves all refer to one geometry. Each trimmed face keeps its patch plus a
:class:`~concavehull_nurbs.trim.TrimRegion` built from its pcurves; every non-degenerate edge
becomes an :class:`~concavehull_nurbs.trim.EdgeCurve` (3D B-spline plus its curves on the
adjacent faces), which the solvers treat as a boundary of the trimmed faces. Volume and area
come from OCCT on the original solid (``eps = 1e-12``), the genus from the B-rep's Euler
characteristic (faces with ``w`` wires count ``2 - w``, degenerate edges count as points), and
the original solid is kept for the Boolean stage and the exports.

Writing: :func:`write_step` and :func:`write_iges` write any OCCT shape (IGES in B-rep mode,
``write.iges.brep.mode = 1``), to a temporary file renamed into place, so a failed write
leaves no partial file.

OCCT's translators print statistics and diagnostics on the process's stdout; reading and
writing capture them (file descriptors 1 and 2 are redirected for the duration of the call,
which also hides other threads' output printed meanwhile).
"""
from __future__ import annotations

import contextlib
import os
import re
import sys
import tempfile
from pathlib import Path
from typing import Any, Iterator

import numpy as np
from numpy.typing import NDArray

from OCP.BRep import BRep_Tool
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace, BRepBuilderAPI_NurbsConvert, BRepBuilderAPI_Sewing
from OCP.BRepClass3d import BRepClass3d
from OCP.BRepGProp import BRepGProp
from OCP.BRepLib import BRepLib
from OCP.BRepTools import BRepTools
from OCP.Geom import Geom_BSplineSurface
from OCP.GProp import GProp_GProps
from OCP.IFSelect import IFSelect_ReturnStatus
from OCP.IGESControl import IGESControl_Controller, IGESControl_Reader, IGESControl_Writer
from OCP.Interface import Interface_Static
from OCP.ShapeAnalysis import ShapeAnalysis_FreeBounds
from OCP.Standard import Standard_Failure
from OCP.STEPControl import STEPControl_AsIs, STEPControl_Reader, STEPControl_Writer
from OCP.Geom import Geom_TrimmedCurve
from OCP.Geom2d import Geom2d_TrimmedCurve
from OCP.Geom2dConvert import Geom2dConvert
from OCP.GeomConvert import GeomConvert
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_REVERSED, TopAbs_SHELL, TopAbs_SOLID, TopAbs_VERTEX, TopAbs_WIRE
from OCP.TopExp import TopExp, TopExp_Explorer
from OCP.TopoDS import TopoDS, TopoDS_Shape

from ._files import atomic_path
from .errors import GeometryKernelError, InvalidInputError
from .surface import ClosedSurface
from .tolerance import Tolerance

__all__ = [
    "read_step",
    "read_iges",
    "read_cad_file",
    "shape_to_surfaces",
    "face_to_arrays",
    "write_step",
    "write_iges",
]

FloatArray = NDArray[np.float64]
CAD_SUFFIXES = (".step", ".stp", ".iges", ".igs")


def _explore(shape: TopoDS_Shape, kind: Any, avoid: Any = None) -> list:
    cast = {TopAbs_FACE: TopoDS.Face_s, TopAbs_SHELL: TopoDS.Shell_s, TopAbs_SOLID: TopoDS.Solid_s}[kind]
    exp = TopExp_Explorer(shape, kind) if avoid is None else TopExp_Explorer(shape, kind, avoid)
    out = []
    while exp.More():
        out.append(cast(exp.Current()))
        exp.Next()
    return out


def _count(shape: TopoDS_Shape, kind: Any) -> int:
    exp = TopExp_Explorer(shape, kind)
    n = 0
    while exp.More():
        n += 1
        exp.Next()
    return n


# ---------------------------------------------------------------------------- reading
@contextlib.contextmanager
def _quiet_occt() -> Iterator[list[str]]:
    """Capture what OCCT prints on the process's stdout and stderr (file descriptors 1, 2).

    Yields a list that receives the captured text when the block ends. OCCT's translators print
    their diagnostics directly; capturing keeps the command line's output clean and lets the
    parser's message be quoted in the error.
    """
    out: list[str] = []
    sys.stdout.flush()
    sys.stderr.flush()
    saved = []
    try:
        saved = [os.dup(1), os.dup(2)]
    except OSError:  # no usable descriptors (embedded interpreter): do not capture
        yield out
        return
    with tempfile.TemporaryFile(mode="w+b") as buf:
        os.dup2(buf.fileno(), 1)
        os.dup2(buf.fileno(), 2)
        try:
            yield out
        finally:
            try:
                sys.stdout.flush()
                sys.stderr.flush()
            except Exception:  # pragma: no cover
                pass
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
            buf.seek(0)
            out.append(buf.read(1 << 20).decode("utf-8", "replace"))


def _parser_message(captured: list[str]) -> str:
    """The first syntax diagnostic of OCCT's STEP parser, without its colour codes."""
    text = re.sub(r"\x1b\[[0-9;]*m", "", "".join(captured))
    m = re.search(r"(Line \d+:[^*\n]*)", text)
    return m.group(1).strip().rstrip(".") if m else ""


def _check_iges_sections(path: Path) -> None:
    """IGES is a fixed-format file: 80-column records tagged S, G, D, P, T in column 73."""
    name = path.name
    try:
        with open(path, "rb") as fh:
            lines = fh.read().decode("latin-1").splitlines()
    except OSError as err:  # pragma: no cover - read just before
        raise InvalidInputError(f"cannot read the file ({err.strerror or err})", source=name) from err
    lines = [ln for ln in lines if ln.strip()]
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
    except Standard_Failure as err:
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
    except Standard_Failure as err:
        raise InvalidInputError(f"the {label} file is damaged: OCCT could not translate it ({err})", source=name) from err
    if not roots or shape.IsNull() or _count(shape, TopAbs_FACE) == 0:
        raise InvalidInputError(
            f"the {label} file contains no surfaces (it is empty, truncated, or holds only curves or points)",
            source=name,
        )
    return shape


def read_step(path: str | os.PathLike, *, tol: "float | Tolerance | None" = None) -> list[ClosedSurface]:
    """Every shell of a STEP file as a :class:`ClosedSurface`.

    Raises
    ------
    InvalidInputError
        For an unreadable, truncated or empty file, an open shell or an unsupported face.
    """
    p = Path(path)
    shape = _read_with(STEPControl_Reader(), p, "STEP")
    return shape_to_surfaces(shape, source=p.name, tol=tol)


def read_iges(path: str | os.PathLike, *, tol: "float | Tolerance | None" = None) -> list[ClosedSurface]:
    """Every shell of an IGES file as a :class:`ClosedSurface` (loose faces are sewn first).

    Raises
    ------
    InvalidInputError
        For an unreadable, truncated or empty file, an open shell or an unsupported face.
    """
    p = Path(path)
    IGESControl_Controller.Init_s()
    shape = _read_with(IGESControl_Reader(), p, "IGES")
    return shape_to_surfaces(shape, source=p.name, tol=tol)


def read_cad_file(path: str | os.PathLike, *, tol: "float | Tolerance | None" = None) -> list[ClosedSurface]:
    """Dispatch on the suffix: ``.step``/``.stp`` or ``.iges``/``.igs``."""
    suffix = Path(path).suffix.lower()
    if suffix in (".step", ".stp"):
        return read_step(path, tol=tol)
    if suffix in (".iges", ".igs"):
        return read_iges(path, tol=tol)
    raise InvalidInputError(f"unsupported CAD file type {suffix!r}", source=Path(path).name)


# ---------------------------------------------------------------------------- conversion
def _area(face: Any) -> float:
    props = GProp_GProps()
    BRepGProp.SurfaceProperties_s(face, props, 1e-9)
    return float(props.Mass())


def _bspline_arrays(surf: Geom_BSplineSurface) -> tuple[FloatArray, FloatArray, FloatArray, int, int]:
    """Homogeneous control net and flat knot vectors of a (non-periodic) B-spline surface."""
    nu, nv = surf.NbUPoles(), surf.NbVPoles()
    rational = surf.IsURational() or surf.IsVRational()
    net = np.empty((nu, nv, 4))
    for i in range(nu):
        for j in range(nv):
            p = surf.Pole(i + 1, j + 1)
            w = surf.Weight(i + 1, j + 1) if rational else 1.0
            net[i, j] = (p.X() * w, p.Y() * w, p.Z() * w, w)

    def flat(n_knots: int, knot: Any, mult: Any) -> FloatArray:
        out: list[float] = []
        for k in range(1, n_knots + 1):
            out.extend([knot(k)] * mult(k))
        return np.asarray(out, float)

    ku = flat(surf.NbUKnots(), surf.UKnot, surf.UMultiplicity)
    kv = flat(surf.NbVKnots(), surf.VKnot, surf.VMultiplicity)
    return net, ku, kv, int(surf.UDegree()), int(surf.VDegree())


def _face_bspline(face: Any, where: str) -> tuple[Geom_BSplineSurface, bool]:
    """The face's surface as a non-periodic B-spline cut to its UV bounds, and whether the face
    is trimmed to less than that rectangle."""
    try:
        converted = TopoDS.Face_s(BRepBuilderAPI_NurbsConvert(face, True).Shape())
        surf = BRep_Tool.Surface_s(converted)
    except Standard_Failure as err:
        raise InvalidInputError(f"{where} could not be converted to NURBS ({err})") from err
    if not isinstance(surf, Geom_BSplineSurface):
        raise InvalidInputError(f"{where} could not be converted to NURBS (got {type(surf).__name__})")
    surf = surf.Copy()
    if not isinstance(surf, Geom_BSplineSurface):  # pragma: no cover - Copy keeps the type
        raise InvalidInputError(f"{where} could not be converted to NURBS")
    try:
        if surf.IsUPeriodic():
            surf.SetUNotPeriodic()
        if surf.IsVPeriodic():
            surf.SetVNotPeriodic()
        u0, u1, v0, v1 = BRepTools.UVBounds_s(converted)
        s0, s1, t0, t1 = surf.Bounds()
        span = max(s1 - s0, t1 - t0)
        eps = 1e-9 * max(span, 1.0)
        if u0 > s0 + eps or u1 < s1 - eps or v0 > t0 + eps or v1 < t1 - eps:
            surf.Segment(max(u0, s0), min(u1, s1), max(v0, t0), min(v1, t1))
        full = BRepBuilderAPI_MakeFace(surf, 1e-7)
        if not full.IsDone():
            raise InvalidInputError(f"{where} could not be converted to NURBS")
        a_face, a_full = _area(converted), _area(full.Face())
    except Standard_Failure as err:
        raise InvalidInputError(f"{where} could not be converted to NURBS ({err})") from err
    if not a_full > 0:
        raise InvalidInputError(f"{where} has a degenerate underlying surface")
    return surf, not abs(a_face - a_full) <= 1e-6 * a_full


def _oriented_arrays(surf: Geom_BSplineSurface, reversed_: bool) -> tuple[FloatArray, FloatArray, FloatArray, int, int]:
    net, ku, kv, pu, pv = _bspline_arrays(surf)
    if reversed_:
        net = np.ascontiguousarray(net[::-1])
        ku = (ku[0] + ku[-1]) - ku[::-1]
    return net, ku, kv, pu, pv


def face_to_arrays(face: Any, *, where: str = "face") -> tuple[FloatArray, FloatArray, FloatArray, int, int]:
    """Convert one untrimmed OCCT face to a NURBS patch, oriented as the face.

    Parameters
    ----------
    face : TopoDS_Face
    where : str
        How to name the face in messages (``"face 3 of shell 0"``).

    Returns
    -------
    ctrlw, knots_u, knots_v, degree_u, degree_v
        Homogeneous control net ``(nu, nv, 4)``; the u direction is reversed for a reversed
        face so that the patch normal is the face's outward normal.

    Raises
    ------
    InvalidInputError
        When the face is trimmed to less than its parameter rectangle (shells with trimmed
        faces are read by :func:`shape_to_surfaces`), or cannot be converted.
    """
    surf, trimmed = _face_bspline(face, where)
    if trimmed:
        raise InvalidInputError(f"{where} is a trimmed face; read its shell with shape_to_surfaces")
    return _oriented_arrays(surf, face.Orientation() == TopAbs_REVERSED)


# ---------------------------------------------------------------------------- trimmed B-reps
def _curve_arrays(curve: Any, first: float, last: float, dim: int) -> tuple[FloatArray, FloatArray, int]:
    """Homogeneous control points ``(n, dim + 1)``, knots and degree of a curve on [first, last]."""
    if dim == 2:
        bs = Geom2dConvert.CurveToBSplineCurve_s(Geom2d_TrimmedCurve(curve, first, last))
    else:
        bs = GeomConvert.CurveToBSplineCurve_s(Geom_TrimmedCurve(curve, first, last))
    if bs.IsPeriodic():
        bs.SetNotPeriodic()
    n = bs.NbPoles()
    rational = bs.IsRational()
    cw = np.empty((n, dim + 1))
    for i in range(n):
        p = bs.Pole(i + 1)
        w = bs.Weight(i + 1) if rational else 1.0
        xyz = (p.X(), p.Y()) if dim == 2 else (p.X(), p.Y(), p.Z())
        cw[i, :dim] = np.asarray(xyz) * w
        cw[i, dim] = w
    knots: list[float] = []
    for k in range(1, bs.NbKnots() + 1):
        knots.extend([bs.Knot(k)] * bs.Multiplicity(k))
    return cw, np.asarray(knots, float), int(bs.Degree())


def _euler_genus(solid: Any) -> int:
    """Genus of a closed B-rep shell from V - E + sum over faces of (2 - wires); degenerate
    (pole) edges count as points."""
    from OCP.TopTools import TopTools_IndexedMapOfShape

    vmap, emap = TopTools_IndexedMapOfShape(), TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(solid, TopAbs_VERTEX, vmap)
    TopExp.MapShapes_s(solid, TopAbs_EDGE, emap)
    edges = sum(1 for i in range(1, emap.Extent() + 1) if not BRep_Tool.Degenerated_s(TopoDS.Edge_s(emap.FindKey(i))))
    chi = vmap.Extent() - edges
    for f in _explore(solid, TopAbs_FACE):
        chi += 2 - _count(f, TopAbs_WIRE)
    return max(0, (2 - chi) // 2)


def _trimmed_surface(shell: Any, index: int, source: str | None, tol: "float | Tolerance | None") -> ClosedSurface:
    """A closed shell with trimmed faces: patches, trims in parameter space, boundary edges."""
    from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape, TopTools_IndexedMapOfShape

    from . import occ
    from .trim import EdgeCurve, TrimRegion

    where = f"shell {index}"
    try:
        original = occ.solid_from_shell(TopoDS.Shell_s(shell), label=where)
        # one conversion of the whole solid: faces, edges and their parameter-space curves
        # then all refer to the same (B-spline) geometry; the original solid (exact analytic
        # surfaces where it has them) is kept for volume, area and the Boolean stage
        solid = TopoDS.Solid_s(BRepBuilderAPI_NurbsConvert(original, True).Shape())
        # every edge needs its 3D curve (some files carry only the curves on the faces): the
        # solver's exclusions next to trims and creases rely on all edges being solved
        BRepLib.BuildCurves3d_s(solid)
    except GeometryKernelError as err:
        raise InvalidInputError(f"{where}: {err}", surface=index, source=source) from err
    except Standard_Failure as err:
        raise InvalidInputError(f"{where} could not be converted to NURBS ({err})", surface=index, source=source) from err
    fmap = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(solid, TopAbs_FACE, fmap)
    faces = [TopoDS.Face_s(fmap.FindKey(i)) for i in range(1, fmap.Extent() + 1)]
    patches, trims, umaps = [], [], []
    try:
        for k, f in enumerate(faces):
            surf, trimmed = _face_bspline(f, f"face {k} of {where}")
            rev = f.Orientation() == TopAbs_REVERSED
            arrays = _oriented_arrays(surf, rev)
            patches.append(arrays)
            ku = arrays[1]
            umaps.append(float(ku[0] + ku[-1]) if rev else None)
            if not trimmed:
                trims.append(None)
                continue
            curves = []
            for edge in occ.shapes_of(f, TopAbs_EDGE):
                c2d, first, last = BRep_Tool.CurveOnSurface_s(edge, f, 0.0, 0.0), *BRep_Tool.Range_s(edge, f)
                curves.append(_flip_u(_curve_arrays(c2d, first, last, 2), umaps[-1]))
            span = float(max(ku[-1] - ku[0], arrays[2][-1] - arrays[2][0]))
            trims.append(TrimRegion(curves, resolution=1e-12 * span))
        ancestors = TopTools_IndexedDataMapOfShapeListOfShape()
        TopExp.MapShapesAndAncestors_s(solid, TopAbs_EDGE, TopAbs_FACE, ancestors)
        edges = []
        for i in range(1, ancestors.Extent() + 1):
            edge = TopoDS.Edge_s(ancestors.FindKey(i))
            if BRep_Tool.Degenerated_s(edge):
                continue
            first, last = BRep_Tool.Range_s(edge)
            c3d = BRep_Tool.Curve_s(edge, 0.0, 0.0)
            if c3d is None:
                raise InvalidInputError(f"{where}: an edge has no 3D curve and none could be built")
            cw, kv, p = _curve_arrays(c3d, first, last, 3)
            on_faces = []
            for anc in ancestors.FindFromIndex(i):
                fi = fmap.FindIndex(anc) - 1
                if fi < 0 or any(fi == g for g, _ in on_faces):
                    continue
                face = faces[fi]
                c2d = BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 0.0)
                f0, f1 = BRep_Tool.Range_s(edge, face)
                on_faces.append((fi, _flip_u(_curve_arrays(c2d, f0, f1, 2), umaps[fi])))
            if on_faces:
                edges.append(EdgeCurve(cw, kv, p, on_faces))
        volume = occ.solid_volume(original, eps=1e-12)
        area = float(sum(_area(f) for f in occ.shapes_of(original, TopAbs_FACE)))
        genus = _euler_genus(solid)
        brep = occ.shape_to_bytes(original)
    except InvalidInputError as err:
        raise err.located(surface=index, source=source) from err
    except (Standard_Failure, ValueError) as err:
        raise InvalidInputError(f"{where}: a trimmed face could not be converted ({err})", surface=index, source=source) from err
    try:
        return ClosedSurface.from_arrays(
            patches, homogeneous=True, tol=tol, kind="brep", name=None, genus=genus,
            trims=trims, edges=edges, brep=brep, volume=volume, area=area,
        )
    except InvalidInputError as err:
        raise InvalidInputError(f"{where}: {err.defect}", surface=index, source=source) from err


def _flip_u(curve: tuple[FloatArray, FloatArray, int], umap: float | None) -> tuple[FloatArray, FloatArray, int]:
    """A parameter-space curve of a reversed face: ``u -> umap - u`` (homogeneous)."""
    if umap is None:
        return curve
    cw, kv, p = curve
    cw = cw.copy()
    cw[:, 0] = umap * cw[:, 2] - cw[:, 0]
    return cw, kv, p


def _free_edge_count(shell: Any, tol: float) -> int:
    fb = ShapeAnalysis_FreeBounds(shell, tol, False, False)
    return _count(fb.GetClosedWires(), TopAbs_EDGE) + _count(fb.GetOpenWires(), TopAbs_EDGE)


def _shell_to_surface(shell: Any, index: int, source: str | None, tol: "float | Tolerance | None") -> ClosedSurface:
    faces = _explore(shell, TopAbs_FACE)
    if not faces:
        raise InvalidInputError(f"shell {index} has no faces", surface=index, source=source)
    free = _free_edge_count(shell, 1e-7)
    if free:
        raise InvalidInputError(
            f"shell {index} is open: {free} edge{'s' if free != 1 else ''} bound{'s' if free == 1 else ''} "
            "only one face (free edges); a closed shell is needed",
            surface=index,
            source=source,
        )
    patches = []
    for k, f in enumerate(faces):
        try:
            surf, trimmed = _face_bspline(f, f"face {k} of shell {index}")
        except InvalidInputError as err:
            raise err.located(surface=index, source=source) from err
        if trimmed:
            return _trimmed_surface(shell, index, source, tol)
        patches.append(_oriented_arrays(surf, f.Orientation() == TopAbs_REVERSED))
    try:
        return ClosedSurface.from_arrays(patches, homogeneous=True, tol=tol, kind="nurbs", name=None)
    except InvalidInputError as err:
        raise InvalidInputError(f"shell {index}: {err.defect}", surface=index, source=source) from err


def shape_to_surfaces(
    shape: TopoDS_Shape,
    *,
    source: str | None = None,
    tol: "float | Tolerance | None" = None,
    outer_only: bool = False,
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

    Raises
    ------
    InvalidInputError
        When there is no shell, a shell is open, or a face cannot be converted exactly.
    """
    if shape is None or shape.IsNull():
        raise InvalidInputError("the shape is empty", source=source)
    shells: list = []
    if outer_only:
        for solid in _explore(shape, TopAbs_SOLID):
            try:
                shells.append(BRepClass3d.OuterShell_s(solid))
            except Standard_Failure:  # pragma: no cover - OCCT fails only on damaged solids
                shells.extend(_explore(solid, TopAbs_SHELL))
        shells.extend(_explore(shape, TopAbs_SHELL, TopAbs_SOLID))
    else:
        shells = _explore(shape, TopAbs_SHELL)
    loose = _explore(shape, TopAbs_FACE, TopAbs_SHELL)
    if loose:
        shells.extend(_sew(loose, source))
    if not shells:
        raise InvalidInputError("the file contains no closed shell or solid", source=source)
    return [_shell_to_surface(sh, k, source, tol) for k, sh in enumerate(shells)]


def _sew(faces: list, source: str | None) -> list:
    """Sew loose faces into shells; faces that stay alone become one-face shells."""
    try:
        sewing = BRepBuilderAPI_Sewing(1e-6)
        for f in faces:
            sewing.Add(f)
        sewing.Perform()
        sewed = sewing.SewedShape()
    except Standard_Failure as err:
        raise InvalidInputError(f"OCCT could not sew the loose faces into shells ({err})", source=source) from err
    shells = _explore(sewed, TopAbs_SHELL)
    from OCP.BRep import BRep_Builder
    from OCP.TopoDS import TopoDS_Shell

    for f in _explore(sewed, TopAbs_FACE, TopAbs_SHELL):
        shell = TopoDS_Shell()
        builder = BRep_Builder()
        builder.MakeShell(shell)
        builder.Add(shell, f)
        shells.append(shell)
    return shells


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
    except Standard_Failure as err:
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
    except Standard_Failure as err:
        raise GeometryKernelError(f"OCCT failed writing IGES: {err}") from err
    return p
