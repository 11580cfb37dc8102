"""Sewing loose faces into closed shells at a tolerance relative to the model's size.

IGES files written in surface mode hold faces that belong to no shell, and some STEP files
hold each face in a shell of its own; their edges coincide only to the writer's precision.
:func:`sew_faces` sews them with ``BRepBuilderAPI_Sewing`` at increasing tolerances, each a
fraction of the model's size (the diagonal of its bounding box): ``1e-7``, ``1e-6`` and
``tol.sewing`` (default ``1e-5``) times the size, then the linear tolerance ``tol.linear`` if
that is larger (so ``--tol`` can raise it). It stops at the first tolerance that leaves no
free edge. No tolerance is ever above half the shortest edge of the faces, so that two
distinct edges (or the two ends of one) are never merged.

Solids that touch along faces (a pin in a hole it fills, a bolt's head on a plate) have edges
where four faces meet, and sewing pairs them arbitrarily: a pin's shank and the hole's wall
become a closed shell of no volume, or a bracket and its bolt one shell touching itself.
:func:`touching_solids` then tells the solids apart (:func:`sew_faces` calls it).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepBndLib import BRepBndLib
from OCP.BRepBuilderAPI import BRepBuilderAPI_Sewing
from OCP.Bnd import Bnd_Box
from OCP.GCPnts import GCPnts_AbscissaPoint
from OCP.BRepAdaptor import BRepAdaptor_Curve
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_SHELL
from OCP.TopTools import TopTools_IndexedMapOfShape
from OCP.TopExp import TopExp
from OCP.TopoDS import TopoDS, TopoDS_Shell

from .._typing import TolLike
from ..errors import InvalidInputError
from ..tolerance import as_tolerance
from .faces import explore
from .failures import OCCT_FAILURES
from .occ import solid_volume

__all__ = ["SewingWarning", "Sewn", "model_size", "sewing_tolerances", "sew_faces", "touching_solids", "free_edges", "free_edge_gap"]


class SewingWarning(UserWarning):
    """Faces of a file were sewn into closed shells; the message names the tolerance."""

#: the first fractions of the model size tried, before ``Tolerance.sewing``
FIRST_STEPS = (1e-7, 1e-6)
#: largest edge tolerance of solids told apart, relative to the sewing tolerance
SPLIT_TOLERANCE = 10.0
#: most faces split into cells to tell touching solids apart (the split of the 62 faces of a
#: five-part assembly takes about a second)
SPLIT_FACES = 2000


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
    separated : bool
        Sewing joined solids that touch along faces; ``shells`` are those of the solids told
        apart by :func:`touching_solids`.
    """

    shells: list
    tolerance: float
    size: float
    faces: int
    free_edges: int
    separated: bool = False

    def message(self, source: str | None) -> str:
        """One line saying what was sewn, at which tolerance."""
        n = len(self.shells)
        closed = "closed " if self.free_edges == 0 else ""
        return (
            f"{source or 'the shape'}: {self.faces} face{'s' if self.faces != 1 else ''} sewn into "
            f"{n} {closed}shell{'s' if n != 1 else ''} at tolerance {self.tolerance:.3g} "
            f"({self.tolerance / self.size:.2g} of the model size {self.size:.6g})"
            + ("; solids touching along faces told apart" if self.separated else "")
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
        except OCCT_FAILURES:  # an edge without a 3D curve: its length is not needed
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
    except OCCT_FAILURES as err:
        raise InvalidInputError(f"OCCT could not sew the loose faces into shells ({err})", source=source) from err
    apart = touching_solids(shells, tolerance=used, size=size) if free == 0 and len(shells) > 1 else None
    if apart is not None:
        return Sewn(apart, used, size, len(faces), free, separated=True)
    return Sewn(shells, used, size, len(faces), free)


def _boxes(shapes: Sequence[Any], grow: float) -> list[tuple[float, ...]]:
    out = []
    for s in shapes:
        box = Bnd_Box()
        BRepBndLib.Add_s(s, box, False)
        box.Enlarge(grow)
        out.append(box.Get())
    return out


def _largest_edge_tolerance(shape: Any) -> float:
    emap = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_EDGE, emap)
    return max((BRep_Tool.Tolerance_s(TopoDS.Edge_s(emap.FindKey(i))) for i in range(1, emap.Extent() + 1)), default=0.0)


def touching_solids(shells: Sequence[Any], *, tolerance: float, size: float) -> list | None:
    """The shells of the solids that sewn shells touching along faces bound, or None.

    Sewing pairs the four faces at an edge where two solids touch arbitrarily. When it
    paired faces of two solids (a sewn shell of no volume, or one that touches itself: it
    holds both faces of a coinciding pair), the faces are split into the cells of space they
    bound (``BOPAlgo_MakerVolume``; coinciding faces become one face of two cells) and the
    cells that are solids are chosen from the outside in: a face piece that came from ``m``
    input faces (1, or 2 where solids touch) has ``m`` of its sides inside solids, and the
    outside is no solid. A gap enclosed between touching solids (a bolt's clearance under
    its head) is a cell that is no solid.

    Parameters
    ----------
    shells : sequence of TopoDS_Shell
        Closed sewn shells.
    tolerance : float
        The sewing tolerance (the fuzzy value of the split).
    size : float
        The model's size.

    Returns
    -------
    list of TopoDS_Shell or None
        The shells of the solids (each solid's shells, solids in the order OCCT gives the
        cells; copies sharing no face). None when the sewn shells are right as they are, or
        when the cells are not consistent, their edges are looser than ``SPLIT_TOLERANCE``
        times the sewing tolerance, or their volumes do not add up to the sewn shells' (then
        the sewn shells are kept). Files of more than ``SPLIT_FACES`` faces are not split.
    """
    from OCP.BOPAlgo import BOPAlgo_MakerVolume
    from OCP.BRepBuilderAPI import BRepBuilderAPI_Copy
    from OCP.TopAbs import TopAbs_SOLID
    from OCP.TopTools import TopTools_ListOfShape

    boxes = np.array(_boxes(shells, tolerance))  # (n, 6): lo, hi
    overlap = np.all((boxes[:, None, :3] <= boxes[None, :, 3:]) & (boxes[None, :, :3] <= boxes[:, None, 3:]), axis=2)
    np.fill_diagonal(overlap, False)
    volumes = [solid_volume(sh) for sh in shells]
    flat = [i for i, v in enumerate(volumes) if abs(v) <= 1e-9 * size ** 3]
    faces = [(f, i) for i, sh in enumerate(shells) for f in explore(sh, TopAbs_FACE)]
    if (not overlap.any() and not flat) or len(faces) > SPLIT_FACES:
        return None
    try:
        maker = BOPAlgo_MakerVolume()
        args = TopTools_ListOfShape()
        for f, _ in faces:
            args.Append(f)
        maker.SetArguments(args)
        maker.SetRunParallel(False)
        maker.SetNonDestructive(True)  # the sewn shells are kept when the split is refused
        maker.SetFuzzyValue(float(tolerance))
        maker.Perform()
        if maker.HasErrors():
            return None
        cells = explore(maker.Shape(), TopAbs_SOLID)
        # each face piece (indexed by OCCT, orientation aside): the cells on its sides, and
        # the sewn shells of the input faces it came from
        index = TopTools_IndexedMapOfShape()
        sides: list[list[int]] = []
        for c, cell in enumerate(cells):
            for f in explore(cell, TopAbs_FACE):
                k = index.Add(f) - 1
                if k == len(sides):
                    sides.append([])
                if c not in sides[k]:
                    sides[k].append(c)
        origins: list[list[int]] = [[] for _ in sides]
        for f, i in faces:
            for im in list(maker.Modified(f)) or ([] if maker.IsDeleted(f) else [f]):
                k = index.FindIndex(im) - 1
                if k >= 0:
                    origins[k].append(i)
    except OCCT_FAILURES:
        return None
    # sewing went wrong only where a piece of two coinciding faces lies on one sewn shell
    if not flat and not any(len(sh) == 2 and sh[0] == sh[1] for sh in origins):
        return None
    solid: list[int | None] = [None] * len(cells)
    pieces = [(cs, len(sh)) for cs, sh in zip(sides, origins)]
    if any(m not in (1, 2) or len(cs) not in (1, 2) for cs, m in pieces):
        return None
    changed = True
    while changed:  # from the outside in: x_a + x_b = m, the outside 0
        changed = False
        for cs, m in pieces:
            known = [solid[c] for c in cs]
            if len(cs) == 1 and known[0] is None:
                solid[cs[0]], changed = m, True
            elif len(cs) == 2 and (known[0] is None) != (known[1] is None):
                a, b = cs if known[0] is not None else cs[::-1]
                solid[b], changed = m - solid[a], True
    if any(x not in (0, 1) for x in solid):
        return None
    if any(sum(solid[c] for c in cs) != m for cs, m in pieces):
        return None
    chosen = [cell for c, cell in enumerate(cells) if solid[c]]
    # the split can build faces whose edges OCCT only bounds loosely (seen on IGES surfaces
    # of revolution: an edge of tolerance 9 on a part of size 143), whose areas and volumes
    # are then wrong: the solids must keep the sewing's precision and the sewn volume
    sewn_volume = sum(abs(v) for v in volumes)
    if not chosen or max(_largest_edge_tolerance(c) for c in chosen) > SPLIT_TOLERANCE * max(tolerance, 1e-7):
        return None
    if abs(sum(solid_volume(c) for c in chosen) - sewn_volume) > 1e-6 * sewn_volume:
        return None
    out = []
    for cell in chosen:
        out.extend(explore(BRepBuilderAPI_Copy(cell).Shape(), TopAbs_SHELL))
    return out


def free_edges(shell: Any, tol: float = 1e-7) -> list:
    """The edges of a shell that bound only one of its faces (``ShapeAnalysis_FreeBounds``)."""
    from OCP.ShapeAnalysis import ShapeAnalysis_FreeBounds
    from OCP.TopExp import TopExp_Explorer

    bounds = ShapeAnalysis_FreeBounds(shell, tol, False, False)
    edges = []
    for wires in (bounds.GetClosedWires(), bounds.GetOpenWires()):
        exp = TopExp_Explorer(wires, TopAbs_EDGE)
        while exp.More():
            edges.append(TopoDS.Edge_s(exp.Current()))
            exp.Next()
    return edges


def free_edge_gap(shell: Any, shells: Sequence[Any] = (), *, most: int = 64, samples: int = 9) -> float | None:
    """How far the free edges of a shell are from the other free edges: the largest distance
    from a point of one of its free edges to the nearest other free edge (of it or of
    ``shells``).

    A shell left open by a gap wider than the sewing tolerance has its free edges across the
    gap from other free edges (its own, or a face sewing left alone), so this is the gap's
    width; a shell missing a face has free edges around the hole, about an edge's length apart.

    Parameters
    ----------
    shell : TopoDS_Shell
    shells : sequence of TopoDS_Shell
        The other shells sewn with it.
    most : int
        More free edges than this in all: not measured.
    samples : int
        Points per free edge (inside it, not at its ends).

    Returns
    -------
    float or None
        None when the shell has no free edge, there is no other free edge, there are more
        than ``most``, or OCCT fails.
    """
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeVertex
    from OCP.BRepExtrema import BRepExtrema_DistShapeShape
    from OCP.TopoDS import TopoDS_Compound

    try:
        own = free_edges(shell)
        every = own + [e for sh in shells if not sh.IsSame(shell) for e in free_edges(sh)]
        if not own or len(every) < 2 or len(every) > most:
            return None
        gap = 0.0
        builder = BRep_Builder()
        for k, edge in enumerate(own):
            others = TopoDS_Compound()
            builder.MakeCompound(others)
            for j, e in enumerate(every):
                if j != k:
                    builder.Add(others, e)
            curve = BRepAdaptor_Curve(edge)
            a, b = curve.FirstParameter(), curve.LastParameter()
            for f in (np.arange(samples) + 0.5) / samples:
                point = BRepBuilderAPI_MakeVertex(curve.Value(a + f * (b - a))).Vertex()
                dist = BRepExtrema_DistShapeShape(point, others)
                if not dist.IsDone():
                    return None
                gap = max(gap, float(dist.Value()))
        return gap
    except OCCT_FAILURES:
        return None
