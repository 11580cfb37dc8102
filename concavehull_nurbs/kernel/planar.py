"""The OCCT bridge of the planar pipeline: faces, their union, STEP output, cadquery input.

The only module of :mod:`concavehull_nurbs.planar` that imports OCP. Curves become planar
faces in z = 0 (one exact ``Geom_BSplineCurve`` edge each); overlapping faces are fused by
the surfaces' ``BRepAlgoAPI_Fuse`` (:func:`concavehull_nurbs.occ.fuse`), coplanar pieces
merged by ``ShapeUpgrade_UnifySameDomain``, and every fused face keeps only its outer wire
(in the plane every hole of a union is filled). Wires come back as chains of NURBS segments.
"""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from numpy.typing import NDArray
from OCP.BRep import BRep_Tool
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeWire
from OCP.BRepTools import BRepTools, BRepTools_WireExplorer
from OCP.Geom import Geom_BSplineCurve
from OCP.gp import gp_Pnt
from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain
from OCP.TColgp import TColgp_Array1OfPnt
from OCP.TColStd import TColStd_Array1OfInteger, TColStd_Array1OfReal
from OCP.TopAbs import TopAbs_FACE, TopAbs_REVERSED
from OCP.TopExp import TopExp_Explorer
from OCP.TopoDS import TopoDS, TopoDS_Shape

from ..errors import GeometryKernelError, InvalidInputError
from .faces import curve_arrays as _curve_arrays
from .failures import OCCT_FAILURES
from ..geometry.curve import ClosedCurve, join_segments, make_curve

__all__ = ["curve_face", "fuse_outer", "loop_segments", "hull_compound_2d", "curves_from_cadquery"]

FloatArray = NDArray[np.float64]
Segment = tuple[FloatArray, FloatArray, int]


def _bspline(ctrlw: FloatArray, knots: FloatArray, degree: int) -> Geom_BSplineCurve:
    n = len(ctrlw)
    poles = TColgp_Array1OfPnt(1, n)
    weights = TColStd_Array1OfReal(1, n)
    for i, (wx, wy, w) in enumerate(ctrlw):
        poles.SetValue(i + 1, gp_Pnt(float(wx / w), float(wy / w), 0.0))
        weights.SetValue(i + 1, float(w))
    values, counts = np.unique(knots, return_counts=True)
    kv = TColStd_Array1OfReal(1, len(values))
    mu = TColStd_Array1OfInteger(1, len(values))
    for i, (v, c) in enumerate(zip(values, counts)):
        kv.SetValue(i + 1, float(v))
        mu.SetValue(i + 1, int(c))
    return Geom_BSplineCurve(poles, weights, kv, mu, int(degree))


def curve_wire(ctrlw: FloatArray, knots: FloatArray, degree: int) -> Any:
    """A closed ``TopoDS_Wire`` in z = 0: one exact Bezier edge per piece of the curve.

    One edge per piece keeps every edge smooth (OCCT's face properties integrate a C0 edge
    poorly) and turns corners into vertices.
    """
    from ..geometry.bezier import _extraction

    C, kv = _extraction(np.asarray(knots, float), int(degree), len(ctrlw))
    cw = C @ np.asarray(ctrlw, float)
    breaks = np.unique(kv)
    p = int(degree)
    try:
        maker = BRepBuilderAPI_MakeWire()
        for i in range(len(breaks) - 1):
            net = cw[i * p : i * p + p + 1]
            bez_knots = np.concatenate([np.full(p + 1, breaks[i]), np.full(p + 1, breaks[i + 1])])
            maker.Add(BRepBuilderAPI_MakeEdge(_bspline(net, bez_knots, p)).Edge())
        if not maker.IsDone():
            raise GeometryKernelError("OCCT could not chain the edges of a curve into a wire")
        return maker.Wire()
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT could not build edges from a curve: {err}") from err


def curve_face(curve: ClosedCurve) -> Any:
    """The planar ``TopoDS_Face`` bounded by a closed curve (normal +z)."""
    maker = BRepBuilderAPI_MakeFace(curve_wire(curve.ctrlw, curve.knots, curve.degree), True)
    if not maker.IsDone():
        raise GeometryKernelError(f"OCCT could not build a planar face from {curve.label}")
    return maker.Face()


def _faces(shape: TopoDS_Shape) -> list:
    out = []
    ex = TopExp_Explorer(shape, TopAbs_FACE)
    while ex.More():
        out.append(TopoDS.Face_s(ex.Current()))
        ex.Next()
    return out


def loop_segments(wire: Any, face: Any | None = None, *, where: str | None = None) -> list[Segment]:
    """The edges of a wire in order, as NURBS segments ``(ctrlw (n, 3), knots, degree)``.

    Reversed edges are reversed, so consecutive segments chain end to start. With ``where``,
    a wire off the plane z = 0 is an input error naming it.
    """
    segs: list[Segment] = []
    zs: list[FloatArray] = []
    ex = BRepTools_WireExplorer(wire, face) if face is not None else BRepTools_WireExplorer(wire)
    while ex.More():
        edge = ex.Current()
        if not BRep_Tool.Degenerated_s(edge):
            first, last = BRep_Tool.Range_s(edge)
            c3d = BRep_Tool.Curve_s(edge, 0.0, 0.0)
            if c3d is None:
                raise GeometryKernelError("a boundary edge of the union has no 3D curve")
            cw, kv, p = _curve_arrays(c3d, first, last, 3)
            zs.append(cw[:, 2] / cw[:, 3])
            cw = cw[:, [0, 1, 3]]
            if edge.Orientation() == TopAbs_REVERSED:
                cw = cw[::-1].copy()
                kv = (kv[0] + kv[-1]) - kv[::-1]
            segs.append((cw, kv, p))
        ex.Next()
    if where is not None and segs:
        xy = np.concatenate([c[:, :2] / c[:, 2:3] for c, _, _ in segs])
        z = np.concatenate(zs)
        size = float(np.linalg.norm(xy.max(axis=0) - xy.min(axis=0)))
        if np.abs(z).max() > 1e-9 * max(size, 1e-300):
            raise InvalidInputError(
                f"{where}: not in the plane z = 0 (z from {z.min():.6g} to {z.max():.6g}); "
                f"planar curves are read in the XY plane"
            )
    return segs


def _outer_loop(face: Any) -> tuple[ClosedCurve, Any]:
    """The outer wire of a face as one joined ClosedCurve, and the face it bounds."""
    wire = BRepTools.OuterWire_s(face)
    segs = loop_segments(wire, face)
    if not segs:
        raise GeometryKernelError("a fused face has an empty outer wire")
    ctrlw, knots, degree = join_segments(segs)
    curve = make_curve(ctrlw, knots, degree, kind="union")
    maker = BRepBuilderAPI_MakeFace(wire, True)
    if not maker.IsDone():
        raise GeometryKernelError("OCCT could not rebuild the face of an outer wire")
    return curve, maker.Face()


def fuse_outer(curves: Sequence[ClosedCurve]) -> list[tuple[ClosedCurve, Any]]:
    """The union of overlapping curves' faces, outer loops only.

    Parameters
    ----------
    curves : sequence of ClosedCurve
        Curves whose regions overlap (a connected group); one curve is returned as it is.

    Returns
    -------
    list of (ClosedCurve, TopoDS_Face)
        One outer loop per fused face (one for a connected group; more only when regions
        touch at single points), ordered by their smallest x then y.

    Raises
    ------
    GeometryKernelError
        When OCCT fails.
    """
    from .occ import fuse

    curves = list(curves)
    if len(curves) == 1:
        return [(curves[0], curve_face(curves[0]))]
    try:
        fused = fuse([curve_face(c) for c in curves]).shape
        unify = ShapeUpgrade_UnifySameDomain(fused, False, True, False)
        unify.Build()
        shape = unify.Shape()
        loops = [_outer_loop(f) for f in _faces(shape)]
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT failed fusing {len(curves)} planar faces: {err}") from err
    except InvalidInputError as err:
        raise GeometryKernelError(f"the fused outline is not a simple closed curve: {err}") from err
    if not loops:
        raise GeometryKernelError(f"the union of {len(curves)} planar faces is empty")
    loops.sort(key=lambda lf: tuple(lf[0].bounding_box[0]))
    return loops


def hull_compound_2d(faces: Sequence[Any], segments: Sequence[tuple[FloatArray, FloatArray]]) -> TopoDS_Shape:
    """A compound of planar faces and straight bridge edges (z = 0)."""
    from .occ import compound

    shapes = list(faces)
    for a, b in segments:
        p, q = gp_Pnt(float(a[0]), float(a[1]), 0.0), gp_Pnt(float(b[0]), float(b[1]), 0.0)
        shapes.append(BRepBuilderAPI_MakeEdge(p, q).Edge())
    return compound(shapes)


# ---------------------------------------------------------------------- cadquery input
def _wire_curve(wire: Any, face: Any | None, where: str) -> ClosedCurve:
    segs = loop_segments(wire, face, where=where)
    if not segs:
        raise InvalidInputError(f"{where}: the wire has no edges")
    try:
        ctrlw, knots, degree = join_segments(segs)
        return make_curve(ctrlw, knots, degree, kind="nurbs_curve")
    except InvalidInputError as err:
        raise InvalidInputError(f"{where}: {err.defect}") from err


def curves_from_cadquery(obj: Any) -> list[ClosedCurve]:
    """Closed planar curves of a ``cadquery.Sketch``, ``Wire`` or ``Face`` (or a list of them).

    A face contributes its outer wire (holes are irrelevant to a hull); a sketch contributes
    the outer wires of its faces. Everything must lie in the plane z = 0.

    Raises
    ------
    InvalidInputError
        When a wire is open, not planar, self-intersecting, or the object holds no curve.
    """
    import cadquery as cq

    items: list[Any]
    if isinstance(obj, cq.Sketch):
        faces = obj._faces  # the sketch's faces (a cq.Compound)
        items = list(faces.Faces()) if faces is not None else []
        if not items:
            raise InvalidInputError("the cadquery sketch holds no face")
    elif isinstance(obj, cq.Workplane):
        items = list(obj.vals())
    elif isinstance(obj, (list, tuple)):
        items = list(obj)
    else:
        items = [obj]
    out: list[ClosedCurve] = []
    for k, item in enumerate(items):
        where = f"curve {k}"
        try:
            curve = _item_curve(item, where)
        except InvalidInputError as err:  # located as curve k (the text stays "curve k: ...")
            raise InvalidInputError(err.defect.removeprefix(f"{where}: "), curve=k, source=err.source) from err
        out.append(curve)
    return out


def _item_curve(item: Any, where: str) -> ClosedCurve:
    """The closed curve of one cadquery Face (its outer wire) or closed Wire."""
    import cadquery as cq

    if isinstance(item, cq.Face):
        face = item.wrapped
        wire = BRepTools.OuterWire_s(face)
        if face.Orientation() == TopAbs_REVERSED:
            face = TopoDS.Face_s(face.Reversed())
        return _wire_curve(wire, face, where)
    if isinstance(item, cq.Wire):
        if not item.IsClosed():
            raise InvalidInputError(f"{where}: the wire is open; a planar input must be a closed wire")
        return _wire_curve(item.wrapped, None, where)
    raise InvalidInputError(f"{where}: expected a cadquery Sketch, Wire or Face, got {type(item).__name__}")


def is_planar_cadquery(obj: Any) -> bool:
    """A cadquery Sketch, Wire or Face (or a workplane holding only those): planar input."""
    import cadquery as cq

    if isinstance(obj, cq.Workplane):
        vals = obj.vals()
        return bool(vals) and all(isinstance(v, (cq.Wire, cq.Face)) for v in vals)
    return isinstance(obj, (cq.Sketch, cq.Wire, cq.Face))
