"""Bounding hierarchies over a prepared surface's sub-patches and the dual-tree first level.

The branch and bound of :mod:`concavehull_nurbs.solver.distance` starts from pairs of the two
surfaces' Bezier sub-patches. Pairing every sub-patch with every other costs the product of
their counts (a 300-face part against a 70-face one: half a million pairs before the first
bound). Here each prepared surface gets a binary tree of axis-aligned boxes over its
sub-patches' control nets (built once and cached on the :class:`Prepared`), and pairs of tree
nodes are expanded only while their box gap can still beat the best distance known: the work
grows with the sub-patches near the minimum, not with the product.

Within one surface, :func:`overlapping_pairs` finds the pairs of sub-patch boxes that overlap
by sort and sweep (the boxes sorted along one axis, each compared with those starting before
it ends), in chunks of a bounded number of candidates: memory stays in proportion to the
chunk, not to the square of the count (a 300 x 300 bicubic net has 88,209 sub-patches).

The certificate is kept: a pair of tree nodes is dropped only when its box gap (a lower bound
of the distance of any two of their points, each net containing its sub-patch) exceeds the
best distance between known surface points by more than ``tol`` - so it can hold neither a
better pair nor a tie. The best distance is taken over the corner points of the
sub-patches (which interpolate the surface), corners outside a trim excepted.

Nothing here is public.
"""
from __future__ import annotations

import numpy as np

from collections.abc import Iterator

from .._typing import FloatArray, IntArray
from . import _compiled
from .subdivision import Prepared

__all__ = ["BoxTree", "box_tree", "dual_tree_pairs", "overlapping_pairs", "SWEEP_CHUNK"]

LEAF = 8  # sub-patches per leaf of a box tree
#: candidate pairs (boxes overlapping along the sweep axis) tested at once by :func:`overlapping_pairs`
SWEEP_CHUNK = 1 << 20


class BoxTree:
    """A binary tree of boxes over the sub-patches of one prepared surface.

    Attributes
    ----------
    lo, hi : (m, 3) float
        Node boxes (node 0 is the root).
    child : (m, 2) int
        Children, ``-1`` for leaves.
    start, stop : (m,) int
        Each node's range in :attr:`order`.
    order : (n,) int
        Sub-patch indices (into ``Prepared.nets``) ordered so that every node is a range.
    rep : (m, 3) float
        A surface point of each node (``nan`` when none is known).
    """

    def __init__(self, lo: FloatArray, hi: FloatArray, points: FloatArray, ok: np.ndarray) -> None:
        if _compiled.enabled():
            self.lo, self.hi, self.child, self.start, self.stop, self.order, self.rep = _compiled.kernels().box_tree(
                np.ascontiguousarray(lo, float), np.ascontiguousarray(hi, float), np.ascontiguousarray(points, float),
                np.ascontiguousarray(ok, np.bool_), LEAF)
            self.diag = np.linalg.norm(self.hi - self.lo, axis=1)
            return
        n = lo.shape[0]
        cen = 0.5 * (lo + hi)
        order = np.arange(n)
        nodes_lo, nodes_hi, child, start, stop, rep = [], [], [], [], [], []
        stack = [(0, n, -1, 0)]  # (start, stop, parent, which child)
        while stack:
            a, b, parent, which = stack.pop()
            idx = order[a:b]
            k = len(nodes_lo)
            nodes_lo.append(lo[idx].min(axis=0))
            nodes_hi.append(hi[idx].max(axis=0))
            child.append([-1, -1])
            start.append(a)
            stop.append(b)
            good = np.flatnonzero(ok[idx])
            rep.append(points[idx[good[0]]] if good.size else np.full(3, np.nan))
            if parent >= 0:
                child[parent][which] = k
            if b - a > LEAF:
                ext = cen[idx].max(axis=0) - cen[idx].min(axis=0)
                ax = int(np.argmax(ext))
                srt = idx[np.argsort(cen[idx, ax], kind="stable")]
                order[a:b] = srt
                mid = (a + b) // 2
                stack.append((mid, b, k, 1))
                stack.append((a, mid, k, 0))
        self.lo, self.hi = np.array(nodes_lo), np.array(nodes_hi)
        self.child = np.array(child, np.intp)
        self.start, self.stop = np.array(start, np.intp), np.array(stop, np.intp)
        self.order = order
        self.rep = np.array(rep)
        self.diag = np.linalg.norm(self.hi - self.lo, axis=1)


def box_tree(prep: Prepared) -> BoxTree:
    """The (cached) :class:`BoxTree` of a prepared surface's sub-patches (faces and edges)."""
    tree = getattr(prep, "_box_tree", None)
    if tree is None:
        pts = prep.nets[..., :3] / prep.nets[..., 3:4]
        flat = pts.reshape(pts.shape[0], -1, 3)
        lo, hi = flat.min(axis=1), flat.max(axis=1)
        corner = pts[:, 0, 0]  # the corner (u0, v0) of every sub-patch: a surface point
        uv = prep.ranges[:, :, 0]
        ok = prep.valid(uv, prep.patch) if prep.has_trims else np.ones(len(uv), bool)
        tree = BoxTree(lo, hi, corner, ok)
        prep._box_tree = tree
    return tree


def _gap(alo: FloatArray, ahi: FloatArray, blo: FloatArray, bhi: FloatArray) -> FloatArray:
    g = np.maximum(0.0, np.maximum(blo - ahi, alo - bhi))
    return np.sqrt(np.einsum("kc,kc->k", g, g))


def dual_tree_pairs(pa: Prepared, pb: Prepared, tol: float) -> tuple[IntArray, IntArray, int, float]:
    """Sub-patch pairs that can hold the minimum or a tie, from the two surfaces' box trees.

    Returns
    -------
    ia, ib : (k,) int
        Sub-patch indices (into each ``Prepared.nets``) of the pairs kept.
    visited : int
        Tree-node pairs examined (the work done).
    ub : float
        Best distance between the representative surface points met (an upper bound).
    """
    A, B = box_tree(pa), box_tree(pb)
    na = np.zeros(1, np.intp)
    nb = np.zeros(1, np.intp)
    ub = np.inf
    visited = 0
    out_a: list[IntArray] = []
    out_b: list[IntArray] = []
    while na.size:
        visited += na.size
        d = np.linalg.norm(A.rep[na] - B.rep[nb], axis=1)
        d = d[np.isfinite(d)]
        if d.size:
            ub = min(ub, float(d.min()))
        lb = _gap(A.lo[na], A.hi[na], B.lo[nb], B.hi[nb])
        keep = lb <= ub + tol
        na, nb, lb = na[keep], nb[keep], lb[keep]
        leaf_a, leaf_b = A.child[na, 0] < 0, B.child[nb, 0] < 0
        done = leaf_a & leaf_b
        if np.any(done):
            out_a.append(na[done])
            out_b.append(nb[done])
        na, nb, leaf_a, leaf_b = na[~done], nb[~done], leaf_a[~done], leaf_b[~done]
        # split the larger side (the one that is not a leaf)
        side_a = ~leaf_a & (leaf_b | (A.diag[na] >= B.diag[nb]))
        ca = np.concatenate([A.child[na[side_a], 0], A.child[na[side_a], 1], na[~side_a], na[~side_a]])
        cb = np.concatenate([nb[side_a], nb[side_a], B.child[nb[~side_a], 0], B.child[nb[~side_a], 1]])
        na, nb = ca, cb
    if not out_a:
        return np.zeros(0, np.intp), np.zeros(0, np.intp), visited, ub
    la, lb_ = np.concatenate(out_a), np.concatenate(out_b)
    # expand the leaf pairs into sub-patch pairs
    sa, sb = A.stop[la] - A.start[la], B.stop[lb_] - B.start[lb_]
    cnt = sa * sb
    rows = np.repeat(np.arange(la.size), cnt)
    off = np.arange(rows.size) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    ia = A.order[A.start[la][rows] + off // sb[rows]]
    ib = B.order[B.start[lb_][rows] + off % sb[rows]]
    return ia, ib, visited, ub


def _sweep_axis(lo: FloatArray, hi: FloatArray) -> tuple[IntArray, IntArray]:
    """The sweep of :func:`overlapping_pairs`: the box order along the axis with the fewest
    candidate pairs, and for each sorted position the end of its candidates (exclusive)."""
    best: tuple[int, IntArray, IntArray] | None = None
    for ax in range(3):
        order = np.argsort(lo[:, ax], kind="stable")
        start = lo[order, ax]
        end = np.searchsorted(start, hi[order, ax], side="right")
        end = np.maximum(end, np.arange(1, order.size + 1))  # a box's candidates follow it
        count = int(np.sum(end - np.arange(1, order.size + 1)))
        if best is None or count < best[0]:
            best = (count, order, end)
    assert best is not None
    return best[1], best[2]


def _overlap_numpy(lo: FloatArray, hi: FloatArray, order: IntArray, end: IntArray, a0: int, a1: int
                   ) -> tuple[IntArray, IntArray]:
    """The overlapping pairs among the candidates of sorted positions ``a0 .. a1 - 1``."""
    first = np.arange(a0, a1) + 1
    cnt = end[a0:a1] - first
    a = np.repeat(np.arange(a0, a1), cnt)
    b = np.arange(a.size) - np.repeat(np.cumsum(cnt) - cnt, cnt) + np.repeat(first, cnt)
    i, j = order[a], order[b]
    meet = np.all((lo[i] <= hi[j]) & (lo[j] <= hi[i]), axis=1)
    return i[meet], j[meet]


def overlapping_pairs(lo: FloatArray, hi: FloatArray, *, chunk: int = SWEEP_CHUNK) -> Iterator[tuple[IntArray, IntArray]]:
    """The pairs of overlapping closed boxes, by sort and sweep, in chunks.

    Parameters
    ----------
    lo, hi : (n, 3) float
        Box corners.
    chunk : int
        Candidate pairs tested at once (at least those of one box).

    Yields
    ------
    i, j : (m,) int
        Box indices, ``i != j``, each unordered pair once over all chunks (in no particular
        order); boxes touching at a side overlap, boxes with a NaN corner overlap nothing.

    Examples
    --------
    >>> lo = np.array([[0.0, 0, 0], [0.5, 0, 0], [2.0, 0, 0]])
    >>> [sorted(zip(i.tolist(), j.tolist())) for i, j in overlapping_pairs(lo, lo + 1.0)]
    [[(0, 1)]]
    """
    lo = np.ascontiguousarray(lo, float)
    hi = np.ascontiguousarray(hi, float)
    n = lo.shape[0]
    if n < 2:
        return
    order, end = _sweep_axis(lo, hi)
    total = np.concatenate([[0], np.cumsum(end - np.arange(1, n + 1))])  # candidates before each position
    compiled = _compiled.enabled()
    a0 = 0
    while a0 < n:
        a1 = max(a0 + 1, int(np.searchsorted(total, total[a0] + chunk, side="right")) - 1)
        a1 = min(a1, n)
        if total[a1] > total[a0]:
            if compiled:
                i, j = _compiled.kernels().overlap_pairs(lo, hi, order.astype(np.intp), end.astype(np.intp), a0, a1,
                                                         int(total[a1] - total[a0]))
            else:
                i, j = _overlap_numpy(lo, hi, order, end, a0, a1)
            if i.size:
                yield i, j
        a0 = a1
