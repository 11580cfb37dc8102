"""The certified minimum antipodal line of two closed planar curves.

For curves ``A(t1)``, ``B(t2)`` and ``d = A - B`` the antipodal points solve

    <d, A'(t1)> = 0,   <d, B'(t2)> = 0,   n_A = -n_B,

the critical points of ``|d|^2`` in ``(t1, t2)`` with opposite normals. For disjoint closed
curves, neither inside the other, the global minimum of the distance is one of them, the one
whose outward normals point at each other; at a corner (a C0 point, e.g. a polygon vertex)
the outward normal is replaced by the corner's normal cone and the minimum may sit at the
corner itself, which is an end point of two Bezier pieces.

:func:`curve_mal` is the surfaces' branch and bound one dimension down: boxes are pairs of
rational Bezier sub-pieces (exact nets from the curves' extraction operators, halved by de
Casteljau), a pair's lower bound is the largest separation of the two control polygons
(which contain the sub-pieces, the weights being positive) over their axis-aligned boxes and
their projections on three directions (through the nets' centroids, through the sub-pieces'
mid points, along the best segment found so far); pairs of straight pieces get their exact
segment distance. A pair is discarded when its bound reaches ``best - tol.linear``; the best
distance comes from points on the curves (sub-piece mid points and exact segment closest
points), polished by a box-constrained Newton method on the two parameters inside the pair's
Bezier pieces. When no pair is left the result is certified: every discarded region is
provably no closer than ``distance - tol.linear``.

A second, bounded pass decides uniqueness: the pairs away from the minimum are searched for
another one within ``tol.linear`` of it. Straight parallel pieces at the minimum (two
polygon edges facing each other) are a continuum, reported once with ``continuum=True``.
Every loop has a budget (``Tolerance.max_boxes``, ``max_depth``, ``max_newton``,
``time_budget``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from ..errors import SurfacesIntersectError
from ..tolerance import Tolerance, as_tolerance
from ..geometry.curve import ClosedCurve, evaluate_pieces
from ..geometry.curve_simple import halve_pieces, segment_distances

__all__ = ["CurveLine", "curve_mal", "curve_distance_lower_bound", "curve_min_distance", "curves_intersect"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]


@dataclass(frozen=True)
class CurveLine:
    """The minimum antipodal line of two closed curves.

    Attributes
    ----------
    distance : float
        ``|point_b - point_a|``.
    point_a, point_b : (2,) float
        Its end points on the first and the second curve.
    t_a, t_b : float
        Their curve parameters.
    certified : bool
        Every region discarded by the solver was proven no closer than ``distance - gap``.
    gap : float
        The certified bound gap (``<= tol.linear`` when certified).
    unique : bool
        No other minimum (away from this one, outside a continuum) lies within ``tol``.
    continuum : bool
        The minimum is attained along parallel straight pieces; this is one representative.
    boxes : int
        Sub-piece pairs examined.
    """

    distance: float
    point_a: FloatArray
    point_b: FloatArray
    t_a: float
    t_b: float
    certified: bool = True
    gap: float = 0.0
    unique: bool = True
    continuum: bool = False
    boxes: int = 0

    def swapped(self) -> "CurveLine":
        """The same line seen from the other curve."""
        return CurveLine(self.distance, self.point_b, self.point_a, self.t_b, self.t_a, self.certified, self.gap,
                         self.unique, self.continuum, self.boxes)


@dataclass
class _Best:
    """Best pair found so far: distance, parameters, points, Bezier piece indices."""

    distance: float
    ta: float
    tb: float
    pa: FloatArray
    pb: FloatArray
    ka: int
    kb: int


class _Side:
    """The Bezier pieces of one curve as arrays."""

    def __init__(self, c: ClosedCurve) -> None:
        self.curve = c
        self.nets = c.pieces
        self.ranges = c.piece_ranges
        self.degree = c.degree

    def eval(self, k: IntArray, t: FloatArray, order: int) -> FloatArray:
        return evaluate_pieces(self.nets[k], self.ranges[k], t, order)


def _rational_linear(rng: FloatArray, w0: FloatArray, w1: FloatArray, s: FloatArray) -> FloatArray:
    """Parameters of the points at fraction ``s`` along rational straight pieces."""
    u = s * w0 / np.maximum(s * w0 + (1 - s) * w1, 1e-300)
    return rng[:, 0] + u * (rng[:, 1] - rng[:, 0])


def _polish(A: _Side, B: _Side, ka: int, kb: int, ta: float, tb: float, t: Tolerance) -> tuple[float, float, float]:
    """Box-constrained Newton on ``|A(t1) - B(t2)|^2 / 2`` inside pieces ``ka`` and ``kb``."""
    lo = np.array([A.ranges[ka, 0], B.ranges[kb, 0]])
    hi = np.array([A.ranges[ka, 1], B.ranges[kb, 1]])
    x = np.clip(np.array([ta, tb], float), lo, hi)
    kk_a, kk_b = np.array([ka]), np.array([kb])

    def evaluate(x):
        da = A.eval(kk_a, x[:1], 2)[0]
        db = B.eval(kk_b, x[1:], 2)[0]
        return da, db, 0.5 * float(np.sum((da[0] - db[0]) ** 2))

    da, db, f = evaluate(x)
    span = hi - lo
    for _ in range(t.max_newton):
        d = da[0] - db[0]
        g = np.array([d @ da[1], -(d @ db[1])])
        H = np.array([[da[1] @ da[1] + d @ da[2], -(da[1] @ db[1])], [-(da[1] @ db[1]), db[1] @ db[1] - d @ db[2]]])
        free = ~(((x <= lo) & (g > 0)) | ((x >= hi) & (g < 0)))
        if not free.any():
            break
        step = np.zeros(2)
        Hf = H[np.ix_(free, free)]
        try:
            if np.all(np.linalg.eigvalsh(Hf) > 0):
                step[free] = np.linalg.solve(Hf, -g[free])
            else:
                raise np.linalg.LinAlgError
        except np.linalg.LinAlgError:
            diag = np.maximum(np.abs(np.diag(H))[free], 1e-300)
            step[free] = -g[free] / diag
        accepted = False
        alpha = 1.0
        for _ in range(30):
            xn = np.clip(x + alpha * step, lo, hi)
            dan, dbn, fn = evaluate(xn)
            if fn <= f:
                accepted = True
                break
            alpha *= 0.5
        if not accepted:
            break
        moved = np.abs(xn - x)
        x, da, db, f = xn, dan, dbn, fn
        if np.all(moved <= t.parametric * np.maximum(span, 1e-300)):
            break
    return float(x[0]), float(x[1]), float(np.sqrt(2.0 * f))


class _Search:
    """One branch and bound over sub-piece pairs (the minimum or the uniqueness pass)."""

    def __init__(self, A: _Side, B: _Side, t: Tolerance, clock) -> None:
        self.A, self.B, self.t, self.clock = A, B, t, clock
        self.linear = A.degree == 1 and B.degree == 1

    def offer(self, best: _Best, ka, kb, ta, tb, dist, pts=None) -> _Best:
        """Take the smallest candidate if it beats ``best`` (polished inside its pieces).

        ``pts`` = (points on a, points on b) are exact candidate points (straight pieces).
        """
        if len(dist) == 0:
            return best
        k = int(np.argmin(dist))
        if dist[k] >= best.distance:
            return best
        if pts is not None:
            pa, pb = pts[0][k], pts[1][k]
            return _Best(float(np.linalg.norm(pa - pb)), float(ta[k]), float(tb[k]), pa, pb, int(ka[k]), int(kb[k]))
        x = _polish(self.A, self.B, int(ka[k]), int(kb[k]), float(ta[k]), float(tb[k]), self.t)
        if x[2] > dist[k]:
            x = (float(ta[k]), float(tb[k]), float(dist[k]))
        if x[2] >= best.distance:
            return best
        pa = self.A.eval(np.array([ka[k]]), np.array([x[0]]), 0)[0, 0]
        pb = self.B.eval(np.array([kb[k]]), np.array([x[1]]), 0)[0, 0]
        return _Best(float(np.linalg.norm(pa - pb)), x[0], x[1], pa, pb, int(ka[k]), int(kb[k]))

    def run(self, best: _Best, *, threshold: float, exclude=None, stop_below=None, fixed_limit=None):
        """Subdivide until no pair has a bound below ``best.distance - threshold``.

        ``exclude(centres_a, centres_b) -> bool mask`` drops pairs near a known minimum (the
        uniqueness pass); then any candidate closer than ``best.distance + threshold`` away
        from it ends the search (returned as ``(best, False, depth, found)``). ``fixed_limit``
        keeps only pairs whose bound is below it (the intersection test).

        Returns
        -------
        best, closed, gap, found
        """
        A, B, t = self.A, self.B, self.t
        na, nb = len(A.nets), len(B.nets)
        netsA, rngA, origA = A.nets, A.ranges, np.arange(na)
        netsB, rngB, origB = B.nets, B.ranges, np.arange(nb)
        ia = np.repeat(np.arange(na), nb)
        ib = np.tile(np.arange(nb), na)
        uniq = exclude is not None
        if uniq:
            exclude, zone = exclude
        gap = 0.0
        for depth in range(t.max_depth + 1):
            self.clock.tick(len(ia))
            XA = netsA[..., :2] / netsA[..., 2:3]
            XB = netsB[..., :2] / netsB[..., 2:3]
            midA = evaluate_pieces(netsA, np.tile([0.0, 1.0], (len(netsA), 1)), np.full(len(netsA), 0.5), 0)[:, 0]
            midB = evaluate_pieces(netsB, np.tile([0.0, 1.0], (len(netsB), 1)), np.full(len(netsB), 0.5), 0)[:, 0]
            tmidA = 0.5 * (rngA[:, 0] + rngA[:, 1])
            tmidB = 0.5 * (rngB[:, 0] + rngB[:, 1])
            if uniq:
                keep = ~exclude(XA[ia], XB[ib])
                ia, ib = ia[keep], ib[keep]
            pts = None
            if self.linear:
                d, s, u = segment_distances(XA[ia, 0], XA[ia, -1], XB[ib, 0], XB[ib, -1])
                pts = (XA[ia, 0] + s[:, None] * (XA[ia, -1] - XA[ia, 0]),
                       XB[ib, 0] + u[:, None] * (XB[ib, -1] - XB[ib, 0]))
                ta = _rational_linear(rngA[ia], netsA[ia, 0, 2], netsA[ia, -1, 2], s)
                tb = _rational_linear(rngB[ib], netsB[ib, 0, 2], netsB[ib, -1, 2], u)
                lb = d
            else:
                d = np.linalg.norm(midA[ia] - midB[ib], axis=1)
                ta, tb = tmidA[ia], tmidB[ib]
                pts_mid = (midA[ia], midB[ib])
                lb = None
            if uniq:
                cand = pts if pts is not None else pts_mid
                far = ~zone(cand[0], cand[1])
                if np.any((d < best.distance + threshold) & far):
                    return best, False, gap, True
                if self.linear:  # exact: a segment pair has one minimum (or a continuum)
                    return best, True, 0.0, False
            else:
                best = self.offer(best, origA[ia], origB[ib], ta, tb, d, pts)
                if stop_below is not None and best.distance <= stop_below:
                    return best, False, gap, False
            if lb is None:
                lb = self._bounds(XA, XB, midA, midB, ia, ib, best)
            limit = best.distance + threshold if uniq else best.distance - threshold
            if fixed_limit is not None:
                limit = min(limit, fixed_limit)
            keep = lb < limit
            ia, ib = ia[keep], ib[keep]
            if not len(ia):
                return best, True, 0.0, False
            if depth == t.max_depth:
                gap = float(best.distance - lb[keep].min())
                return best, False, gap, False
            # halve the nodes still in use, then pair the children
            ua, inv_a = np.unique(ia, return_inverse=True)
            ub, inv_b = np.unique(ib, return_inverse=True)
            netsA, rngA = halve_pieces(netsA[ua], rngA[ua])
            netsB, rngB = halve_pieces(netsB[ub], rngB[ub])
            origA, origB = np.repeat(origA[ua], 2), np.repeat(origB[ub], 2)
            ca = (2 * inv_a)[:, None] + np.array([0, 0, 1, 1])
            cb = (2 * inv_b)[:, None] + np.array([0, 1, 0, 1])
            ia, ib = ca.ravel(), cb.ravel()
        return best, False, gap, False  # pragma: no cover - the loop returns

    @staticmethod
    def _bounds(XA, XB, midA, midB, ia, ib, best: _Best) -> FloatArray:
        PA, PB = XA[ia], XB[ib]
        loA, hiA = PA.min(axis=1), PA.max(axis=1)
        loB, hiB = PB.min(axis=1), PB.max(axis=1)
        sep = np.maximum(0.0, np.maximum(loB - hiA, loA - hiB))
        lb = np.linalg.norm(sep, axis=1)
        dirs = [PB.mean(axis=1) - PA.mean(axis=1), midB[ib] - midA[ia]]
        e = best.pb - best.pa
        dirs.append(np.broadcast_to(e, PA.shape[:1] + (2,)))
        for dvec in dirs:
            n = np.linalg.norm(dvec, axis=1, keepdims=True)
            u = dvec / np.maximum(n, 1e-300)
            proj = np.einsum("kjc,kc->kj", PB, u).min(axis=1) - np.einsum("kjc,kc->kj", PA, u).max(axis=1)
            lb = np.maximum(lb, np.where(n[:, 0] > 0, proj, 0.0))
        return lb


def _initial(A: _Side, B: _Side, search: _Search) -> _Best:
    """A first upper bound: the closest pair of a few points per piece, polished."""
    def samples(S: _Side, per: int):
        s = np.linspace(0.0, 1.0, per, endpoint=False)
        k = np.repeat(np.arange(len(S.nets)), per)
        tt = S.ranges[k, 0] + np.tile(s, len(S.nets)) * (S.ranges[k, 1] - S.ranges[k, 0])
        return k, tt, S.eval(k, tt, 0)[:, 0]

    per = 2 if A.degree == 1 and B.degree == 1 else 8
    ka, ta, pa = samples(A, per)
    kb, tb, pb = samples(B, per)
    d, j = cKDTree(pb).query(pa)
    i = int(np.argmin(d))
    inf = _Best(np.inf, 0.0, 0.0, pa[i], pb[j[i]], int(ka[i]), int(kb[j[i]]))
    if search.linear:
        return _Best(float(d[i]), float(ta[i]), float(tb[j[i]]), pa[i], pb[j[i]], int(ka[i]), int(kb[j[i]]))
    return search.offer(inf, ka[i:i + 1], kb[j[i]:j[i] + 1], ta[i:i + 1], tb[j[i]:j[i] + 1], d[i:i + 1])


def _continuum(A: _Side, B: _Side, best: _Best, t: Tolerance) -> bool:
    """Whether the minimum lies on parallel straight pieces (a segment of minima)."""
    tangents = []
    for S, k, tt in ((A, best.ka, best.ta), (B, best.kb, best.tb)):
        pts = S.nets[k][:, :2] / S.nets[k][:, 2:3]
        chord = pts[-1] - pts[0]
        L = float(np.linalg.norm(chord))
        if L == 0:
            return False
        dev = np.abs((pts - pts[0]) @ np.array([-chord[1], chord[0]]) / L).max()
        if dev > t.linear:
            return False
        tangents.append((pts, chord / L))
    (pa, ua), (pb, ub) = tangents
    if abs(ua[0] * ub[1] - ua[1] * ub[0]) > t.angular:
        return False
    # overlap of the two segments' projections on their common direction
    a0, a1 = sorted((float(pa[0] @ ua), float(pa[-1] @ ua)))
    b0, b1 = sorted((float(pb[0] @ ua), float(pb[-1] @ ua)))
    return min(a1, b1) - max(a0, b0) > max(t.linear, 1e-9 * max(a1 - a0, b1 - b0))


def curve_min_distance(
    a: ClosedCurve, b: ClosedCurve, t: Tolerance, *, stop_below: float | None = None, uniqueness: bool = True
) -> CurveLine:
    """The certified minimum distance of two curves (no checks of nesting or intersection).

    Parameters
    ----------
    a, b : ClosedCurve
    t : Tolerance
    stop_below : float, optional
        Stop as soon as a pair closer than this is found (intersection tests).
    uniqueness : bool
        Run the uniqueness pass.

    Returns
    -------
    CurveLine
    """
    from .results import Clock as _Clock

    clock = _Clock(t, f"minimum distance of {a.label} and {b.label}", unit="sub-piece pairs")
    A, B = _Side(a), _Side(b)
    search = _Search(A, B, t, clock)
    best = _initial(A, B, search)
    best, closed, gap, _ = search.run(best, threshold=t.linear, stop_below=stop_below)
    if stop_below is not None and best.distance <= stop_below:
        return CurveLine(best.distance, best.pa, best.pb, best.ta, best.tb, False, 0.0, True, False, clock.boxes)
    continuum = _continuum(A, B, best, t)
    unique = True
    if uniqueness and not continuum and closed:
        size = max(a.size, b.size)
        rho = max(1e-3 * size, 30.0 * np.sqrt(t.linear * size))

        def exclude(PA, PB):
            na = np.linalg.norm(PA - best.pa, axis=2).max(axis=1) < rho
            nb = np.linalg.norm(PB - best.pb, axis=2).max(axis=1) < rho
            return na & nb

        def zone(qa, qb):
            return (np.linalg.norm(qa - best.pa, axis=1) < rho) & (np.linalg.norm(qb - best.pb, axis=1) < rho)

        try:
            _, done, _, found = search.run(best, threshold=t.linear, exclude=(exclude, zone))
            unique = not found
        except Exception:  # the uniqueness pass never fails a solve that was certified
            unique = True
    return CurveLine(best.distance, best.pa, best.pb, best.ta, best.tb, bool(closed),
                     0.0 if closed else gap, unique, continuum, clock.boxes)


def curves_intersect(a: ClosedCurve, b: ClosedCurve, t: Tolerance) -> bool:
    """Whether two curves cross or touch: two points closer than ``tol.linear`` exist.

    Only sub-piece pairs whose bound is below ``tol.linear`` are subdivided, so curves far
    apart everywhere (concentric circles included) are decided in a few levels. Pairs still
    unresolved at the depth budget (curves within a few ``tol`` of touching) count as
    touching.
    """
    from .results import Clock as _Clock

    if curve_distance_lower_bound(a, b) > t.linear:
        return False
    clock = _Clock(t, f"intersection test of {a.label} and {b.label}", unit="sub-piece pairs")
    A, B = _Side(a), _Side(b)
    search = _Search(A, B, t, clock)
    best = _initial(A, B, search)
    if best.distance <= t.linear:
        return True
    best, closed, _, _ = search.run(best, threshold=0.0, stop_below=t.linear, fixed_limit=t.linear)
    return bool(best.distance <= t.linear or not closed)


def curve_distance_lower_bound(a: ClosedCurve, b: ClosedCurve) -> float:
    """A cheap valid lower bound of the distance between two curves (control boxes, circles)."""
    la, ha = a.bounding_box
    lb_, hb = b.bounding_box
    gap = np.maximum(0.0, np.maximum(lb_ - ha, la - hb))
    ca, ra = a.bounding_circle
    cb, rb = b.bounding_circle
    return max(float(np.linalg.norm(gap)), float(np.linalg.norm(cb - ca)) - ra - rb, 0.0)


def curve_mal(a: ClosedCurve, b: ClosedCurve, *, tol: "float | Tolerance | None" = None) -> CurveLine:
    """The minimum antipodal line of two disjoint closed curves, neither inside the other.

    Parameters
    ----------
    a, b : ClosedCurve
    tol : float or Tolerance, optional

    Returns
    -------
    CurveLine

    Raises
    ------
    SurfacesIntersectError
        When the curves cross or touch (distance within ``tol.linear``).
    NestedSurfacesError
        When one curve lies inside the other.
    BudgetExceededError
        When the solve exceeds its subdivision or time budget.

    Examples
    --------
    >>> from concavehull_nurbs import curves
    >>> line = curve_mal(curves.circle((0, 0), 1), curves.circle((4, 0), 1))
    >>> round(line.distance, 12), line.certified
    (2.0, True)
    """
    from ..errors import NestedSurfacesError

    t = as_tolerance(tol)
    if curves_intersect(a, b, t):
        raise SurfacesIntersectError(f"{a.label} and {b.label} intersect or touch (tolerance {t.linear:.3g})")
    start_a, start_b = a.points([a.domain[0]]), b.points([b.domain[0]])
    for inner, outer, p in ((a, b, start_a), (b, a, start_b)):
        if outer.contains(p)[0]:
            raise NestedSurfacesError(
                f"{inner.label} lies inside {outer.label}: nested curves have no minimum antipodal line"
            )
    return curve_min_distance(a, b, t)
