"""Certified self-intersection test of one closed planar curve.

A closed curve is simple when no two different parameters map to the same point. The test
works on the curve's rational Bezier pieces, split into **cells** (sub-pieces, exact nets by
de Casteljau), and settles every pair of cells, only with Bernstein arithmetic:

* **One cell** is one-to-one when its tangent turns by less than ``pi``: the Bernstein
  coefficients of ``w^2 C' = w P' - w' P`` (``(P, w)`` the homogeneous net; ``C'`` itself for
  a polynomial cell) lie in an open half-plane ``{x : x . u > 0}``, so ``C . u`` increases
  strictly. Cells are halved until every hodograph cone is narrower than :data:`CELL_CONE`.
* **Neighbouring cells** ``A`` (ending at ``E``) and ``B`` (starting at ``E``) meet only at
  ``E`` when the cones ``-K_A`` and ``K_B`` of their hodograph coefficients are disjoint:
  ``A(s) - E = -int_s^1 A'`` lies in ``-K_A`` and ``B(t) - E`` in ``K_B``, so a common point
  is in ``E + (-K_A n K_B) = {E}``. Smooth joins pass at once; a corner passes when its
  turning angle is below ``pi`` by more than the two cones' widths, and the two cells are
  halved until it does. A corner that never passes turns back on itself (a cusp): the test
  looks for two points of the two cells closer than ``tol.linear``, both more than
  ``2 tol.linear`` from ``E`` (an intersection), and otherwise leaves it undecided.
* **Other cells** (at least one cell apart) are a branch and bound over pairs of sub-cells:
  a pair is dropped when its control polygons (which contain the sub-cells, the weights
  being positive) are farther apart than ``tol.linear`` along a separating direction (the
  axes, the normals of both chords, the line through the centroids); straight cells (degree
  1) get their exact segment distance; otherwise a damped Gauss-Newton search inside the
  pair looks for two points closer than ``tol.linear`` (an intersection, reported with its
  location) and the pair is halved.

The outcome is certified apart from floating-point rounding of the cone angles and bounds.
Every loop is bounded: ``Tolerance.max_boxes`` pairs, ``Tolerance.max_depth`` halvings of a
pair, :data:`MAX_CELLS` cells and :data:`MAX_SPLITS` halvings of a cell; a test that runs out
says so (``"undecided"``) instead of running on.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._typing import FloatArray, IntArray
from ..tolerance import Tolerance
from .bernstein import bern_mul, bernstein_basis, half_matrices

__all__ = ["CurveSimplicity", "curve_self_intersection", "CELL_CONE", "MAX_CELLS", "MAX_SPLITS"]

#: widest hodograph cone (radians) of a cell; narrower than pi so that every cell is
#: one-to-one and smooth joins pass the neighbour test without further splitting
CELL_CONE = np.pi / 3
#: halvings of one cell (cone narrowing and corner separation) before giving up
MAX_SPLITS = 30
#: cells of the decomposition beyond which the test gives up
MAX_CELLS = 200_000
#: angular margin (radians) kept between cones that must be disjoint (rounding of atan2)
_CONE_MARGIN = 1e-10
#: damped Gauss-Newton iterations of the close-point search in a cell pair
_NEWTON = 10
#: samples per cell in the witness search at a cusp
_WITNESS_SAMPLES = 65
#: entries of one block of the box-overlap matrix of the broad phase
_CHUNK = 4_000_000
#: a corner's cells are not halved further below this diameter (in units of ``tol.linear``)
_CORNER_CELL = 64.0


@dataclass(frozen=True)
class CurveSimplicity:
    """Result of :func:`curve_self_intersection`.

    Attributes
    ----------
    verdict : str
        ``"clear"`` (certified simple), ``"intersects"`` (two points at least one cell apart
        closer than ``tol.linear``) or ``"undecided"`` (a budget ran out, or a cusp).
    point : (2,) float or None
        With ``"intersects"``: the midpoint of the two close points; with ``"undecided"`` at
        a cusp: the cusp.
    params : (2,) float or None
        With ``"intersects"``: the two curve parameters.
    cells : int
        Cells of the final decomposition.
    pairs : int
        Cell pairs examined by the branch and bound.
    reason : str
        Why the test is undecided.
    """

    verdict: str
    point: FloatArray | None = None
    params: FloatArray | None = None
    cells: int = 0
    pairs: int = 0
    reason: str = ""


# ---------------------------------------------------------------------------- cells
class _Cells:
    """Consecutive sub-pieces of a closed curve (cyclic order), as arrays."""

    def __init__(self, nets: FloatArray, ranges: FloatArray, rational: bool) -> None:
        self.nets = np.ascontiguousarray(nets, dtype=float)
        self.ranges = np.ascontiguousarray(ranges, dtype=float)
        self.depth = np.zeros(len(nets), np.intp)
        self.rational = rational

    def __len__(self) -> int:
        return len(self.nets)

    @property
    def points(self) -> FloatArray:
        """(M, p + 1, 2) Cartesian control points."""
        return self.nets[..., :2] / self.nets[..., 2:3]

    def split(self, which: IntArray) -> None:
        """Replace the cells ``which`` by their two halves, in place (order kept)."""
        if not len(which):
            return
        mark = np.zeros(len(self), bool)
        mark[which] = True
        count = np.where(mark, 2, 1)
        nets, ranges = halve_pieces(self.nets[mark], self.ranges[mark])
        new_nets = np.empty((count.sum(),) + self.nets.shape[1:])
        new_ranges = np.empty((count.sum(), 2))
        new_depth = np.empty(count.sum(), np.intp)
        start = np.concatenate([[0], np.cumsum(count)[:-1]])
        keep = ~mark
        new_nets[start[keep]] = self.nets[keep]
        new_ranges[start[keep]] = self.ranges[keep]
        new_depth[start[keep]] = self.depth[keep]
        s = start[mark]
        both = np.stack([s, s + 1], axis=1).ravel()
        new_nets[both] = nets
        new_ranges[both] = ranges
        new_depth[both] = np.repeat(self.depth[mark] + 1, 2)
        self.nets, self.ranges, self.depth = new_nets, new_ranges, new_depth

    def arcs(self) -> tuple[FloatArray, FloatArray]:
        """Hodograph cones of every cell: start angle (M,) and width (M,) (``inf``: none)."""
        return _arcs(hodograph(self.nets, self.rational))


def halve_pieces(nets: FloatArray, rng: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The two halves of every net ``(k, p + 1, 3)``, in order, and their parameter ranges."""
    k, n1, c = nets.shape
    M = half_matrices(n1 - 1)
    out = np.matmul(M[None], nets[:, None]).reshape(2 * k, n1, c)
    mid = 0.5 * (rng[:, 0] + rng[:, 1])
    r = np.empty((k, 2, 2))
    r[:, 0, 0], r[:, 0, 1] = rng[:, 0], mid
    r[:, 1, 0], r[:, 1, 1] = mid, rng[:, 1]
    return out, r.reshape(2 * k, 2)


def hodograph(nets: FloatArray, rational: bool) -> FloatArray:
    """Bernstein coefficients of a positive multiple of the tangent of every cell.

    Parameters
    ----------
    nets : (M, p + 1, 3) float
        Homogeneous nets ``(w x, w y, w)``.
    rational : bool
        Whether the weights vary (else the Cartesian differences are used).

    Returns
    -------
    (M, K, 2) float
        ``K = p`` (polynomial: ``C'``) or ``2 p`` (rational: ``w P' - w' P = w^2 C'``).
    """
    p = nets.shape[1] - 1
    if not rational:
        X = nets[..., :2] / nets[..., 2:3]
        return p * (X[:, 1:] - X[:, :-1])
    P, w = nets[..., :2], nets[..., 2]
    dP, dw = p * (P[:, 1:] - P[:, :-1]), p * (w[:, 1:] - w[:, :-1])
    a = bern_mul(dP[:, :, None, :], w[:, :, None, None])
    b = bern_mul(dw[:, :, None, None], P[:, :, None, :])
    return (a - b)[:, :, 0, :]


def _arcs(coef: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Smallest circular arc holding the directions of every row of vectors ``(M, K, 2)``.

    Zero vectors are left out (they add nothing to a positive combination). Returns the arc's
    start angle and its width (``inf`` when a row has no non-zero vector).
    """
    M, K, _ = coef.shape
    ang = np.arctan2(coef[..., 1], coef[..., 0])
    zero = (coef[..., 0] == 0) & (coef[..., 1] == 0)
    none = zero.all(axis=1)
    first = np.argmax(~zero, axis=1)
    ang = np.where(zero, ang[np.arange(M), first][:, None], ang)
    a = np.sort(ang, axis=1)
    gaps = np.empty((M, K))
    gaps[:, :-1] = a[:, 1:] - a[:, :-1]
    gaps[:, -1] = a[:, 0] + 2 * np.pi - a[:, -1]
    g = np.argmax(gaps, axis=1)
    start = a[np.arange(M), (g + 1) % K]
    width = 2 * np.pi - gaps[np.arange(M), g]
    width = np.where(none, np.inf, np.maximum(width, 0.0))
    return start, width


def _corner_ok(start: FloatArray, width: FloatArray, a: IntArray, b: IntArray) -> np.ndarray:
    """Whether ``-K_a`` and ``K_b`` are disjoint (cells ``a`` end where cells ``b`` start)."""
    d = np.mod(start[b] - start[a] - np.pi, 2 * np.pi)
    ok = (d > width[a] + _CONE_MARGIN) & (d + width[b] < 2 * np.pi - _CONE_MARGIN)
    return ok & np.isfinite(width[a]) & np.isfinite(width[b])


# ---------------------------------------------------------------------------- evaluation
def _eval(nets: FloatArray, s: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Points (k, 2) and first derivatives in the local parameter (k, 2) of nets at ``s``."""
    b = bernstein_basis(nets.shape[1] - 1, np.clip(s, 0.0, 1.0), 1)
    A = np.einsum("mkj,mjc->mkc", b, nets)
    w = A[:, 0, 2:3]
    C = A[:, 0, :2] / w
    return C, (A[:, 1, :2] - A[:, 1, 2:3] * C) / w


def _close_points(na: FloatArray, nb: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Damped Gauss-Newton on ``|A(s) - B(t)|^2`` inside every pair, from the mid points.

    Returns the distances (k,) and the local parameters s, t (k,) reached.
    """
    s = np.full(len(na), 0.5)
    t = np.full(len(na), 0.5)
    pa, da = _eval(na, s)
    pb, db = _eval(nb, t)
    best = np.linalg.norm(pa - pb, axis=1)
    bs, bt = s.copy(), t.copy()
    for _ in range(_NEWTON):
        f = pa - pb
        # J = [da, -db]; normal equations with a small damping
        a11 = np.einsum("ij,ij->i", da, da)
        a22 = np.einsum("ij,ij->i", db, db)
        a12 = -np.einsum("ij,ij->i", da, db)
        g1 = np.einsum("ij,ij->i", da, f)
        g2 = -np.einsum("ij,ij->i", db, f)
        mu = 1e-12 * (a11 + a22) + 1e-300
        a11, a22 = a11 + mu, a22 + mu
        det = a11 * a22 - a12 * a12
        with np.errstate(divide="ignore", invalid="ignore"):
            ds = np.where(det > 0, -(a22 * g1 - a12 * g2) / det, 0.0)
            dt = np.where(det > 0, -(a11 * g2 - a12 * g1) / det, 0.0)
        s = np.clip(s + np.nan_to_num(ds), 0.0, 1.0)
        t = np.clip(t + np.nan_to_num(dt), 0.0, 1.0)
        pa, da = _eval(na, s)
        pb, db = _eval(nb, t)
        d = np.linalg.norm(pa - pb, axis=1)
        better = d < best
        best, bs, bt = np.where(better, d, best), np.where(better, s, bs), np.where(better, t, bt)
    return best, bs, bt


def segment_distances(a0, a1, b0, b1) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Exact distances of segment pairs (k, 2) each, and the fractions of the closest points."""
    u, v, w0 = a1 - a0, b1 - b0, a0 - b0
    uu = np.einsum("ij,ij->i", u, u)
    vv = np.einsum("ij,ij->i", v, v)
    uv = np.einsum("ij,ij->i", u, v)
    uw = np.einsum("ij,ij->i", u, w0)
    vw = np.einsum("ij,ij->i", v, w0)
    den = uu * vv - uv * uv
    cs, ct = [], []
    with np.errstate(divide="ignore", invalid="ignore"):
        ok = den > 1e-14 * uu * vv
        s = np.where(ok, (uv * vw - vv * uw) / den, 0.0)
        t = np.where(ok, (uu * vw - uv * uw) / den, 0.0)
        inside = ok & (s >= 0) & (s <= 1) & (t >= 0) & (t <= 1)
        cs.append(np.where(inside, s, 0.0))
        ct.append(np.where(inside, t, 0.0))
        for ft in (0.0, 1.0):
            cs.append(np.clip(np.where(uu > 0, (uv * ft - uw) / uu, 0.0), 0, 1))
            ct.append(np.full_like(s, ft))
        for fs in (0.0, 1.0):
            ct.append(np.clip(np.where(vv > 0, (uv * fs + vw) / vv, 0.0), 0, 1))
            cs.append(np.full_like(s, fs))
    S, T = np.stack(cs), np.stack(ct)
    diff = w0[None] + S[..., None] * u[None] - T[..., None] * v[None]
    dist = np.linalg.norm(diff, axis=2)
    k = np.argmin(dist, axis=0)
    i = np.arange(len(a0))
    return dist[k, i], S[k, i], T[k, i]


def _separation(XA: FloatArray, XB: FloatArray) -> FloatArray:
    """A lower bound of the distance of the convex hulls of control polygons ``(k, n, 2)``."""
    loA, hiA = XA.min(axis=1), XA.max(axis=1)
    loB, hiB = XB.min(axis=1), XB.max(axis=1)
    lb = np.linalg.norm(np.maximum(0.0, np.maximum(loB - hiA, loA - hiB)), axis=1)
    ca, cb = XA[:, -1] - XA[:, 0], XB[:, -1] - XB[:, 0]
    dirs = (np.stack([-ca[:, 1], ca[:, 0]], 1), np.stack([-cb[:, 1], cb[:, 0]], 1), XB.mean(1) - XA.mean(1))
    for d in dirs:
        n = np.linalg.norm(d, axis=1, keepdims=True)
        u = d / np.maximum(n, 1e-300)
        pa = np.einsum("kjc,kc->kj", XA, u)
        pb = np.einsum("kjc,kc->kj", XB, u)
        sep = np.maximum(pb.min(1) - pa.max(1), pa.min(1) - pb.max(1))
        lb = np.maximum(lb, np.where(n[:, 0] > 0, sep, 0.0))
    return lb


# ---------------------------------------------------------------------------- the test
def curve_self_intersection(nets: FloatArray, ranges: FloatArray, tol: Tolerance) -> CurveSimplicity:
    """Whether a closed curve, given by its Bezier pieces, intersects itself.

    Parameters
    ----------
    nets : (m, p + 1, 3) float
        Homogeneous nets of the rational Bezier pieces, in order around the curve (the end
        of each is the start of the next, the last ends where the first starts).
    ranges : (m, 2) float
        Their parameter intervals.
    tol : Tolerance
        ``linear`` (two points closer than it intersect), ``max_boxes`` (pairs examined) and
        ``max_depth`` (halvings of a pair).

    Returns
    -------
    CurveSimplicity
    """
    nets = np.asarray(nets, float)
    ranges = np.asarray(ranges, float)
    X = nets[..., :2] / nets[..., 2:3]
    point = np.all(X == X[:, :1], axis=(1, 2))  # a piece that is a single point adds nothing
    if point.all():
        return CurveSimplicity("undecided", X[0, 0], reason="the curve is a single point")
    nets, ranges = nets[~point], ranges[~point]
    w = nets[..., 2]
    cells = _Cells(nets, ranges, rational=bool(np.any(w != w.ravel()[0])))
    straight = nets.shape[1] == 2
    eps = tol.linear

    # ---- every cell one-to-one, at least three cells
    for _ in range(MAX_SPLITS + 1):
        start, width = cells.arcs()
        wide = np.flatnonzero(width >= CELL_CONE)
        if len(cells) < 3:
            wide = np.arange(len(cells))
        if not len(wide):
            break
        if len(cells) + len(wide) > MAX_CELLS or cells.depth[wide].max() >= MAX_SPLITS:
            k = int(wide[0])
            where = cells.points[k].mean(axis=0)
            return CurveSimplicity("undecided", where, cells=len(cells),
                                   reason=f"the tangent turns too fast or vanishes near ({where[0]:.6g}, {where[1]:.6g})")
        cells.split(wide)

    # ---- neighbouring cells meet only at their shared end point
    stuck: list[tuple[int, FloatArray]] = []
    for _ in range(MAX_SPLITS + 1):
        start, width = cells.arcs()
        M = len(cells)
        a = np.arange(M)
        b = (a + 1) % M
        bad = np.flatnonzero(~_corner_ok(start, width, a, b))
        if not len(bad):
            break
        X = cells.points
        diam = np.linalg.norm(X.max(axis=1) - X.min(axis=1), axis=1)
        small = (np.maximum(diam[a[bad]], diam[b[bad]]) < _CORNER_CELL * eps) | straight
        small |= np.maximum(cells.depth[a[bad]], cells.depth[b[bad]]) >= MAX_SPLITS
        for k in bad[small]:
            hit = _cusp_witness(cells, int(k), int((k + 1) % M), eps)
            if hit is not None:
                return CurveSimplicity("intersects", hit[0], hit[1], cells=len(cells))
            E = X[k, -1]
            stuck.append((int(k), E))
        bad = bad[~small]
        if not len(bad):
            break
        which = np.unique(np.concatenate([a[bad], b[bad]]))
        if len(cells) + len(which) > MAX_CELLS:
            E = X[bad[0], -1]
            return CurveSimplicity("undecided", E, cells=len(cells), reason="too many cells at the corners")
        cells.split(which)

    # ---- cells at least one apart: branch and bound
    res = _separate(cells, straight, tol)
    if res.verdict == "clear" and stuck:
        E = stuck[0][1]
        return CurveSimplicity("undecided", E, cells=len(cells), pairs=res.pairs,
                               reason=f"the curve turns back on itself (a cusp) near ({E[0]:.6g}, {E[1]:.6g})")
    return res


def _cusp_witness(cells: _Cells, ka: int, kb: int, eps: float) -> tuple[FloatArray, FloatArray] | None:
    """Two points of neighbouring cells closer than ``eps``, both ``2 eps`` from the shared end."""
    s = np.linspace(0.0, 1.0, _WITNESS_SAMPLES)
    na = np.repeat(cells.nets[ka][None], len(s), axis=0)
    nb = np.repeat(cells.nets[kb][None], len(s), axis=0)
    pa, _ = _eval(na, s)
    pb, _ = _eval(nb, s)
    E = pa[-1]
    # distance of every sample of A to the polyline through the samples of B, then the exact point
    a0 = np.repeat(pa, len(s) - 1, axis=0)
    b0 = np.tile(pb[:-1], (len(s), 1))
    b1 = np.tile(pb[1:], (len(s), 1))
    d, _, frac = segment_distances(a0, a0, b0, b1)
    d = d.reshape(len(s), len(s) - 1)
    j = np.argmin(d, axis=1)
    tb = (j + frac.reshape(len(s), len(s) - 1)[np.arange(len(s)), j]) / (len(s) - 1)
    qb, _ = _eval(nb, tb)
    dist = np.linalg.norm(pa - qb, axis=1)
    far = (np.linalg.norm(pa - E, axis=1) > 2 * eps) & (np.linalg.norm(qb - E, axis=1) > 2 * eps)
    ok = far & (dist < eps)
    if not ok.any():
        return None
    i = int(np.argmax(ok))
    ra, rb = cells.ranges[ka], cells.ranges[kb]
    params = np.array([ra[0] + s[i] * (ra[1] - ra[0]), rb[0] + tb[i] * (rb[1] - rb[0])])
    return 0.5 * (pa[i] + qb[i]), params


def _candidates(X: FloatArray, eps: float) -> tuple[IntArray, IntArray]:
    """Pairs ``i < j`` of cells at least one apart whose control boxes come within ``eps``."""
    M = len(X)
    lo, hi = X.min(axis=1) - eps, X.max(axis=1)
    out_i, out_j = [], []
    chunk = max(1, _CHUNK // max(M, 1))
    for s in range(0, M, chunk):
        i = np.arange(s, min(M, s + chunk))
        over = (lo[i, None, 0] <= hi[None, :, 0]) & (lo[None, :, 0] <= hi[i, None, 0])
        over &= (lo[i, None, 1] <= hi[None, :, 1]) & (lo[None, :, 1] <= hi[i, None, 1])
        ii, jj = np.nonzero(over)
        ii = i[ii]
        sel = (jj > ii + 1) & ~((ii == 0) & (jj == M - 1))
        out_i.append(ii[sel])
        out_j.append(jj[sel])
    if not out_i:
        return np.zeros(0, np.intp), np.zeros(0, np.intp)
    return np.concatenate(out_i).astype(np.intp), np.concatenate(out_j).astype(np.intp)


def _separate(cells: _Cells, straight: bool, tol: Tolerance) -> CurveSimplicity:
    eps = tol.linear
    ia, ib = _candidates(cells.points, eps)
    na, nb = cells.nets[ia], cells.nets[ib]
    ra, rb = cells.ranges[ia], cells.ranges[ib]
    pairs = 0
    for depth in range(tol.max_depth + 1):
        if not len(na):
            return CurveSimplicity("clear", cells=len(cells), pairs=pairs)
        pairs += len(na)
        if pairs > tol.max_boxes:
            where = (na[0, 0, :2] / na[0, 0, 2])
            return CurveSimplicity("undecided", where, cells=len(cells), pairs=pairs,
                                   reason=f"more than Tolerance.max_boxes = {tol.max_boxes} cell pairs")
        XA, XB = na[..., :2] / na[..., 2:3], nb[..., :2] / nb[..., 2:3]
        if straight:
            d, s, t = segment_distances(XA[:, 0], XA[:, -1], XB[:, 0], XB[:, -1])
            # parameters of the fractions on rational straight cells
            s = s * na[:, 0, 2] / np.maximum(s * na[:, 0, 2] + (1 - s) * na[:, -1, 2], 1e-300)
            t = t * nb[:, 0, 2] / np.maximum(t * nb[:, 0, 2] + (1 - t) * nb[:, -1, 2], 1e-300)
        else:
            keep = _separation(XA, XB) <= eps
            na, nb, ra, rb, XA, XB = na[keep], nb[keep], ra[keep], rb[keep], XA[keep], XB[keep]
            if not len(na):
                return CurveSimplicity("clear", cells=len(cells), pairs=pairs)
            d, s, t = _close_points(na, nb)
        hit = np.flatnonzero(d < eps)
        if len(hit):
            k = int(hit[np.argmin(d[hit])])
            pa, _ = _eval(na[k:k + 1], s[k:k + 1])
            pb, _ = _eval(nb[k:k + 1], t[k:k + 1])
            params = np.array([ra[k, 0] + s[k] * (ra[k, 1] - ra[k, 0]), rb[k, 0] + t[k] * (rb[k, 1] - rb[k, 0])])
            return CurveSimplicity("intersects", 0.5 * (pa[0] + pb[0]), params, cells=len(cells), pairs=pairs)
        if straight:  # exact distances: every pair is decided
            return CurveSimplicity("clear", cells=len(cells), pairs=pairs)
        if depth == tol.max_depth:
            break
        ha, rha = halve_pieces(na, ra)
        hb, rhb = halve_pieces(nb, rb)
        ca = (2 * np.arange(len(na)))[:, None] + np.array([0, 0, 1, 1])
        cb = (2 * np.arange(len(nb)))[:, None] + np.array([0, 1, 0, 1])
        na, ra = ha[ca.ravel()], rha[ca.ravel()]
        nb, rb = hb[cb.ravel()], rhb[cb.ravel()]
    where = na[0, 0, :2] / na[0, 0, 2]
    return CurveSimplicity("undecided", where, cells=len(cells), pairs=pairs,
                           reason=f"cell pairs within tolerance after Tolerance.max_depth = {tol.max_depth} halvings")
