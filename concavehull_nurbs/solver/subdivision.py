"""Machinery of the antipodal solver: prepared surfaces and Bezier node trees.

A :class:`Prepared` surface holds the rational Bezier sub-patches of a :class:`ClosedSurface`
(degree-elevated to one common degree so that every operation runs on one numpy batch) and a
fast evaluator of points and derivatives up to order 2. A :class:`NodeTree` is the lazily
refined subdivision hierarchy of those sub-patches used by the branch-and-bound loops: every
node stores its homogeneous control net, parameter rectangle, control-net bounding volumes and
split preference; normal cones (Bernstein coefficients of ``S_u x S_v``) are computed on demand.
The local polish of pairs of points lives in :mod:`concavehull_nurbs.solver.polish`.

Nothing here is public; :mod:`concavehull_nurbs.solver.antipodal` is the interface.
"""
from __future__ import annotations

from bisect import bisect_right
from functools import cached_property, lru_cache
from math import comb, sqrt
from weakref import WeakKeyDictionary

import numpy as np
from numpy.typing import NDArray

from ..geometry.bernstein import elevate, bezier_evaluate, halve, half_matrices, to_power, cones, normal_coefficients
from ..geometry.surface import ClosedSurface
from ..geometry.trim import BOUNDARY, INSIDE
from .. import _jit
from .._typing import FloatArray, IntArray
from . import _compiled
from .preparation import common_degree, edge_batches, patch_grids, plane_normals

__all__ = ["Prepared", "NodeTree", "pair_children", "prepare"]


_CACHE: "WeakKeyDictionary[ClosedSurface, Prepared]" = WeakKeyDictionary()


# --------------------------------------------------------------------------- prepared surface
class Prepared:
    """Bezier form of a :class:`ClosedSurface` for the solvers.

    Attributes
    ----------
    nets : (n, P + 1, Q + 1, 4) float
        Homogeneous nets of all rational Bezier sub-patches at one common degree ``(P, Q)``.
    ranges : (n, 2, 2) float
        ``[[u0, u1], [v0, v1]]`` of every sub-patch in its patch's parameters.
    patch : (n,) int
    rational : bool
        Whether some weights differ (rational arithmetic needed for normal cones).
    scale : float
        Diagonal of the control-point bounding box.
    """

    def __init__(self, surface: ClosedSurface) -> None:
        data, edges = surface.data, surface.edges
        nf = len(data)
        # one batch per patch; boundary edges of trimmed faces join as degenerate patches
        # (constant along v): the solvers then treat face-face, edge-face and edge-edge pairs
        # alike. The arrays are built batch-wise (solver.preparation): the same arrays as
        # patch by patch
        batches = [(b.nets, b.ranges, b.patch, b.breaks) for b in surface.bezier_pieces]
        batches += edge_batches(edges, nf)
        P = max(b[0].shape[1] for b in batches) - 1
        Q = max(b[0].shape[2] for b in batches) - 1
        # pieces of lower degree (edges, planar faces) elevated to (P, Q) once per net shape
        # (the elevation is elementwise: the same nets as one by one); a surface of one batch
        # at one degree shares its pieces' array (no copy)
        self.surface = surface
        self.P, self.Q = P, Q
        self.nets = common_degree([b[0] for b in batches], P, Q)
        self.pow_nets = np.ascontiguousarray(to_power(self.nets))
        counts = [b[0].shape[0] for b in batches]
        self.ranges = _jit.frozen(batches[0][1] if len(batches) == 1 else np.concatenate([b[1] for b in batches]))
        self.patch = np.repeat(np.array([b[2] for b in batches], np.intp), counts)
        w = self.nets[..., 3]
        self.rational = bool(np.ptp(w) > 1e-14 * np.max(np.abs(w)))
        box = surface.control_box  # the scale of step tolerances: the net, cheap and exact
        self.scale = float(np.linalg.norm(box[1] - box[0]))
        self.n_faces = nf
        self.edges = edges
        self.trims = [d.trim for d in data] + [None] * len(edges)
        self.has_trims = any(tr is not None for tr in self.trims)
        self.trimmed_patch = np.array([tr is not None for tr in self.trims], bool)
        self.domains = [d.domain for d in data]
        if edges:
            self.domains += list(np.array([(edge.domain, (0.0, 1.0)) for edge in edges], float))
        self.periodic = [(d.boundaries.get("u0") == "seam", d.boundaries.get("v0") == "seam") for d in data]
        self.periodic += [(False, False)] * len(edges)
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.intp)
        self.breaks, self.grids = patch_grids(self.ranges, self.patch,
                                              [(int(a), c, b[2], b[3]) for a, c, b in zip(starts, counts, batches)], len(self.domains))
        self.domain_arr = np.array(self.domains)  # (npatch, 2, 2)
        # planar faces (the caps of a cylinder, a box's sides): their normal cone is one exact
        # direction, S_u x S_v at the centre (zeros when not planar)
        self.plane_normal = plane_normals(self, data)
        # sides of a face's rectangle that are edges of the B-rep (solved as edge patches):
        # (npatch, 2, 2) bool, [direction, low/high]
        self.crease_sides = np.zeros((len(self.domains), 2, 2), bool)
        if edges:
            self.crease_sides[:nf] = [[[d.boundaries.get(f"{name}{side}") == "shared" for side in (0, 1)] for name in "uv"]
                                      for d in data]
        self.periodic_arr = np.array(self.periodic, bool)  # (npatch, 2)


    @cached_property
    def locate_tables(self) -> tuple[FloatArray, IntArray, FloatArray, IntArray, IntArray, IntArray]:
        """The sub-patch breaks and grids of all patches, concatenated for the compiled polish:
        ``(bu, bu_offsets, bv, bv_offsets, grid, grid_offsets)``; patch ``k``'s u breaks are
        ``bu[bu_offsets[k]:bu_offsets[k + 1]]`` and its grid is row-major from
        ``grid_offsets[k]``."""
        bu = [b[0] for b in self.breaks]
        bv = [b[1] for b in self.breaks]
        off = lambda parts: np.concatenate([[0], np.cumsum([len(p) for p in parts])]).astype(np.intp)  # noqa: E731
        grids = [g.ravel() for g in self.grids]
        return (np.ascontiguousarray(np.concatenate(bu), float), off(bu), np.ascontiguousarray(np.concatenate(bv), float), off(bv),
                np.ascontiguousarray(np.concatenate(grids), np.intp), off(grids))

    @cached_property
    def pole_points(self) -> FloatArray:
        """(m, 3) float: the distinct points of the collapsed edge rows (poles) of the surface."""
        x = self.nets[..., :3] / self.nets[..., 3:4]
        rows = [x[:, 0], x[:, -1], x[:, :, 0], x[:, :, -1]]  # (n, m, 3) each
        found = [r[:, 0][np.ptp(r, axis=1).max(axis=1) <= 1e-12 * self.scale] for r in rows]
        pts = np.concatenate(found) if found else np.zeros((0, 3))
        return np.unique(np.round(pts / max(self.scale, 1e-300), 9), axis=0) * self.scale if len(pts) else pts
    def locate(self, uv: FloatArray, patch: IntArray) -> tuple[IntArray, FloatArray]:
        """Sub-patch index and local parameters of global parameters.

        Parameters
        ----------
        uv : (m, 2) float
        patch : (m,) int

        Returns
        -------
        index : (m,) int
        local : (m, 2) float
        """
        if uv.shape[0] == 1:  # one point (an incumbent's ends, a normal): the same lookup, in Python
            k = 0 if len(self.grids) == 1 else int(patch[0])
            bu, bv = self.breaks[k]
            iu = min(max(bisect_right(bu, uv[0, 0]) - 1, 0), len(bu) - 2)
            iv = min(max(bisect_right(bv, uv[0, 1]) - 1, 0), len(bv) - 2)
            r = self.ranges[self.grids[k][iu, iv]][None]
            return np.array([self.grids[k][iu, iv]], np.intp), (uv - r[:, :, 0]) / (r[:, :, 1] - r[:, :, 0])
        idx = np.empty(uv.shape[0], np.intp)
        for k in (range(1) if len(self.grids) == 1 else np.unique(patch)):
            sel = slice(None) if len(self.grids) == 1 else patch == k
            bu, bv = self.breaks[k]
            iu = np.minimum(np.maximum(np.searchsorted(bu, uv[sel, 0], side="right") - 1, 0), len(bu) - 2)
            iv = np.minimum(np.maximum(np.searchsorted(bv, uv[sel, 1], side="right") - 1, 0), len(bv) - 2)
            idx[sel] = self.grids[k][iu, iv]
        r = self.ranges[idx]
        local = (uv - r[:, :, 0]) / (r[:, :, 1] - r[:, :, 0])
        return idx, local

    def derivatives(self, uv: FloatArray, patch: IntArray, order: int = 2) -> FloatArray:
        """Points and derivatives in global patch parameters.

        Parameters
        ----------
        uv : (m, 2) float
        patch : (m,) int
        order : int
            1 or 2.

        Returns
        -------
        d : (m, 6, 3) float
            ``S, S_u, S_v, S_uu, S_uv, S_vv`` (second derivatives zero when ``order == 1``).
        """
        idx, loc = self.locate(uv, patch)
        return bezier_evaluate(self.pow_nets[idx], self.ranges[idx], loc, self.P, self.Q, order)

    def face_point(self, uv: FloatArray, patch: int) -> tuple[FloatArray, int]:
        """Parameters and patch of a point on a face: edge points move to the edge's first face."""
        if patch < self.n_faces:
            return np.asarray(uv, float), int(patch)
        face, fuv = self.edges[patch - self.n_faces].face_uv([float(uv[0])])
        return fuv[0], face

    def valid(self, uv: FloatArray, patch: IntArray) -> NDArray[np.bool_]:
        """(m,) bool: which parameter points lie on the surface (inside their face's trim)."""
        uv = np.asarray(uv, float).reshape(-1, 2)
        ok = np.ones(uv.shape[0], bool)
        if not self.has_trims:
            return ok
        patch = np.asarray(patch, np.intp)
        for k in np.unique(patch):
            if self.trims[k] is not None:  # edges (k >= n_faces) carry no trim
                sel = patch == k
                ok[sel] = self.surface.inside_trim(uv[sel], int(k))
        return ok

    def normal(self, uv: FloatArray, patch: int) -> FloatArray:
        """(3,) float: the unit outward normal at one parameter pair (pole limit included).

        On a boundary edge: the normalised sum of its faces' normals (a direction inside the
        normal fan of a convex crease).
        """
        if patch >= self.n_faces:
            edge = self.edges[patch - self.n_faces]
            n = np.zeros(3)
            for which in range(len(edge.faces)):
                face, fuv = edge.face_uv([float(uv[0])], which)
                n += self.normal(fuv[0], face)
            return n / max(sqrt(n.dot(n)), 1e-300)
        d = self.derivatives(np.asarray(uv, float).reshape(1, 2), np.array([patch]), 1)[0]
        a, b = d[1], d[2]  # numpy.cross and numpy.linalg.norm, the same arithmetic
        n = np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])
        nn = sqrt(n.dot(n))
        if nn > 1e-10 * max(sqrt(a.dot(a)), sqrt(b.dot(b))) ** 2:
            return n / nn
        return self.surface.normals(np.asarray(uv, float).reshape(1, 2), patch)[0]

    def project(self, uv: FloatArray, patch: IntArray) -> FloatArray:
        """Wrap periodic directions and clamp the others into the patch domains."""
        dom = self.domain_arr[patch]
        per = self.periodic_arr[patch]
        lo, hi = dom[:, :, 0], dom[:, :, 1]
        span = hi - lo
        wrapped = lo + np.mod(uv - lo, span)
        return np.where(per, wrapped, np.minimum(np.maximum(uv, lo), hi))


def prepare(surface: ClosedSurface) -> Prepared:
    """The (cached) :class:`Prepared` form of a surface."""
    try:
        return _CACHE[surface]
    except (KeyError, TypeError):
        pass
    prep = Prepared(surface)
    try:
        _CACHE[surface] = prep
    except TypeError:  # pragma: no cover - surfaces are weak-referenceable
        pass
    return prep


# --------------------------------------------------------------------------- node tree
@lru_cache(maxsize=8)
def _binomials(n: int) -> FloatArray:
    """(n + 1, n + 1) float: ``[m, i]`` = m choose i (0 above the diagonal), for the compiled cones."""
    out = np.zeros((n + 1, n + 1))
    for m in range(n + 1):
        for i in range(m + 1):
            out[m, i] = comb(m, i)
    out.flags.writeable = False
    return out


def _root_cache(prep: Prepared, P: int, Q: int, create: bool = False) -> dict[str, np.ndarray] | None:
    """The per-surface record of its sub-patches' trim states and normal cones at degree ``(P, Q)``.

    Arrays of one row per sub-patch of ``prep``: ``state`` (int8, -1 unknown), ``corner_ok``
    (4 bool), ``cone_cos`` (-2 unknown) and ``cone_axis`` (3,). None when not recorded yet
    (and ``create`` is false) or when ``prep`` keeps no record.
    """
    store = getattr(prep, "_roots", None)
    if store is None:
        if not create or not isinstance(prep.__dict__, dict) or type(prep) is not Prepared:
            return None
        store = prep._roots = {}
    known = store.get((P, Q))
    if known is None and create:
        n = prep.nets.shape[0]
        known = store[(P, Q)] = {"state": np.full(n, -1, np.int8), "corner_ok": np.zeros((n, 4), bool),
                                 "cone_cos": np.full(n, -2.0), "cone_axis": np.zeros((n, 3))}
    return known


#: nodes a tree reserves beyond its roots, at most (small trees reserve three times their roots;
#: the arrays grow by doubling when a solve needs more): ~1.5 kB each
_HEADROOM = 1 << 14
#: nodes whose derivative enclosures are computed in one batch (the temporaries of
#: :func:`~concavehull_nurbs.solver.certify.derivative_enclosures` take ~3 kB a node)
_ENCLOSURE_BATCH = 1 << 13
_IN_PLANE = 1e-3  # weight of in-plane control-net curvature in a node's split preference
_EXTENT = 1e-4  # weight of a node's extent along a direction in its split preference (long flat sides split too)
class NodeTree:
    """Lazily refined subdivision tree over the Bezier sub-patches of one or more surfaces.

    Node arrays grow as nodes are split. A node splits at the middle of the parameter
    directions whose flatness defect is within a factor 4 of its worst one (2 or 4 children,
    ``child[i]`` padded with ``-1``); the roots are the sub-patches, ``roots[s]`` those of
    surface ``s``; ``patch`` indexes the patches of each node's own surface.
    """

    _FIELDS = ("net", "pts", "lo", "hi", "cen", "rad", "score", "dirs", "rng", "patch", "depth",
               "child", "nchild", "corners", "cone_axis", "cone_cos", "detail", "owner", "state", "corner_ok", "crease", "enc_lo", "enc_hi", "enc_ok", "enc_done")

    def __init__(self, *preps: Prepared) -> None:
        # one tree for all sides of a solve: every split and bound then runs as one batch;
        # the sides' sub-patches are degree-elevated to a common degree (exact)
        self.P = max(p.P for p in preps)
        self.Q = max(p.Q for p in preps)
        self.rational = any(p.rational for p in preps)
        self.n = 0
        nets = []
        for p in preps:
            net = p.nets
            while net.shape[1] - 1 < self.P:
                net = elevate(net, 0)
            while net.shape[2] - 1 < self.Q:
                net = elevate(net, 1)
            nets.append(net)
        counts = [p.nets.shape[0] for p in preps]
        starts = np.cumsum([0] + counts[:-1])
        faces = [int(np.count_nonzero(p.patch < p.n_faces)) for p in preps]
        self.roots = [np.arange(a, a + f) for a, f in zip(starts, faces)]  # face sub-patches
        self.edge_roots = [np.arange(a + f, a + c) for a, f, c in zip(starts, faces, counts)]
        self.trims = [p.trims for p in preps]
        self.has_creases = any(p.crease_sides.any() for p in preps)
        self.has_trims = any(p.has_trims for p in preps) or self.has_creases
        self._crease_sides = [p.crease_sides for p in preps]
        self._plane_normals = [p.plane_normal for p in preps]
        self._domains = [p.domain_arr for p in preps]
        total = sum(counts)
        cap = max(64, total + min(3 * total, _HEADROOM))
        P1, Q1 = self.P + 1, self.Q + 1
        self.net = np.empty((cap, P1, Q1, 4))
        self.pts = np.empty((cap, 3, P1 * Q1))  # component-first Cartesian control points
        self.lo = np.empty((cap, 3))
        self.hi = np.empty((cap, 3))
        self.cen = np.empty((cap, 3))
        self.rad = np.empty(cap)
        self.score = np.empty(cap)
        self.dirs = np.empty(cap, np.intp)
        self.rng = np.empty((cap, 2, 2))
        self.patch = np.empty(cap, np.intp)
        self.depth = np.empty((cap, 2), np.intp)
        self.child = np.empty((cap, 4), np.intp)
        self.nchild = np.empty(cap, np.intp)
        self.corners = np.empty((cap, 4, 3))
        self.cone_axis = np.empty((cap, 3))
        self.cone_cos = np.empty(cap)
        self.detail = np.empty(cap, bool)
        self.owner = np.empty(cap, np.intp)
        self.state = np.empty(cap, np.int8)  # trim state: INSIDE, OUTSIDE, BOUNDARY, -1 unknown
        self.corner_ok = np.empty((cap, 4), bool)  # corners usable as surface points
        self.crease = np.empty(cap, bool)  # touches a rectangle side that is a B-rep edge
        self.enc_lo = np.empty((cap, 6, 3))  # derivative enclosures, computed on demand
        self.enc_hi = np.empty((cap, 6, 3))
        self.enc_ok = np.empty(cap, bool)
        self.enc_done = np.empty(cap, bool)
        self._proj_dir: FloatArray | None = None
        self._proj_n = 0
        self._proj = np.empty((0, 2))
        owner = np.repeat(np.arange(len(preps)), counts)
        patch = np.concatenate([p.patch for p in preps])
        trimmed = np.concatenate([p.trimmed_patch[p.patch] for p in preps])
        self._append(nets[0] if len(nets) == 1 else np.concatenate(nets), np.concatenate([p.ranges for p in preps]), patch,
                     np.zeros((sum(counts), 2), np.intp), owner, np.where(trimmed, -1, INSIDE).astype(np.int8))
        # what is known of the roots from earlier trees on the same surfaces (their trim
        # states and normal cones depend only on the sub-patch and the common degree)
        self._preps = preps
        self._starts = [int(a) for a in starts]
        self._counts = counts
        self.n_roots = sum(counts)
        for p, a, c in zip(preps, self._starts, counts):
            known = _root_cache(p, self.P, self.Q)
            if known is None:
                continue
            sl = slice(a, a + c)
            st = known["state"]
            done = st >= 0
            if np.any(done):
                self.state[sl][done] = st[done]
                self.corner_ok[sl][done] = known["corner_ok"][done]
            cd = known["cone_cos"] >= -1.5
            if np.any(cd):
                self.cone_cos[sl][cd] = known["cone_cos"][cd]
                self.cone_axis[sl][cd] = known["cone_axis"][cd]

    def _remember(self, nodes: IntArray) -> None:
        """Keep the trim states and normal cones of root nodes on their surfaces' caches."""
        nodes = nodes[nodes < self.n_roots]
        if nodes.size == 0:
            return
        for p, a, c in zip(self._preps, self._starts, self._counts):
            mine = nodes[(nodes >= a) & (nodes < a + c)]
            if mine.size == 0:
                continue
            known = _root_cache(p, self.P, self.Q, create=True)
            if known is None:
                continue
            loc = mine - a
            known["state"][loc] = self.state[mine]
            known["corner_ok"][loc] = self.corner_ok[mine]
            known["cone_cos"][loc] = self.cone_cos[mine]
            known["cone_axis"][loc] = self.cone_axis[mine]

    def _grow(self, need: int) -> None:
        cap = self.net.shape[0]
        if need <= cap:
            return
        new = max(need, 2 * cap)
        for name in self._FIELDS:
            old = getattr(self, name)
            arr = np.empty((new,) + old.shape[1:], old.dtype)
            arr[: self.n] = old[: self.n]
            setattr(self, name, arr)

    def _append(self, nets: FloatArray, rng: FloatArray, patch: IntArray, depth: IntArray,
                owner: IntArray, state: NDArray[np.int8]) -> IntArray:
        k = nets.shape[0]
        self._grow(self.n + k)
        sl = slice(self.n, self.n + k)
        P1, Q1 = nets.shape[1], nets.shape[2]
        self.net[sl] = nets
        if _compiled.enabled():
            flat, lo, hi, cen, rad, corners = _compiled.kernels().node_geometry(_jit.frozen(nets))
            self.pts[sl] = flat
            self.lo[sl], self.hi[sl], self.cen[sl], self.rad[sl], self.corners[sl] = lo, hi, cen, rad, corners
        else:
            # Cartesian points component-first, (k, 3, P + 1, Q + 1): reductions run on the last axis
            pts = np.ascontiguousarray((nets[..., :3] / nets[..., 3:4]).transpose(0, 3, 1, 2))
            flat = pts.reshape(k, 3, P1 * Q1)
            lo, hi = flat.min(axis=2), flat.max(axis=2)
            cen = 0.5 * (lo + hi)
            self.pts[sl] = flat
            self.lo[sl], self.hi[sl], self.cen[sl] = lo, hi, cen
            self.rad[sl] = 0.5 * np.sqrt(np.einsum("kc,kc->k", hi - lo, hi - lo))  # the box's half-diagonal
            self.corners[sl] = flat[:, :, [0, (P1 - 1) * Q1, Q1 - 1, P1 * Q1 - 1]].transpose(0, 2, 1)  # (k, 4, 3)
        self.detail[sl] = False
        self.rng[sl] = rng
        self.patch[sl] = patch
        self.depth[sl] = depth
        self.child[sl] = -1
        self.nchild[sl] = 0
        self.cone_cos[sl] = -2.0  # not computed
        self.owner[sl] = owner
        self.state[sl] = state
        self.enc_done[sl] = False
        if not self.has_trims:  # nothing trimmed, no B-rep edges: every node is inside
            self.corner_ok[sl] = True
            self.crease[sl] = False
            ids = np.arange(self.n, self.n + k)
            self.n += k
            return ids
        self.corner_ok[sl] = (np.asarray(state) == INSIDE)[:, None]
        crease = np.zeros(k, bool)
        for o in (np.unique(owner) if self.has_creases else ()):
            sides = self._crease_sides[int(o)]
            if not sides.any():
                continue
            sel = np.flatnonzero(owner == o)
            dom = self._domains[int(o)][patch[sel]]  # (m, 2, 2)
            span = dom[:, :, 1] - dom[:, :, 0]
            at = np.abs(rng[sel] - dom) <= 1e-12 * span[:, :, None]  # node side on the patch side
            crease[sel] = np.any(at & sides[patch[sel]], axis=(1, 2))
        self.crease[sl] = crease
        ids = np.arange(self.n, self.n + k)
        self.n += k
        return ids

    def extent_along(self, e: FloatArray, nodes: IntArray) -> tuple[FloatArray, FloatArray]:
        """Smallest and largest projections of nodes' control points on a direction.

        Cached for one direction at a time (the solver's best direction changes rarely);
        nodes appended since the last call are projected in one batch.
        """
        if self._proj_dir is None or not np.array_equal(self._proj_dir, e):
            self._proj_dir = np.array(e, float)
            self._proj_n = 0
            self._proj = np.empty((self.net.shape[0], 2))
        if self._proj.shape[0] < self.n:
            grown = np.empty((self.net.shape[0], 2))
            grown[: self._proj_n] = self._proj[: self._proj_n]
            self._proj = grown
        if self._proj_n < self.n:
            pr = np.einsum("c,kcm->km", self._proj_dir, self.pts[self._proj_n : self.n])
            self._proj[self._proj_n : self.n, 0] = pr.min(axis=1)
            self._proj[self._proj_n : self.n, 1] = pr.max(axis=1)
            self._proj_n = self.n
        ext = self._proj[nodes]
        return ext[:, 0], ext[:, 1]

    def details(self, nodes: IntArray) -> None:
        """Compute the split preferences of nodes (lazily: most children are discarded by
        their bounds before these are needed)."""
        todo = np.unique(nodes[~self.detail[nodes]])
        if todo.size == 0:
            return
        k = todo.size
        P1, Q1 = self.P + 1, self.Q + 1
        if _compiled.enabled():
            self.score[todo], self.dirs[todo] = _compiled.kernels().node_details(self.pts, self.corners, todo, P1, Q1, _IN_PLANE, _EXTENT)
            self.detail[todo] = True
            return
        flat = self.pts[todo]
        pts = flat.reshape(k, 3, P1, Q1)
        corners = self.corners[todo]
        # the node's plane: the lower bounds project on (near) normal directions, so what
        # needs splitting is the net's defect out of its plane (in-plane curvature, e.g. the
        # rings of a polar wedge, does not weaken them)
        d1, d2 = corners[:, 3] - corners[:, 0], corners[:, 2] - corners[:, 1]
        nrm = np.stack([d1[:, 1] * d2[:, 2] - d1[:, 2] * d2[:, 1], d1[:, 2] * d2[:, 0] - d1[:, 0] * d2[:, 2],
                        d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]], axis=1)
        nn = np.sqrt(np.einsum("kc,kc->k", nrm, nrm))
        nrm = nrm / np.maximum(nn, 1e-300)[:, None]

        # flatness: second differences along u and v and the twist of the net, measured out of
        # the node's plane (plus a small in-plane share); extents as a weak tie-breaker
        parts = [pts[:, :, 1:, 1:] - pts[:, :, 1:, :-1] - pts[:, :, :-1, 1:] + pts[:, :, :-1, :-1]]
        if P1 >= 3:
            parts.append(pts[:, :, 2:] - 2 * pts[:, :, 1:-1] + pts[:, :, :-2])
        if Q1 >= 3:
            parts.append(pts[:, :, :, 2:] - 2 * pts[:, :, :, 1:-1] + pts[:, :, :, :-2])
        sizes = [p.shape[2] * p.shape[3] for p in parts]
        d = np.concatenate([p.reshape(k, 3, -1) for p in parts], axis=2)
        normal = np.abs(nrm[:, 0, None] * d[:, 0] + nrm[:, 1, None] * d[:, 1] + nrm[:, 2, None] * d[:, 2])
        full = d[:, 0] ** 2 + d[:, 1] ** 2 + d[:, 2] ** 2
        starts = np.cumsum([0] + sizes[:-1])
        dfx = np.maximum.reduceat(normal, starts, axis=1) + _IN_PLANE * np.sqrt(np.maximum.reduceat(full, starts, axis=1))
        tw = dfx[:, 0]
        du2 = dfx[:, 1] if P1 >= 3 else np.zeros(k)
        dv2 = dfx[:, -1] if Q1 >= 3 else np.zeros(k)
        eu = np.linalg.norm(corners[:, 1] - corners[:, 0], axis=1)
        ev = np.linalg.norm(corners[:, 2] - corners[:, 0], axis=1)
        su = du2 + 0.5 * tw + _EXTENT * eu
        sv = dv2 + 0.5 * tw + _EXTENT * ev
        top = np.maximum(su, sv)
        self.score[todo] = top
        self.dirs[todo] = np.where(su >= 0.25 * top, 1, 0) + np.where(sv >= 0.25 * top, 2, 0)
        self.detail[todo] = True

    def split(self, nodes: IntArray, max_depth: int) -> IntArray:
        """Children of nodes (created when missing).

        Parameters
        ----------
        nodes : (k,) int
        max_depth : int
            Splits per parameter direction allowed; a node that cannot split any more has
            itself as its only child.

        Returns
        -------
        children : (k, 4) int
            Padded with ``-1``.
        """
        nodes = np.asarray(nodes, np.intp)
        todo = np.unique(nodes[self.nchild[nodes] == 0])
        if todo.size:
            dirs = self.dirs[todo]  # callers have computed the nodes' details
            ok_u = self.depth[todo, 0] < max_depth
            ok_v = self.depth[todo, 1] < max_depth
            want_u = (dirs & 1).astype(bool) & ok_u
            want_v = (dirs & 2).astype(bool) & ok_v
            none = ~want_u & ~want_v
            want_u |= none & ok_u
            want_v |= none & ~ok_u & ok_v
            stuck = ~want_u & ~want_v
            self.child[todo[stuck], 0] = todo[stuck]
            self.nchild[todo[stuck]] = -1
            code = want_u.astype(int) + 2 * want_v.astype(int)
            if _compiled.enabled():
                self._split_compiled(todo, code)
                return self.child[nodes]
            nets, rngs, pats, deps, owners, counts, whose, states = [], [], [], [], [], [], [], []
            for c in (1, 2, 3):
                sel = todo[code == c]
                if sel.size == 0:
                    continue
                net = self.net[sel][:, None]
                rr = self.rng[sel][:, None]
                dd = self.depth[sel][:, None]
                for ax in (0, 1):
                    if (c >> ax) & 1:
                        net, rr, dd = halve(net, rr, dd, ax)
                cnt = net.shape[1]
                nets.append(net.reshape((-1,) + net.shape[2:]))
                rngs.append(rr.reshape(-1, 2, 2))
                deps.append(dd.reshape(-1, 2))
                pats.append(np.repeat(self.patch[sel], cnt))
                whose.append(np.repeat(self.owner[sel], cnt))
                # children of a node inside its trim are inside; others are classified on demand
                if self.has_trims:
                    states.append(np.repeat(np.where(self.state[sel] == INSIDE, INSIDE, -1).astype(np.int8), cnt))
                owners.append(sel)
                counts.append(cnt)
            if nets:
                ids = self._append(np.concatenate(nets), np.concatenate(rngs), np.concatenate(pats), np.concatenate(deps),
                                   np.concatenate(whose), np.concatenate(states) if self.has_trims else INSIDE)
                pos = 0
                for sel, cnt in zip(owners, counts):
                    self.child[sel, :cnt] = ids[pos : pos + cnt * sel.size].reshape(sel.size, cnt)
                    self.nchild[sel] = cnt
                    pos += cnt * sel.size
        return self.child[nodes]

    def _split_compiled(self, todo: IntArray, code: IntArray) -> None:
        """The children of ``todo`` split by ``code`` (1 u, 2 v, 3 both; 0 not at all), made by
        the compiled kernel in the order of the numpy code of :meth:`split`."""
        code = code.astype(np.intp)
        if not np.any(code):
            return
        nets, rngs, deps, parent, first = _compiled.kernels().halve_nodes(
            self.net, self.rng, self.depth, todo, code, half_matrices(self.P), half_matrices(self.Q))
        par = todo[parent]
        states = np.where(self.state[par] == INSIDE, INSIDE, -1).astype(np.int8) if self.has_trims else INSIDE
        ids = self._append(nets, rngs, self.patch[par], deps, self.owner[par], states)
        for cnt, c in ((2, 1), (2, 2), (4, 3)):
            rows = np.flatnonzero(code == c)
            if rows.size:
                self.child[todo[rows], :cnt] = ids[0] + first[rows, None] + np.arange(cnt)
                self.nchild[todo[rows]] = cnt

    def split_level(self, ia: IntArray, ib: IntArray, max_depth: int, e: FloatArray | None, refine_below: float,
                    crowded: int, size_share: float, split_share: float) -> tuple[IntArray, IntArray, FloatArray, bool]:
        """One level of the branch and bound in one compiled pass (a tree without trims or
        creases): the side(s) of each pair to split (its need of splitting, :meth:`details`
        plus ``size_share`` of its radius, at least ``split_share`` of the pair's larger one),
        the child pairs (:func:`pair_children`) and their control-net bounds
        (:func:`concavehull_nurbs.solver.bounds.pair_lower_bounds`, the corner planes tried
        below ``refine_below`` when more than ``crowded`` pairs).

        Returns
        -------
        ca, cb : (m,) int
        lb : (m,) float
        stuck : bool
            Whether some pair could not be split on its chosen sides (depth budget).
        """
        K = _compiled.kernels()
        ia = np.ascontiguousarray(ia, np.intp)
        ib = np.ascontiguousarray(ib, np.intp)
        ee = np.zeros(3) if e is None else np.ascontiguousarray(e, float)
        Mu, Mv = half_matrices(self.P), half_matrices(self.Q)
        for _ in range(2):  # the second pass has the rows it asked for
            n, ca, cb, lb, stuck = K.split_level(
                self.net, self.rng, self.depth, self.patch, self.owner, self.state, self.child, self.nchild, self.dirs,
                self.score, self.detail, self.pts, self.lo, self.hi, self.cen, self.rad, self.corners, self.cone_cos,
                self.enc_done, self.corner_ok, self.crease, self.n, ia, ib, max_depth, Mu, Mv, size_share, split_share,
                _IN_PLANE, _EXTENT, ee, e is not None, float(refine_below), crowded, INSIDE)
            if n >= 0:
                self.n = n
                return ca, cb, lb, bool(stuck)
            self._grow(-n)
        raise AssertionError("node arrays not grown")  # pragma: no cover

    def normal_cones(self, nodes: IntArray) -> tuple[FloatArray, FloatArray]:
        """Normal cones (axis (k, 3), cos of half-angle (k,)) of nodes, computed on demand."""
        nodes = np.asarray(nodes, np.intp)
        todo = todo0 = np.unique(nodes[self.cone_cos[nodes] < -1.5])
        if todo.size:
            owner, patch = self.owner[todo], self.patch[todo]
            plane = np.empty((todo.size, 3))
            for o, normals in enumerate(self._plane_normals):  # the planar faces' exact normals
                sel = owner == o
                plane[sel] = normals[patch[sel]]
            flat = np.any(plane != 0, axis=1)
            if np.any(flat):
                self.cone_axis[todo[flat]] = plane[flat]
                self.cone_cos[todo[flat]] = 1.0
                todo = todo[~flat]
        if todo.size:
            if _compiled.enabled():
                ax, cc = _compiled.kernels().normal_cones(np.ascontiguousarray(self.net[todo]), self.rational,
                                                          _binomials(3 * max(self.P, self.Q) + 1))
            else:
                ax, cc = cones(normal_coefficients(self.net[todo], self.rational))
            self.cone_axis[todo] = ax
            self.cone_cos[todo] = cc
        if todo0.size:
            self._remember(todo0)
        return self.cone_axis[nodes], self.cone_cos[nodes]

    def enclosures(self, nodes: IntArray) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
        """Bounds ``(k, 6, 3)`` of ``S`` and its derivatives up to order 2 over nodes (local
        parameters; :func:`concavehull_nurbs.solver.certify.derivative_enclosures`), computed on
        demand, and whether each is valid."""
        from .certify import derivative_enclosures

        nodes = np.asarray(nodes, np.intp)
        todo = np.unique(nodes[~self.enc_done[nodes]])
        for s in range(0, todo.size, _ENCLOSURE_BATCH):  # node by node: the batches change no bit
            part = todo[s : s + _ENCLOSURE_BATCH]
            lo, hi, ok = derivative_enclosures(self.net[part], self.rational)
            self.enc_lo[part], self.enc_hi[part], self.enc_ok[part] = lo, hi, ok
            self.enc_done[part] = True
        return self.enc_lo[nodes], self.enc_hi[nodes], self.enc_ok[nodes]

    def trim_states(self, nodes: IntArray) -> NDArray[np.int8]:
        """(k,) int8: where nodes lie relative to their face's trim (classified on demand).

        ``INSIDE`` for every node of an untrimmed patch or an edge; for a ``BOUNDARY`` node
        the corners inside the trim are recorded in ``corner_ok``.
        """
        nodes = np.asarray(nodes, np.intp)
        todo = np.unique(nodes[self.state[nodes] < 0])
        if todo.size:
            keys = self.owner[todo] * (1 << 32) + self.patch[todo]
            for key in np.unique(keys):
                sel = todo[keys == key]
                trim = self.trims[int(self.owner[sel[0]])][int(self.patch[sel[0]])]
                self.state[sel], self.corner_ok[sel] = _rect_states(trim, self.rng[sel])
            self._remember(todo)
        return self.state[nodes]

    def centre_uv(self, nodes: IntArray) -> FloatArray:
        """(k, 2) float: parameter centres of nodes."""
        return self.rng[nodes].mean(axis=2)


def _corner_points(r: FloatArray) -> FloatArray:
    """(4 k, 2) float: the corners of parameter rectangles ``(k, 2, 2)``, four per rectangle
    (``(u0, v0), (u1, v0), (u0, v1), (u1, v1)``)."""
    return np.stack([r[:, 0, [0, 1, 0, 1]], r[:, 1, [0, 0, 1, 1]]], axis=2).reshape(-1, 2)


def _rect_states(trim, r: FloatArray) -> tuple[NDArray[np.int8], NDArray[np.bool_]]:
    """Trim states of rectangles ``r (k, 2, 2)`` of one face and which of their corners lie
    inside it: :meth:`~concavehull_nurbs.geometry.trim.TrimRegion.classify_rects` (a
    rectangle no trimming curve meets has its centre's state), with the corners of the
    rectangles that one meets classified in the same batch as the centres.

    Returns
    -------
    state : (k,) int8
    corner_ok : (k, 4) bool
        All true inside, all false outside, the corners' own states on the boundary.
    """
    touched = trim.touches(r)
    if np.all(touched):  # every rectangle on the boundary (a face's own): only corners
        return np.full(r.shape[0], BOUNDARY, np.int8), (trim.classify_points(_corner_points(r)) == INSIDE).reshape(-1, 4)
    free, hit = np.flatnonzero(~touched), np.flatnonzero(touched)
    cs = trim.classify_points(np.concatenate([r[free].mean(axis=2), _corner_points(r[hit])]))
    state = np.full(r.shape[0], BOUNDARY, np.int8)
    state[free] = cs[: free.size]
    ok = np.zeros((r.shape[0], 4), bool)
    ok[hit] = (cs[free.size :] == INSIDE).reshape(-1, 4)
    late = free[state[free] == BOUNDARY]  # undecided centres: boundary rectangles too
    if late.size:
        ok[late] = (trim.classify_points(_corner_points(r[late])) == INSIDE).reshape(-1, 4)
    ok[state == INSIDE] = True
    return state, ok


def pair_children(
    ta: NodeTree, tb: NodeTree, ia: IntArray, ib: IntArray, split_a: NDArray[np.bool_], split_b: NDArray[np.bool_], max_depth: int
) -> tuple[IntArray, IntArray, NDArray[np.bool_]]:
    """Child pairs of sub-patch pairs, splitting the chosen sides.

    Parameters
    ----------
    ia, ib : (k,) int
    split_a, split_b : (k,) bool
        Which side(s) of each pair to split.

    Returns
    -------
    ca, cb : (n,) int
        The child pairs.
    stuck : (k,) bool
        Pairs neither of whose chosen sides could be split (depth budget).
    """
    k = ia.size
    ca = np.full((k, 4), -1, np.intp)
    cb = np.full((k, 4), -1, np.intp)
    ca[:, 0] = ia
    cb[:, 0] = ib
    grew = np.zeros(k, bool)
    if ta is tb:  # one tree: one batched split of both sides
        ra, rb = np.flatnonzero(split_a), np.flatnonzero(split_b)
        ch = ta.split(np.concatenate([ia[ra], ib[rb]]), max_depth)
        cha, chb = ch[: ra.size], ch[ra.size :]
        real = cha[:, 0] != ia[ra]
        ca[ra[real]] = cha[real]
        grew[ra[real]] = True
        real = chb[:, 0] != ib[rb]
        cb[rb[real]] = chb[real]
        grew[rb[real]] = True
    else:
        for tree, nodes, split, out in ((ta, ia, split_a, ca), (tb, ib, split_b, cb)):
            if np.any(split):
                rows = np.flatnonzero(split)
                ch = tree.split(nodes[rows], max_depth)
                real = ch[:, 0] != nodes[rows]
                out[rows[real]] = ch[real]
                grew[rows[real]] = True
    stuck = ~grew
    na = np.broadcast_to(ca[:, :, None], (k, 4, 4))[grew]
    nb = np.broadcast_to(cb[:, None, :], (k, 4, 4))[grew]
    valid = (na >= 0) & (nb >= 0)
    return na[valid], nb[valid], stuck
