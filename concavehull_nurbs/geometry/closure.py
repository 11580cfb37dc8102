"""How patches close: the seams and poles of a single patch, snapped exactly, and which
boundary of a set of patches meets which.

A single patch's boundary is a seam (it meets the opposite one), a pole (it collapses to a
point) or open (refused); :func:`close_single_patch` classifies the four and
:func:`snap_boundaries` makes seams and poles exact. Between patches, a boundary is sampled
at a few parameters; two boundaries meet when their samples coincide (in the same or the
reverse order) within a gap (:func:`first_matches`). Comparing every boundary with every other
is quadratic in the number of patches; a k-d tree on the middle samples (the middle sample
of a boundary maps to the middle sample of its reverse) leaves only the boundaries near each
one to compare, so a part of a thousand faces is matched in a fraction of a second.
"""
from __future__ import annotations

from typing import Literal

import numpy as np
from scipy.spatial import cKDTree

from .validation import _defect
from .._typing import FloatArray

__all__ = ["BoundaryKind", "close_single_patch", "snap_boundaries", "first_matches"]

BoundaryKind = Literal["seam", "pole", "shared"]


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


def close_single_patch(
    ctrlw: FloatArray, gap: float
) -> tuple[FloatArray, FloatArray, dict[str, BoundaryKind]]:
    """Classify and snap the four boundaries of a single closed patch.

    Returns the snapped homogeneous net, its exact Cartesian points and the boundary kinds;
    raises when a boundary is open.
    """
    pts = ctrlw[..., :3] / ctrlw[..., 3:4]
    kinds: dict[str, BoundaryKind] = {}
    worst: dict[str, float] = {}

    def collapsed(row: FloatArray) -> float:
        return float(np.max(np.linalg.norm(row - row.mean(axis=0), axis=1)))

    for axis, (lo, hi) in enumerate((("u0", "u1"), ("v0", "v1"))):
        a = pts[0] if axis == 0 else pts[:, 0]
        b = pts[-1] if axis == 0 else pts[:, -1]
        wa = ctrlw[0, :, 3] if axis == 0 else ctrlw[:, 0, 3]
        wb = ctrlw[-1, :, 3] if axis == 0 else ctrlw[:, -1, 3]
        seam_gap = float(np.max(np.linalg.norm(a - b, axis=1)))
        ratio = wb / wa
        weights_match = bool(np.all(np.abs(ratio - ratio[0]) <= 1e-9 * max(1.0, abs(ratio[0]))))
        ca, cb = collapsed(a), collapsed(b)
        if seam_gap <= gap and weights_match and not (ca <= gap and cb <= gap and seam_gap > 0):
            kinds[lo] = kinds[hi] = "seam"
            continue
        for key, cg in ((lo, ca), (hi, cb)):
            if cg <= gap:
                kinds[key] = "pole"
            else:
                worst[key] = min(seam_gap, cg)
    if worst:
        key = sorted(worst)[0]
        param = {"u0": "u = start", "u1": "u = end", "v0": "v = start", "v1": "v = end"}[key]
        raise _defect(
            f"the surface is open: its boundary at {param} neither meets the opposite boundary nor "
            f"collapses to a point (gap {worst[key]:.3g}, tolerance {gap:.3g})"
        )
    ctrlw, snapped = snap_boundaries(ctrlw, pts, kinds)
    return ctrlw, snapped, kinds


def snap_boundaries(
    ctrlw: FloatArray, pts: FloatArray, kinds: dict[str, BoundaryKind]
) -> tuple[FloatArray, FloatArray]:
    """Snap the seams and poles of a single patch exactly, given their kinds.

    A seam's two boundaries become their mean, a pole row its mean point (an exact pole stays
    bit-identical), then the seams are applied again so corners agree.

    Parameters
    ----------
    ctrlw : (nu, nv, 4) float
        Homogeneous net.
    pts : (nu, nv, 3) float
        Its Cartesian points ``ctrlw[..., :3] / ctrlw[..., 3:]``.
    kinds : dict
        ``"seam"`` or ``"pole"`` for each of ``"u0", "u1", "v0", "v1"``.

    Returns
    -------
    ctrlw : (nu, nv, 4) float
        The snapped homogeneous net (same weights).
    snapped : (nu, nv, 3) float
        Its exact Cartesian points.
    """
    weights = ctrlw[..., 3].copy()
    snapped = pts.copy()
    for axis, (lo, hi) in enumerate((("u0", "u1"), ("v0", "v1"))):
        a = pts[0] if axis == 0 else pts[:, 0]
        b = pts[-1] if axis == 0 else pts[:, -1]
        if kinds[lo] == "seam":
            mean = 0.5 * (a + b)
            if axis == 0:
                snapped[0] = snapped[-1] = mean
            else:
                snapped[:, 0] = snapped[:, -1] = mean
            continue
        for key, row in ((lo, a), (hi, b)):
            if kinds[key] == "pole":
                centre = row[0] if np.all(row == row[0]) else row.mean(axis=0)
                idx = 0 if key.endswith("0") else -1
                if axis == 0:
                    snapped[idx] = centre
                else:
                    snapped[:, idx] = centre
    # poles were snapped after seams: re-apply seams so corners agree
    for axis, kind_key in ((0, "u0"), (1, "v0")):
        if kinds.get(kind_key) == "seam":
            if axis == 0:
                snapped[-1] = snapped[0]
            else:
                snapped[:, -1] = snapped[:, 0]
    ctrlw = np.concatenate([snapped * weights[..., None], weights[..., None]], axis=2)
    return ctrlw, snapped
