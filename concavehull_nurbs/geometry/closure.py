"""Matching the boundaries of a set of patches: which boundary meets which.

A boundary is sampled at a few parameters; two boundaries meet when their samples coincide
(in the same or the reverse order) within a gap. Comparing every boundary with every other
is quadratic in the number of patches; a k-d tree on the middle samples (the middle sample
of a boundary maps to the middle sample of its reverse) leaves only the boundaries near each
one to compare, so a part of a thousand faces is matched in a fraction of a second.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .._typing import FloatArray

__all__ = ["first_matches"]


def first_matches(samples: FloatArray, gap: float) -> tuple[np.ndarray, np.ndarray]:
    """For each sampled boundary, whether it is a point and the first other boundary it meets.

    Parameters
    ----------
    samples : (m, s, 3) float
        ``s`` points along each of ``m`` boundaries (``s`` odd, the middle one at index
        ``s // 2``).
    gap : float
        Distance under which points coincide.

    Returns
    -------
    pole : (m,) bool
        The boundary is a point: all its samples lie within ``gap`` of their mean.
    match : (m,) int
        The smallest index ``j != i`` whose samples lie within ``gap`` of boundary ``i``'s,
        in the same or the reverse order (-1: none). The same answer as comparing every pair
        in index order.
    """
    pts = np.asarray(samples, float)
    m, s = pts.shape[:2]
    pole = np.max(np.linalg.norm(pts - pts.mean(axis=1, keepdims=True), axis=2), axis=1) <= gap
    match = np.full(m, -1, dtype=np.int64)
    if m < 2:
        return pole, match
    mid = pts[:, s // 2]
    tree = cKDTree(mid)
    # a little above gap so that no pair within gap is lost to rounding
    near = tree.query_ball_point(mid, r=gap * (1.0 + 1e-9) + 1e-300)
    rev = pts[:, ::-1]
    for i in np.flatnonzero(~pole):
        cand = np.asarray(sorted(j for j in near[i] if j != i), dtype=np.int64)
        if cand.size == 0:
            continue
        d_same = np.max(np.linalg.norm(pts[cand] - pts[i], axis=2), axis=1)
        d_rev = np.max(np.linalg.norm(rev[cand] - pts[i], axis=2), axis=1)
        ok = np.flatnonzero(np.minimum(d_same, d_rev) <= gap)
        if ok.size:
            match[i] = cand[ok[0]]
    return pole, match
