"""The vertices of a discrete geodesic on a closed surface, and their passage across the
edges of a B-rep.

:class:`PathVertices` keeps each interior vertex of a polyline on one patch (its parameters)
or held on an edge of a B-rep (the edge's parameter); :func:`shortest_path
<concavehull_nurbs.stages.geodesic.shortest_path>` moves them by Newton steps. Across an edge
the discrete energy alone does not make the path a geodesic (a segment between two faces cuts
across the edge, and a vertex cannot pass from face to face within its parameters), so before
each step :func:`hold_crossings` holds a vertex on the edge where the path crosses and
:func:`faces_on_edges` gives a vertex lying on an edge the face the descent leads into, and at
convergence :func:`shift_crossings` passes vertices across a held one until the path unfolds
straight.
"""
from __future__ import annotations

import numpy as np

from .._typing import FloatArray
from ..geometry.trim import EdgeCurve
from .sampling import SurfaceSampler

__all__ = ["PathVertices", "edge_derivatives", "hold_crossings", "shift_crossings", "faces_on_edges",
           "CROSSING_SHIFTS"]

#: most vertices passed across edges from face to face in one geodesic (:func:`shift_crossings`),
#: per vertex
CROSSING_SHIFTS = 2


class PathVertices:
    """The interior vertices of a path: patch and parameters on one sampler's surface.

    A vertex held on an edge of a B-rep (``edge >= 0``, patch -1) has the edge's parameter
    ``t`` as its first parameter (the second is 0) and moves along the edge only.
    """

    def __init__(self, sampler: SurfaceSampler, points: FloatArray) -> None:
        self.sampler = sampler
        self.patch, self.uv, self.points, _ = sampler.project(points)
        self.edge = np.full(len(self.uv), -1, dtype=np.intp)

    def derivatives(self) -> FloatArray:
        """(m, 3, 3, 3) second-order derivatives at the vertices (of the edge's curve in the
        first parameter for a vertex on an edge)."""
        out = np.zeros((len(self.uv), 3, 3, 3))
        free = self.edge < 0
        for k in np.unique(self.patch[free]):
            sel = np.flatnonzero(free & (self.patch == k))
            out[sel] = self.sampler.surface.derivatives(self.uv[sel], 2, int(k))
        for e in np.unique(self.edge[~free]):
            sel = np.flatnonzero(self.edge == e)
            out[sel, 0, 0], out[sel, 1, 0], out[sel, 2, 0] = edge_derivatives(self.sampler.surface.edges[int(e)], self.uv[sel, 0])
        return out

    def moved(self, delta: FloatArray, jac: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Patches, parameters and points after the parameter steps ``delta (m, 2)``.

        A vertex whose step leaves its patch's domain (or trim) is put at the closest surface
        point of its linearised position instead; a vertex on an edge stops at the edge's end.
        """
        s = self.sampler
        patch, uv = self.patch.copy(), self.uv + delta
        pts = np.zeros((len(uv), 3))
        lost = np.zeros(len(uv), dtype=bool)
        free = self.edge < 0
        for k in np.unique(patch[free]):
            sel = np.flatnonzero(free & (patch == k))
            dom = s._domains[int(k)]
            w = s._wrap(uv[sel], int(k))
            out = np.zeros(len(sel), dtype=bool)
            for axis in (0, 1):
                if not s._periodic[int(k)][axis]:
                    out |= (uv[sel, axis] < dom[axis, 0]) | (uv[sel, axis] > dom[axis, 1])
            out |= ~s.surface.inside_trim(w, int(k))
            uv[sel] = w
            lost[sel] = out
            pts[sel] = s.surface.evaluate(w, int(k))
        for e in np.unique(self.edge[~free]):
            sel = np.flatnonzero(self.edge == e)
            edge = s.surface.edges[int(e)]
            uv[sel, 0] = np.clip(uv[sel, 0], *edge.domain)
            uv[sel, 1] = 0.0
            pts[sel] = edge.evaluate(uv[sel, 0])
        if np.any(lost):
            lin = self.points[lost] + np.einsum("mij,mj->mi", jac[lost], delta[lost])
            p2, uv2, f2, _ = s.project(lin)
            patch[lost], uv[lost], pts[lost] = p2, uv2, f2
        return patch, uv, pts

    def set(self, patch: FloatArray, uv: FloatArray, pts: FloatArray) -> None:
        self.patch, self.uv, self.points = patch, uv, pts

    def release(self, idx: np.ndarray) -> None:
        """Let the vertices ``idx`` on edges move on the surface again (on the face of their
        closest point)."""
        idx = np.asarray(idx, dtype=np.intp)
        idx = idx[self.edge[idx] >= 0]
        if len(idx):
            self.patch[idx], self.uv[idx], _, _ = self.sampler.project(self.points[idx])
            self.edge[idx] = -1


def edge_derivatives(edge: EdgeCurve, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Points, first and second derivatives ``(m, 3)`` of an edge's curve at ``t (m,)``
    (central differences of step ``1e-4`` of the edge's parameter range, the stencil kept
    within the curve at its ends)."""
    t0, t1 = edge.domain
    h = 1e-4 * (t1 - t0)
    c = np.clip(t, t0 + h, t1 - h)  # the stencil within the curve
    m = len(t)
    q = edge.evaluate(np.concatenate([c - h, c, c + h])).reshape(3, m, 3)
    d1 = (q[2] - q[0]) / (2 * h)
    d2 = (q[2] - 2 * q[1] + q[0]) / (h * h)
    x = edge.evaluate(t)
    return x, d1 + d2 * (t - c)[:, None], d2


def hold_crossings(
    verts: PathVertices, path: FloatArray, active: np.ndarray, tol: float
) -> tuple[np.ndarray, np.ndarray, FloatArray]:
    """Hold a vertex on the edge where the path passes between two faces of a B-rep (updated
    in place); returns the free vertices lying on an edge (``SurfaceSampler.on_edges``: their
    indices, edges and parameters), for :func:`faces_on_edges`.

    Between two free vertices on faces that share an edge, the segment cuts across the edge
    (a chord through or over the solid) and nothing couples the path's directions on the two
    faces: each face's vertices take a constant speed, and the vertices of one face cannot pass
    to the other, so the path bends where its first guess crossed. Of the two, the vertex
    nearer to the edge point closest to the segment's midpoint is moved there and then moves
    along the edge only (with the descent of the energy balancing the path's directions on
    both faces); a vertex lying on an edge (within ``tol``; :func:`faces_on_edges` gives it a
    face) or next to a vertex held already stays. A held vertex whose neighbours are not on
    the two faces of its edge (the path no longer crosses there) moves on the surface again.
    """
    s = verts.sampler
    m = len(verts.uv)
    # a held vertex whose neighbours are not on the two faces of its edge is let go
    for j in np.flatnonzero(verts.edge >= 0):
        faces = {f for f, _ in s.surface.edges[int(verts.edge[j])].faces}
        around = [int(verts.patch[q]) for q in (j - 1, j + 1) if 0 <= q < m]
        if (len(around) < 2 or any(verts.edge[q] >= 0 for q in (j - 1, j + 1) if 0 <= q < m)
                or around[0] == around[1] or not set(around) <= faces):
            verts.release(np.array([j]))
    free = np.flatnonzero(verts.edge < 0)
    rows, edges, t_on = s.on_edges(verts.points[free], tol)
    lying = (free[rows], edges, t_on)
    on_edge = np.zeros(m, dtype=bool)
    on_edge[lying[0]] = True
    i = 0
    while i < m - 1:
        j = i + 1
        a, b = int(verts.patch[i]), int(verts.patch[j])
        if (verts.edge[i] >= 0 or verts.edge[j] >= 0 or active[i] >= 0 or active[j] >= 0 or a == b
                or on_edge[i] or on_edge[j]
                or (i > 0 and verts.edge[i - 1] >= 0) or (j + 1 < m and verts.edge[j + 1] >= 0)):
            i += 1
            continue
        shared = s.edges_between(a, b)
        if not shared:
            i += 1
            continue
        mid = 0.5 * (path[1 + i] + path[1 + j])
        best = None
        for e in shared:
            t, q = s.closest_on_edge(e, mid[None])
            d = float(np.linalg.norm(q[0] - mid))
            if best is None or d < best[0]:
                best = (d, e, float(t[0]), q[0])
        _, e, t, q = best
        k = i if np.linalg.norm(path[1 + i] - q) <= np.linalg.norm(path[1 + j] - q) else j
        verts.edge[k], verts.patch[k] = e, -1
        verts.uv[k] = (t, 0.0)
        verts.points[k] = q
        i = j + 1
    return lying


def shift_crossings(verts: PathVertices, path: FloatArray, active: np.ndarray, skip: set[int]) -> int | None:
    """Pass vertices across the first edge where the path's parts across it differ on its two
    faces (updated in place), its held vertex not in ``skip``; the index of that held vertex,
    or None (:func:`~concavehull_nurbs.stages.geodesic.shortest_path` undoes it when the path
    converged again is not shorter).

    The vertices of a face keep a constant speed, but the counts on the two faces of an edge
    come from the first guess: with ``k`` segments on one face and ``l`` on the other, the
    balance along the edge makes the segments' parts along it equal, and their parts across it
    are the faces' distances to cover over ``k`` and ``l``: the path bends at the edge (the
    unfolded path is straight when the parts across are equal too). The counts that make them
    equal share ``k + l`` in proportion to ``k across_in : l across_out``; the held vertex and
    as many of the other face's next vertices as that takes (one, when rounding gives none but
    one brings the parts closer: they scale by ``k / (k + 1)`` and ``l / (l - 1)``) join the
    face with the larger part across, put at the crossing, and the next vertex is held on the
    edge.
    """
    s = verts.sampler
    m = len(verts.uv)
    for j in np.flatnonzero(verts.edge >= 0):
        if not 0 < j < m - 1 or verts.edge[j] < 0 or int(j) in skip:
            continue
        # the segments' parts across the edge (vertex j is path point j + 1), and the segments
        # from the previous and to the next vertex held on an edge (or end)
        tangent = edge_derivatives(s.surface.edges[int(verts.edge[j])], verts.uv[j : j + 1, 0])[1][0]
        tangent /= max(float(np.linalg.norm(tangent)), 1e-300)
        seg_in, seg_out = path[j + 1] - path[j], path[j + 2] - path[j + 1]
        across_in = float(np.linalg.norm(seg_in - (seg_in @ tangent) * tangent))
        across_out = float(np.linalg.norm(seg_out - (seg_out @ tangent) * tangent))
        held = np.flatnonzero(verts.edge >= 0)
        k = j - int(held[held < j].max(initial=-1))
        l = int(held[held > j].min(initial=m)) - j
        if active[j] >= 0 or not across_in + across_out > 0:
            continue
        # the counts making the parts across equal (the faces' distances to cover, across_in k
        # and across_out l, shared in proportion); else one vertex across if that brings them closer
        want = int(np.round((k + l) * across_in * k / (across_in * k + across_out * l))) - k
        step = 1 if across_in > across_out else -1
        if want == 0:
            grow, shrink = (k / (k + 1.0), l / max(l - 1.0, 0.5)) if step > 0 else (k / max(k - 1.0, 0.5), l / (l + 1.0))
            if not abs(across_in * grow - across_out * shrink) < abs(across_in - across_out):
                continue
            want = step
        face = int(verts.patch[j - step])  # the face gaining the vertices
        e = int(verts.edge[j])
        edge = s.surface.edges[e]
        faces = {f for f, _ in edge.faces}
        other = int(verts.patch[j + step])  # the face losing them
        count = 0  # the vertices passing: a run on the other face, leaving it one segment at least
        while (count < abs(want) and 0 <= j + step * (count + 1) < m and abs(want) < (l if step > 0 else k)
               and verts.edge[j + step * (count + 1)] < 0 and active[j + step * (count + 1)] < 0
               and int(verts.patch[j + step * (count + 1)]) == other):
            count += 1
        sides = [w for w in range(len(edge.faces)) if edge.faces[w][0] == face]
        if not count or not sides or other not in faces:
            continue
        t = verts.uv[j, 0]
        uvs = [edge.face_uv(np.array([t]), w)[1][0] for w in sides]
        near = verts.uv[j - step]
        at = min(uvs, key=lambda q: float(np.linalg.norm(q - near)))
        point = verts.points[j].copy()
        for q in range(count):  # the held vertex and the ones passing, at the crossing on the face
            i = j + step * q
            verts.patch[i], verts.uv[i], verts.edge[i], verts.points[i] = face, at, -1, point
            path[1 + i] = point
        nxt = j + step * count
        t2, q2 = s.closest_on_edge(e, verts.points[nxt][None])
        verts.edge[nxt], verts.patch[nxt] = e, -1
        verts.uv[nxt] = (float(t2[0]), 0.0)
        verts.points[nxt] = q2[0]
        path[1 + nxt] = q2[0]
        return int(j)  # one crossing at a time: the next is weighed on the path converged again
    return None


def faces_on_edges(verts: PathVertices, path: FloatArray, active: np.ndarray,
                   lying: tuple[np.ndarray, np.ndarray, FloatArray]) -> None:
    """Put the free vertices lying on an edge of a B-rep (``lying``: their indices, edges and
    parameters, from :func:`hold_crossings`) on the face that the descent of the energy leads
    into (updated in place).

    A vertex on an edge has the parameters of one of its faces, and Newton's method moves it
    within that face only: where the descent ``x_{i-1} + x_{i+1} - 2 x_i`` points into the
    other face (the path folds over the edge), the vertex would stay on the edge, the path
    bent along it. It takes the face (or side of a seam) whose direction across the edge makes
    the smallest angle with the descent, its own kept unless another is strictly better.
    """
    s = verts.sampler
    rows, edges, t = lying
    keep = (active[rows] < 0) & (verts.edge[rows] < 0)
    rows, edges, t = rows[keep], edges[keep], t[keep]
    if not len(rows):
        return
    descent = path[:-2][rows] + path[2:][rows] - 2.0 * verts.points[rows]
    for e in np.unique(edges):
        sel = edges == e
        idx = rows[sel]
        foot = verts.points[idx]
        best = np.full(len(idx), -np.inf)
        own = np.full(len(idx), -np.inf)
        patch, uv = verts.patch[idx].copy(), verts.uv[idx].copy()
        sides = s.edge_sides(s.surface.edges[int(e)], t[sel], foot)
        span = np.array([float(np.max(s._domains[f][:, 1] - s._domains[f][:, 0])) for f, _, _ in sides])
        for (face, at, into), extent in zip(sides, span):
            score = np.einsum("mi,mi->m", descent[sel], into)
            mine = (verts.patch[idx] == face) & (np.linalg.norm(verts.uv[idx] - at, axis=1) <= 1e-6 * extent)
            own[mine] = np.maximum(own[mine], score[mine])
            take = score > best
            best[take], patch[take], uv[take] = score[take], face, at[take]
        switch = best > own + 1e-12 * np.maximum(np.linalg.norm(descent[sel], axis=1), 1e-300)
        if np.any(switch):
            verts.patch[idx[switch]] = patch[switch]
            verts.uv[idx[switch]] = uv[switch]
