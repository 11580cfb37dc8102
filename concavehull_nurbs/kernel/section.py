"""Section views: a solid cut by a plane, meshed with its cut faces marked.

The half-space on the positive side of the plane (the side the normal points to) is removed
with ``BRepAlgoAPI_Cut`` (a large box stands for the half-space, which Booleans handle more
robustly than an infinite solid); the remaining part is triangulated by ``BRepMesh``. The cut
faces are the faces of the result lying in the plane: a void-filled solid shows a filled void
as one solid cut face, a hollow one as a face with a hole.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
from numpy.typing import NDArray
from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt
from OCP.TopAbs import TopAbs_FACE, TopAbs_SOLID
from OCP.TopoDS import TopoDS_Shape

from .._typing import FloatArray
from ..errors import GeometryKernelError
from . import occ
from .failures import OCCT_FAILURES

__all__ = ["cut_by_plane", "section_mesh", "void_solids"]


def _unit(normal: Sequence[float]) -> FloatArray:
    n = np.asarray(normal, float).reshape(3)
    norm = float(np.linalg.norm(n))
    if not np.isfinite(norm) or norm <= 1e-300:
        raise GeometryKernelError("the section plane needs a non-zero normal")
    return n / norm


def cut_by_plane(shape: TopoDS_Shape, origin: Sequence[float], normal: Sequence[float], *, size: float) -> TopoDS_Shape:
    """The part of ``shape`` on the negative side of a plane.

    Parameters
    ----------
    shape : TopoDS_Shape
        A solid or a compound of solids.
    origin : (3,) float
        A point of the plane.
    normal : (3,) float
        Points to the removed half (need not be unit).
    size : float
        A length larger than the shape (the removed box extends ``2 * size`` from the origin).

    Returns
    -------
    TopoDS_Shape

    Raises
    ------
    GeometryKernelError
        When OCCT's cut fails.
    """
    n = _unit(normal)
    o = np.asarray(origin, float).reshape(3)
    x = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(n, x)
    half = 2.0 * float(size)
    corner = o - half * x - half * y
    frame = gp_Ax2(gp_Pnt(*map(float, corner)), gp_Dir(*map(float, n)), gp_Dir(*map(float, x)))
    box = BRepPrimAPI_MakeBox(frame, 2.0 * half, 2.0 * half, half).Shape()
    try:
        cut = BRepAlgoAPI_Cut(shape, box)
        ok = cut.IsDone()
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT could not cut the solid by the section plane: {err}") from err
    if not ok:
        raise GeometryKernelError("OCCT could not cut the solid by the section plane")
    return cut.Shape()


def section_mesh(
    shape: TopoDS_Shape, origin: Sequence[float], normal: Sequence[float], *, size: float, deflection: float
) -> tuple[FloatArray, NDArray[np.intp], NDArray[np.bool_]]:
    """Triangles of the part of ``shape`` behind a plane, and which of them lie in the plane.

    Parameters
    ----------
    shape : TopoDS_Shape
    origin, normal : (3,) float
        The plane (``normal`` towards the removed half).
    size : float
        A length larger than the shape.
    deflection : float
        Linear deflection of the mesh (model units).

    Returns
    -------
    vertices : (m, 3) float
    triangles : (k, 3) int
        Oriented outward.
    on_plane : (k,) bool
        Triangles of the cut faces.
    """
    cut = cut_by_plane(shape, origin, normal, size=size)
    if not occ.shapes_of(cut, TopAbs_FACE):
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.intp), np.zeros(0, dtype=bool)
    v, f, _ = occ.triangulate(cut, deflection=deflection, angle=0.3)
    n = _unit(normal)
    dist = np.abs((v - np.asarray(origin, float)) @ n)
    on_plane = np.all(dist[f] <= 1e-6 * float(size), axis=1) if len(f) else np.zeros(0, dtype=bool)
    return v, f, on_plane


def void_solids(shape: TopoDS_Shape) -> list:
    """The voids of a (not void-filled) union as solids: one per inner shell of its solids.

    Parameters
    ----------
    shape : TopoDS_Shape
        A solid or a compound of solids (a component's ``fused`` union).

    Returns
    -------
    list of TopoDS_Solid
        Positive-volume solids bounded by the inner shells (empty when there is no void).
    """
    out = []
    for piece in occ.shapes_of(shape, TopAbs_SOLID):
        shells = occ.shells_of(piece)
        if len(shells) < 2:
            continue
        outer = occ.outer_shell(piece)
        for k, shell in enumerate(shells):
            if not shell.IsSame(outer):
                out.append(occ.solid_from_shell(shell, label=f"inner shell {k}"))
    return out
