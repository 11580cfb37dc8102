"""Sewing loose faces into closed shells at a tolerance relative to the model's size.

IGES files written in surface mode hold faces that belong to no shell, and some STEP files
hold each face in a shell of its own; their edges coincide only to the writer's precision.
:func:`sew_faces` sews them with ``BRepBuilderAPI_Sewing`` at increasing tolerances, each a
fraction of the model's size (the diagonal of its bounding box): ``1e-7``, ``1e-6`` and
``tol.sewing`` (default ``1e-5``) times the size, then the linear tolerance ``tol.linear`` if
that is larger (so ``--tol`` can raise it). It stops at the first tolerance that leaves no
free edge. No tolerance is ever above half the shortest edge of the faces, so that two
distinct edges (or the two ends of one) are never merged.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepBndLib import BRepBndLib
from OCP.BRepBuilderAPI import BRepBuilderAPI_Sewing
from OCP.Bnd import Bnd_Box
from OCP.GCPnts import GCPnts_AbscissaPoint
from OCP.BRepAdaptor import BRepAdaptor_Curve
from OCP.Standard import Standard_Failure
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_SHELL
from OCP.TopTools import TopTools_IndexedMapOfShape
from OCP.TopExp import TopExp
from OCP.TopoDS import TopoDS, TopoDS_Shell

from .._typing import TolLike
from ..errors import InvalidInputError
from ..tolerance import as_tolerance
from .faces import explore

__all__ = ["SewingWarning", "Sewn", "model_size", "sewing_tolerances", "sew_faces"]


class SewingWarning(UserWarning):
    """Faces of a file were sewn into closed shells; the message names the tolerance."""

#: the first fractions of the model size tried, before ``Tolerance.sewing``
FIRST_STEPS = (1e-7, 1e-6)


@dataclass(frozen=True)
class Sewn:
    """The outcome of :func:`sew_faces`.

    Attributes
    ----------
    shells : list of TopoDS_Shell
        The sewn shells, then one one-face shell per face left alone.
    tolerance : float
        The sewing tolerance used (model units).
    size : float
        The model's size (diagonal of the faces' bounding box).
    faces : int
        How many faces were sewn.
    free_edges : int
        Free edges left (0: every shell is closed).
    """

    shells: list
    tolerance: float
    size: float
    faces: int
    free_edges: int

    def message(self, source: str | None) -> str:
        """One line saying what was sewn, at which tolerance."""
        n = len(self.shells)
        closed = "closed " if self.free_edges == 0 else ""
        return (
            f"{source or 'the shape'}: {self.faces} face{'s' if self.faces != 1 else ''} sewn into "
            f"{n} {closed}shell{'s' if n != 1 else ''} at tolerance {self.tolerance:.3g} "
            f"({self.tolerance / self.size:.2g} of the model size {self.size:.6g})"
        )


def model_size(shapes: Sequence[Any]) -> float:
    """The diagonal of the shapes' bounding box (OCCT's, without triangulation)."""
    box = Bnd_Box()
    for s in shapes:
        BRepBndLib.Add_s(s, box, False)
    if box.IsVoid():
        return 0.0
    x0, y0, z0, x1, y1, z1 = box.Get()
    return math.dist((x0, y0, z0), (x1, y1, z1))


def _shortest_edge(faces: Sequence[Any]) -> float:
    """Length of the shortest non-degenerate edge of the faces (inf when there is none)."""
    emap = TopTools_IndexedMapOfShape()
    for f in faces:
        TopExp.MapShapes_s(f, TopAbs_EDGE, emap)
    shortest = math.inf
    for i in range(1, emap.Extent() + 1):
        edge = TopoDS.Edge_s(emap.FindKey(i))
        if BRep_Tool.Degenerated_s(edge):
            continue
        try:
            length = GCPnts_AbscissaPoint.Length_s(BRepAdaptor_Curve(edge))
        except Standard_Failure:  # an edge without a 3D curve: its length is not needed
            continue
        if length > 0:
            shortest = min(shortest, length)
    return shortest


def sewing_tolerances(size: float, shortest_edge: float, tol: TolLike = None) -> list[float]:
    """The increasing sewing tolerances tried for a model of this size.

    Parameters
    ----------
    size : float
        The model's size.
    shortest_edge : float
        Length of its shortest edge: no tolerance is above half of it.
    tol : float or Tolerance, optional
        ``tol.sewing`` is the largest fraction of the size tried; ``tol.linear`` is tried
        last when it is larger.

    Returns
    -------
    list of float
        Distinct, increasing.
    """
    t = as_tolerance(tol)
    steps = [f * size for f in FIRST_STEPS if f < t.sewing] + [t.sewing * size]
    if t.linear > steps[-1]:
        steps.append(t.linear)
    cap = 0.5 * shortest_edge
    return sorted({min(s, cap) for s in steps if s > 0})


def _one_face_shell(face: Any) -> TopoDS_Shell:
    shell = TopoDS_Shell()
    builder = BRep_Builder()
    builder.MakeShell(shell)
    builder.Add(shell, face)
    return shell


def _sew_at(faces: Sequence[Any], tolerance: float) -> tuple[list, int]:
    sewing = BRepBuilderAPI_Sewing(tolerance)
    for f in faces:
        sewing.Add(f)
    sewing.Perform()
    sewed = sewing.SewedShape()
    shells = explore(sewed, TopAbs_SHELL)
    shells.extend(_one_face_shell(f) for f in explore(sewed, TopAbs_FACE, TopAbs_SHELL))
    return shells, int(sewing.NbFreeEdges())


def sew_faces(faces: Sequence[Any], *, size: float, tol: TolLike = None, source: str | None = None) -> Sewn:
    """Sew faces into shells at the smallest tolerance of :func:`sewing_tolerances` that
    leaves no free edge (or, when none does, at the largest).

    Parameters
    ----------
    faces : sequence of TopoDS_Face
    size : float
        The model's size (:func:`model_size`).
    tol : float or Tolerance, optional
    source : str, optional
        File name for messages.

    Raises
    ------
    InvalidInputError
        When OCCT fails while sewing.
    """
    steps = sewing_tolerances(size, _shortest_edge(faces), tol)
    shells: list = []
    free = -1
    used = steps[0]
    try:
        for used in steps:
            shells, free = _sew_at(faces, used)
            if free == 0:
                break
    except Standard_Failure as err:
        raise InvalidInputError(f"OCCT could not sew the loose faces into shells ({err})", source=source) from err
    return Sewn(shells, used, size, len(faces), free)
