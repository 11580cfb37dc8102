"""The OCCT bridge: every OCP call of the kernel's geometry stages goes through this module.

NURBS patches become ``Geom_BSplineSurface`` faces, closed surfaces become validated solids,
and OCCT failures are wrapped into :class:`GeometryKernelError`.
"""
from __future__ import annotations

from typing import Iterable, Sequence

import numpy as np
from numpy.typing import NDArray

from OCP.BRep import BRep_Builder
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeSolid, BRepBuilderAPI_Sewing
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.BRepGProp import BRepGProp
from OCP.Geom import Geom_BSplineSurface
from OCP.GProp import GProp_GProps
from OCP.gp import gp_Pnt
from OCP.ShapeFix import ShapeFix_Solid
from OCP.Standard import Standard_Failure
from OCP.TColgp import TColgp_Array2OfPnt
from OCP.TColStd import TColStd_Array1OfInteger, TColStd_Array1OfReal, TColStd_Array2OfReal
from OCP.TopAbs import TopAbs_FACE, TopAbs_SHELL, TopAbs_SOLID
from OCP.TopExp import TopExp_Explorer
from OCP.TopoDS import TopoDS, TopoDS_Compound, TopoDS_Shape, TopoDS_Shell, TopoDS_Solid

from .errors import GeometryKernelError
from .surface import ClosedSurface, PatchData

__all__ = [
    "patch_to_bspline",
    "surface_to_faces",
    "surface_to_solid",
    "solid_volume",
    "is_valid",
    "shapes_of",
    "compound",
]

FloatArray = NDArray[np.float64]


def _knots_and_mults(knots: FloatArray) -> tuple[TColStd_Array1OfReal, TColStd_Array1OfInteger]:
    values, counts = np.unique(knots, return_counts=True)
    k = TColStd_Array1OfReal(1, len(values))
    m = TColStd_Array1OfInteger(1, len(values))
    for i, (v, c) in enumerate(zip(values, counts), start=1):
        k.SetValue(i, float(v))
        m.SetValue(i, int(c))
    return k, m


def patch_to_bspline(patch: PatchData) -> Geom_BSplineSurface:
    """The exact ``Geom_BSplineSurface`` of one patch (rational when weights differ)."""
    pts = patch.points
    w = patch.weights
    nu, nv = w.shape
    poles = TColgp_Array2OfPnt(1, nu, 1, nv)
    weights = TColStd_Array2OfReal(1, nu, 1, nv)
    for i in range(nu):
        for j in range(nv):
            x, y, z = pts[i, j]
            poles.SetValue(i + 1, j + 1, gp_Pnt(float(x), float(y), float(z)))
            weights.SetValue(i + 1, j + 1, float(w[i, j]))
    uk, um = _knots_and_mults(patch.knots_u)
    vk, vm = _knots_and_mults(patch.knots_v)
    try:
        if np.allclose(w, w.flat[0], rtol=0, atol=0):
            return Geom_BSplineSurface(poles, uk, vk, um, vm, patch.degree_u, patch.degree_v)
        return Geom_BSplineSurface(poles, weights, uk, vk, um, vm, patch.degree_u, patch.degree_v)
    except Standard_Failure as err:
        raise GeometryKernelError(f"OCCT rejected a NURBS patch: {err}") from err


def surface_to_faces(surface: ClosedSurface, *, tol: float = 1e-7) -> list:
    """One untrimmed ``TopoDS_Face`` per patch."""
    faces = []
    for p in surface.data:
        maker = BRepBuilderAPI_MakeFace(patch_to_bspline(p), tol)
        if not maker.IsDone():
            raise GeometryKernelError(f"OCCT could not make a face of {surface.label}")
        faces.append(maker.Face())
    return faces


def shapes_of(shape: TopoDS_Shape, kind) -> list:
    """Sub-shapes of one kind (``TopAbs_FACE``, ``TopAbs_SHELL``, ``TopAbs_SOLID``...)."""
    cast = {TopAbs_FACE: TopoDS.Face_s, TopAbs_SHELL: TopoDS.Shell_s, TopAbs_SOLID: TopoDS.Solid_s}.get(kind)
    out = []
    exp = TopExp_Explorer(shape, kind)
    while exp.More():
        cur = exp.Current()
        out.append(cast(cur) if cast else cur)
        exp.Next()
    return out


def is_valid(shape: TopoDS_Shape) -> bool:
    """``BRepCheck_Analyzer`` verdict."""
    return bool(BRepCheck_Analyzer(shape).IsValid())


def solid_volume(shape: TopoDS_Shape) -> float:
    """Volume with ``eps = 1e-9`` (the default is ~1% off on rational surfaces)."""
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(shape, props, 1e-9)
    return float(props.Mass())


def surface_to_solid(surface: ClosedSurface, *, tol: float = 1e-7) -> TopoDS_Solid:
    """A validated OCCT solid bounded by the closed surface.

    Faces are sewn into a shell (built explicitly when sewing returns a lone face), made into a
    solid, fixed with ``ShapeFix_Solid`` and checked with ``BRepCheck_Analyzer``.

    Raises
    ------
    GeometryKernelError
        When OCCT cannot make a valid solid of positive volume.
    """
    try:
        faces = surface_to_faces(surface, tol=tol)
        sewing = BRepBuilderAPI_Sewing(max(tol, 1e-6 * _size(surface)))
        for f in faces:
            sewing.Add(f)
        sewing.Perform()
        sewed = sewing.SewedShape()
        shells = shapes_of(sewed, TopAbs_SHELL)
        if shells:
            shell = shells[0]
        else:
            shell = TopoDS_Shell()
            builder = BRep_Builder()
            builder.MakeShell(shell)
            for f in shapes_of(sewed, TopAbs_FACE):
                builder.Add(shell, f)
            shell.Closed(True)
        maker = BRepBuilderAPI_MakeSolid(shell)
        if not maker.IsDone():
            raise GeometryKernelError(f"OCCT could not make a solid of {surface.label}")
        fixer = ShapeFix_Solid(maker.Solid())
        fixer.Perform()
        solids = shapes_of(fixer.Solid(), TopAbs_SOLID)
    except Standard_Failure as err:
        raise GeometryKernelError(f"OCCT failed on {surface.label}: {err}") from err
    if len(solids) != 1:
        raise GeometryKernelError(f"OCCT made {len(solids)} solids of {surface.label}, expected 1")
    solid = solids[0]
    if not is_valid(solid):
        raise GeometryKernelError(f"OCCT reports the solid of {surface.label} as invalid")
    vol = solid_volume(solid)
    if not vol > 0:
        raise GeometryKernelError(f"the solid of {surface.label} has non-positive volume {vol:g}")
    return solid


def compound(shapes: Iterable[TopoDS_Shape]) -> TopoDS_Compound:
    """A compound of shapes."""
    comp = TopoDS_Compound()
    builder = BRep_Builder()
    builder.MakeCompound(comp)
    for s in shapes:
        builder.Add(comp, s)
    return comp


def _size(surface: ClosedSurface) -> float:
    box = surface.bounding_box
    return float(np.linalg.norm(box[1] - box[0]))
