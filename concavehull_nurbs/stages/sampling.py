"""Closest points, signed distances and inside tests against a closed NURBS surface.

A :class:`SurfaceSampler` keeps a dense parameter grid of a :class:`ClosedSurface` in a KD-tree;
queries start from the nearest sample (and, on a surface of several patches, from the nearest
sample of another patch as well) and are polished by Gauss-Newton in parameter space, so the
returned feet lie on the exact surface.
"""
from __future__ import annotations

from typing import NamedTuple, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from ..geometry.closest import edge_feet, newton_feet, wrapped_parameters
from ..geometry.surface import ClosedSurface
from ..geometry.trim import OUTSIDE, EdgeCurve
from .._typing import FloatArray

__all__ = ["SurfaceSampler", "restrict_pairs", "nearest_feet"]

#: Samples looked up around a query point of a several-patch surface: the nearest of them on
#: another patch than the nearest one starts a second descent.
NEAREST_SAMPLES = 8

#: Samples per edge of a trimmed B-rep surface for the closest points on its edges (a foot
#: whose descent leaves its face lies on an edge; refined by at most
#: :data:`~concavehull_nurbs.geometry.closest.EDGE_NEWTON` Newton steps).
EDGE_SAMPLES = 48

#: From this many points, the inside test of a trimmed B-rep surface classifies with OCCT
#: only the points not already decided by a classified point's surface-free ball.
SHARED_SIGNS_FROM = 256

#: Deflection (relative to the size) of the triangulation whose winding numbers give the side
#: of points farther from a B-rep's surface than :data:`MESH_SIGN_MARGIN` deflections.
MESH_SIGN_DEFLECTION, MESH_SIGN_MARGIN = 1e-4, 4.0

#: Slack (relative to the size) between a foot's distance and the clearance under which the
#: foot's normal gives the sign of a point's distance to a trimmed B-rep surface.
NORMAL_SIGN_SLACK = 3e-6

#: Sub-boxes of the surface's Bezier pieces (about this many in all) behind the distance lower
#: bounds of those balls.
CLEARANCE_BOXES = 4096
#: Most halvings of one Bezier piece in each direction for those sub-boxes.
CLEARANCE_LEVELS = 6
#: Boxes of each size class whose distance to a point is computed exactly (the nearest by
#: centre); size classes differ by factors of two in the half-diagonal, at most
#: :data:`CLEARANCE_CLASSES` of them (the last holds every smaller box).
CLEARANCE_NEAREST, CLEARANCE_CLASSES = 16, 6


def _clearance_boxes(surface: ClosedSurface) -> list["_BoxClass"]:
    """Control-point boxes and slabs of the Bezier pieces of ``surface`` for
    :meth:`SurfaceSampler.clearance`, in size classes (:class:`_BoxClass`); empty when a weight
    is not positive.

    Every piece is split into ``4^l`` equal sub-pieces, with the level ``l`` (at most
    :data:`CLEARANCE_LEVELS`) the least that brings its box diagonal over ``2^l`` under a common
    size, the smallest size for which the sub-pieces number at most :data:`CLEARANCE_BOXES`:
    one large piece (a quarter of a cylinder's wall) no longer weakens the bound near the small
    ones. On a trimmed face, the sub-pieces whose parameter rectangles lie wholly outside the
    trim (``TrimRegion.classify_rects``) are left out: the plane of a plate's face has no
    surface across the plate's slot.
    """
    from ..geometry.bernstein import halve

    pieces = surface.bezier_pieces
    if any(np.any(pc.nets[..., 3] <= 0) for pc in pieces):
        return []
    diags = []
    for pc in pieces:
        cart = pc.nets[..., :3] / pc.nets[..., 3:]
        cart = cart.reshape(len(cart), -1, 3)
        diags.append(np.linalg.norm(cart.max(axis=1) - cart.min(axis=1), axis=1))
    diag = np.concatenate(diags)

    def levels(size: float) -> NDArray[np.intp]:
        need = np.ceil(np.log2(np.maximum(diag, 1e-300) / size))
        return np.clip(need, 0, CLEARANCE_LEVELS).astype(np.intp)

    lo_s, hi_s = 0.0, float(np.max(diag)) or 1.0  # sizes: too many boxes below, few enough above
    if np.sum(4 ** levels(hi_s)) <= CLEARANCE_BOXES:
        for _ in range(40):
            mid = 0.5 * (lo_s + hi_s)
            if mid <= 0.0:
                break
            if np.sum(4 ** levels(mid)) <= CLEARANCE_BOXES:
                hi_s = mid
            else:
                lo_s = mid
    level = levels(hi_s)
    lo, hi, centre, normals, thick = [], [], [], [], []
    at = 0
    for pc in pieces:
        own = level[at : at + len(pc)]
        at += len(pc)
        trim = surface.data[pc.patch].trim
        for lv in np.unique(own):
            net = pc.nets[own == lv][:, None]
            rng = pc.ranges[own == lv][:, None]
            depth = np.zeros((len(net), 1, 2), np.intp)
            for _ in range(int(lv)):
                for ax in (0, 1):
                    net, rng, depth = halve(net, rng, depth, ax)
            cart = net[..., :3] / net[..., 3:]
            cart = cart.reshape(-1, cart.shape[-3] * cart.shape[-2], 3)
            if trim is not None:  # sub-pieces wholly outside a trimmed face are no surface
                on = trim.classify_rects(rng.reshape(-1, 2, 2)) != OUTSIDE
                cart = cart[on]
            lo.append(cart.min(axis=1))
            hi.append(cart.max(axis=1))
            # the slab of each net about its plane of least spread: nearly flat pieces (a
            # turned plane, whose axis-aligned box is thick) are bounded by their plane
            mid = cart.mean(axis=1)
            normal = np.linalg.svd(cart - mid[:, None], full_matrices=False)[2][:, -1]
            centre.append(mid)
            normals.append(normal)
            thick.append(np.abs(np.einsum("kpi,ki->kp", cart - mid[:, None], normal)).max(axis=1))
    blo, bhi = np.concatenate(lo), np.concatenate(hi)
    if not len(blo):
        return []
    mid, normal, thickness = np.concatenate(centre), np.concatenate(normals), np.concatenate(thick)
    half = 0.5 * np.linalg.norm(bhi - blo, axis=1)
    top = float(np.max(half)) or 1.0
    cls = np.clip(np.floor(np.log2(top / np.maximum(half, 1e-300 * top))), 0, CLEARANCE_CLASSES - 1).astype(np.intp)
    out = []
    for c in np.unique(cls):
        sel = cls == c
        out.append(_BoxClass(blo[sel], bhi[sel], cKDTree(0.5 * (blo[sel] + bhi[sel])), float(np.max(half[sel])),
                             mid[sel], normal[sel], thickness[sel]))
    return out


class _BoxClass(NamedTuple):
    """Sub-piece bounds of one size class (:func:`_clearance_boxes`): each sub-piece's control
    points lie in its box ``[lo, hi]`` and in its slab ``|(x - centre) . normal| <= thickness``."""

    lo: FloatArray
    hi: FloatArray
    tree: cKDTree  # of the boxes' centres
    half: float  # the largest half-diagonal of the class's boxes
    centre: FloatArray
    normal: FloatArray
    thickness: FloatArray


def restrict_pairs(pairs: NDArray[np.intp], keep: NDArray[np.bool_]) -> NDArray[np.intp]:
    """The pairs ``(k, 2)`` of indices both of whose points are kept (``keep (m,)``), renumbered
    as indices into the kept points."""
    index = np.cumsum(keep) - 1
    both = keep[pairs[:, 0]] & keep[pairs[:, 1]]
    return index[pairs[both]]


def nearest_feet(samplers: Sequence["SurfaceSampler"], points: ArrayLike) -> FloatArray:
    """The closest points ``(m, 3)`` of ``points (m, 3)`` on the nearest of several surfaces
    (on ties, the first of ``samplers``): what projecting onto every surface and keeping the
    nearest foot gives, since a foot does not depend on the points projected with it.

    Each point is projected first onto the surface of the least :meth:`SurfaceSampler.clearance`
    (a lower bound of the distance), then onto the others only where that bound does not
    exceed the nearest distance found: a point on one surface is not projected onto a far one
    (far points are the costly closest-point queries).
    """
    x = np.atleast_2d(np.asarray(points, dtype=float))
    n = len(samplers)
    bounds = np.zeros((n, len(x)))
    for j, s in enumerate(samplers):
        b = s.clearance(x)
        if b is not None:
            bounds[j] = b
    best, owner, out = np.full(len(x), np.inf), np.full(len(x), n), np.zeros_like(x)
    first = np.argmin(bounds, axis=0)
    for rows_of in (lambda j: first == j, lambda j: (first != j) & (bounds[j] <= best)):
        for j, s in enumerate(samplers):
            rows = np.flatnonzero(rows_of(j))
            if not len(rows):
                continue
            foot, dist = s.project(x[rows])[2:]
            take = (dist < best[rows]) | ((dist == best[rows]) & (j < owner[rows]))
            rows = rows[take]
            out[rows], best[rows], owner[rows] = foot[take], dist[take], j
    return out


class SurfaceSampler:
    """Point queries against one closed surface.

    Parameters
    ----------
    surface : ClosedSurface
    n : int
        Samples per parameter direction and patch for the initial guesses.
    """

    def __init__(self, surface: ClosedSurface, n: int = 96) -> None:
        self.surface = surface
        pts, uv, patch = surface.sample(n)
        self._pts = pts
        self._uv = uv
        self._patch = patch
        self._tree = cKDTree(pts)
        self._data = surface.data
        self._domains = [p.domain for p in self._data]
        self._periodic = [
            (p.boundaries.get("u0") == "seam", p.boundaries.get("v0") == "seam") for p in self._data
        ]
        box = surface.control_box
        self.size = float(np.linalg.norm(box[1] - box[0]))
        self._classifier = None  # OCCT classifier of a trimmed surface, made on first use
        self._boxes: list[_BoxClass] | None = None  # for :meth:`clearance`
        self._edges: tuple | None = None  # samples of a trimmed surface's edges, made on first use
        self._edge_feet = surface.trimmed and bool(surface.edges)  # feet looked for on edges too
        self._mesh: tuple | None = None  # a triangulation of a B-rep's solid, made on first use
        self._between: dict[tuple[int, int], list[int]] | None = None  # faces -> the edges they share

    def _wrap(self, uv: FloatArray, k: int) -> FloatArray:
        return wrapped_parameters(uv, self._domains[k], self._periodic[k])

    def project(
        self, points: ArrayLike, *, iterations: int = 12, start: tuple[ArrayLike, ArrayLike] | None = None
    ) -> tuple[NDArray[np.intp], FloatArray, FloatArray, FloatArray]:
        """Closest points on the surface.

        Parameters
        ----------
        points : (m, 3) float
        iterations : int
            Newton steps after the initial guess (fewer when the step stops moving).
        start : ((m,) int, (m, 2) float), optional
            Initial patches and parameters (a previous foot of a nearby point); default the
            nearest sample of the grid.

        Returns
        -------
        patch : (m,) int
        uv : (m, 2) float
        foot : (m, 3) float
            Points on the surface.
        distance : (m,) float
        """
        x = np.atleast_2d(np.asarray(points, dtype=float))
        if start is None:
            several = len(self._domains) > 1
            _, idx = self._tree.query(x, k=NEAREST_SAMPLES if several else 1)
            idx = np.asarray(idx).reshape(len(x), -1)
            patch = self._patch[idx[:, 0]].copy()
            uv = self._uv[idx[:, 0]].copy()
            foot = self._pts[idx[:, 0]].copy()
            patch, uv, foot, left = self._descend(x, patch, uv, foot, iterations)
            dist = np.linalg.norm(x - foot, axis=1)
            if several:
                # the nearest sample of another patch too: a foot on the far side of a patch's
                # edge (a face split along a seam, a trimmed face's boundary) is out of reach of
                # the descent on the patch of the nearest sample, which stops at its edge
                other = self._patch[idx] != patch[:, None]
                alt = np.flatnonzero(other.any(axis=1))
                if len(alt):
                    pick = idx[alt, np.argmax(other[alt], axis=1)]
                    p2, uv2, f2, left2 = self._descend(x[alt], self._patch[pick].copy(), self._uv[pick].copy(),
                                                       self._pts[pick].copy(), iterations)
                    d2 = np.linalg.norm(x[alt] - f2, axis=1)
                    better = d2 < dist[alt]
                    rows = alt[better]
                    patch[rows], uv[rows], foot[rows], dist[rows] = p2[better], uv2[better], f2[better], d2[better]
                    left[rows] = left2[better]
            if self._edge_feet:
                self._onto_edges(x, patch, uv, foot, dist, left)
            return patch, uv, foot, dist
        patch = np.asarray(start[0], dtype=np.intp).copy()
        uv = np.array(start[1], dtype=float, ndmin=2)
        foot = np.zeros_like(x)
        for k in np.unique(patch):
            sel = np.flatnonzero(patch == k)
            foot[sel] = self.surface.evaluate(uv[sel], int(k))
        patch, uv, foot, _ = self._descend(x, patch, uv, foot, iterations)
        return patch, uv, foot, np.linalg.norm(x - foot, axis=1)

    def _onto_edges(self, x: FloatArray, patch: NDArray[np.intp], uv: FloatArray, foot: FloatArray,
                    dist: FloatArray, left: NDArray[np.bool_]) -> None:
        """Feet on the trimmed faces' edges where they are nearer (updated in place).

        The closest point of a trimmed face lies on its boundary when the descent towards it
        leaves the face (``left (m,)``), and the descent then stops at its starting sample.
        For those points, and for any point with an edge sample nearer than its foot, the
        nearest edge sample is refined (:meth:`_edge_params`); an edge foot takes the face
        of :meth:`_edge_face`.
        """
        tree, owner, params, gaps = self._edge_samples()
        near, idx = tree.query(x)
        rows = np.flatnonzero((left & (near < dist + gaps[owner[idx]])) | (near < dist))
        if not len(rows):
            return
        edges = self.surface.edges
        for e in np.unique(owner[idx[rows]]):
            sel = rows[owner[idx[rows]] == e]
            edge = edges[int(e)]
            t, q = self._edge_params(edge, x[sel], params[idx[sel]])
            d_e = np.linalg.norm(q - x[sel], axis=1)
            better = d_e < dist[sel]
            if not np.any(better):
                continue
            take = sel[better]
            patch[take], uv[take] = self._edge_face(edge, t[better], q[better], x[take] - q[better])
            foot[take] = q[better]
            dist[take] = d_e[better]

    def _edge_samples(self) -> tuple[cKDTree, NDArray[np.intp], FloatArray, FloatArray]:
        """:data:`EDGE_SAMPLES` points of every edge: their tree, edges ``(s,)`` and parameters
        ``(s,)``, and each edge's largest gap between samples ``(edges,)`` (made once)."""
        if self._edges is None:
            pts, owner, params, gaps = [], [], [], []
            for e, edge in enumerate(self.surface.edges):
                t = np.linspace(*edge.domain, EDGE_SAMPLES)
                q = edge.evaluate(t)
                pts.append(q)
                owner.append(np.full(len(t), e, dtype=np.intp))
                params.append(t)
                gaps.append(float(np.max(np.linalg.norm(np.diff(q, axis=0), axis=1))))
            self._edges = (cKDTree(np.concatenate(pts)), np.concatenate(owner), np.concatenate(params), np.array(gaps))
        return self._edges

    @staticmethod
    def _edge_params(edge: EdgeCurve, x: FloatArray, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Parameters ``(m,)`` and points ``(m, 3)`` of the closest points of ``x (m, 3)`` on an
        edge, from its samples at ``t (m,)`` (:func:`~concavehull_nurbs.geometry.closest.edge_feet`,
        each step kept within the two sample intervals about ``t``)."""
        t0, t1 = edge.domain
        return edge_feet(edge, x, t, (t1 - t0) / (EDGE_SAMPLES - 1))

    def on_edges(self, points: ArrayLike, tol: float) -> tuple[NDArray[np.intp], NDArray[np.intp], FloatArray]:
        """The points lying on an edge of a B-rep surface (within ``tol``).

        Returns
        -------
        rows : (k,) int
            Indices of those points.
        edge : (k,) int
            Their edges (indices into ``surface.edges``).
        t : (k,) float
            Their parameters on them.
        """
        x = np.atleast_2d(np.asarray(points, dtype=float))
        none = (np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp), np.zeros(0))
        if not self.surface.edges or not len(x):
            return none
        tree, owner, params, gaps = self._edge_samples()
        near, idx = tree.query(x)
        rows = np.flatnonzero(near <= gaps[owner[idx]] + tol)
        out_rows, out_edges, out_t = [], [], []
        for e in np.unique(owner[idx[rows]]):
            sel = rows[owner[idx[rows]] == e]
            t, q = self._edge_params(self.surface.edges[int(e)], x[sel], params[idx[sel]])
            on = np.linalg.norm(q - x[sel], axis=1) <= tol
            out_rows.append(sel[on])
            out_edges.append(np.full(int(on.sum()), e, dtype=np.intp))
            out_t.append(t[on])
        if not out_rows:
            return none
        rows, edges, t = np.concatenate(out_rows), np.concatenate(out_edges), np.concatenate(out_t)
        order = np.argsort(rows, kind="stable")
        rows, edges, t = rows[order], edges[order], t[order]
        first = np.concatenate([np.ones(min(len(rows), 1), dtype=bool), np.diff(rows) > 0])  # on two edges: the first
        return rows[first], edges[first], t[first]

    def edges_between(self, a: int, b: int) -> list[int]:
        """The edges (indices into ``surface.edges``) the faces ``a`` and ``b != a`` share."""
        if self._between is None:
            self._between = {}
            for e, edge in enumerate(self.surface.edges):
                faces = sorted({f for f, _ in edge.faces})
                for i, f in enumerate(faces):
                    for g in faces[i + 1 :]:
                        self._between.setdefault((f, g), []).append(e)
        return self._between.get((min(a, b), max(a, b)), [])

    def closest_on_edge(self, e: int, points: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Parameters ``(m,)`` and points ``(m, 3)`` of the closest points of ``points`` on edge
        ``e`` (from its nearest of :meth:`_edge_samples`, :meth:`_edge_params`)."""
        x = np.atleast_2d(np.asarray(points, dtype=float))
        tree, owner, params, _ = self._edge_samples()
        mine = owner == e
        q, t = tree.data[mine], params[mine]
        near = np.argmin(((x[:, None, :] - q[None]) ** 2).sum(axis=2), axis=1)
        return self._edge_params(self.surface.edges[e], x, t[near])

    def edge_sides(self, edge: EdgeCurve, t: FloatArray, foot: FloatArray) -> list[tuple[int, FloatArray, FloatArray]]:
        """The faces across an edge at its points ``foot (m, 3)`` (parameters ``t (m,)``).

        Returns, for each face of the edge (each side of a seam), its patch, the points'
        parameters on it ``(m, 2)`` and the unit directions ``(m, 3)`` from the points into
        the face, across the edge (to a point of the face ``1e-4`` of its parameter box away).
        """
        t0, t1 = edge.domain
        h = 1e-6 * (t1 - t0)
        out = []
        for which in range(len(edge.faces)):
            face, at = edge.face_uv(t, which)
            dom = self._domains[face]
            span = dom[:, 1] - dom[:, 0]
            tangent = (edge.face_uv(np.clip(t + h, t0, t1), which)[1] - edge.face_uv(np.clip(t - h, t0, t1), which)[1]) / span
            across = np.column_stack([-tangent[:, 1], tangent[:, 0]])
            across /= np.maximum(np.linalg.norm(across, axis=1), 1e-300)[:, None]
            probe = at + 1e-4 * across * span
            inward = self.surface.inside_trim(self._wrap(probe, face), face)
            for axis in (0, 1):
                if not self._periodic[face][axis]:
                    inward &= (probe[:, axis] >= dom[axis, 0]) & (probe[:, axis] <= dom[axis, 1])
            probe[~inward] = at[~inward] - 1e-4 * across[~inward] * span
            into = self.surface.evaluate(self._wrap(probe, face), face) - foot
            into /= np.maximum(np.linalg.norm(into, axis=1), 1e-300)[:, None]
            out.append((face, at, into))
        return out

    def _edge_face(self, edge: EdgeCurve, t: FloatArray, foot: FloatArray,
                   ahead: FloatArray) -> tuple[NDArray[np.intp], FloatArray]:
        """The face and its parameters ``((m,), (m, 2))`` given to feet ``(m, 3)`` at ``t (m,)``
        on an edge: of the edge's faces (or sides of a seam, :meth:`edge_sides`), the one whose
        direction into it makes the smallest angle with ``ahead (m, 3)`` (ties: the first face).
        For a foot of ``x``, ``ahead = x - foot``: the face that a point beyond the edge's other
        face lies over, so a foot does not depend on the order in which the B-rep lists the
        faces, and a point moving on across the edge goes on on the face it reaches."""
        best = np.full(len(t), -np.inf)
        patch = np.zeros(len(t), dtype=np.intp)
        uv = np.zeros((len(t), 2))
        for face, at, into in self.edge_sides(edge, t, foot):
            score = np.einsum("mi,mi->m", ahead, into)
            take = score > best
            best[take], patch[take], uv[take] = score[take], face, at[take]
        return patch, uv

    def _descend(self, x: FloatArray, patch: NDArray[np.intp], uv: FloatArray, foot: FloatArray,
                 iterations: int) -> tuple[NDArray[np.intp], FloatArray, FloatArray, NDArray[np.bool_]]:
        """Newton descent of the feet ``(m, 3)`` of ``x`` on their patches (updated in place).

        A foot that leaves its trimmed face falls back to its initial guess; the last value
        returned says which ones did ``(m,)``.
        """
        left = np.zeros(len(x), dtype=bool)
        for k in np.unique(patch):
            sel = np.flatnonzero(patch == k)
            u = self.polish(x[sel], int(k), uv[sel], iterations=iterations)
            on = self.surface.inside_trim(u, int(k))  # a foot that left its trimmed face
            uv[sel[on]] = u[on]  # falls back to the initial guess
            foot[sel[on]] = self.surface.evaluate(u[on], int(k))
            left[sel[~on]] = True
        return patch, uv, foot, left

    def polish(self, points: FloatArray, k: int, uv: FloatArray, *, iterations: int = 12) -> FloatArray:
        """Newton steps towards the closest points of ``points (m, 3)`` on patch ``k``.

        Full Newton where the Hessian of ``|x - S|^2 / 2`` is positive definite, else
        Gauss-Newton; steps are capped at a tenth of the domain and backtracked until the
        distance does not grow (:func:`concavehull_nurbs.geometry.closest.newton_feet`).
        Returns the parameters ``(m, 2)``.
        """
        return newton_feet(self._data[k], points, uv, iterations=iterations)

    def signed_distance(self, points: ArrayLike, *, iterations: int = 12) -> FloatArray:
        """Signed distance ``(m,)``: positive outside the closed surface, negative inside.

        For a trimmed B-rep surface (a foot point's normal is ambiguous next to a crease) the
        sign comes from the foot's normal only where that foot is certified to be the closest
        point: the point lies on the foot's normal line and :meth:`clearance` is within
        :data:`NORMAL_SIGN_SLACK` of the size of its distance, so the segment to the foot meets
        no other face (but one closer than that slack to the foot); a point within 1e-9 of the
        size of the surface is on it (not inside, as the classifier would say); elsewhere from
        OCCT's solid classifier. ``iterations`` bounds the Newton steps of the closest-point query.
        """
        return self._signed_distance(points, iterations)[0]

    def _signed_distance(
        self, points: ArrayLike, iterations: int = 12,
        feet: tuple[NDArray[np.intp], FloatArray, FloatArray, FloatArray] | None = None,
    ) -> tuple[FloatArray, FloatArray | None]:
        """:meth:`signed_distance` ``(m,)`` and, for fewer than :data:`SHARED_SIGNS_FROM` points
        of a trimmed B-rep surface with a convex-hull property, the points' :meth:`clearance`
        ``(m,)`` it took (0 for the points on the surface, whose clearance is 0); else None.
        ``feet``: the points' :meth:`project` with ``iterations``, when the caller has it."""
        x = np.atleast_2d(np.asarray(points, dtype=float))
        patch, uv, foot, dist = self.project(x, iterations=iterations) if feet is None else feet
        # a few points on a B-rep: their feet certified instead of classified, those on it +
        few = self.surface.brep is not None and len(x) < SHARED_SIGNS_FROM and self._has_clearance()
        on = dist <= 1e-9 * self.size  # on the boundary, within the classifier's tolerance
        oriented = ~on if few else np.ones(len(x), dtype=bool)  # the points whose normal counts
        along = np.zeros(len(x))
        for k in np.unique(patch[oriented]):
            sel = np.flatnonzero((patch == k) & oriented)
            n = self.surface.normals(uv[sel], int(k))
            along[sel] = np.einsum("mi,mi->m", x[sel] - foot[sel], n)
        sign = np.where(along < 0, -1.0, 1.0)
        if self.surface.brep is None:
            return sign * dist, None
        rows = np.arange(len(x))
        clear = None
        if few:
            clear = np.zeros(len(x))
            if not on.all():  # a point on the surface clears nothing: bound 0
                clear[~on] = self.clearance(x[~on])
            perpendicular = np.abs(along) >= (1.0 - 1e-9) * dist
            certified = perpendicular & ~on & (clear >= dist - NORMAL_SIGN_SLACK * self.size)
            sign[on] = 1.0  # not strictly inside
            rows = rows[~(certified | on)]
        if len(rows):
            sign[rows] = np.where(self._classified_inside(x[rows]), -1.0, 1.0)
        return sign * dist, clear

    def _classified_inside(self, x: FloatArray, pairs: NDArray[np.intp] | None = None,
                           radius: FloatArray | None = None) -> NDArray[np.bool_]:
        """OCCT's verdict (strictly inside the B-rep solid) for points ``x`` ``(m, 3)``.

        Every point within :meth:`clearance` of a classified point shares its verdict: the
        ball of that radius meets no face, so nothing separates the two. Points are taken
        farthest first (ties by index: deterministic), and only the ones no earlier ball
        holds go to OCCT; the verdicts are the ones OCCT would give each point.

        ``pairs (k, 2)`` (indices into ``x``, for example the edges of a grid of the points)
        share verdicts further: the two points of a pair whose clearance balls cover the
        segment between them (radii adding up to its length) are on the same side, so each
        group of points connected by such pairs takes the verdict of its point farthest from
        the surface. ``radius (m,)`` is the points' :meth:`clearance` when the caller has it.

        Fewer than :data:`SHARED_SIGNS_FROM` points share no balls; once the solid's
        triangulation exists (made for many points, or for the coarse test of :meth:`inside`),
        those far from it take its side (:meth:`_shared_verdicts`), the others go to OCCT.
        """
        tol = 1e-9 * self.size
        if self._classifier is None:
            from ..kernel import occ

            self._classifier = occ.PointClassifier(occ.shape_from_bytes(self.surface.brep))
        clf = self._classifier
        if len(x) < SHARED_SIGNS_FROM:
            if self._mesh is None:  # a few points: not worth a triangulation of the solid
                return clf.inside(x, tol=tol)
            return self._shared_verdicts(x, None, tol)
        if radius is None:
            radius = self.clearance(x)
        if radius is None:
            return clf.inside(x, tol=tol)
        if pairs is not None and len(pairs):
            i, j = pairs[:, 0], pairs[:, 1]
            sure = radius[i] + radius[j] >= np.linalg.norm(x[i] - x[j], axis=1)
            graph = coo_matrix((np.ones(int(sure.sum())), (i[sure], j[sure])), shape=(len(x), len(x)))
            _, group = connected_components(graph, directed=False)
            order = np.lexsort((np.arange(len(x)), -radius))
            _, first = np.unique(group[order], return_index=True)  # groups are 0 .. g - 1
            reps = order[first]
            return self._shared_verdicts(x[reps], radius[reps], tol)[group]
        return self._shared_verdicts(x, radius, tol)

    def _shared_verdicts(self, x: FloatArray, radius: FloatArray | None, tol: float) -> NDArray[np.bool_]:
        """OCCT's verdicts for ``x (m, 3)``, shared within the surface-free balls ``radius (m,)``
        (None: not shared).

        The points farther than :data:`MESH_SIGN_MARGIN` times its deflection from a
        triangulation of the solid take the side of that closed mesh (its winding number
        within 0.25 of 0 or 1): the mesh lies within its deflection of the surface, so no face
        passes between a point and the mesh's side.
        """
        clf = self._classifier
        out = np.zeros(len(x), dtype=bool)
        known = np.zeros(len(x), dtype=bool)
        far, w = self._mesh_sides(x)
        sure = far & (np.abs(w - 0.5) > 0.25)
        out[sure] = w[sure] > 0.5
        known[sure] = True
        if radius is None:
            if not known.all():
                out[~known] = clf.inside(x[~known], tol=tol)
            return out
        tree = cKDTree(x)
        for i in np.lexsort((np.arange(len(x)), -radius)):
            if known[i]:
                continue
            verdict = bool(clf.inside(x[i : i + 1], tol=tol)[0])
            out[i] = verdict
            known[i] = True
            if radius[i] > tol:
                near = np.asarray(tree.query_ball_point(x[i], radius[i]), dtype=np.intp)
                near = near[~known[near]]
                out[near] = verdict
                known[near] = True
        return out

    def _mesh_sides(self, x: FloatArray) -> tuple[NDArray[np.bool_], FloatArray]:
        """Which points ``(m,)`` lie farther than :data:`MESH_SIGN_MARGIN` deflections from a
        triangulation of the B-rep solid (:meth:`_triangulation`), and their winding numbers
        about it ``(m,)`` (1 inside, 0 outside; 0 for the points not that far)."""
        far = self._mesh_distance(x) > MESH_SIGN_MARGIN * MESH_SIGN_DEFLECTION * self.size
        w = np.zeros(len(x))
        if np.any(far):
            w[far] = self._mesh_winding(x[far])
        return far, w

    def _triangulation(self) -> tuple[FloatArray, NDArray[np.int64], object, object]:
        """Vertices ``(v, 3)`` and triangles ``(t, 3)`` of the B-rep solid, deflection
        :data:`MESH_SIGN_DEFLECTION` of the size, with libigl's trees over them for distances
        (``igl.AABB``) and winding numbers (``igl.FastWindingNumberBVH``); made once, by
        OCCT's mesher on its threads (the DRSP stage runs after the hull's process pool is
        made)."""
        import igl

        from ..kernel import occ

        if self._mesh is None:
            verts, tris, _ = occ.triangulate(occ.shape_from_bytes(self.surface.brep),
                                             deflection=MESH_SIGN_DEFLECTION * self.size, angle=0.5, parallel=True)
            verts = np.ascontiguousarray(verts, dtype=np.float64)
            tris = np.ascontiguousarray(tris, dtype=np.int64)
            boxes = igl.AABB()
            boxes.init(verts, tris)
            winding = igl.FastWindingNumberBVH()
            winding.init(verts, tris)
            self._mesh = (verts, tris, boxes, winding)
        return self._mesh

    def _mesh_distance(self, x: FloatArray) -> FloatArray:
        """Distances ``(m,)`` of points to :meth:`_triangulation`."""
        if not len(x):
            return np.zeros(0)
        verts, tris, boxes, _ = self._triangulation()
        sq, _, _ = boxes.squared_distance(verts, tris, np.ascontiguousarray(x, dtype=np.float64))
        return np.sqrt(np.asarray(sq, dtype=float))

    def _mesh_winding(self, x: FloatArray) -> FloatArray:
        """Winding numbers ``(m,)`` of :meth:`_triangulation` about points (1 inside, 0 outside)."""
        if not len(x):
            return np.zeros(0)
        winding = self._triangulation()[3]
        return np.asarray(winding.winding_number(np.ascontiguousarray(x, dtype=np.float64)), dtype=float)

    def _may_contain(self, x: FloatArray) -> NDArray[np.bool_]:
        """Which points ``(m,)`` lie in the control-point box and the bounding sphere (the
        others are outside)."""
        box = self.surface.control_box
        near = np.all((x >= box[0]) & (x <= box[1]), axis=1)
        centre, radius = self.surface.bounding_sphere
        return near & (np.einsum("mi,mi->m", x - centre, x - centre) <= radius * radius)

    def surely_inside(self, points: ArrayLike, depth: float, *, triangulate: bool = True) -> NDArray[np.bool_]:
        """True ``(m,)`` for points known, without OCCT, to lie deeper than ``depth`` inside.

        A False says nothing. For an untrimmed surface the signed distance decides; for a
        trimmed B-rep surface a point is inside when it lies farther than ``depth`` and than
        :data:`MESH_SIGN_MARGIN` deflections from the solid's triangulation and the mesh's
        winding number about it exceeds 3/4 (the verdicts :meth:`_shared_verdicts` takes from
        the mesh). ``triangulate=False``: nothing is known of a B-rep surface whose
        triangulation has not been made yet (it is not made for this).
        """
        x = np.atleast_2d(np.asarray(points, dtype=float))
        out = np.zeros(len(x), dtype=bool)
        rows = np.flatnonzero(self._may_contain(x))
        if not len(rows):
            return out
        if self.surface.brep is None:
            out[rows] = self.signed_distance(x[rows]) < -depth
            return out
        if self._mesh is None and not triangulate:
            return out
        deep = self._mesh_distance(x[rows]) > max(depth, MESH_SIGN_MARGIN * MESH_SIGN_DEFLECTION * self.size)
        rows = rows[deep]
        out[rows] = self._mesh_winding(x[rows]) > 0.75
        return out

    def _has_clearance(self) -> bool:
        """Whether :meth:`clearance` gives bounds (its boxes made on the first call)."""
        if self._boxes is None:
            self._boxes = _clearance_boxes(self.surface)
        return bool(self._boxes)

    def clearance(self, points: ArrayLike) -> FloatArray | None:
        """A lower bound ``(m,)`` of the distance from each point to the surface, or None when
        the surface has a non-positive weight (no convex-hull property).

        The bound is the distance to the nearest convex hull of the control points of the
        surface's Bezier pieces, the larger pieces split more and those wholly outside a
        trimmed face's trim left out (:func:`_clearance_boxes`, about :data:`CLEARANCE_BOXES`
        sub-pieces in all), each hull bounded by its box and its slab (the larger of the two
        distances). The sub-pieces are queried in classes of similar size: per class, that
        distance to the :data:`CLEARANCE_NEAREST` nearest by box centre, and the distance to
        the last of those centres less the class's largest box half-diagonal for the others;
        less ``1e-6`` of the size.
        """
        x = np.atleast_2d(np.asarray(points, dtype=float))
        if not self._has_clearance():
            return None
        bound = np.full(len(x), np.inf)
        for b in self._boxes:
            k = min(CLEARANCE_NEAREST, len(b.lo))
            d, j = b.tree.query(x, k=k)
            d, j = d.reshape(len(x), k), j.reshape(len(x), k)
            gap = np.maximum(np.maximum(b.lo[j] - x[:, None], x[:, None] - b.hi[j]), 0.0)
            slab = np.abs(np.einsum("mkc,mkc->mk", x[:, None] - b.centre[j], b.normal[j])) - b.thickness[j]
            near = np.maximum(np.sqrt(np.einsum("mkc,mkc->mk", gap, gap)), slab)
            bound = np.minimum(bound, near.min(axis=1))
            if k < len(b.lo):
                bound = np.minimum(bound, d[:, -1] - b.half)
        return np.maximum(bound - 1e-6 * self.size, 0.0)

    def inside(
        self, points: ArrayLike, *, margin: float = 0.0, iterations: int = 12, pairs: NDArray[np.intp] | None = None,
        exact: bool = True,
    ) -> NDArray[np.bool_]:
        """True for points deeper than ``margin`` inside the surface.

        Points outside the control-point box or bounding sphere are outside without a
        closest-point query; for a trimmed B-rep surface, so are the points OCCT's classifier
        puts outside (only the ones inside are measured against ``margin``, and of
        ``SHARED_SIGNS_FROM`` or more points near it only those whose :meth:`clearance`, a lower
        bound of the distance, does not exceed it). ``pairs (k, 2)`` of neighbouring points (indices
        into ``points``) let the classifier share verdicts along them.

        ``exact=False`` makes it a coarse test for a trimmed B-rep surface, without OCCT: a
        point near the box and bounding sphere is inside when the winding number of the
        solid's triangulation (deflection :data:`MESH_SIGN_DEFLECTION` of the size) about it
        exceeds 1/2 and its distance to the triangulation exceeds ``margin``; so points within
        about that deflection of the surface may be put on the wrong side. For many points
        whose use does not need more, such as the nodes of a grid path that exact tests refine.
        """
        x = np.atleast_2d(np.asarray(points, dtype=float))
        near = self._may_contain(x)
        out = np.zeros(len(x), dtype=bool)
        if not np.any(near):
            return out
        if self.surface.brep is None:
            out[near] = self.signed_distance(x[near], iterations=iterations) < -margin
            return out
        rows = np.flatnonzero(near)
        if not exact:
            inside = self._mesh_winding(x[rows]) > 0.5
            rows = rows[inside]
            out[rows] = self._mesh_distance(x[rows]) > margin
            return out
        # the points' clearance (a lower bound of their distance) when the classifier shares
        # verdicts: an inside point clearing ``margin`` needs no closest-point query
        clear = self.clearance(x[rows]) if len(rows) >= SHARED_SIGNS_FROM else None
        found = self._classified_inside(x[rows], None if pairs is None else restrict_pairs(pairs, near), clear)
        rows = rows[found]
        if clear is not None:
            deep = clear[found] > margin
            out[rows[deep]] = True
            rows = rows[~deep]
        if len(rows):
            out[rows] = self.project(x[rows], iterations=iterations)[3] > margin
        return out
