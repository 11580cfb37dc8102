"""Hole rims of a B-rep solid, found from its own topology (OCCT side).

A handle of a solid is spanned across a *rim*: a closed chain of the solid's edges that goes
once around the hole. Rims are found and told apart by the topology of the B-rep, with no
probe of the solid near the hole:

1. **Chain space.** Every non-degenerate edge is one coordinate of a vector space over GF(2)
   (edge sets, XOR as sum). The boundary of a face is the set of its edges counted mod 2, so a
   seam edge (used twice by its face) drops out.
2. **Candidates.** Closed edge chains of the boundary of single faces and of *smooth regions*
   (faces joined across edges where their normals agree, e.g. the quarters of a plane or of a
   cylinder split by a CAD writer): each connected component of such a boundary is one
   candidate, whatever the number of edges (split circles, seams, rims of several arcs);
   closed seam edges are candidates as well. The solid is first merged with
   ``ShapeUpgrade_UnifySameDomain`` (faces of one surface split by the writer become one).
3. **Homology.** A candidate in the span of the face boundaries bounds a piece of the surface
   (an outer outline, a blind hole's rim): it goes around no handle. Two candidates go around
   the same hole when their sum is in that span (the top and bottom rims of a through hole
   cobound the hole's wall). Exact, by Gaussian elimination over GF(2).
4. **Outside.** A loop on the surface bounds a disc outside the solid (a rim) or inside it (a
   cross-section of a ring). The rims are the loops whose linking number with every candidate
   pushed slightly into the solid is 0; a cross-section links the rims pushed in once. The
   linking number is an integer computed exactly for polygons (Gauss integral as a sum of
   solid angles) and rounded.
5. **Selection.** Candidates passing 4 are taken shortest first (ties by their centroid)
   while independent of the face boundaries and of the rims already taken, until there are
   ``genus`` of them: one rim per handle.

The loops returned are polylines ordered along the chain (an Euler circuit of its edges).

:func:`cut_regions` splits a shell into the regions its faces make when joined across every
edge but given ones (a union's outer shell cut along its intersection edges: the pieces of the
inputs' surfaces whose graph gives the handles' cycles of loops).
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve
from OCP.BRepGProp import BRepGProp_Face
from OCP.GCPnts import GCPnts_QuasiUniformDeflection
from OCP.gp import gp_Pnt, gp_Vec
from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_FORWARD, TopAbs_VERTEX
from OCP.TopExp import TopExp, TopExp_Explorer
from OCP.TopoDS import TopoDS, TopoDS_Shape
from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape, TopTools_IndexedMapOfShape

from ..errors import GeometryKernelError
from .failures import OCCT_FAILURES

__all__ = ["BrepLoop", "hole_rims", "rim_points", "linking_number", "iso_loops", "section_loops", "cut_regions"]

FloatArray = NDArray[np.float64]

#: Angle (radians) under which two faces meeting along an edge belong to one smooth region.
SMOOTH_ANGLE = 1e-3
#: Depth, relative to the solid's size, of the inward copies used for linking numbers.
PUSH_DEPTH = 1e-3
#: Most points per region returned by :func:`cut_regions`.
REGION_POINTS = 64
#: Chord deflection, relative to the rim's length, of the polylines of the rims returned (a
#: DRSP is fitted through them: they stay within this of the solid's edges)
RIM_DEFLECTION = 1e-6
#: Most points per edge of a returned rim
RIM_POINTS = 4096
#: Iso-parameter loops per periodic face and direction, and points per loop (:func:`iso_loops`)
ISO_LOOPS, ISO_SAMPLES = 65, 257



def _curve_samples(curve: BRepAdaptor_Curve, deflection: float, *, fallback: int, most: int | None = None,
                   least: int | None = None) -> tuple[FloatArray, FloatArray]:
    """Parameters ``(n,)`` and points ``(n, 3)`` along an edge's curve, at most ``deflection``
    from its chords (``GCPnts_QuasiUniformDeflection``, ends included), or ``fallback`` uniform
    parameters; uniform with ``most`` / ``least`` points when there would be more / fewer."""
    a, b = curve.FirstParameter(), curve.LastParameter()
    sampler = GCPnts_QuasiUniformDeflection(curve, deflection, a, b)
    if sampler.IsDone() and sampler.NbPoints() >= 2:
        t = np.array([sampler.Parameter(i + 1) for i in range(sampler.NbPoints())])
    else:  # pragma: no cover - OCCT samples every curve it can evaluate
        t = np.linspace(a, b, fallback)
    t = np.unique(np.concatenate([[a], t, [b]]))
    if most is not None and len(t) > most:
        t = np.linspace(a, b, most)
    if least is not None and len(t) < least:
        t = np.linspace(a, b, least)
    return t, np.array([[q.X(), q.Y(), q.Z()] for q in (curve.Value(float(x)) for x in t)])

class BrepLoop:
    """A closed chain of B-rep edges.

    Attributes
    ----------
    edges : frozenset of int
        Indices of its edges (in the order of :func:`hole_rims`' edge map).
    points : (n, 3) float
        The loop as a polyline along the chain (first point not repeated).
    length : float
    """

    def __init__(self, edges: frozenset[int], points: FloatArray) -> None:
        self.edges = edges
        self.points = points
        closed = np.vstack([points, points[:1]])
        self.length = float(np.sum(np.linalg.norm(np.diff(closed, axis=0), axis=1)))

    @property
    def mask(self) -> int:
        """The loop as a GF(2) vector (bit ``k`` set for edge ``k``)."""
        out = 0
        for e in self.edges:
            out |= 1 << e
        return out


def linking_number(a: FloatArray, b: FloatArray) -> float:
    """Gauss linking number of two disjoint closed polygons (exact up to rounding).

    Parameters
    ----------
    a : (n, 3) float
    b : (m, 3) float
        Closed polygons, first vertex not repeated.

    Returns
    -------
    float
        Close to an integer when the polygons are disjoint.
    """
    p0, p1 = a, np.roll(a, -1, axis=0)
    out = 0.0
    for lo in range(0, len(b), 256):  # bounded memory: (n, 256) segment pairs at a time
        q0 = b[lo : lo + 256]
        q1 = np.roll(b, -1, axis=0)[lo : lo + 256]
        r13 = q0[None] - p0[:, None]
        r14 = q1[None] - p0[:, None]
        r23 = q0[None] - p1[:, None]
        r24 = q1[None] - p1[:, None]

        def unit(v):
            n = np.linalg.norm(v, axis=-1, keepdims=True)
            return np.divide(v, n, out=np.zeros_like(v), where=n > 0)

        n1 = unit(np.cross(r13, r14))
        n2 = unit(np.cross(r14, r24))
        n3 = unit(np.cross(r24, r23))
        n4 = unit(np.cross(r23, r13))
        dot = lambda u, v: np.clip(np.sum(u * v, axis=-1), -1.0, 1.0)  # noqa: E731
        omega = np.arcsin(dot(n1, n2)) + np.arcsin(dot(n2, n3)) + np.arcsin(dot(n3, n4)) + np.arcsin(dot(n4, n1))
        r12 = (p1 - p0)[:, None]
        r34 = (q1 - q0)[None]
        sign = np.sign(np.sum(np.cross(r34, r12) * r13, axis=-1))
        out += float(np.sum(omega * sign))
    return out / (4 * np.pi)


def _unify(shape: TopoDS_Shape) -> TopoDS_Shape:
    try:
        op = ShapeUpgrade_UnifySameDomain(shape, True, True, False)
        op.Build()
        out = op.Shape()
        return shape if out.IsNull() else out
    except OCCT_FAILURES:  # pragma: no cover - the original topology is as good a start
        return shape


def _reduce(vec: int, basis: dict[int, int]) -> int:
    """``vec`` reduced against a GF(2) echelon basis ``{leading bit: vector}``."""
    while vec:
        top = vec.bit_length() - 1
        row = basis.get(top)
        if row is None:
            return vec
        vec ^= row
    return 0


def _insert(vec: int, basis: dict[int, int]) -> bool:
    vec = _reduce(vec, basis)
    if vec:
        basis[vec.bit_length() - 1] = vec
    return bool(vec)


class _Brep:
    """Edges, vertices, faces and their incidences of one shape, with sampled edges."""

    def __init__(self, shape: TopoDS_Shape) -> None:
        from OCP.Bnd import Bnd_Box
        from OCP.BRepBndLib import BRepBndLib

        box = Bnd_Box()
        BRepBndLib.Add_s(shape, box)
        x0, y0, z0, x1, y1, z1 = box.Get()
        self.size = float(np.linalg.norm([x1 - x0, y1 - y0, z1 - z0]))
        fmap, emap, vmap = TopTools_IndexedMapOfShape(), TopTools_IndexedMapOfShape(), TopTools_IndexedMapOfShape()
        TopExp.MapShapes_s(shape, TopAbs_FACE, fmap)
        TopExp.MapShapes_s(shape, TopAbs_EDGE, emap)
        TopExp.MapShapes_s(shape, TopAbs_VERTEX, vmap)
        self.faces = [TopoDS.Face_s(fmap.FindKey(i)) for i in range(1, fmap.Extent() + 1)]
        self.edges, self.ends, self.params, self.points, self.lengths = [], [], [], [], []
        index: dict[int, int] = {}
        deflection = PUSH_DEPTH * self.size / 20
        on_faces = set()  # edges of faces (a compound may also hold loose edges and wires)
        for face in self.faces:
            exp = TopExp_Explorer(face, TopAbs_EDGE)
            while exp.More():
                on_faces.add(emap.FindIndex(exp.Current()))
                exp.Next()
        for i in range(1, emap.Extent() + 1):
            edge = TopoDS.Edge_s(emap.FindKey(i).Oriented(TopAbs_FORWARD))
            if BRep_Tool.Degenerated_s(edge) or i not in on_faces:
                continue
            index[i] = len(self.edges)
            self.edges.append(edge)
            v0 = vmap.FindIndex(TopExp.FirstVertex_s(edge)) - 1
            v1 = vmap.FindIndex(TopExp.LastVertex_s(edge)) - 1
            self.ends.append((v0, v1))
            t, pts = _curve_samples(BRepAdaptor_Curve(edge), deflection, fallback=33, least=9)
            self.params.append(t)
            self.points.append(pts)
            self.lengths.append(float(np.sum(np.linalg.norm(np.diff(self.points[-1], axis=0), axis=1))))
        # face boundaries mod 2 (seams cancel) and the faces of each edge
        self.boundary: list[int] = []
        self.edge_faces: list[list[int]] = [[] for _ in self.edges]
        self.seam = [False] * len(self.edges)
        for fi, face in enumerate(self.faces):
            vec = 0
            seen: dict[int, int] = {}
            exp = TopExp_Explorer(face, TopAbs_EDGE)
            while exp.More():
                k = index.get(emap.FindIndex(exp.Current()))
                if k is not None:
                    vec ^= 1 << k
                    seen[k] = seen.get(k, 0) + 1
                exp.Next()
            for k, count in seen.items():
                self.edge_faces[k].append(fi)
                if count > 1:
                    self.seam[k] = True
            self.boundary.append(vec)

    def fine_points(self, k: int, deflection: float) -> FloatArray:
        """(n, 3) samples of edge ``k`` with chord deflection ``deflection`` (ends included)."""
        return _curve_samples(BRepAdaptor_Curve(self.edges[k]), deflection, fallback=257, most=RIM_POINTS, least=9)[1]

    def normals(self, k: int, face: int, t: FloatArray) -> FloatArray:
        """(len(t), 3) unit outward normals of ``face`` at parameters ``t`` of edge ``k``."""
        edge, f = self.edges[k], self.faces[face]
        c2d, _, _ = BRep_Tool.CurveOnSurface_s(edge, f, 0.0, 0.0), *BRep_Tool.Range_s(edge, f)
        prop = BRepGProp_Face(f)
        out = np.zeros((len(t), 3))
        for i, s in enumerate(t):
            uv = c2d.Value(float(s))
            p, v = gp_Pnt(), gp_Vec()
            prop.Normal(uv.X(), uv.Y(), p, v)
            out[i] = (v.X(), v.Y(), v.Z())
        n = np.linalg.norm(out, axis=1, keepdims=True)
        return np.divide(out, n, out=np.zeros_like(out), where=n > 0)


def _smooth_regions(brep: _Brep) -> list[list[int]]:
    """Faces joined across edges where the two faces' normals agree (regions of > 1 face)."""
    parent = list(range(len(brep.faces)))

    def find(x: int) -> int:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for k, faces in enumerate(brep.edge_faces):
        if len(faces) != 2 or brep.seam[k]:
            continue
        t = brep.params[k]
        probe = np.quantile(t, [0.2, 0.5, 0.8])
        try:
            n0, n1 = brep.normals(k, faces[0], probe), brep.normals(k, faces[1], probe)
        except OCCT_FAILURES:  # pragma: no cover - an edge without its curve on a face
            continue
        if np.all(np.sum(n0 * n1, axis=1) >= np.cos(SMOOTH_ANGLE)):
            parent[find(faces[0])] = find(faces[1])
    groups: dict[int, list[int]] = {}
    for f in range(len(brep.faces)):
        groups.setdefault(find(f), []).append(f)
    return [g for g in groups.values() if len(g) > 1]


def _components(brep: _Brep, vec: int) -> list[frozenset[int]]:
    """Connected components (through shared vertices) of the edge set ``vec``."""
    edges = [k for k in range(vec.bit_length()) if vec >> k & 1]
    parent: dict[int, int] = {}

    def find(x: int) -> int:
        parent.setdefault(x, x)
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for k in edges:
        a, b = brep.ends[k]
        parent[find(a)] = find(b)
    out: dict[int, set[int]] = {}
    for k in edges:
        out.setdefault(find(brep.ends[k][0]), set()).add(k)
    return [frozenset(s) for s in out.values()]


def _is_circuit(brep: _Brep, edges: frozenset[int]) -> bool:
    """Whether the edges form one closed chain (connected, every vertex of even degree); a
    candidate made of two disjoint cycles (the wires of a face split where solids touched)
    is not a rim."""
    import networkx as nx

    graph = nx.MultiGraph()
    for k in edges:
        graph.add_edge(*brep.ends[k], key=k)
    return nx.is_eulerian(graph)


def _ordered(brep: _Brep, edges: frozenset[int], points: dict[int, FloatArray] | None = None) -> FloatArray:
    """The polyline of a closed chain, edges in circuit order (Euler circuit).

    ``points`` gives other samples of the edges (edge -> ``(n, 3)`` from its first vertex to
    its last) than ``brep.points``.
    """
    import networkx as nx

    graph = nx.MultiGraph()
    for k in sorted(edges):
        graph.add_edge(*brep.ends[k], key=k)
    start = brep.ends[min(edges)][0]
    pieces = []
    for u, v, k in nx.eulerian_circuit(graph, source=start, keys=True):
        pts = brep.points[k] if points is None else points[k]
        a, b = brep.ends[k]
        pieces.append(pts if (a, b) == (u, v) else pts[::-1])
    out = [pieces[0]] + [p[1:] for p in pieces[1:]]
    poly = np.vstack(out)
    return poly[:-1]


def _pushed_in(brep: _Brep, edges: frozenset[int], depth: float) -> FloatArray:
    """The loop of ``edges`` moved ``depth`` into the solid (against the faces' mean normal)."""
    import networkx as nx

    graph = nx.MultiGraph()
    for k in sorted(edges):
        graph.add_edge(*brep.ends[k], key=k)
    pieces = []
    for u, v, k in nx.eulerian_circuit(graph, source=brep.ends[min(edges)][0], keys=True):
        t = brep.params[k]
        normal = np.zeros((len(t), 3))
        for f in brep.edge_faces[k]:
            normal += brep.normals(k, f, t)
        n = np.linalg.norm(normal, axis=1, keepdims=True)
        normal = np.divide(normal, n, out=np.zeros_like(normal), where=n > 0)
        pts = brep.points[k] - depth * normal
        a, b = brep.ends[k]
        pieces.append(pts if (a, b) == (u, v) else pts[::-1])
    return np.vstack([pieces[0]] + [p[1:] for p in pieces[1:]])[:-1]


def _candidates(brep: _Brep) -> list[frozenset[int]]:
    sets: set[frozenset[int]] = set()
    regions = [[f] for f in range(len(brep.faces))] + _smooth_regions(brep)
    for region in regions:
        vec = 0
        for f in region:
            vec ^= brep.boundary[f]
        sets.update(_components(brep, vec))
    for k, (a, b) in enumerate(brep.ends):
        if brep.seam[k] and a == b:
            sets.add(frozenset([k]))
    return sorted(sets, key=lambda s: sorted(s))


def _tree_cycles(brep: _Brep, max_roots: int = 200) -> list[frozenset[int]]:
    """Fundamental cycles of shortest-path trees of the edge graph (Erickson-Whittlesey).

    For each root vertex (all of them, or ``max_roots`` spread over the vertex list), every
    edge outside the tree closes one cycle: tree path, edge, tree path back (edge sets XORed).
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    n = 1 + max(max(e) for e in brep.ends)
    lengths = brep.lengths
    best: dict[tuple[int, int], int] = {}
    for k, (a, b) in enumerate(brep.ends):
        if a == b:
            continue
        key = (min(a, b), max(a, b))
        if key not in best or lengths[k] < lengths[best[key]]:
            best[key] = k
    if not best:
        return []
    rows = [a for a, _ in best] + [b for _, b in best]
    cols = [b for _, b in best] + [a for a, _ in best]
    vals = [max(lengths[k], 1e-300) for k in best.values()] * 2
    graph = coo_matrix((vals, (rows, cols)), shape=(n, n)).tocsr()
    used = sorted({v for e in brep.ends for v in e})
    roots = used if len(used) <= max_roots else [used[i] for i in np.linspace(0, len(used) - 1, max_roots).astype(int)]
    _, pred = dijkstra(graph, directed=False, indices=roots, return_predecessors=True)
    out: set[frozenset[int]] = set()
    for r in range(len(roots)):

        def path(v: int) -> int:
            vec = 0
            while pred[r, v] >= 0:
                u = int(pred[r, v])
                vec ^= 1 << best[(min(u, v), max(u, v))]
                v = u
            return vec

        tree = {best[(min(int(pred[r, v]), v), max(int(pred[r, v]), v))] for v in range(n) if pred[r, v] >= 0}
        for k, (a, b) in enumerate(brep.ends):
            if k in tree:
                continue
            if pred[r, a] < 0 and a != roots[r]:
                continue  # another connected piece
            vec = path(a) ^ path(b) ^ (1 << k)
            if vec:
                out.add(frozenset(i for i in range(vec.bit_length()) if vec >> i & 1))
    return sorted(out, key=lambda s: sorted(s))


def hole_rims(shape: TopoDS_Shape, genus: int | None = None, *, unify: bool = True) -> list[BrepLoop]:
    """One rim per handle of a B-rep solid (see the module description).

    Parameters
    ----------
    shape : TopoDS_Shape
        A solid (or a compound of solids).
    genus : int, optional
        Stop after this many rims (default: every independent rim found).
    unify : bool
        Merge faces of one underlying surface first (``ShapeUpgrade_UnifySameDomain``).

    Returns
    -------
    list of BrepLoop
        Shortest first; their polylines lie on the solid's edges.

    Raises
    ------
    GeometryKernelError
        When OCCT fails on the shape.
    """
    if unify:
        merged = _rims(_unify(shape), genus)
        if genus is not None and len(merged) >= genus:
            return merged
        plain = _rims(shape, genus)  # merging can also lose edges (a split torus loses all)
        return merged if len(merged) >= len(plain) else plain
    return _rims(shape, genus)


def _rims(shape: TopoDS_Shape, genus: int | None) -> list[BrepLoop]:
    try:
        brep = _Brep(shape)
        if not brep.edges:
            return []
        faces: dict[int, int] = {}
        for vec in brep.boundary:
            _insert(vec, faces)
        faced = _candidates(brep)
        witnesses = _witnesses(brep, faces, faced + _tree_cycles(brep, max_roots=4))
        chosen = _select(brep, faces, faced, witnesses, genus)
        if genus is None or len(chosen) < genus:
            # rims that are no face's boundary (a torus split into quarters): cycles of the
            # edge graph
            chosen = _select(brep, faces, faced + _tree_cycles(brep), witnesses, genus)
        # the rims returned sampled finely (relative to their own length, not the solid's)
        fine = []
        for lp in chosen:
            pts = {k: brep.fine_points(k, RIM_DEFLECTION * lp.length) for k in lp.edges}
            fine.append(BrepLoop(lp.edges, _ordered(brep, lp.edges, pts)))
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT failed while reading the edges of a solid: {err}") from err
    return fine


def _mask(edges: frozenset[int]) -> int:
    out = 0
    for e in edges:
        out |= 1 << e
    return out


def _witnesses(brep: _Brep, faces: dict[int, int], pool: list[frozenset[int]]) -> list[FloatArray]:
    """Loops pushed into the solid, one per class of a GF(2) basis of the edge cycles' classes.

    A rim links none of them; a loop bounding inside the solid links the pushed-in rim of its
    handle. Shortest first, so the witnesses stay local.
    """
    span = dict(faces)
    out = []
    for edges in sorted(dict.fromkeys(pool), key=lambda e: (sum(brep.lengths[k] for k in e), sorted(e))):
        if _insert(_mask(edges), span):
            out.append(_pushed_in(brep, edges, PUSH_DEPTH * brep.size))
    return out


def _select(
    brep: _Brep, faces: dict[int, int], candidates: list[frozenset[int]], witnesses: list[FloatArray], genus: int | None
) -> list[BrepLoop]:
    """Steps 3 to 5 of the module description on a list of candidate edge sets."""
    loops = [BrepLoop(e, _ordered(brep, e)) for e in dict.fromkeys(candidates)
             if _reduce(_mask(e), faces) and _is_circuit(brep, e)]
    if not loops:
        return []
    grow = 2 * PUSH_DEPTH * brep.size
    wboxes = [(w.min(axis=0) - grow, w.max(axis=0) + grow) for w in witnesses]

    def outside(lp: BrepLoop) -> bool:
        lo, hi = lp.points.min(axis=0), lp.points.max(axis=0)
        for w, (lo2, hi2) in zip(witnesses, wboxes):
            if np.any(lo2 > hi) or np.any(hi2 < lo):
                continue  # disjoint boxes: not linked
            if abs(linking_number(lp.points, w)) >= 0.5:
                return False
        return True

    order = sorted(loops, key=lambda lp: (round(lp.length / brep.size, 9), *np.round(lp.points.mean(axis=0) / brep.size, 9)))
    chosen: list[BrepLoop] = []
    span = dict(faces)
    for lp in order:
        if genus is not None and len(chosen) >= genus:
            break
        if not _reduce(lp.mask, span):
            continue  # around a hole already taken
        if not outside(lp):
            continue
        _insert(lp.mask, span)
        chosen.append(lp)
    return chosen


def rim_points(shape: TopoDS_Shape, genus: int | None = None) -> list[FloatArray]:
    """The polylines of :func:`hole_rims` (``(n, 3)`` each)."""
    return [lp.points for lp in hole_rims(shape, genus)]



def iso_loops(shape: TopoDS_Shape, *, n: int = ISO_LOOPS, samples: int = ISO_SAMPLES) -> list[FloatArray]:
    """Closed iso-parameter curves of the faces of a solid, shortest first.

    A face whose surface is periodic in one parameter and covers the whole period (after
    ``ShapeUpgrade_UnifySameDomain``: a torus's faces merged into one) carries a closed curve
    at every value of the other parameter; ``n`` of them per face and direction, those lying on
    the trimmed face, are returned (ties in length by their centroids). They are the other
    loops around a handle when the rims (edge chains) give no spanning patch: the parallels of
    a torus whose only edge chain is its outer equator.

    Parameters
    ----------
    shape : TopoDS_Shape
    n : int
        Curves per face and periodic direction.
    samples : int
        Points per curve.

    Returns
    -------
    list of (samples - 1, 3) float
        Closed polylines (first point not repeated).
    """
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.BRepTools import BRepTools
    from OCP.BRepTopAdaptor import BRepTopAdaptor_FClass2d
    from OCP.gp import gp_Pnt2d
    from OCP.TopAbs import TopAbs_OUT

    out: list[tuple[float, tuple, FloatArray]] = []
    try:
        merged = _unify(shape)
        exp = TopExp_Explorer(merged, TopAbs_FACE)
        while exp.More():
            face = TopoDS.Face_s(exp.Current())
            exp.Next()
            surf = BRepAdaptor_Surface(face)
            u0, u1, v0, v1 = BRepTools.UVBounds_s(face)
            classifier = BRepTopAdaptor_FClass2d(face, 1e-9)
            for axis, periodic, period in ((0, surf.IsUPeriodic(), surf.UPeriod() if surf.IsUPeriodic() else 0.0),
                                           (1, surf.IsVPeriodic(), surf.VPeriod() if surf.IsVPeriodic() else 0.0)):
                lo, hi = (u0, u1) if axis == 0 else (v0, v1)
                olo, ohi = (v0, v1) if axis == 0 else (u0, u1)
                if not periodic or hi - lo < period * (1 - 1e-9):
                    continue
                run = np.linspace(lo, lo + period, samples)[:-1]
                for w in np.linspace(olo, ohi, n + 2)[1:-1]:
                    uv = [(r, w) if axis == 0 else (w, r) for r in run]
                    if any(classifier.Perform(gp_Pnt2d(float(a), float(b))) == TopAbs_OUT for a, b in uv):
                        continue
                    pts = np.array([[p.X(), p.Y(), p.Z()] for p in (surf.Value(float(a), float(b)) for a, b in uv)])
                    closed = np.vstack([pts, pts[:1]])
                    length = float(np.sum(np.linalg.norm(np.diff(closed, axis=0), axis=1)))
                    out.append((round(length, 9), tuple(np.round(pts.mean(axis=0), 9)), pts))
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT failed while reading the faces of a solid: {err}") from err
    out.sort(key=lambda e: (e[0], e[1]))
    return [e[2] for e in out]


def section_loops(
    shape: TopoDS_Shape, origin: FloatArray, normal: FloatArray, *, deflection: float, tol: float,
    faces: tuple[list, FloatArray] | None = None,
) -> list[FloatArray]:
    """Closed loops where a plane meets the boundary of a solid.

    The other loops around a handle when no patch over its rim clears the solid: the section of
    a through hole by a plane across it goes around the hole as its rims do, and its planar
    disc lies in the hole. Only the faces whose boxes reach the plane (within ``tol``) are cut,
    as a compound: a face wholly on one side adds no edge, and the faces cut keep the edges
    they share.

    Parameters
    ----------
    shape : TopoDS_Shape
        A solid.
    origin, normal : (3,) float
        A point of the plane and its normal.
    deflection : float
        Chord deflection of the polylines.
    tol : float
        Gap under which the section's edges are joined into wires, and a wire is closed.
    faces : (list of TopoDS_Face, (f, 6) float), optional
        The shape's :func:`~concavehull_nurbs.kernel.occ.face_boxes` (for several planes
        cutting one shape); default computed here.

    Returns
    -------
    list of (n, 3) float
        Closed polylines (first point not repeated), ordered along their wires; open chains
        (a plane touching the solid) are left out.
    """
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Section
    from OCP.BRepTools import BRepTools_WireExplorer
    from OCP.gp import gp_Dir, gp_Pln
    from OCP.ShapeAnalysis import ShapeAnalysis_FreeBounds
    from OCP.TopTools import TopTools_HSequenceOfShape

    from .occ import compound, face_boxes

    out: list[FloatArray] = []
    try:
        faces_all, boxes = face_boxes(shape) if faces is None else faces
        o, n = np.asarray(origin, float), np.asarray(normal, float)
        n = n / np.linalg.norm(n)
        # how far each box stays off the plane (negative: the plane passes through it)
        centre, half = 0.5 * (boxes[:, :3] + boxes[:, 3:]), 0.5 * (boxes[:, 3:] - boxes[:, :3])
        reach = np.abs((centre - o) @ n) - half @ np.abs(n)
        cut = np.flatnonzero(reach <= tol)
        if not len(cut):
            return []
        target = shape if len(cut) == len(faces_all) else compound([faces_all[k] for k in cut])
        plane = gp_Pln(gp_Pnt(*map(float, origin)), gp_Dir(*map(float, normal)))
        section = BRepAlgoAPI_Section(target, plane, False)
        section.SetNonDestructive(True)
        # OCCT's threads: the same edges, 1.4-1.7x faster on a gear's union (oriented boxes,
        # SetUseOBB, lose the edges of a plain block's section by a plane)
        section.SetRunParallel(True)
        section.Build()
        if not section.IsDone():
            return []
        edges = TopTools_HSequenceOfShape()
        exp = TopExp_Explorer(section.Shape(), TopAbs_EDGE)
        while exp.More():
            edges.Append(exp.Current())
            exp.Next()
        if edges.Length() == 0:
            return []
        wires = TopTools_HSequenceOfShape()
        ShapeAnalysis_FreeBounds.ConnectEdgesToWires_s(edges, float(tol), False, wires)
        for w in range(1, wires.Length() + 1):
            wire = TopoDS.Wire_s(wires.Value(w))
            pieces = []
            walk = BRepTools_WireExplorer(wire)
            while walk.More():
                pts = _curve_samples(BRepAdaptor_Curve(walk.Current()), deflection, fallback=65, most=RIM_POINTS)[1]
                pieces.append(pts if walk.Orientation() == TopAbs_FORWARD else pts[::-1])
                walk.Next()
            if not pieces:
                continue
            poly = np.vstack([pieces[0]] + [p[1:] for p in pieces[1:]])
            if len(poly) < 4 or np.linalg.norm(poly[0] - poly[-1]) > tol:
                continue  # an open chain
            out.append(poly[:-1])
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT failed while cutting a solid by a plane: {err}") from err
    return out


def cut_regions(
    shape: TopoDS_Shape, cuts: Sequence[TopoDS_Shape], *, deflection: float
) -> tuple[list[tuple[int, int] | None], list[FloatArray]]:
    """The faces of a shell (or solid) joined into regions across every edge but the ``cuts``.

    For a union's outer shell cut along its intersection edges, a region is one connected
    piece of one input's surface on the boundary: two intersection loops are joined by a path
    on that input outside the others exactly when they bound the same region.

    Parameters
    ----------
    shape : TopoDS_Shape
    cuts : sequence of TopoDS_Edge
        Edges the regions do not cross (matched to the shape's edges as the same edge,
        orientation aside).
    deflection : float
        Linear deflection of the triangulation giving the regions' points (model units).

    Returns
    -------
    sides : list of (int, int) or None
        Per cut, the regions of its two faces; None for an edge that is not an edge of two
        different faces of the shape.
    points : list of (k, 3) float
        Per region, up to ``REGION_POINTS`` points on its faces (centroids of the triangles
        of ``BRepMesh``), in region order. Regions are numbered by their first face in the
        shape's face order.
    """
    from .occ import shapes_of, triangulate

    try:
        fmap = TopTools_IndexedMapOfShape()
        TopExp.MapShapes_s(shape, TopAbs_FACE, fmap)
        ancestors = TopTools_IndexedDataMapOfShapeListOfShape()
        TopExp.MapShapesAndAncestors_s(shape, TopAbs_EDGE, TopAbs_FACE, ancestors)
        cut_ids = [ancestors.FindIndex(e) for e in cuts]
        blocked = set(cut_ids)
        parent = list(range(fmap.Extent()))

        def find(x: int) -> int:
            while parent[x] != x:
                parent[x] = parent[parent[x]]
                x = parent[x]
            return x

        def faces_of(i: int) -> list[int]:
            return sorted({fmap.FindIndex(f) - 1 for f in ancestors.FindFromIndex(i)} - {-1})

        for i in range(1, ancestors.Extent() + 1):
            if i in blocked:
                continue
            faces = faces_of(i)
            for f in faces[1:]:
                parent[find(f)] = find(faces[0])
        roots: dict[int, int] = {}
        region = [roots.setdefault(find(f), len(roots)) for f in range(fmap.Extent())]
        sides: list[tuple[int, int] | None] = []
        for i in cut_ids:
            faces = faces_of(i) if i > 0 else []
            sides.append((region[faces[0]], region[faces[1]]) if len(faces) == 2 else None)
        verts, tris, owner = triangulate(shape, deflection=deflection, angle=0.5)
        order = np.array([fmap.FindIndex(f) - 1 for f in shapes_of(shape, TopAbs_FACE)], dtype=np.intp)
    except OCCT_FAILURES as err:
        raise GeometryKernelError(f"OCCT failed while splitting a shell into regions: {err}") from err
    of_triangle = np.asarray(region, dtype=np.intp)[order[owner]] if len(owner) else np.zeros(0, dtype=np.intp)
    centroids = verts[tris].mean(axis=1) if len(tris) else np.zeros((0, 3))
    points = []
    for r in range(len(roots)):
        mine = centroids[of_triangle == r]
        if len(mine) > REGION_POINTS:
            mine = mine[np.linspace(0, len(mine) - 1, REGION_POINTS).round().astype(np.intp)]
        points.append(mine)
    return sides, points
