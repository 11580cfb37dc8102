"""Shortest paths on a parameter grid of a closed surface: the start of a discrete geodesic.

:class:`ParameterGrid` is a 16-neighbour graph on a uniform parameter grid of every patch (seams
and poles welded; on a trimmed B-rep surface the solid's edges joined to the faces' grids), and
its :meth:`~ParameterGrid.rough_path` the shortest polyline over the nodes outside other
members, which :func:`concavehull_nurbs.stages.geodesic.shortest_path` then solves to
convergence on the exact surface.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from .._typing import FloatArray
from ..geometry.surface import ClosedSurface
from .sampling import SurfaceSampler, restrict_pairs

__all__ = ["ParameterGrid", "GRID_NEWTON"]

#: Newton steps of the inside test of the grid nodes (the grid path only starts the finish)
GRID_NEWTON = 0
_OFFSETS = ((1, 0), (0, 1), (1, 1), (1, -1), (2, 1), (1, 2), (2, -1), (1, -2))

#: grid nodes of each face an edge point of a trimmed B-rep surface is joined to, and how far
#: they may lie (in the face's grid spacings)
EDGE_LINKS, EDGE_REACH = 4, 2.5


class ParameterGrid:
    """16-neighbour graph on a parameter grid of every patch, seams and poles welded.

    On a trimmed B-rep surface the faces' grids do not meet along the faces' edges (each face's
    grid spans its own parameter box), so every edge of the solid is sampled too, about as
    densely as the grids of its faces, its points joined in a chain and each to the nearest
    grid nodes on its faces (:data:`EDGE_LINKS` per face, within :data:`EDGE_REACH` grid
    spacings): paths pass from face to face only across the edges they share. There each
    face's grid has about the spacing of the largest face's ``n x n`` grid
    (:func:`face_resolutions`): a gear's tooth flank is not sampled as densely as its side.
    """

    def __init__(self, surface: ClosedSurface, n: int) -> None:
        # faces joined through their edges may differ in resolution; patches welded along
        # their borders (the untrimmed surfaces) keep n x n nodes each, so that borders meet
        shapes = face_resolutions(surface, n) if surface.edges else np.full((len(surface.data), 2), n)
        pts, on_surface, patch, rows, cols, along = [], [], [], [], [], []
        base = 0
        templates: dict[tuple[int, int], tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.bool_]]] = {}
        for k, p in enumerate(surface.data):
            nu, nv = (int(x) for x in shapes[k])
            uv = _box_grid(p.domain, nu, nv)
            pts.append(surface.evaluate(uv, k))
            # grid nodes outside a trimmed face's trim are no surface points: never on a path
            on_surface.append(surface.inside_trim(uv, k))
            patch.append(np.full(len(uv), k))
            if (nu, nv) not in templates:
                templates[nu, nv] = _grid_links(nu, nv)
            r, c, axis = templates[nu, nv]
            rows.append(base + r)
            cols.append(base + c)
            along.append(axis)
            base += nu * nv
        pts_a, on_a, patch_a = np.concatenate(pts), np.concatenate(on_surface), np.concatenate(patch)
        r, c = np.concatenate(rows), np.concatenate(cols)
        box = surface.bounding_box
        size = float(np.linalg.norm(box[1] - box[0]))
        if surface.edges:
            spacing = _face_spacings(pts_a, on_a, patch_a, r, c, np.concatenate(along), len(surface.data))
            pts_a, on_a, r, c = _edge_nodes(surface, n, pts_a, patch_a, on_a, r, c, spacing)
        self.points = pts_a
        self.on_surface = on_a
        w = _link_lengths(pts_a, r, c)
        welded = cKDTree(pts_a).query_pairs(1e-9 * size, output_type="ndarray")
        self.rows = np.concatenate([r, welded[:, 0]])
        self.cols = np.concatenate([c, welded[:, 1]])
        self.weights = np.concatenate([np.maximum(w, 1e-15 * size), np.full(len(welded), 1e-15 * size)])
        self._outside: dict[tuple, tuple[tuple, NDArray[np.bool_], NDArray[np.bool_]]] = {}

    def outside(
        self, others: Sequence[SurfaceSampler], margin: float, within: NDArray[np.bool_] | None = None
    ) -> NDArray[np.bool_]:
        """Which nodes ``(m,)`` lie on the surface and not deeper than ``margin`` inside any of
        ``others``, decided for the nodes ``within`` (default all); the others are False.

        Each node is decided once per set of others and margin (the geodesics of a component's
        cycles and their alternatives share the verdicts), and the verdicts do not depend on
        which nodes are decided together. The grid path is only the start of the Newton finish:
        a coarse inside test does (``GRID_NEWTON`` closest-point steps; against a trimmed B-rep,
        the side of its triangulation, without OCCT's classifier: ``SurfaceSampler.inside``
        with ``exact=False``).
        """
        key = (tuple(id(o) for o in others), float(margin))
        if key not in self._outside:  # the samplers kept: their ids stay theirs
            self._outside[key] = (tuple(others), np.zeros(len(self.points), dtype=bool), self.on_surface.copy())
        _, known, allowed = self._outside[key]
        todo = ~known if within is None else within & ~known
        if np.any(todo):
            pairs = np.column_stack([self.rows, self.cols])
            left = todo & self.on_surface  # not yet found inside one of the others
            for o in others:
                rows = np.flatnonzero(left)
                if not len(rows):
                    break
                inside = o.inside(self.points[rows], margin=margin, iterations=GRID_NEWTON,
                                  pairs=restrict_pairs(pairs, left), exact=False)
                left[rows[inside]] = False
                allowed[rows[inside]] = False
            known |= todo
        return allowed & (known if within is None else within)

    def path(self, start: FloatArray, end: FloatArray, allowed: NDArray[np.bool_], *,
             limit: float = np.inf) -> FloatArray | None:
        """Shortest polyline on allowed nodes from the node nearest ``start`` to ``end``
        (None when they are not connected within a graph distance ``limit``)."""
        allowed = allowed & self.on_surface
        idx = np.flatnonzero(allowed)
        if len(idx) < 2:
            return None
        tree = cKDTree(self.points[idx])
        a = int(idx[tree.query(start)[1]])
        b = int(idx[tree.query(end)[1]])
        keep = allowed[self.rows] & allowed[self.cols]
        n = len(self.points)
        graph = coo_matrix((self.weights[keep], (self.rows[keep], self.cols[keep])), shape=(n, n)).tocsr()
        dist, pred = dijkstra(graph, directed=False, indices=a, return_predecessors=True, limit=limit)
        if not np.isfinite(dist[b]):
            return None
        chain = [b]
        while chain[-1] != a:
            chain.append(int(pred[chain[-1]]))
        return np.vstack([start, self.points[chain[::-1]], end])

    def rough_path(self, start: FloatArray, end: FloatArray, others: Sequence[SurfaceSampler],
                   margin: float) -> FloatArray | None:
        """:meth:`path` on the nodes outside ``others`` (:meth:`outside`), deciding only the
        nodes it may need.

        The nodes are decided within an ellipsoid ``|x - start| + |x - end| <= bound``,
        ``bound`` doubled from twice the distance of the end points until the path found lies
        within it, its first and last nodes included (``2 |a - start| + |start - end| <= bound``):
        every node of a polyline from ``start`` to ``end`` of length at most ``bound`` lies in
        the ellipsoid, so the path is the one over the whole grid.
        """
        gap = float(np.linalg.norm(end - start))
        reach = np.linalg.norm(self.points - start, axis=1) + np.linalg.norm(self.points - end, axis=1)
        bound = 2.0 * gap
        while True:
            within = reach <= bound
            rough = self.path(start, end, self.outside(others, margin, within), limit=bound)
            if within.all():
                return rough
            if rough is not None:
                length = float(np.sum(np.linalg.norm(np.diff(rough, axis=0), axis=1)))
                ends = max(np.linalg.norm(rough[1] - start), np.linalg.norm(rough[-2] - end))
                if length <= bound and 2.0 * ends + gap <= bound:
                    return rough
            bound = 2.0 * bound if bound > 0 else float(np.max(reach))


#: fewest grid nodes per parameter direction of a face (:func:`face_resolutions`), and the
#: samples per direction measuring a face's extent
MIN_FACE_NODES, EXTENT_SAMPLES = 9, 9


def face_resolutions(surface: ClosedSurface, n: int) -> NDArray[np.intp]:
    """Grid nodes ``(patches, 2)`` along u and v of each face of a trimmed B-rep surface.

    A face's extent along u (v) is the longest of its iso curves' lengths over its parameter
    box, measured as polylines through :data:`EXTENT_SAMPLES` points. The largest extent of
    any face gets ``n`` nodes; every other direction about the same spacing, at least
    :data:`MIN_FACE_NODES` and at most ``n`` nodes.
    """
    m = EXTENT_SAMPLES
    extents = np.zeros((len(surface.data), 2))
    for k, p in enumerate(surface.data):
        x = surface.evaluate(_box_grid(p.domain, m, m), k).reshape(m, m, 3)
        extents[k, 0] = np.linalg.norm(np.diff(x, axis=0), axis=2).sum(axis=0).max()
        extents[k, 1] = np.linalg.norm(np.diff(x, axis=1), axis=2).sum(axis=1).max()
    top = float(extents.max())
    if not top > 0:
        return np.full((len(surface.data), 2), n, dtype=np.intp)
    h = top / (n - 1)
    return np.clip(np.ceil(extents / h - 1e-9) + 1, min(MIN_FACE_NODES, n), n).astype(np.intp)


def _box_grid(domain: FloatArray, nu: int, nv: int) -> FloatArray:
    """Parameters ``(nu nv, 2)`` of a uniform grid over a patch's domain, row-major (u outer)."""
    uu, vv = np.meshgrid(np.linspace(domain[0, 0], domain[0, 1], nu), np.linspace(domain[1, 0], domain[1, 1], nv),
                         indexing="ij")
    return np.column_stack([uu.ravel(), vv.ravel()])


def _grid_links(nu: int, nv: int) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.bool_]]:
    """The 16-neighbour links of an ``nu x nv`` grid: rows, columns, and which links join
    neighbours along u or v."""
    ii, jj = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    rows, cols, along = [], [], []
    for di, dj in _OFFSETS:
        i2, j2 = ii + di, jj + dj
        ok = (i2 < nu) & (j2 >= 0) & (j2 < nv)
        rows.append((ii * nv + jj)[ok])
        cols.append((i2 * nv + j2)[ok])
        along.append(np.full(int(ok.sum()), (di, dj) in ((1, 0), (0, 1))))
    return np.concatenate(rows), np.concatenate(cols), np.concatenate(along)


def _link_lengths(pts: FloatArray, rows: NDArray[np.intp], cols: NDArray[np.intp]) -> FloatArray:
    """Lengths ``(k,)`` of the links ``rows -> cols`` between ``pts (m, 3)``: ``np.linalg.norm``
    of the differences along axis 1, the same sums in the same order, without its temporaries
    (a quarter of the time on a gear's 840,000 links)."""
    d = np.take(pts, rows, axis=0)
    d -= np.take(pts, cols, axis=0)
    d *= d
    out = d[:, 0] + d[:, 1]
    out += d[:, 2]
    return np.sqrt(out, out=out)


def _face_spacings(pts: FloatArray, on_surface: NDArray[np.bool_], patch: NDArray[np.intp], rows: NDArray[np.intp],
                   cols: NDArray[np.intp], along: NDArray[np.bool_], faces: int) -> FloatArray:
    """Median length ``(faces,)`` of each face's grid links along u or v with both nodes on
    the face (inf for a face without one)."""
    sel = np.flatnonzero(along & on_surface[rows] & on_surface[cols])
    sel = sel[np.argsort(patch[rows[sel]], kind="stable")]
    bounds = np.searchsorted(patch[rows[sel]], np.arange(faces + 1))
    spacing = np.full(faces, np.inf)
    for k in np.flatnonzero(np.diff(bounds)):
        run = sel[bounds[k] : bounds[k + 1]]
        spacing[k] = float(np.median(np.linalg.norm(pts[rows[run]] - pts[cols[run]], axis=1)))
    return spacing


def _edge_nodes(
    surface: ClosedSurface, n: int, pts: FloatArray, patch: NDArray[np.intp], on_surface: NDArray[np.bool_],
    rows: NDArray[np.intp], cols: NDArray[np.intp], spacing: FloatArray,
) -> tuple[FloatArray, NDArray[np.bool_], NDArray[np.intp], NDArray[np.intp]]:
    """The grid of :class:`ParameterGrid` with the points of the surface's edges added.

    ``spacing`` ``(faces,)``: each face's grid spacing (:func:`_face_spacings`). Returns the
    points ``(m + e, 3)``, which of them lie on the surface, and the graph's edge rows and
    columns, the new nodes' links appended.
    """
    new_pts: list[FloatArray] = []
    new_rows: list[NDArray[np.intp]] = []
    new_cols: list[NDArray[np.intp]] = []
    links: dict[int, list[tuple[int, NDArray[np.intp]]]] = {}  # face -> (slot, the edge's node ids)
    at = len(pts)
    for edge in surface.edges:
        faces = [f for f, _ in edge.faces if np.isfinite(spacing[f])]
        if not faces:
            continue
        t0, t1 = edge.domain
        dense = edge.evaluate(np.linspace(t0, t1, 65))
        length = float(np.sum(np.linalg.norm(np.diff(dense, axis=0), axis=1)))
        h = float(min(spacing[f] for f in faces))
        m = int(np.clip(np.ceil(length / max(h, 1e-300)) + 1, 2, 8 * n))
        ids = at + np.arange(m)
        new_pts.append(edge.evaluate(np.linspace(t0, t1, m)))
        new_rows.append(ids[:-1])
        new_cols.append(ids[1:])
        for f in faces:  # the links to the face's grid, found below for all its edges at once
            links.setdefault(f, []).append((len(new_rows), ids))
            new_rows.append(ids[:0])
            new_cols.append(ids[:0])
        at += m
    every = np.vstack([pts, *new_pts]) if new_pts else pts
    for f, slots in links.items():
        nodes = np.flatnonzero(on_surface & (patch == f))
        k = min(EDGE_LINKS, len(nodes))
        ids = np.concatenate([i for _, i in slots])
        d, j = cKDTree(pts[nodes]).query(every[ids], k=k, distance_upper_bound=EDGE_REACH * spacing[f])
        d, j = d.reshape(len(ids), k), j.reshape(len(ids), k)
        start = 0
        for slot, i in slots:
            ok = np.isfinite(d[start : start + len(i)])
            new_rows[slot] = np.repeat(i, k).reshape(len(i), k)[ok]
            new_cols[slot] = nodes[j[start : start + len(i)][ok]]
            start += len(i)
    if not new_pts:
        return pts, on_surface, rows, cols
    return (every, np.concatenate([on_surface, np.ones(at - len(pts), dtype=bool)]),
            np.concatenate([rows, *new_rows]), np.concatenate([cols, *new_cols]))
