"""Compiled inner loop of :meth:`concavehull_nurbs.geometry.trim.TrimRegion.classify_points`.

:func:`classify_frontier` walks the query-piece pairs depth first in one compiled loop and
decides each pair with the same floating-point operations as the numpy rounds of
``TrimRegion._classify_points`` (ray in +u, piece boxes, exact crossings of straight pieces),
so the states are identical. Halving a piece stays with the numpy code: a pair whose piece
must be halved but has no children yet is handed back, and the caller creates the children
and resumes.

Imported only through :mod:`concavehull_nurbs.geometry.trim` (numba on first use). Nothing
here is public.
"""
from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["classify_frontier"]


@njit(cache=True, nogil=True)
def _grow(a, n):
    """A copy of ``a`` (k,) with room for at least ``n`` entries."""
    out = np.empty(max(n, 2 * a.shape[0]), a.dtype)
    out[: a.shape[0]] = a
    return out


@njit(cache=True, nogil=True)
def classify_frontier(uv, q, pc, depth, lo, hi, p0, p1, straight, child, resolution, max_rounds, parity, ambiguous):
    """Decide query-piece pairs, halving through existing children.

    Parameters
    ----------
    uv : (m, 2) float
        Query points.
    q, pc, depth : (k,) int
        The pairs: query index, piece index and halvings so far.
    lo, hi, p0, p1 : (n, 2) float
        Piece boxes and end points.
    straight : (n,) bool
    child : (n, 2) int
        Children of the pieces (-1: not halved yet).
    resolution : float
    max_rounds : int
        Halvings after which a pair counts as ambiguous.
    parity : (m,) int
        Ray crossings, incremented in place.
    ambiguous : (m,) bool
        Set in place for queries on (or undecided near) the boundary.

    Returns
    -------
    q, pc, depth : (j,) int
        The pairs whose piece must be halved and has no children yet.
    """
    cap = max(64, 2 * q.shape[0])
    sq = np.empty(cap, np.intp)
    sp = np.empty(cap, np.intp)
    sd = np.empty(cap, np.intp)
    k = q.shape[0]
    sq[:k] = q
    sp[:k] = pc
    sd[:k] = depth
    wq = np.empty(16, np.intp)
    wp = np.empty(16, np.intp)
    wd = np.empty(16, np.intp)
    nw = 0
    while k > 0:
        k -= 1
        i, j, d = sq[k], sp[k], sd[k]
        if d >= max_rounds:
            ambiguous[i] = True
            continue
        px, py = uv[i, 0], uv[i, 1]
        if hi[j, 0] < px or lo[j, 1] > py or hi[j, 1] <= py:
            continue
        above_a = p0[j, 1] > py
        above_b = p1[j, 1] > py
        if lo[j, 0] > px:
            if above_a != above_b:
                parity[i] += 1
            continue
        if straight[j]:
            dy = p1[j, 1] - p0[j, 1]
            t = (py - p0[j, 1]) / (dy if dy != 0 else 1.0)
            x = p0[j, 0] + t * (p1[j, 0] - p0[j, 0])
            if abs(x - px) <= resolution:
                ambiguous[i] = True
            elif x > px and above_a != above_b:
                parity[i] += 1
            continue
        if max(hi[j, 0] - lo[j, 0], hi[j, 1] - lo[j, 1]) <= resolution:
            ambiguous[i] = True
            continue
        if child[j, 0] < 0:
            if nw == wq.shape[0]:
                wq, wp, wd = _grow(wq, nw + 1), _grow(wp, nw + 1), _grow(wd, nw + 1)
            wq[nw], wp[nw], wd[nw] = i, j, d
            nw += 1
            continue
        if k + 2 > sq.shape[0]:
            sq, sp, sd = _grow(sq, k + 2), _grow(sp, k + 2), _grow(sd, k + 2)
        sq[k], sp[k], sd[k] = i, child[j, 1], d + 1
        sq[k + 1], sp[k + 1], sd[k + 1] = i, child[j, 0], d + 1
        k += 2
    return wq[:nw].copy(), wp[:nw].copy(), wd[:nw].copy()
