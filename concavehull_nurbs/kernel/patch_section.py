"""Where a surface patch meets a solid: the exact section curves, for the DRSP crossing test.

A :class:`FaceIndex` keeps the faces of one solid with their bounding boxes, so that a small
patch (a DRSP spanning one hole of a part with hundreds of faces) is cut only against the
faces whose box meets its own, and answers point-in-solid queries with one classifier built
once.

:func:`section_samples` intersects the patch's surface with the surfaces of those faces
(``GeomAPI_IntSS``; ``BRepAlgoAPI_Section`` where it fails), keeps the points of the section
curves lying on the trimmed faces, and returns them with their parameters on the patch and the
curves' tangents, so that the caller can tell a curve along the patch's boundary (which lies on
the surfaces by construction) from one across its interior, and a crossing from a touching
contact. The faces' surfaces, projectors and 2D classifiers are kept in the index, so a solid's
data is set up once for all the patches cut against it.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from OCP.Bnd import Bnd_Box
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve
from OCP.BRepAlgoAPI import BRepAlgoAPI_Section
from OCP.BRepBndLib import BRepBndLib
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace
from OCP.BRepClass3d import BRepClass3d_SolidClassifier
from OCP.BRepTools import BRepTools
from OCP.Geom import Geom_Plane, Geom_RectangularTrimmedSurface
from OCP.GeomLib import GeomLib_IsPlanarSurface
from OCP.GeomAPI import GeomAPI_IntSS
from OCP.BRepTopAdaptor import BRepTopAdaptor_FClass2d
from OCP.gp import gp_Pnt, gp_Pnt2d, gp_Vec
from OCP.ShapeAnalysis import ShapeAnalysis_Surface
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_IN, TopAbs_OUT
from OCP.TopoDS import TopoDS_Face, TopoDS_Shape

from .._typing import FloatArray
from ..errors import GeometryKernelError
from ..geometry.surface import PatchData
from .failures import OCCT_FAILURES
from . import occ

__all__ = ["FaceIndex", "SectionSamples", "interior_face", "section_samples"]

#: points taken on every section curve (its ends excluded)
LINE_SAMPLES = 33
#: parametric tolerance of the projections onto a face or the patch, and of the classification
#: of a point in a face's parameter domain
PROJECTION_TOL = 1e-9
#: distance (model units) under which a face's surface counts as planar for the intersection
PLANAR_TOL = 1e-9


def interior_face(patch: PatchData, margin: float, *, tol: float = 1e-7) -> TopoDS_Face:
    """The face of a patch over ``[0, 1]^2`` shrunk by ``margin`` on every side.

    Parameters
    ----------
    patch : PatchData
        A patch over ``[0, 1]^2`` (a DRSP).
    margin : float
        In ``[0, 0.5)``; 0 gives the whole patch.
    tol : float
        The face's tolerance.
    """
    if not 0.0 <= margin < 0.5:
        raise GeometryKernelError(f"a patch cannot be shrunk by {margin} of its parameter range")
    try:
        maker = BRepBuilderAPI_MakeFace(occ.patch_to_bspline(patch), margin, 1.0 - margin, margin, 1.0 - margin, tol)
        if not maker.IsDone():
            raise GeometryKernelError("OCCT could not make a face of a NURBS patch")
        return maker.Face()
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT could not make a face of a NURBS patch: {err}") from err


class FaceIndex:
    """The faces of a solid, their bounding boxes and a point classifier (built on first use).

    Parameters
    ----------
    solid : TopoDS_Shape
        A solid (or a compound of solids).
    """

    def __init__(self, solid: TopoDS_Shape) -> None:
        self.solid = solid
        self.faces: list[TopoDS_Face] = occ.shapes_of(solid, TopAbs_FACE)
        boxes = np.zeros((len(self.faces), 2, 3))
        try:
            for k, face in enumerate(self.faces):
                box = Bnd_Box()
                BRepBndLib.Add_s(face, box)  # contains the face (grown by its tolerance)
                x0, y0, z0, x1, y1, z1 = box.Get()
                boxes[k] = ((x0, y0, z0), (x1, y1, z1))
        except OCCT_FAILURES as err:
            raise GeometryKernelError(f"OCCT could not bound the faces of a solid: {err}") from err
        #: (n, 2, 3) float: lower and upper corners of every face's box
        self.boxes = boxes
        self._classifier: BRepClass3d_SolidClassifier | None = None
        self._surfaces: dict[int, object] = {}
        self._cutting: dict[int, object] = {}
        self._domains: dict[int, tuple[object, BRepTopAdaptor_FClass2d]] = {}

    def surface(self, k: int):
        """The underlying ``Geom_Surface`` of face ``k`` (with the face's location)."""
        if k not in self._surfaces:
            self._surfaces[k] = BRep_Tool.Surface_s(self.faces[k])
        return self._surfaces[k]

    def cutting_surface(self, k: int):
        """The surface face ``k`` is intersected with: its ``Geom_Plane`` when the surface is
        planar (a box's B-spline faces), which OCCT intersects faster and more robustly, else
        its own surface. Parameters on the face are always those of :meth:`surface`."""
        if k not in self._cutting:
            surf = self.surface(k)
            planar = GeomLib_IsPlanarSurface(surf, PLANAR_TOL)
            self._cutting[k] = Geom_Plane(planar.Plan()) if planar.IsPlanar() else surf
        return self._cutting[k]

    def on_face(self, k: int, point: gp_Pnt) -> bool:
        """Whether a point of face ``k``'s surface lies on the trimmed face (or its boundary)."""
        if k not in self._domains:
            self._domains[k] = (ShapeAnalysis_Surface(self.surface(k)), BRepTopAdaptor_FClass2d(self.faces[k], PROJECTION_TOL))
        projector, classifier = self._domains[k]
        uv = projector.ValueOfUV(point, PROJECTION_TOL)
        return classifier.Perform(gp_Pnt2d(uv.X(), uv.Y())) != TopAbs_OUT

    def near(self, lo: FloatArray, hi: FloatArray) -> list[int]:
        """Indices of the faces whose box meets the box ``[lo, hi]`` (both ``(3,)``)."""
        hit = np.all(self.boxes[:, 0] <= np.asarray(hi)[None], axis=1) & np.all(self.boxes[:, 1] >= np.asarray(lo)[None], axis=1)
        return [int(k) for k in np.flatnonzero(hit)]

    def states(self, points: FloatArray, *, tol: float, until_inside: bool = False) -> NDArray[np.int8]:
        """(m,) int8: 1 inside the solid, 0 on its boundary (within ``tol``), -1 outside.

        With ``until_inside``, the points after the first one inside are not classified (their
        states are left 0).
        """
        try:
            if self._classifier is None:
                self._classifier = BRepClass3d_SolidClassifier(self.solid)
            out = np.zeros(len(points), dtype=np.int8)
            for k, p in enumerate(np.asarray(points, float)):
                self._classifier.Perform(gp_Pnt(*map(float, p)), float(tol))
                state = self._classifier.State()
                out[k] = 1 if state == TopAbs_IN else (-1 if state == TopAbs_OUT else 0)
                if until_inside and out[k] == 1:
                    break
        except OCCT_FAILURES as err:
            raise GeometryKernelError(f"OCCT could not classify a point: {err}") from err
        return out

    def inside(self, points: FloatArray, *, tol: float) -> NDArray[np.bool_]:
        """(m,) bool: which of ``points (m, 3)`` lie strictly inside the solid."""
        return self.states(points, tol=tol) == 1

    def any_inside(self, points: FloatArray, *, tol: float) -> bool:
        """Whether one of ``points (m, 3)`` lies strictly inside the solid (classified in order,
        up to the first inside)."""
        return bool(np.any(self.states(points, tol=tol, until_inside=True) == 1))


class SectionSamples:
    """Points of the section curves of a patch with some faces.

    Attributes
    ----------
    points : (m, 3) float
        On the section curves, on the faces cut against.
    st : (m, 2) float
        Their parameters on the patch.
    tangents : (m, 3) float
        Unit tangents of the section curves there.
    edge : (m,) int
        The section curve each point belongs to.
    """

    def __init__(self, points: FloatArray, st: FloatArray, tangents: FloatArray, edge: NDArray[np.intp]) -> None:
        self.points, self.st, self.tangents, self.edge = points, st, tangents, edge

    def __len__(self) -> int:
        return len(self.points)


def _empty() -> SectionSamples:
    return SectionSamples(np.zeros((0, 3)), np.zeros((0, 2)), np.zeros((0, 3)), np.zeros(0, dtype=np.intp))


class _Collector:
    """Section points gathered curve by curve, with their parameters on the patch."""

    def __init__(self, patch_surface, gap: float) -> None:
        self.projector = ShapeAnalysis_Surface(patch_surface)
        self.gap = gap  # a projection farther than this from the point is searched again
        self.pts: list[tuple[float, float, float]] = []
        self.st: list[tuple[float, float]] = []
        self.tan: list[tuple[float, float, float]] = []
        self.which: list[int] = []
        self.curves = 0

    def add(self, p: gp_Pnt, d: gp_Vec, on_patch: tuple[float, float] | None = None) -> None:
        if on_patch is None:
            if self.which and self.which[-1] == self.curves:
                # along a curve: Newton from the previous point's parameters (OCCT's global
                # search again when that ends farther than ``gap`` from the point)
                uv = self.projector.NextValueOfUV(gp_Pnt2d(*self.st[-1]), p, PROJECTION_TOL, self.gap)
            else:
                uv = self.projector.ValueOfUV(p, PROJECTION_TOL)
            on_patch = (uv.X(), uv.Y())
        self.pts.append((p.X(), p.Y(), p.Z()))
        self.st.append(on_patch)
        self.tan.append((d.X(), d.Y(), d.Z()))
        self.which.append(self.curves)

    def result(self) -> SectionSamples:
        if not self.pts:
            return _empty()
        tan = np.array(self.tan, dtype=float)
        norm = np.linalg.norm(tan, axis=1, keepdims=True)
        tan = np.divide(tan, norm, out=np.zeros_like(tan), where=norm > 0)
        return SectionSamples(np.array(self.pts, float), np.array(self.st, float), tan, np.array(self.which, dtype=np.intp))


def _boolean_section(face: TopoDS_Face, other: TopoDS_Face, out: _Collector) -> None:
    """``BRepAlgoAPI_Section`` of the patch's face with one face, sampled into ``out``."""
    sec = BRepAlgoAPI_Section(face, other, False)
    sec.SetNonDestructive(True)  # ``other`` is a face of a cached input solid
    sec.ComputePCurveOn1(True)
    sec.Approximation(True)
    sec.Build()
    if not sec.IsDone():
        raise GeometryKernelError("OCCT could not intersect a DRSP with an input's faces")
    for edge in occ.shapes_of(sec.Shape(), TopAbs_EDGE):
        curve = BRepAdaptor_Curve(edge)
        a, b = curve.FirstParameter(), curve.LastParameter()
        pcurve = BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 0.0)
        pa, pb = BRep_Tool.Range_s(edge, face)
        for f in (np.arange(LINE_SAMPLES) + 0.5) / LINE_SAMPLES:
            p, d = gp_Pnt(), gp_Vec()
            curve.D1(float(a + f * (b - a)), p, d)
            uv = None
            if pcurve is not None:
                q = pcurve.Value(float(pa + f * (pb - pa)))
                uv = (q.X(), q.Y())
            out.add(p, d, uv)
        out.curves += 1


def section_samples(face: TopoDS_Face, index: FaceIndex, near: Sequence[int]) -> SectionSamples:
    """The section curves of a patch's face with some faces of a solid, sampled.

    The underlying surfaces are intersected (``GeomAPI_IntSS`` of the patch's surface over the
    face's parameter range with each face's surface), and the points of the curves are kept
    where they lie on the trimmed face (``BRepTopAdaptor_FClass2d``); where OCCT's surface
    intersection fails, the face is cut with ``BRepAlgoAPI_Section`` instead.

    Parameters
    ----------
    face : TopoDS_Face
        The patch (an untrimmed B-spline face, e.g. from :func:`interior_face`).
    index : FaceIndex
        The solid's faces.
    near : sequence of int
        The faces of ``index`` to cut against (for example ``index.near`` of the patch's box).

    Returns
    -------
    SectionSamples
        ``LINE_SAMPLES`` points per section curve, those on the faces.

    Raises
    ------
    GeometryKernelError
        When OCCT cannot intersect the shapes.
    """
    if not near:
        return _empty()
    try:
        surface = BRep_Tool.Surface_s(face)
        u0, u1, v0, v1 = BRepTools.UVBounds_s(face)
        trimmed = Geom_RectangularTrimmedSurface(surface, u0, u1, v0, v1)
        tol = max(BRep_Tool.Tolerance_s(face), 1e-7)
        out = _Collector(surface, 10.0 * tol)
        for j in near:
            other = index.faces[j]
            try:
                inter = GeomAPI_IntSS(trimmed, index.cutting_surface(j), tol)
            except OCCT_FAILURES:  # a degenerate point (StdFail_UndefinedDerivative)
                inter = None
            if inter is None or not inter.IsDone():
                _boolean_section(face, other, out)
                continue
            for i in range(1, inter.NbLines() + 1):
                curve = inter.Line(i)
                a, b = curve.FirstParameter(), curve.LastParameter()
                if not (np.isfinite(a) and np.isfinite(b)) or abs(a) > 1e50 or abs(b) > 1e50:
                    _boolean_section(face, other, out)  # an unbounded line: let the Boolean bound it
                    break
                for f in (np.arange(LINE_SAMPLES) + 0.5) / LINE_SAMPLES:
                    p, d = gp_Pnt(), gp_Vec()
                    curve.D1(float(a + f * (b - a)), p, d)
                    if index.on_face(j, p):
                        out.add(p, d)
                out.curves += 1
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT could not intersect a DRSP with an input's faces: {err}") from err
    return out.result()
