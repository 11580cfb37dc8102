"""B-rep inputs: closed surfaces read from OCCT solids with trimmed faces.

A :class:`BrepSurface` is a :class:`~concavehull_nurbs.geometry.surface.ClosedSurface` whose
patches are the solid's NURBS-converted faces, each with its exact trim
(:class:`~concavehull_nurbs.geometry.trim.TrimRegion`), plus the solid's boundary edges
(:class:`~concavehull_nurbs.geometry.trim.EdgeCurve`) and the original solid itself. The
solvers see only the patches, trims and edges (numpy); the solid goes to the Booleans, the
classifier and the exports, and it is what meshing and rigid motions act on.
"""
from __future__ import annotations

from dataclasses import replace
from functools import cached_property
from typing import Any, Iterable, Sequence

import numpy as np

from OCP.BRep import BRep_Tool
from OCP.BRepBuilderAPI import BRepBuilderAPI_NurbsConvert
from OCP.BRepLib import BRepLib
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_REVERSED, TopAbs_SHELL
from OCP.TopExp import TopExp
from OCP.TopoDS import TopoDS

from .._typing import ArrayLike, FloatArray, IntArray, TolLike
from ..errors import GeometryKernelError, InvalidInputError
from ..geometry.surface import ClosedSurface, _close_multi_patch, _to_geomdl, affine_map
from ..geometry.validation import _check_size, _defect
from ..geometry.trim import EdgeCurve, TrimRegion
from ..tolerance import as_tolerance
from .failures import OCCT_FAILURES
from . import occ
from .faces import curve_arrays, euler_genus, explore, face_area, face_bspline, flip_u, oriented_arrays

__all__ = ["BrepSurface", "brep_surface"]

#: enclosed volume below which a solid counts as flat, relative to its size cubed
FLAT_VOLUME = 1e-12


class BrepSurface(ClosedSurface):
    """A closed surface bounded by the trimmed faces of an OCCT solid (STEP, IGES, cadquery).

    Attributes
    ----------
    brep : bytes
        The original solid (OCCT ``BinTools`` bytes); :func:`concavehull_nurbs.kernel.occ.shape_from_bytes`
        turns it back into a ``TopoDS_Shape``.
    edges : tuple of EdgeCurve
        The solid's non-degenerate edges (3D B-spline and its parameter curves on the faces).
    """

    @classmethod
    def from_faces(
        cls,
        patches: Iterable[tuple[ArrayLike, ArrayLike, ArrayLike, int, int]],
        *,
        trims: Sequence[TrimRegion | None],
        edges: Sequence[EdgeCurve],
        brep: bytes,
        volume: float,
        area: float | None = None,
        genus: int = 0,
        name: str | None = None,
        tol: TolLike = None,
        kind: str = "brep",
    ) -> "BrepSurface":
        """Build from the faces of a validated solid.

        Parameters
        ----------
        patches : iterable of (ctrlw (nu, nv, 4), knots_u, knots_v, degree_u, degree_v)
            Homogeneous control nets of the faces' untrimmed surfaces, outward oriented.
        trims : sequence of TrimRegion or None
            One per patch (None: the whole parameter rectangle).
        edges : sequence of EdgeCurve
        brep : bytes
            The solid.
        volume, area : float
            Measured on the solid (OCCT).
        genus : int
            From the B-rep's Euler characteristic.

        The patches are taken as watertight along their edges (checked on the B-rep), not
        along their parameter rectangles.
        """
        datas = cls._validated(patches, True)
        trims = list(trims)
        if len(trims) != len(datas):
            raise ValueError("a B-rep surface needs one trim entry per patch")
        self = cls.__new__(cls)
        t = as_tolerance(tol)
        allpts = np.concatenate([(cw[..., :3] / cw[..., 3:4]).reshape(-1, 3) for cw, *_ in datas])
        size = float(np.linalg.norm(allpts.max(axis=0) - allpts.min(axis=0)))
        if size <= 0:
            raise _defect("the surface is degenerate: all control points coincide")
        _check_size(size, t)
        if not (np.isfinite(volume) and volume > FLAT_VOLUME * size**3):
            raise _defect("the surface encloses no volume (it is flat or folded onto itself)")
        patches_ = _close_multi_patch(datas, max(t.linear, t.closure * size), strict=False)
        self.name = name
        self.kind = kind
        self.spec = None
        self.tolerance = t
        self._data = [replace(p, trim=tr) for p, tr in zip(patches_, trims)]
        self.genus = int(genus or 0)
        self._volume = float(volume)
        self._edges = tuple(edges)
        self._brep = bytes(brep)
        if area is not None:
            self.__dict__["area"] = float(area)
        self._patches = tuple(_to_geomdl(p) for p in self._data)
        return self

    @property
    def edges(self) -> tuple[EdgeCurve, ...]:
        """Boundary edges of the trimmed faces."""
        return self._edges

    @property
    def brep(self) -> bytes:
        """The original solid as OCCT ``BinTools`` bytes."""
        return self._brep

    @cached_property
    def bounding_box(self) -> FloatArray:
        """(2, 3) float: ``[lo, hi]``, OCCT's optimal box of the trimmed solid, grown by its
        edge and face tolerances (so it contains the solid)."""
        return occ.tight_bounding_box(occ.shape_from_bytes(self.brep))

    @property
    def shape(self):
        """The original solid as a ``cadquery.Solid`` (its exact faces, as read)."""
        import cadquery as cq

        return cq.Shape.cast(occ.shape_from_bytes(self.brep))

    def tessellate(self, n: int = 24) -> tuple[FloatArray, IntArray]:
        """An OCCT mesh of the solid, of about the density of an ``n x n`` grid per face.

        Returns
        -------
        vertices : (m, 3) float
        faces : (k, 3) int
        """
        box = self.control_box
        shape = occ.shape_from_bytes(self.brep)
        v, f, _ = occ.triangulate(shape, deflection=float(np.linalg.norm(box[1] - box[0])) / (4.0 * n), angle=0.3)
        return v, f

    def transformed(self, matrix: ArrayLike | None = None, translation: ArrayLike | None = None) -> "BrepSurface":
        """The image under ``x -> matrix @ x + translation``: the solid transformed by OCCT and
        read again (its faces re-converted and re-trimmed)."""
        m, t = affine_map(matrix, translation)
        shape = occ.transform_shape(occ.shape_from_bytes(self.brep), m, t)
        out = brep_surface(explore(shape, TopAbs_SHELL)[0], 0, None, self.tolerance)
        out.name = self.name
        for key in ("source_unit", "unit_scale", "sewing_tolerance"):
            if key in self.__dict__:
                setattr(out, key, self.__dict__[key])
        return out


def brep_surface(shell: Any, index: int, source: str | None, tol: TolLike) -> "BrepSurface":
    """A closed shell with trimmed faces: patches, trims in parameter space, boundary edges."""
    from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape, TopTools_IndexedMapOfShape


    where = f"shell {index}"
    try:
        original, volume = occ.solid_with_volume(TopoDS.Shell_s(shell), label=where, eps=1e-12)
        # one conversion of the whole solid: faces, edges and their parameter-space curves
        # then all refer to the same (B-spline) geometry; the original solid (exact analytic
        # surfaces where it has them) is kept for volume, area and the Boolean stage
        solid = TopoDS.Solid_s(BRepBuilderAPI_NurbsConvert(original, True).Shape())
        # every edge needs its 3D curve (some files carry only the curves on the faces): the
        # solver's exclusions next to trims and creases rely on all edges being solved
        BRepLib.BuildCurves3d_s(solid)
    except GeometryKernelError as err:
        raise InvalidInputError(f"{where}: {err}", surface=index, source=source) from err
    except OCCT_FAILURES as err:
        raise InvalidInputError(f"{where} could not be converted to NURBS ({err})", surface=index, source=source) from err
    fmap = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(solid, TopAbs_FACE, fmap)
    faces = [TopoDS.Face_s(fmap.FindKey(i)) for i in range(1, fmap.Extent() + 1)]
    patches, trims, umaps = [], [], []
    try:
        for k, f in enumerate(faces):
            surf, trimmed = face_bspline(f, f"face {k} of {where}")
            rev = f.Orientation() == TopAbs_REVERSED
            arrays = oriented_arrays(surf, rev)
            patches.append(arrays)
            ku = arrays[1]
            umaps.append(float(ku[0] + ku[-1]) if rev else None)
            if not trimmed:
                trims.append(None)
                continue
            curves = []
            for edge in occ.shapes_of(f, TopAbs_EDGE):
                c2d, first, last = BRep_Tool.CurveOnSurface_s(edge, f, 0.0, 0.0), *BRep_Tool.Range_s(edge, f)
                curves.append(flip_u(curve_arrays(c2d, first, last, 2), umaps[-1]))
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
            cw, kv, p = curve_arrays(c3d, first, last, 3)
            on_faces = []
            for anc in ancestors.FindFromIndex(i):
                fi = fmap.FindIndex(anc) - 1
                if fi < 0 or any(fi == g for g, _ in on_faces):
                    continue
                face = faces[fi]
                c2d = BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 0.0)
                f0, f1 = BRep_Tool.Range_s(edge, face)
                on_faces.append((fi, flip_u(curve_arrays(c2d, f0, f1, 2), umaps[fi])))
            if on_faces:
                edges.append(EdgeCurve(cw, kv, p, on_faces))
        area = float(sum(face_area(f) for f in occ.shapes_of(original, TopAbs_FACE)))
        genus = euler_genus(solid)
        brep = occ.shape_to_bytes(original)
    except InvalidInputError as err:
        raise err.located(surface=index, source=source) from err
    except (*OCCT_FAILURES, ValueError) as err:
        raise InvalidInputError(f"{where}: a trimmed face could not be converted ({err})", surface=index, source=source) from err
    try:
        return BrepSurface.from_faces(
            patches, tol=tol, name=None, genus=genus, trims=trims, edges=edges, brep=brep, volume=volume, area=area,
        )
    except InvalidInputError as err:
        raise InvalidInputError(f"{where}: {err.defect}", surface=index, source=source) from err
