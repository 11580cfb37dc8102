"""The arrays of a prepared surface, built in batches.

:class:`~concavehull_nurbs.solver.subdivision.Prepared` holds one numpy batch of the rational
Bezier sub-patches of all faces and boundary edges of a surface, with per-patch lookup grids
and the normals of planar faces. A B-rep part has tens of faces and edges; built one patch at
a time, these arrays cost more than a whole solve that finds its minimum in a few levels. Here
every step runs once per kind of patch instead:

* the edges' Bezier segments (:func:`edge_batches`) slice the control points directly when
  the knots need no insertion (B-rep lines and circles);
* the degree elevation to the common degree (:func:`common_degree`) runs once per net shape,
  not once per patch (it is elementwise: the same nets as one by one);
* the lookup grids (:func:`patch_grids`) follow from the breaks the decomposition found (a
  face's distinct knots, an edge's segment breaks), without sorting the rectangles again;
* the planarity test and the normals of planar faces (:func:`plane_normals`) are one batched
  SVD per control-net size and one evaluation of all planar faces' centres.

Every array equals, bit for bit, the one the patch-by-patch construction gives (the tests
compare both on B-rep parts).

Nothing here is public.
"""
from __future__ import annotations

from bisect import bisect_right
from math import sqrt
from typing import Sequence

import numpy as np

from .._typing import FloatArray, IntArray
from ..geometry.bernstein import bezier_evaluate
from ..geometry.bezier import decompose_axis

__all__ = ["edge_batches", "common_degree", "patch_grids", "plane_normals"]


def _edge_segments(ctrlw: FloatArray, knots: FloatArray, degree: int) -> FloatArray:
    """(k, degree + 1, 4) float: the rational Bezier segments of an edge's 3D curve by knot
    insertion, as :meth:`~concavehull_nurbs.geometry.trim.EdgeCurve.pieces`."""
    ctrlw, knots = decompose_axis(ctrlw, knots, degree)
    n = len(np.unique(knots)) - 1
    idx = (np.arange(n) * degree)[:, None] + np.arange(degree + 1)[None, :]
    return ctrlw[idx]


def _layout(knots: FloatArray, degree: int) -> tuple[IntArray | None, FloatArray | None, FloatArray | None]:
    """How an edge's knot vector cuts its control points into Bezier segments.

    Returns
    -------
    rows : (k, degree + 1) int or None
        The control points of each segment, or None when knots must be inserted (an interior
        knot of multiplicity below the degree).
    breaks : (k + 1,) float or None
        The segments' parameter breaks (None: no segment).
    ranges : (k, 2, 2) float or None
        Their rectangles ``[[t0, t1], [0, 1]]``.
    """
    p = degree
    if len(knots) == 2 * p + 2 and knots[0] == knots[p] < knots[p + 1] == knots[-1]:
        rows, breaks = np.arange(p + 1)[None, :], knots[p : p + 2].copy()  # one span (a line)
    else:
        n = len(np.unique(knots)) - 1
        if n < 1:
            return None, None, None
        inner = np.unique(knots[p + 1 : len(knots) - p - 1])
        mult = np.searchsorted(knots, inner, side="right") - np.searchsorted(knots, inner, side="left")
        rows = None if np.any(mult < p) else (np.arange(n) * p)[:, None] + np.arange(p + 1)[None, :]
        breaks = np.unique(knots[p : len(knots) - p])
    ranges = np.empty((len(breaks) - 1, 2, 2))
    ranges[:, 0, 0], ranges[:, 0, 1] = breaks[:-1], breaks[1:]
    ranges[:, 1, 0], ranges[:, 1, 1] = 0.0, 1.0
    return rows, breaks, ranges


_UNIT = np.array([0.0, 1.0])
_UNIT.flags.writeable = False


def edge_batches(edges: Sequence, first: int) -> list[tuple[FloatArray, FloatArray, int, tuple[FloatArray, FloatArray]]]:
    """The Bezier segments of boundary edges as degenerate patches (constant along v).

    Parameters
    ----------
    edges : sequence of EdgeCurve
    first : int
        Patch index of the first edge (the number of faces).

    Returns
    -------
    list of (nets (k, p + 1, 1, 4), ranges (k, 2, 2), patch, (bu (k + 1,), bv (2,)))
        One entry per edge with segments, in the order of the edges; ``bu`` the segments'
        parameter breaks, ``bv = [0, 1]``. Edges of one knot vector (a B-rep's circles and
        lines of one length) share ``ranges`` and ``bu`` (read only).
    """
    out = []
    layouts: dict[tuple[int, bytes], tuple] = {}
    for e, edge in enumerate(edges):
        kv, p = edge.knots, edge.degree
        key = (p, kv.tobytes())
        lay = layouts.get(key)
        if lay is None:
            lay = layouts[key] = _layout(kv, p)
        rows, breaks, ranges = lay
        if breaks is None:
            continue
        segs = _edge_segments(edge.ctrlw, kv, p) if rows is None else edge.ctrlw[rows]
        out.append((segs[:, :, None, :], ranges, first + e, (breaks, _UNIT)))
    return out


def _elevate(net: FloatArray, axis: int) -> FloatArray:
    """:func:`~concavehull_nurbs.geometry.bernstein.elevate` (the same arithmetic per control
    point) on slices along ``axis`` (0: u, 1: v) of a batch ``(k, p + 1, q + 1, c)``."""
    n = net.shape[axis + 1] - 1
    shape = list(net.shape)
    shape[axis + 1] = n + 2
    out = np.empty(shape)
    lead = (slice(None),) * (axis + 1)
    out[lead + (0,)] = net[lead + (0,)]
    out[lead + (n + 1,)] = net[lead + (n,)]
    if n >= 1:
        a = (np.arange(1, n + 1) / (n + 1)).reshape((n,) + (1,) * (net.ndim - axis - 2))
        out[lead + (slice(1, n + 1),)] = a * net[lead + (slice(0, n),)] + (1.0 - a) * net[lead + (slice(1, n + 1),)]
    return out


def common_degree(nets: Sequence[FloatArray], P: int, Q: int) -> FloatArray:
    """(n, P + 1, Q + 1, 4) float, C-contiguous: batches of nets elevated to degree ``(P, Q)``
    and concatenated in order (one elevation per net shape; a single batch at the degree is
    returned as it is, made contiguous)."""
    if len(nets) == 1 and nets[0].shape[1:3] == (P + 1, Q + 1):
        return np.ascontiguousarray(nets[0])
    counts = [n.shape[0] for n in nets]
    offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.intp)
    out = np.empty((int(offsets[-1]), P + 1, Q + 1, nets[0].shape[3]))
    groups: dict[tuple[int, int], list[int]] = {}
    for i, n in enumerate(nets):
        groups.setdefault(n.shape[1:3], []).append(i)
    for shape, members in groups.items():
        net = nets[members[0]] if len(members) == 1 else np.concatenate([nets[i] for i in members])
        while net.shape[1] - 1 < P:
            net = _elevate(net, 0)
        while net.shape[2] - 1 < Q:
            net = _elevate(net, 1)
        pos = 0
        for i in members:
            out[offsets[i] : offsets[i + 1]] = net[pos : pos + counts[i]]
            pos += counts[i]
    return out


def patch_grids(ranges: FloatArray, patch: IntArray, batches: Sequence[tuple[int, int, int, tuple | None]],
                n_patches: int) -> tuple[list[tuple[FloatArray, FloatArray]], list[IntArray]]:
    """The sub-patch breaks and index grids of every patch (what :meth:`Prepared.locate` reads).

    Parameters
    ----------
    ranges : (n, 2, 2) float
        Parameter rectangles of all sub-patches.
    patch : (n,) int
    batches : sequence of (start, count, patch, breaks)
        The rows of each batch, one patch each; ``breaks`` ``(bu, bv)`` when the batch is
        known to tile its patch row-major over them (an edge's segments), else None.
    n_patches : int

    Returns
    -------
    breaks : list of (bu, bv)
        Sorted distinct rectangle bounds of each patch.
    grids : list of (len(bu) - 1, len(bv) - 1) int
        ``grids[k][i, j]``: the sub-patch over ``[bu[i], bu[i + 1]] x [bv[j], bv[j + 1]]``
        (-1 where none).
    """
    breaks: list = [None] * n_patches
    grids: list = [None] * n_patches
    rows: list = [None] * n_patches
    alone = np.bincount(np.array([b[2] for b in batches], np.intp), minlength=n_patches) == 1
    for start, count, k, known in batches:
        if not alone[k]:
            continue
        if known is not None:
            bu, bv = known
            breaks[k] = known
            grids[k] = np.arange(start, start + count, dtype=np.intp).reshape(len(bu) - 1, len(bv) - 1)
        else:
            rows[k] = np.arange(start, start + count, dtype=np.intp)  # the patch's sub-patches
    for k in range(n_patches):
        if grids[k] is not None:
            continue
        idx = rows[k] if rows[k] is not None else np.flatnonzero(patch == k)
        bu = np.unique(ranges[idx, 0].ravel())
        bv = np.unique(ranges[idx, 1].ravel())
        grid = np.full((len(bu) - 1, len(bv) - 1), -1, np.intp)
        grid[np.searchsorted(bu, ranges[idx, 0, 0]), np.searchsorted(bv, ranges[idx, 1, 0])] = idx
        breaks[k] = (bu, bv)
        grids[k] = grid
    return breaks, grids


def plane_normals(prep, data: Sequence) -> FloatArray:
    """(npatch, 3) float: the unit normal ``S_u x S_v`` at the centre of each planar face
    (control points in a plane within 1e-13 of the scale), zeros elsewhere.

    Parameters
    ----------
    prep : Prepared
        The surface's arrays so far (sub-patches, lookup grids, domains, scale).
    data : sequence of PatchData
        Its faces (patches ``0 .. len(data) - 1``).
    """
    out = np.zeros((len(prep.domains), 3))
    if not data:
        return out
    pts = [d.points.reshape(-1, 3) for d in data]
    sizes: dict[int, list[int]] = {}
    for k, p in enumerate(pts):
        sizes.setdefault(p.shape[0], []).append(k)
    flat = np.zeros(len(data), bool)
    limit = 1e-13 * max(prep.scale, 1e-300)
    for members in sizes.values():
        stack = np.stack([pts[k] for k in members])
        c = stack.mean(axis=1)
        sv = np.linalg.svd(stack - c[:, None, :], full_matrices=False)[1]
        flat[members] = sv[:, -1] <= limit
    faces = np.flatnonzero(flat)
    if faces.size == 0:
        return out
    uv = prep.domain_arr[faces].mean(axis=2)  # (m, 2): the faces' parameter centres
    idx = np.empty(faces.size, np.intp)
    for row, k in enumerate(faces):  # Prepared.locate, one point per face
        bu, bv = prep.breaks[k]
        iu = min(max(bisect_right(bu, uv[row, 0]) - 1, 0), len(bu) - 2)
        iv = min(max(bisect_right(bv, uv[row, 1]) - 1, 0), len(bv) - 2)
        idx[row] = prep.grids[k][iu, iv]
    r = prep.ranges[idx]
    local = (uv - r[:, :, 0]) / (r[:, :, 1] - r[:, :, 0])
    der = bezier_evaluate(prep.pow_nets[idx], r, local, prep.P, prep.Q, 1)
    a, b = der[:, 1], der[:, 2]  # their cross product (numpy.cross's arithmetic)
    n = np.stack([a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1], a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                  a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]], axis=1)
    for row, k in enumerate(faces):
        nn = sqrt(n[row].dot(n[row]))  # numpy.linalg.norm of a vector: the root of its dot product
        if nn > 0:
            out[k] = n[row] / nn
    return out
