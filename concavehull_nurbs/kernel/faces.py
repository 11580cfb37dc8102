"""OCCT faces and curves as arrays: B-spline conversion of faces, parameter curves, topology
counts. Shared by the B-rep reader (:mod:`.brep`) and the file readers (:mod:`.exchange`)."""
from __future__ import annotations

from typing import Any

import numpy as np

from OCP.BRep import BRep_Tool
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace, BRepBuilderAPI_NurbsConvert
from OCP.BRepGProp import BRepGProp
from OCP.BRepTools import BRepTools
from OCP.Geom import Geom_BSplineSurface
from OCP.GProp import GProp_GProps
from OCP.Geom import Geom_TrimmedCurve
from OCP.Geom2d import Geom2d_TrimmedCurve
from OCP.Geom2dConvert import Geom2dConvert
from OCP.GeomConvert import GeomConvert
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_REVERSED, TopAbs_SHELL, TopAbs_SOLID, TopAbs_VERTEX, TopAbs_WIRE
from OCP.TopExp import TopExp, TopExp_Explorer
from OCP.TopoDS import TopoDS, TopoDS_Shape

from .._typing import FloatArray
from ..errors import InvalidInputError
from .failures import OCCT_FAILURES

__all__ = ["explore", "count", "face_area", "bspline_arrays", "face_bspline", "oriented_arrays", "face_to_arrays",
           "curve_arrays", "euler_genus", "flip_u"]


def explore(shape: TopoDS_Shape, kind: Any, avoid: Any = None) -> list:
    cast = {TopAbs_FACE: TopoDS.Face_s, TopAbs_SHELL: TopoDS.Shell_s, TopAbs_SOLID: TopoDS.Solid_s}[kind]
    exp = TopExp_Explorer(shape, kind) if avoid is None else TopExp_Explorer(shape, kind, avoid)
    out = []
    while exp.More():
        out.append(cast(exp.Current()))
        exp.Next()
    return out


def count(shape: TopoDS_Shape, kind: Any) -> int:
    exp = TopExp_Explorer(shape, kind)
    n = 0
    while exp.More():
        n += 1
        exp.Next()
    return n


# ---------------------------------------------------------------------------- reading


def face_area(face: Any) -> float:
    props = GProp_GProps()
    BRepGProp.SurfaceProperties_s(face, props, 1e-9)
    return float(props.Mass())


def bspline_arrays(surf: Geom_BSplineSurface) -> tuple[FloatArray, FloatArray, FloatArray, int, int]:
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


def face_bspline(face: Any, where: str) -> tuple[Geom_BSplineSurface, bool]:
    """The face's surface as a non-periodic B-spline cut to its UV bounds, and whether the face
    is trimmed to less than that rectangle."""
    try:
        surf = BRep_Tool.Surface_s(face)
        if isinstance(surf, Geom_BSplineSurface):  # already converted (the faces of a converted solid)
            converted = face
        else:
            converted = TopoDS.Face_s(BRepBuilderAPI_NurbsConvert(face, True).Shape())
            surf = BRep_Tool.Surface_s(converted)
    except OCCT_FAILURES as err:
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
        a_face, a_full = face_area(converted), face_area(full.Face())
    except OCCT_FAILURES as err:
        raise InvalidInputError(f"{where} could not be converted to NURBS ({err})") from err
    if not a_full > 0:
        raise InvalidInputError(f"{where} has a degenerate underlying surface")
    return surf, not abs(a_face - a_full) <= 1e-6 * a_full


def oriented_arrays(surf: Geom_BSplineSurface, reversed_: bool) -> tuple[FloatArray, FloatArray, FloatArray, int, int]:
    net, ku, kv, pu, pv = bspline_arrays(surf)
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
    surf, trimmed = face_bspline(face, where)
    if trimmed:
        raise InvalidInputError(f"{where} is a trimmed face; read its shell with shape_to_surfaces")
    return oriented_arrays(surf, face.Orientation() == TopAbs_REVERSED)


# ---------------------------------------------------------------------------- trimmed B-reps


def curve_arrays(curve: Any, first: float, last: float, dim: int) -> tuple[FloatArray, FloatArray, int]:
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


def euler_genus(solid: Any) -> int:
    """Genus of a closed B-rep shell from V - E + sum over faces of (2 - wires); degenerate
    (pole) edges count as points."""
    from OCP.TopTools import TopTools_IndexedMapOfShape

    vmap, emap = TopTools_IndexedMapOfShape(), TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(solid, TopAbs_VERTEX, vmap)
    TopExp.MapShapes_s(solid, TopAbs_EDGE, emap)
    edges = sum(1 for i in range(1, emap.Extent() + 1) if not BRep_Tool.Degenerated_s(TopoDS.Edge_s(emap.FindKey(i))))
    chi = vmap.Extent() - edges
    for f in explore(solid, TopAbs_FACE):
        chi += 2 - count(f, TopAbs_WIRE)
    return max(0, (2 - chi) // 2)


def flip_u(curve: tuple[FloatArray, FloatArray, int], umap: float | None) -> tuple[FloatArray, FloatArray, int]:
    """A parameter-space curve of a reversed face: ``u -> umap - u`` (homogeneous)."""
    if umap is None:
        return curve
    cw, kv, p = curve
    cw = cw.copy()
    cw[:, 0] = umap * cw[:, 2] - cw[:, 0]
    return cw, kv, p
