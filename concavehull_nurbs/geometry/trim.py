"""Trimmed faces: the part of a patch's parameter rectangle bounded by its trimming curves.

A face of a B-rep (a STEP cylinder's planar cap, a face with a hole) is a NURBS patch
restricted to a region of its parameter rectangle. The region is bounded by the face's
parameter-space edge curves (pcurves); here they are a set of rational Bezier pieces in
homogeneous form ``(w u, w v, w)`` and the region is everything the even-odd rule puts inside
them. Both queries are exact up to floating point, not polygon approximations:

* :meth:`TrimRegion.classify_points` casts a ray in +u from each point. A piece whose control
  box lies left of, above or below the point adds no crossing; one lying wholly to the right
  adds the parity of its end points' sides (the end points interpolate the curve); any other
  piece contains the point in its box and is halved (de Casteljau). A point whose pieces stay
  ambiguous down to ``resolution`` is reported as on the boundary.
* :meth:`TrimRegion.classify_rects` first decides whether the curves meet a rectangle (a
  piece's end point inside the rectangle: yes; its box disjoint: no; else halve), then
  classifies the centre of a rectangle the curves miss.

Pieces are halved lazily and the children kept, so repeated queries near the same stretch of
boundary reuse the refinement.
"""
from __future__ import annotations

from bisect import bisect_right
from types import ModuleType
from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _jit
from .bernstein import half_matrices
from .bezier import decompose_axis
from .._typing import FloatArray, IntArray

__all__ = ["TrimRegion", "OUTSIDE", "INSIDE", "BOUNDARY"]


OUTSIDE, INSIDE, BOUNDARY = 0, 1, 2
_MAX_ROUNDS = 64  # halvings of a piece before a query counts as ambiguous
_CHUNK = 512  # queries classified together (bounds the memory of the query-piece frontier)
_MAX_PIECES = 200_000  # refined pieces kept between queries (the refinement is a cache)
_MAX_FRONTIER = 1 << 20  # query-piece pairs of one halving round of a rectangle query


def _import_kernels() -> ModuleType:
    from . import _trim_kernels  # numba

    return _trim_kernels


_load_kernels = _jit.loader(_import_kernels)


def _kernels() -> ModuleType | None:
    """The compiled classification loop (numba, imported on first use) when switched on, else None.

    The switch is :data:`concavehull_nurbs._jit.ENABLED` (``CONCAVEHULL_NUMBA=0`` selects the
    numpy reference); when numba cannot be imported the numpy path runs.
    """
    return _load_kernels() if _jit.ENABLED else None


def _segment_meets_rect(a: FloatArray, b: FloatArray, r: FloatArray, eps: float) -> NDArray[np.bool_]:
    """(k,) bool: whether segments ``a -> b`` meet closed rectangles ``r`` (grown by ``eps``)."""
    t0 = np.zeros(a.shape[0])
    t1 = np.ones(a.shape[0])
    ok = np.ones(a.shape[0], bool)
    d = b - a
    for ax in (0, 1):
        lo, hi = r[:, ax, 0] - eps, r[:, ax, 1] + eps
        par = d[:, ax] == 0
        ok &= ~par | ((a[:, ax] >= lo) & (a[:, ax] <= hi))
        with np.errstate(divide="ignore", invalid="ignore"):
            ta = (lo - a[:, ax]) / d[:, ax]
            tb = (hi - a[:, ax]) / d[:, ax]
        t_in = np.where(par, 0.0, np.minimum(ta, tb))
        t_out = np.where(par, 1.0, np.maximum(ta, tb))
        t0 = np.maximum(t0, t_in)
        t1 = np.minimum(t1, t_out)
    return ok & (t0 <= t1)


WELD = 1e-12  # piece ends closer than this share one point (relative to the trim's extent)


def _weld_ends(nets: FloatArray) -> None:
    """Give the ends of pieces that meet one common point, in place (nets ``(k, p + 1, 3)``).

    The ray test decides a crossing from the pieces' end points. Where two pieces meet (knot
    insertion, or the start and end of a closed edge) their copies of the junction can differ
    in the last bits; a point whose ray passes between them would then see the junction once
    or twice and get the wrong parity, however far it is from the curve.
    """
    w0, w1 = nets[:, 0, 2:], nets[:, -1, 2:]
    ends = np.concatenate([nets[:, 0, :2] / w0, nets[:, -1, :2] / w1])  # (2k, 2)
    if not np.all(np.isfinite(ends)):
        return
    extent = float(np.max(np.abs(ends))) + float(np.max(np.ptp(ends, axis=0)))
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    pairs = cKDTree(ends).query_pairs(WELD * max(extent, 1e-300), output_type="ndarray")
    if pairs.size == 0:
        return
    m = ends.shape[0]
    graph = coo_matrix((np.ones(pairs.shape[0]), (pairs[:, 0], pairs[:, 1])), shape=(m, m))
    _, label = connected_components(graph, directed=False)
    first = np.full(m, m, np.intp)
    np.minimum.at(first, label, np.arange(m))  # each cluster's point: its lowest index
    snapped = ends[first[label]]
    k = nets.shape[0]
    nets[:, 0, :2] = snapped[:k] * w0
    nets[:, -1, :2] = snapped[k:] * w1


def _elevate_curve(net: FloatArray, to: int) -> FloatArray:
    """Degree-elevate Bezier curve nets ``(k, p + 1, d)`` to degree ``to``."""
    while net.shape[1] - 1 < to:
        n = net.shape[1] - 1
        out = np.empty((net.shape[0], n + 2, net.shape[2]))
        out[:, 0], out[:, n + 1] = net[:, 0], net[:, n]
        a = (np.arange(1, n + 1) / (n + 1))[None, :, None]
        out[:, 1 : n + 1] = a * net[:, :n] + (1.0 - a) * net[:, 1:]
        net = out
    return net


def bezier_pieces(ctrlw: ArrayLike, knots: ArrayLike, degree: int) -> list[FloatArray]:
    """Rational Bezier segments of a clamped B-spline curve (knot insertion).

    Parameters
    ----------
    ctrlw : (n, d) float
        Homogeneous control points (last column the weight).
    knots : (n + degree + 1,) float
    degree : int

    Returns
    -------
    list of (degree + 1, d) float
    """
    cw, kv = decompose_axis(np.asarray(ctrlw, float), np.asarray(knots, float), int(degree))
    breaks = np.unique(kv)
    return [cw[i * degree : i * degree + degree + 1].copy() for i in range(len(breaks) - 1)]


class TrimRegion:
    """The trimmed part of a parameter rectangle.

    Parameters
    ----------
    curves : sequence of (ctrlw, knots, degree)
        The trimming curves in parameter space: homogeneous control points ``(n, 3)`` =
        ``(w u, w v, w)`` with positive weights, clamped knots. Together they must form closed
        loops; orientation and order do not matter (even-odd rule).
    resolution : float
        Parameter distance under which a point counts as on the boundary.
    """

    def __init__(self, curves: Sequence[tuple[ArrayLike, ArrayLike, int]], resolution: float = 1e-12) -> None:
        pieces: list[FloatArray] = []
        for cw, kv, p in curves:
            pieces.extend(bezier_pieces(cw, kv, p))
        if not pieces:
            raise ValueError("a trimmed region needs at least one trimming curve")
        deg = max(pc.shape[0] - 1 for pc in pieces)
        self.degree = deg
        nets = np.concatenate([_elevate_curve(pc[None], deg) for pc in pieces])
        if np.any(nets[..., 2] <= 0):
            raise ValueError("trimming curves need positive weights")
        _weld_ends(nets)
        self.curves = [(np.asarray(cw, float).copy(), np.asarray(kv, float).copy(), int(p)) for cw, kv, p in curves]
        self.resolution = float(resolution)
        self.n = 0
        cap = max(64, 4 * nets.shape[0])
        self.net = np.empty((cap, deg + 1, 3))
        self.lo = np.empty((cap, 2))
        self.hi = np.empty((cap, 2))
        self.p0 = np.empty((cap, 2))  # end points (on the curve)
        self.p1 = np.empty((cap, 2))
        self.straight = np.empty(cap, bool)
        self.child = np.empty((cap, 2), np.intp)
        self.roots = self._append(nets)
        pts = nets[..., :2] / nets[..., 2:]
        self.bounds = np.array([pts.reshape(-1, 2).min(axis=0), pts.reshape(-1, 2).max(axis=0)])

    def __getstate__(self) -> dict:
        return {"curves": self.curves, "resolution": self.resolution}

    def __setstate__(self, state: dict) -> None:
        self.__init__(state["curves"], state["resolution"])

    # ------------------------------------------------------------------ piece tree
    def _append(self, nets: FloatArray) -> IntArray:
        k = nets.shape[0]
        if self.n + k > self.net.shape[0]:
            new = max(self.n + k, 2 * self.net.shape[0])
            for name in ("net", "lo", "hi", "p0", "p1", "straight", "child"):
                old = getattr(self, name)
                arr = np.empty((new,) + old.shape[1:], old.dtype)
                arr[: self.n] = old[: self.n]
                setattr(self, name, arr)
        sl = slice(self.n, self.n + k)
        pts = nets[..., :2] / nets[..., 2:]
        self.net[sl] = nets
        self.lo[sl] = pts.min(axis=1)
        self.hi[sl] = pts.max(axis=1)
        self.p0[sl] = pts[:, 0]
        self.p1[sl] = pts[:, -1]
        # straight pieces (every control point on the chord): decided exactly, never split
        chord = pts[:, -1] - pts[:, 0]
        rel = pts - pts[:, :1]
        cross = np.abs(rel[..., 0] * chord[:, None, 1] - rel[..., 1] * chord[:, None, 0])
        length = np.sqrt(np.einsum("kc,kc->k", chord, chord))
        self.straight[sl] = (length > 0) & (cross.max(axis=1) <= 1e-14 * length**2)
        self.child[sl] = -1
        ids = np.arange(self.n, self.n + k)
        self.n += k
        return ids

    def _children(self, ids: IntArray) -> IntArray:
        """(k, 2) int: the two halves of pieces (created when missing)."""
        if ids.size == 0:
            return np.zeros((0, 2), np.intp)
        todo = np.unique(ids[self.child[ids, 0] < 0])
        if todo.size:
            M = half_matrices(self.degree)  # (2, p + 1, p + 1)
            halves = np.einsum("hij,kjc->khic", M, self.net[todo])  # (k, 2, p + 1, 3)
            new = self._append(halves.reshape(-1, self.degree + 1, 3))
            self.child[todo] = new.reshape(-1, 2)
        return self.child[ids]

    def _ends(self, ids: IntArray) -> tuple[FloatArray, FloatArray]:
        return self.p0[ids], self.p1[ids]

    def _small(self, ids: IntArray) -> NDArray[np.bool_]:
        return np.max(self.hi[ids] - self.lo[ids], axis=1) <= self.resolution

    def _evict(self) -> None:
        """Drop the refinement (keep the root pieces) once it holds too many pieces."""
        if self.n > _MAX_PIECES:
            self.n = int(self.roots[-1]) + 1
            self.child[: self.n] = -1

    # ------------------------------------------------------------------ queries
    def classify_points(self, uv: ArrayLike) -> NDArray[np.int8]:
        """Where parameter points lie.

        Parameters
        ----------
        uv : (m, 2) float

        Returns
        -------
        state : (m,) int8
            :data:`INSIDE`, :data:`OUTSIDE` or :data:`BOUNDARY` (within ``resolution`` of a
            trimming curve, or undecided).
        """
        uv = np.ascontiguousarray(np.asarray(uv, float).reshape(-1, 2))
        K = _kernels()
        out = []
        for k in range(0, len(uv), _CHUNK):
            self._evict()
            if K is not None:
                out.append(self._classify_points_compiled(uv[k : k + _CHUNK], K))
            else:
                out.append(self._classify_points(uv[k : k + _CHUNK]))
        return np.concatenate(out) if out else np.zeros(0, np.int8)

    def _classify_points_compiled(self, uv: FloatArray, K: ModuleType) -> NDArray[np.int8]:
        """:meth:`_classify_points` with the pair decisions in one compiled loop (same states).

        The loop descends through existing children and hands back the pairs whose piece has
        none yet; their children are made here (the numpy halving) and the walk resumes. Each
        pass deepens the handed-back pairs by one halving, so ``_MAX_ROUNDS + 1`` passes end it.
        """
        m = uv.shape[0]
        parity = np.zeros(m, np.intp)
        ambiguous = np.zeros(m, bool)
        q = np.repeat(np.arange(m), self.roots.size)
        pc = np.tile(self.roots, m).astype(np.intp)
        depth = np.zeros(q.size, np.intp)
        for _ in range(_MAX_ROUNDS + 1):
            if q.size == 0:
                break
            wq, wp, wd = K.classify_frontier(uv, q, pc, depth, self.lo, self.hi, self.p0, self.p1, self.straight,
                                             self.child, self.resolution, _MAX_ROUNDS, parity, ambiguous)
            q = np.repeat(wq, 2)
            pc = self._children(wp).ravel()
            depth = np.repeat(wd + 1, 2)
        ambiguous[q] = True
        state = np.where(parity % 2 == 1, INSIDE, OUTSIDE).astype(np.int8)
        state[ambiguous] = BOUNDARY
        return state

    def _classify_points(self, uv: FloatArray) -> NDArray[np.int8]:
        m = uv.shape[0]
        parity = np.zeros(m, np.intp)
        ambiguous = np.zeros(m, bool)
        q = np.repeat(np.arange(m), self.roots.size)
        pc = np.tile(self.roots, m)
        for _ in range(_MAX_ROUNDS):
            if q.size == 0:
                break
            p = uv[q]
            lo, hi = self.lo[pc], self.hi[pc]
            off = (hi[:, 0] < p[:, 0]) | (lo[:, 1] > p[:, 1]) | (hi[:, 1] <= p[:, 1])
            a, b = self._ends(pc)
            above_a, above_b = a[:, 1] > p[:, 1], b[:, 1] > p[:, 1]
            right = ~off & (lo[:, 0] > p[:, 0])
            # a straight piece in the point's box: its crossing with the ray is exact
            line = ~off & ~right & self.straight[pc]
            cross = np.zeros(q.size, bool)
            if np.any(line):
                dy = b[line, 1] - a[line, 1]
                t = (p[line, 1] - a[line, 1]) / np.where(dy != 0, dy, 1.0)
                x = a[line, 0] + t * (b[line, 0] - a[line, 0])
                on = np.abs(x - p[line, 0]) <= self.resolution
                ambiguous[q[line][on]] = True
                cross[np.flatnonzero(line)[~on]] = (x[~on] > p[line, 0][~on]) & (above_a[line][~on] != above_b[line][~on])
            flips = (right & (above_a != above_b)) | cross
            np.add.at(parity, q[flips], 1)
            split = ~off & ~right & ~line
            small = split & self._small(pc)
            ambiguous[q[small]] = True
            split &= ~small
            ch = self._children(pc[split])
            q = np.repeat(q[split], 2)
            pc = ch.ravel()
        ambiguous[q] = True
        state = np.where(parity % 2 == 1, INSIDE, OUTSIDE).astype(np.int8)
        state[ambiguous] = BOUNDARY
        return state

    def touches(self, rects: ArrayLike) -> NDArray[np.bool_]:
        """Whether the trimming curves meet closed parameter rectangles.

        Parameters
        ----------
        rects : (m, 2, 2) float
            ``[[u0, u1], [v0, v1]]``.

        Returns
        -------
        (m,) bool
            True also when a curve comes within ``resolution`` of a rectangle, or when that
            stays undecided (conservative): after ``_MAX_ROUNDS`` halvings, or once the pieces
            to halve next number over ``_MAX_FRONTIER`` (a curve running along a rectangle's
            side, within rounding, would double them at every round).
        """
        rects = np.asarray(rects, float).reshape(-1, 2, 2)
        # a rectangle holding an end point of a root piece meets the curves (the first test
        # of the descent, decided here without it: a face's whole rectangle holds its loops)
        ends = self.p0[self.roots]  # (n, 2): the loops' vertices (each piece starts at one)
        lo, hi = rects[:, None, :, 0], rects[:, None, :, 1]
        whole = np.any(np.all((ends[None] >= lo) & (ends[None] <= hi), axis=2), axis=1)
        if np.all(whole):
            return whole
        rest = np.flatnonzero(~whole)
        out = []
        for k in range(0, rest.size, _CHUNK):
            self._evict()
            out.append(self._touches(rects[rest[k : k + _CHUNK]]))
        whole[rest] = np.concatenate(out)
        return whole

    def _touches(self, rects: FloatArray) -> NDArray[np.bool_]:
        m = rects.shape[0]
        hit = np.zeros(m, bool)
        q = np.repeat(np.arange(m), self.roots.size)
        pc = np.tile(self.roots, m)
        for _ in range(_MAX_ROUNDS):
            if q.size == 0:
                break
            r = rects[q]
            lo, hi = self.lo[pc], self.hi[pc]
            overlap = np.all((lo <= r[:, :, 1]) & (hi >= r[:, :, 0]), axis=1) & ~hit[q]
            q, pc, r = q[overlap], pc[overlap], r[overlap]
            a, b = self._ends(pc)
            # an end within the resolution of the rectangle (as for the straight pieces below):
            # a curve running along a side of it, within rounding, is never split apart from it
            lo_r, hi_r = r[:, :, 0] - self.resolution, r[:, :, 1] + self.resolution
            inside = np.all((a >= lo_r) & (a <= hi_r), axis=1) | np.all((b >= lo_r) & (b <= hi_r), axis=1)
            line = ~inside & self.straight[pc]
            if np.any(line):  # a straight piece: clip the segment to the rectangle (Liang-Barsky)
                inside[line] = _segment_meets_rect(a[line], b[line], r[line], self.resolution)
            small = self._small(pc)
            hit[q[inside | small]] = True
            go = ~inside & ~small & ~line
            if 2 * np.count_nonzero(go) > _MAX_FRONTIER:  # undecided: counted as met
                hit[q[go]] = True
                return hit
            ch = self._children(pc[go])
            q = np.repeat(q[go], 2)
            pc = ch.ravel()
        hit[q] = True
        return hit

    def classify_rects(self, rects: ArrayLike) -> NDArray[np.int8]:
        """Where closed parameter rectangles lie.

        Parameters
        ----------
        rects : (m, 2, 2) float

        Returns
        -------
        state : (m,) int8
            :data:`INSIDE` or :data:`OUTSIDE` when the rectangle lies wholly on one side,
            :data:`BOUNDARY` when a trimming curve meets it (or that is undecided).
        """
        rects = np.asarray(rects, float).reshape(-1, 2, 2)
        state = np.full(rects.shape[0], BOUNDARY, np.int8)
        free = ~self.touches(rects)
        if np.any(free):
            state[free] = self.classify_points(rects[free].mean(axis=2))
        return state

    def polyline(self, per_piece: int = 16) -> FloatArray:
        """(k, per_piece + 1, 2) float: points along every root piece (for pictures and samples)."""
        from math import comb

        t = np.linspace(0.0, 1.0, per_piece + 1)
        p = self.degree
        B = np.stack([comb(p, i) * t**i * (1 - t) ** (p - i) for i in range(p + 1)], axis=1)
        h = np.einsum("ti,kic->ktc", B, self.net[self.roots])
        return h[..., :2] / h[..., 2:]


class EdgeCurve:
    """A boundary edge of a trimmed B-rep surface: its 3D curve and its curves on the faces.

    Parameters
    ----------
    ctrlw : (n, 4) float
        Homogeneous control points ``(w x, w y, w z, w)`` of the 3D curve.
    knots : (n + degree + 1,) float
        Clamped knots; the edge is the whole parameter range.
    degree : int
    faces : sequence of (face, (ctrlw2, knots2, degree2))
        The patches the edge bounds, each with the edge's curve in that patch's parameters
        (homogeneous ``(w u, w v, w)``), parametrised like the 3D curve.
    """

    def __init__(self, ctrlw: ArrayLike, knots: ArrayLike, degree: int, faces: Sequence[tuple[int, tuple[ArrayLike, ArrayLike, int]]]) -> None:
        self.ctrlw = np.ascontiguousarray(ctrlw, float)
        self.knots = np.asarray(knots, float)
        self.degree = int(degree)
        self.faces = [(int(f), (np.asarray(c, float), np.asarray(k, float), int(p))) for f, (c, k, p) in faces]
        if self.ctrlw.ndim != 2 or self.ctrlw.shape[1] != 4 or len(self.knots) != self.ctrlw.shape[0] + self.degree + 1:
            raise ValueError("an edge curve needs (n, 4) homogeneous control points and n + degree + 1 knots")

    @property
    def domain(self) -> tuple[float, float]:
        """``(t0, t1)``: the edge's parameter range."""
        return float(self.knots[self.degree]), float(self.knots[-self.degree - 1])

    def pieces(self) -> list[FloatArray]:
        """Rational Bezier segments ``(degree + 1, 4)`` of the 3D curve."""
        return bezier_pieces(self.ctrlw, self.knots, self.degree)

    def evaluate(self, t: ArrayLike) -> FloatArray:
        """(m, 3) float: points of the 3D curve."""
        return _curve_points(self.ctrlw, self.knots, self.degree, t)

    def face_uv(self, t: ArrayLike, which: int = 0) -> tuple[int, FloatArray]:
        """The patch index and ``(m, 2)`` parameters of curve points on one of the edge's faces."""
        face, (cw, kv, p) = self.faces[which]
        return face, _curve_points(cw, kv, p, t)

    def transformed(self, matrix: FloatArray, translation: FloatArray) -> "EdgeCurve":
        """The image under ``x -> matrix @ x + translation`` (parameter curves unchanged)."""
        w = self.ctrlw[:, 3:]
        pts = (self.ctrlw[:, :3] / w) @ matrix.T + translation
        return EdgeCurve(np.concatenate([pts * w, w], axis=1), self.knots, self.degree, self.faces)


def _curve_points(ctrlw: FloatArray, knots: FloatArray, degree: int, t: ArrayLike) -> FloatArray:
    """Points ``(m, d - 1)`` of a rational curve (homogeneous control points ``(n, d)``) at
    ``t (m,)``: the compiled loop when switched on (``_bspline_kernels.curve_points``, the same
    algorithm), else numpy."""
    from .bspline import _load_kernels, basis_derivatives, find_spans

    kernels = _load_kernels() if _jit.ENABLED else None
    if kernels is not None:
        return kernels.curve_points(ctrlw, knots, degree, t)
    t = np.atleast_1d(np.asarray(t, float))
    n = ctrlw.shape[0]
    if t.shape[0] == 1:  # one parameter (an edge point's face parameters): the basis in Python
        spans, N = _one_basis(knots, degree, n, float(t[0]))
    else:
        t = np.clip(t, knots[degree], knots[n])
        spans = find_spans(knots, degree, n, t)
        N = basis_derivatives(knots, degree, spans, t, 0)[:, 0]  # (m, degree + 1)
    idx = spans[:, None] - degree + np.arange(degree + 1)[None, :]
    h = np.einsum("mi,mic->mc", N, ctrlw[idx])
    return h[:, :-1] / h[:, -1:]


def _one_basis(knots: FloatArray, degree: int, n: int, t: float) -> tuple[NDArray[np.intp], FloatArray]:
    """The span ``(1,)`` and the non-zero basis functions ``(1, degree + 1)`` at one parameter:
    :func:`~concavehull_nurbs.geometry.bspline.find_spans` and
    :func:`~concavehull_nurbs.geometry.bspline.basis_derivatives` (order 0, the same
    arithmetic) without their array set-up."""
    kv = knots.tolist()
    p = degree
    x = min(max(t, kv[p]), kv[n])
    span = min(max(bisect_right(kv, x) - 1, p), n - 1)
    ndu = [[0.0] * (p + 1) for _ in range(p + 1)]
    ndu[0][0] = 1.0
    left, right = [0.0] * (p + 1), [0.0] * (p + 1)
    for j in range(1, p + 1):
        left[j] = x - kv[span + 1 - j]
        right[j] = kv[span + j] - x
        saved = 0.0
        for r in range(j):
            denom = right[r + 1] + left[j - r]
            ndu[j][r] = denom
            temp = ndu[r][j - 1] / denom if denom != 0.0 else 0.0
            ndu[r][j] = saved + right[r + 1] * temp
            saved = left[j - r] * temp
        ndu[j][j] = saved
    return np.array([span], np.intp), np.array([[ndu[i][p] for i in range(p + 1)]])
